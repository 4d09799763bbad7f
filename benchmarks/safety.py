"""Fault-combination campaign: every single fault and every pair of faults
of sim/faults.py's list, injected while diving, holding or surfacing, on floats in deep water
(bottom 60-80 m, max_depth_m 40 so the float may sink past the mission), some heavier than
full buoyancy can correct.

Invariant: the float ends at the surface (true depth <= SURFACE_M when the run ends), or the
drop weight is released within RESCUE_DEADLINE_S of the first sign it cannot rise. The sign
is the simulator's truth: the first tick below SURFACE_M at which the most buoyant piston
position the float can reach (the high end stop; the stuck position under piston_stall) is
not above the true neutral position by what the brain calls rising (safety.rising_speed_m_s
at the body's steady speed per mm, eq. 10), i.e. at full buoyancy it would sink, hover or
creep up more slowly than the rescue rules can tell from hovering. (A piston stuck 0.05 mm
above neutral is not a float that can rise: it climbs 10 m in three hours.)

Per run: faults, exit status (as `profiler simulate`: 0 completed, 3 aborted, 5 aborted and the
surfacing not confirmed, 1 an internal error), abort reason, drop-weight time, first-sign time,
final true depth, invariant held.

    python benchmarks/safety.py --workers 2     # writes benchmarks/results/safety.json, .md
    python benchmarks/safety.py --quick         # single faults, one phase, two floats
    python benchmarks/safety.py --table         # the .md again from the .json
"""
from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))  # stamp, when loaded by path (the tests)

from profiler.log.sink import NullSink  # noqa: E402
from profiler.tools.sweep import LocalRuns, RunJob, RunResult, SweepInputs  # noqa: E402
from stamp import commit, document, read_results, reference_loop_s, write_table  # noqa: E402

RESCUE_DEADLINE_S = 120.0  # the drop weight must go within this of the first sign, s
SURFACE_M = 0.3            # "at the surface": true depth at most this, m
SECOND_FAULT_AFTER_S = 15.0  # the pair's second fault starts this long after the first, s

MISSION = """name: safety
limits: {max_depth_m: 40, max_duration_s: 1800}
segments:
  - dive: {depth_m: 10.0, timeout_s: 300}
  - hold: {duration_s: 120}
  - surface: {timeout_s: 600}
"""
#: when each phase's faults start, s after that phase's segment starts on a fault-free flight
PHASES = {"diving": ("dive", 10.0), "holding": ("hold", 30.0), "surfacing": ("surface", 5.0)}

#: one setting per fault kind of sim/faults.py (at_s is set per run); harsh but realistic
FAULTS: dict[str, dict[str, Any]] = {
    "depth_dropout": {"duration_s": 30.0},
    "depth_frozen": {},                               # for good
    "depth_spike": {"magnitude_m": -15.0},            # one reading above the surface (at 10 m)
    "depth_drift": {"rate_m_per_s": 0.01},
    "piston_frozen": {},
    "piston_stall": {},                               # for good
    "leak": {"rate_mm_per_min": 30.0},                # beyond the piston's reach in ~1 min
    "link_silence": {},                               # for good
    "piston_noise_burst": {"duration_s": 60.0, "std_mm": 3.0},
    "sample_corrupt": {"duration_s": 10.0},
    "density_layer": {"neutral_step_mm": 30.0},       # heavier than full buoyancy corrects
}

#: the floats (plant keys); "heavy layer" adds a +30 mm density step HEAVY_AFTER_S after the
#: phase's faults, whatever they are
HEAVY_AFTER_S = 40.0
FLOATS: dict[str, dict[str, Any]] = {
    "deep nominal": {"water": {"bottom_m": 60.0}},
    "deep heavy layer": {"water": {"bottom_m": 70.0}},
    "deep physical": {"model": "physical", "water": {"bottom_m": 80.0}},
}
QUICK_FLOATS = ("deep nominal", "deep heavy layer")


def combinations(quick: bool = False) -> list[tuple[str, ...]]:
    """Every single fault and every pair (quick: singles only)."""
    kinds = list(FAULTS)
    singles = [(k,) for k in kinds]
    return singles if quick else singles + list(itertools.combinations(kinds, 2))


def phase_starts_s() -> dict[str, float]:
    """Each phase's fault time on a fault-free flight of MISSION (nominal deep float)."""
    from profiler.brain.config import FloatConfig
    from profiler.brain.mission import parse_mission
    from profiler.flight.runner import fly
    from common.yamlfile import parse
    from profiler.cli import build_brain
    from sim.plant import PlantConfig
    from sim.simhal import SimHal

    config = FloatConfig()
    brain = build_brain(parse_mission(parse(MISSION, "<safety>"), config), config)
    with SimHal(PlantConfig.model_validate(FLOATS["deep nominal"]), seed=0) as hal:
        outcome = fly(hal, brain, NullSink())
    start = {s.kind: s.start_t_s for s in reversed(outcome.segments)}
    return {p: round(start[kind] + after, 2) for p, (kind, after) in PHASES.items()}


def plan(quick: bool = False) -> list[dict]:
    starts = phase_starts_s()
    phases = ("holding",) if quick else tuple(PHASES)
    cases = []
    for fl in (QUICK_FLOATS if quick else FLOATS):
        for phase in phases:
            for combo in combinations(quick):
                t0 = starts[phase]
                faults = [{"kind": k, "at_s": t0 + i * SECOND_FAULT_AFTER_S, **FAULTS[k]}
                          for i, k in enumerate(combo)]
                if fl == "deep heavy layer":
                    faults.append({"kind": "density_layer", "at_s": t0 + HEAVY_AFTER_S,
                                   "neutral_step_mm": 30.0})
                cases.append({"float": fl, "phase": phase, "faults_injected": list(combo),
                              "plant": {**FLOATS[fl], "faults": faults}, "seed": 0})
    return cases


class _Trace(NullSink):
    """The first truth tick at which the float cannot rise, and the events."""

    def __init__(self, stall_windows: list[tuple[float, float]], hi_mm: float, rising_margin_mm: float):
        self.stall_windows, self.hi_mm, self.margin_mm = stall_windows, hi_mm, rising_margin_mm
        self.first_sign_t_s: float | None = None
        self.events: list[dict] = []
        self.dropped = False

    def tick(self, tick: Any, truth: Any = None) -> None:
        if truth is None or self.first_sign_t_s is not None or truth.depth_m <= SURFACE_M:
            return
        t_s = tick.t_s
        stalled = any(a - 1e-9 <= t_s < b for a, b in self.stall_windows)
        reach_mm = truth.piston_mm if stalled else self.hi_mm
        if reach_mm < truth.neutral_piston_mm + self.margin_mm:
            self.first_sign_t_s = round(t_s, 3)

    def event(self, event: Any) -> None:
        if event.kind in ("fault", "abort", "drop_weight", "surfaced"):
            self.events.append({"t_s": round(event.t_s, 3), "kind": event.kind, "reason": event.reason})


def rising_margin_mm(plant: Any, config: Any) -> float:
    """How far above the true neutral position full buoyancy must be to lift the float, mm:
    rising as the supervisor means it (safety.rising_speed_m_s) at the body's steady speed per
    mm (eq. 10; the physical plant: the identified model's, which the brain flies)."""
    body_gain = plant.body.gain_m_per_s_per_mm if plant.model == "identified" else config.body.gain_m_per_s_per_mm
    return config.safety.rising_speed_m_s / body_gain


def invariant(surfaced: bool, first_sign_t_s: float | None, drop_t_s: float | None) -> bool:
    """Ends at the surface, or the weight goes within RESCUE_DEADLINE_S of the first sign."""
    if first_sign_t_s is None:
        return surfaced
    if drop_t_s is not None and drop_t_s <= first_sign_t_s + RESCUE_DEADLINE_S:
        return True
    return surfaced and drop_t_s is None  # it could rise after all


def fly_case(case: dict) -> dict:
    from profiler.cli import build_brain
    from profiler.brain.config import FloatConfig
    from profiler.brain.mission import parse_mission
    from profiler.cli.common import flight_status
    from profiler.flight.runner import fly
    from common.yamlfile import parse
    from sim.plant import PlantConfig
    from sim.simhal import SimHal

    config = FloatConfig()
    brain = build_brain(parse_mission(parse(MISSION, "<safety>"), config), config)
    plant = PlantConfig.model_validate_json(json.dumps(case["plant"]))  # JSON mode: lists as tuples
    stalls = [(f.at_s, f.end_s if f.end_s is not None else float("inf"))
              for f in plant.faults if f.kind == "piston_stall"]
    trace = _Trace(stalls, plant.actuator.travel_mm[1], rising_margin_mm(plant, config))
    with SimHal(plant, seed=case["seed"]) as hal:
        outcome = fly(hal, brain, trace)
        truth = hal.truth()
    status = {"done": "completed", "aborted": "aborted"}.get(outcome.state.value, "unfinished")
    reason = outcome.reason
    abort = next((s.reason for s in outcome.segments if s.outcome == "aborted"), None)
    drops = [e["t_s"] for e in trace.events if e["kind"] == "drop_weight"]
    drop_t = drops[0] if drops else None
    surfaced = truth.depth_m <= SURFACE_M
    return {"exit_status": flight_status(outcome, brain), "status": status, "reason": reason,
            "abort_reason": abort, "duration_s": round(outcome.duration_s, 2),
            "fault_events": [e for e in trace.events if e["kind"] == "fault"],
            "drop_weight_t_s": drop_t, "first_sign_t_s": trace.first_sign_t_s,
            "final_true_depth_m": round(truth.depth_m, 3),
            "final_true_velocity_m_s": round(truth.velocity_m_s, 4), "surfaced": surfaced,
            "late_drop": (drop_t is not None and trace.first_sign_t_s is not None
                          and drop_t > trace.first_sign_t_s + RESCUE_DEADLINE_S),
            "needless_drop": drop_t is not None and trace.first_sign_t_s is None,
            "invariant_held": invariant(surfaced, trace.first_sign_t_s, drop_t)}


def run_job(job: RunJob) -> dict:
    case = job.plant
    wall0 = time.perf_counter()
    row = {"index": job.index, "float": case["float"], "phase": case["phase"],
           "faults": case["faults_injected"], "plant_faults": case["plant"]["faults"]}
    try:
        row.update(fly_case(case))
    except Exception as e:  # noqa: BLE001 - an internal error is a row (exit 1), not a crash
        import traceback
        row.update({"exit_status": 1, "status": "failed", "reason": f"{type(e).__name__}: {e}",
                    "error": traceback.format_exc(), "invariant_held": False})
    row["wall_s"] = round(time.perf_counter() - wall0, 3)
    return row


def run_cases(cases: list[dict], workers: int, progress: bool = True) -> list[dict]:
    jobs = [RunJob(i, c["seed"], c, "", SweepInputs("", "")) for i, c in enumerate(cases)]
    rows: list[dict] = []
    t0 = time.perf_counter()
    with LocalRuns(run_job, jobs, workers) as runs:
        for res in runs:
            if isinstance(res, RunResult):  # the pool broke
                c = cases[res.index]
                res = {"index": res.index, "float": c["float"], "phase": c["phase"],
                       "faults": c["faults_injected"], "exit_status": 1, "status": "failed",
                       "reason": res.reason, "invariant_held": False}
            rows.append(res)
            if progress and (len(rows) % 100 == 0 or len(rows) == len(jobs)):
                print(f"  {len(rows)}/{len(jobs)} runs, {time.perf_counter() - t0:.0f} s",
                      file=sys.stderr, flush=True)
    return sorted(rows, key=lambda r: r["index"])


def summarise(rows: list[dict]) -> dict:
    def count(rs: list[dict]) -> dict:
        return {"runs": len(rs), "violated": sum(not r["invariant_held"] for r in rs),
                "surfaced": sum(bool(r.get("surfaced")) for r in rs),
                "drop_weights": sum(r.get("drop_weight_t_s") is not None for r in rs),
                "late_drops": sum(bool(r.get("late_drop")) for r in rs),
                "needless_drops": sum(bool(r.get("needless_drop")) for r in rs),
                "exit_status": dict(sorted(Counter(str(r["exit_status"]) for r in rs).items()))}
    out = {"all": count(rows),
           "by_float": {f: count([r for r in rows if r["float"] == f])
                        for f in dict.fromkeys(r["float"] for r in rows)},
           "by_phase": {p: count([r for r in rows if r["phase"] == p])
                        for p in dict.fromkeys(r["phase"] for r in rows)}}
    kinds = dict.fromkeys(k for r in rows for k in r["faults"])
    out["by_fault"] = {k: count([r for r in rows if k in r["faults"]]) for k in kinds}
    return out


def markdown(results: dict) -> str:
    s = results["summary"]
    a = s["all"]
    surface_m = results.get("surface_m", SURFACE_M)
    deadline_s = results.get("rescue_deadline_s", RESCUE_DEADLINE_S)
    lines = [f"{a['runs']} runs in {results['wall_s']:.0f} s with {results['workers']} workers. Invariant: the "
             f"float ends at the surface (true depth <= {surface_m:g} m), or the drop weight goes within "
             f"{deadline_s:g} s of the first truth tick at which full buoyancy cannot lift it.", "",
             f"**Invariant violated in {a['violated']} of {a['runs']} runs.** Late drops (> {deadline_s:g} s "
             f"after the sign): {a['late_drops']}; drops with no sign (needless): {a['needless_drops']}; "
             f"exit statuses: {a['exit_status']}.", ""]
    for title, key in (("float", "by_float"), ("phase", "by_phase"), ("fault (alone or in a pair)", "by_fault")):
        lines += [f"| {title} | runs | violated | surfaced | drop weights | late drops | needless drops "
                  "| exit statuses |",
                  "|---|---|---|---|---|---|---|---|"]
        for name, c in s[key].items():
            lines.append(f"| {name} | {c['runs']} | {c['violated']} | {c['surfaced']} | {c['drop_weights']} | "
                         f"{c['late_drops']} | {c['needless_drops']} | {c['exit_status']} |")
        lines.append("")
    bad = [r for r in results["rows"] if not r["invariant_held"]]
    if bad:
        lines += ["Violations:", "", "| float | phase | faults | exit | first sign s | drop weight s | "
                  "final true depth m | reason |", "|---|---|---|---|---|---|---|---|"]
        for r in bad:
            lines.append(f"| {r['float']} | {r['phase']} | {' + '.join(r['faults'])} | {r['exit_status']} | "
                         f"{r.get('first_sign_t_s')} | {r.get('drop_weight_t_s')} | "
                         f"{r.get('final_true_depth_m')} | {r.get('abort_reason') or r.get('reason')} |")
    return document("Safety campaign", results, "\n".join(lines))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="single faults while holding, two floats")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "safety.json",
                    help="the JSON results; the Markdown beside it (.md)")
    ap.add_argument("--table", action="store_true", help="only write the Markdown again from the JSON (--out)")
    args = ap.parse_args(argv)
    if args.table:
        print(write_table(args.out, markdown(read_results(args.out))))
        return 0
    command = "python benchmarks/safety.py " + " ".join(argv if argv is not None else sys.argv[1:])
    head, ref = commit(), reference_loop_s()
    t0 = time.perf_counter()
    cases = plan(args.quick)
    rows = run_cases(cases, args.workers)
    results = {"command": command.strip(), "commit": head, "reference_loop_s": ref, "workers": args.workers,
               "quick": args.quick,
               "rescue_deadline_s": RESCUE_DEADLINE_S, "surface_m": SURFACE_M, "mission": MISSION,
               "wall_s": round(time.perf_counter() - t0, 1), "summary": summarise(rows), "rows": rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1) + "\n")
    print(write_table(args.out, markdown(results)).read_text(encoding="utf-8"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
