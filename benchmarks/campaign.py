"""Campaign: realistic missions over a population of fault-free floats,
the default controller ("tracking") and the paper's PI ("pi") side by side.

Missions: dives up and down with holds, surface then dive again, profiles up and down at
0.05 m/s, and the pool examples missions/cycle.yaml, pool-fig11.yaml and hour.yaml (nominal
and physical floats only: it is long; pool-steps.yaml repeats "updown"; experiment-*.yaml
are not depth missions). Seeds 0-2 on floats the brain's model describes, fewer with model
error (ON_MODEL_SEEDS, OFF_MODEL_SEEDS); the PI flies seed 0 of every cell.
Floats (the plant, the simulated truth; the brain believes the default float): nominal, the
physical plant, neutral offsets and drifts, each
model parameter x0.5 / x0.7 / x1.3 / x2, pairs of them, depth sensors quieter and noisier
than the configuration says. Each run flies as `profiler simulate` does (profiler.flight.runner.fly,
profiler.cli.build_brain, sim.SimHal), on `profiler sweep`'s LocalRuns and segment_metrics.

Per run: exit status (0 completed, 3 aborted), faults, drop weight, abort reason. Per dive:
5 % settling (on the truth) / the true plant's minimum rest-to-rest time
(profiler.brain.trajectory.fastest, full voltage and travel, overshoot allowed; the physical plant:
the nominal identified model's), overshoot, final error. Per hold: true RMS and final error,
steady offset (mean error over the hold's last half). Summaries per float class and
controller, and the campaign's criteria (benchmarks/campaign_summary.py) as pass/fail.

    python benchmarks/campaign.py --workers 2          # the full campaign
    python benchmarks/campaign.py --quick              # a small subset, for trying changes
    python benchmarks/campaign.py --controllers tracking --out /tmp/c.json
    python benchmarks/campaign.py --table              # the .md again from the .json
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from anywhere, without installing
sys.path.insert(0, str(ROOT / "benchmarks"))  # and loaded by path (the tests)

from campaign_summary import CLASSES, criteria, markdown, summarise  # noqa: E402, F401 (the tests use them here)
from profiler.log.sink import NullSink  # noqa: E402
from profiler.tools.sweep import LocalRuns, RunJob, RunResult, SweepInputs, segment_metrics  # noqa: E402
from stamp import commit, read_results, reference_loop_s, write_table  # noqa: E402

CONTROLLERS = ("tracking", "pi")
SEEDS = (0, 1, 2)
QUICK_SEEDS = (0,)
NOMINAL = {"actuator": {"gain_mm_per_s_per_v": 0.444, "time_constant_s": 0.09},
           "body": {"gain_m_per_s_per_mm": 0.0156, "time_constant_s": 10.1}}
PARAMS = (("actuator", "gain_mm_per_s_per_v", "K_x"), ("actuator", "time_constant_s", "tau_x"),
          ("body", "gain_m_per_s_per_mm", "K_b"), ("body", "time_constant_s", "tau_b"))

_HEAD = "limits: {max_depth_m: 4.5, max_duration_s: %d}\nsegments:\n"
MISSIONS: dict[str, str] = {
    "updown": "name: updown\n" + _HEAD % 1500 + """\
  - dive: {depth_m: 1.5, timeout_s: 300}
  - hold: {duration_s: 60}
  - dive: {depth_m: 0.5, timeout_s: 300}
  - hold: {duration_s: 120}
  - dive: {depth_m: 3.0, timeout_s: 300}
  - hold: {duration_s: 90}
  - dive: {depth_m: 2.0, timeout_s: 300}
  - hold: {duration_s: 90}
  - surface: {timeout_s: 300}
""",
    "surface-dive": "name: surface-dive\n" + _HEAD % 1500 + """\
  - dive: {depth_m: 3.0, timeout_s: 300}
  - hold: {duration_s: 90}
  - surface: {timeout_s: 300}
  - dive: {depth_m: 2.0, timeout_s: 300}
  - hold: {duration_s: 90}
  - surface: {timeout_s: 300}
""",
    "profiles": "name: profiles\n" + _HEAD % 1500 + """\
  - dive: {depth_m: 1.0, timeout_s: 300}
  - hold: {duration_s: 60}
  - profile: {to_depth_m: 3.5, speed_m_s: 0.05}
  - hold: {duration_s: 60}
  - profile: {to_depth_m: 1.0, speed_m_s: 0.05}
  - hold: {duration_s: 60}
  - surface: {timeout_s: 300}
""",
}
LONG_MISSIONS = ("hour",)  # in missions/ (like cycle and pool-fig11); seed 0, LONG_FLOATS only
QUICK_MISSIONS = ("updown", "surface-dive")


@dataclass(frozen=True)
class Float:
    name: str
    cls: str    # the summary's class
    band: str   # the dive criterion: pm30, x0.5-2 or physical
    plant: dict


def _scaled(factors: dict[str, float]) -> dict:
    keys = json.loads(json.dumps(NOMINAL))
    for group, key, short in PARAMS:
        if short in factors:
            keys[group][key] = round(NOMINAL[group][key] * factors[short], 6)
    return keys


def _band(factors: dict[str, float]) -> str:
    return "pm30" if all(0.7 - 1e-9 <= f <= 1.3 + 1e-9 for f in factors.values()) else "x0.5-2"


def floats(quick: bool = False) -> list[Float]:
    """The population (plant keys over the default plant)."""
    out = [Float("nominal", "nominal", "pm30", {}), Float("physical", "physical", "physical",
                                                          {"model": "physical"})]
    for mm in (0.1, 0.45, 1, 3, 5):
        for sign in (1, -1):
            out.append(Float(f"offset {sign * mm:+g} mm", "offsets/drifts", "pm30",
                             {"neutral_offset_mm": sign * mm}))
    for d in (0.5, 1.0):
        for sign in (1, -1):
            out.append(Float(f"drift {sign * d:+g} mm/m", "offsets/drifts", "pm30",
                             {"neutral_drift_mm_per_m": sign * d}))
    for rate in (0.1, 0.3):  # the plant's slow drift of x_n (a leak far below the 2 mm/min alarm)
        out.append(Float(f"slow drift {rate:g} mm/min", "offsets/drifts", "pm30",
                         {"faults": [{"kind": "leak", "at_s": 0.0, "rate_mm_per_min": rate}]}))
    for f, cls in ((0.7, "±30 %"), (1.3, "±30 %"), (0.5, "x0.5-x2"), (2.0, "x0.5-x2")):
        for _, _, short in PARAMS:
            out.append(Float(f"{short} x{f:g}", cls, _band({short: f}), _scaled({short: f})))
    for pair in ({"K_b": 0.7, "tau_b": 1.3}, {"K_b": 1.3, "tau_b": 0.7}, {"K_x": 0.7, "K_b": 0.7},
                 {"K_x": 0.5, "K_b": 2.0}, {"K_x": 2.0, "K_b": 0.5}, {"K_b": 0.5, "tau_b": 2.0},
                 {"K_x": 0.5, "tau_b": 2.0}, {"tau_x": 2.0, "tau_b": 0.5}):
        out.append(Float(" ".join(f"{k} x{v:g}" for k, v in pair.items()), "pairs", _band(pair),
                         _scaled(pair)))
    for noise in (0.0005, 0.0008, 0.001, 0.003, 0.005):
        out.append(Float(f"depth noise {1000 * noise:g} mm", "sensors", "pm30",
                         {"sensors": {"depth_noise_m": noise, "depth_resolution_m": 0.002}}))
    if quick:
        keep = ("nominal", "physical", "offset +0.45 mm", "K_b x0.7 tau_b x1.3", "depth noise 0.8 mm")
        out = [f for f in out if f.name in keep]
    return out


def mission_text(name: str, controller: str) -> str:
    text = MISSIONS[name] if name in MISSIONS else (ROOT / "missions" / f"{name}.yaml").read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith("controller:")]
    if controller != "tracking":
        lines.insert(1, f"controller: {controller}")
    return "\n".join(lines) + "\n"


ON_MODEL_CLASSES = ("nominal", "physical", "offsets/drifts", "sensors")
GRID_MISSIONS = ("updown", "surface-dive", "profiles", "cycle", "pool-fig11")
#: seeds per mission: floats whose model the brain knows (the sensor noise matters more), and
#: floats with model error (fewer: the tracking controller plans more on them, so each run
#: costs more)
ON_MODEL_SEEDS = {m: SEEDS for m in GRID_MISSIONS}
OFF_MODEL_SEEDS = {"updown": SEEDS[:2], "surface-dive": SEEDS[:2], "profiles": SEEDS[:1],
                   "cycle": SEEDS[:1], "pool-fig11": SEEDS[:1]}
LONG_FLOATS = ("nominal", "physical")  # hour.yaml, seed 0
PI_SEEDS = SEEDS[:1]  # the paper's PI (and any other controller): seed 0 of each cell


def plan(quick: bool = False, controllers: tuple[str, ...] = CONTROLLERS) -> list[dict]:
    """Every case: (controller, float, mission, seed); long missions first (load balance)."""
    cases = []
    for m in (QUICK_MISSIONS if quick else (*LONG_MISSIONS, *GRID_MISSIONS)):
        for fl in floats(quick):
            if quick:
                seeds = QUICK_SEEDS
            elif m in LONG_MISSIONS:
                seeds = SEEDS[:1] if fl.name in LONG_FLOATS else ()
            else:
                seeds = (ON_MODEL_SEEDS if fl.cls in ON_MODEL_CLASSES else OFF_MODEL_SEEDS)[m]
            for s in seeds:
                for c in controllers:
                    if c != "tracking" and s not in PI_SEEDS:
                        continue
                    cases.append({"controller": c, "float": fl.name, "class": fl.cls, "band": fl.band,
                                  "plant": fl.plant, "mission": m, "seed": s})
    return cases


# --------------------------------------------------------------------------- one run

class _Trace(NullSink):
    """A sink that keeps what the campaign needs: each tick's segment and true depth, and the
    events (faults, abort, drop weight)."""

    def __init__(self) -> None:
        self.t_s: list[float] = []
        self.segment: list[int] = []
        self.depth_m: list[float] = []
        self.events: list[dict] = []

    def tick(self, tick: Any, truth: Any = None) -> None:
        if truth is None:
            return
        aborted = tick.segment is None or tick.state in ("abort", "aborted")
        self.t_s.append(tick.t_s)
        self.segment.append(-1 if aborted else tick.segment)
        self.depth_m.append(truth.depth_m)

    def event(self, event: Any) -> None:
        if event.kind in ("fault", "abort", "drop_weight", "surfaced"):
            self.events.append({"t_s": round(event.t_s, 3), "kind": event.kind, "reason": event.reason,
                                "segment": event.segment})


BOUND_DT_S = 0.1  # the minimum-time LP's step: the bound is within 0.1 s (a 0.05 s step costs several times as much)


def _bound(plant_json: str, start_m: float, target_m: float) -> float:
    from common.model_params import ActuatorParams, BodyParams
    from profiler.brain.model import LinearModel
    from profiler.brain.trajectory import PlanLimits, fastest
    from sim.plant import PlantConfig

    plant = PlantConfig.model_validate_json(plant_json)
    if plant.model == "identified":
        act, body = plant.actuator, plant.body
    else:  # the physical plant: the nominal identified model's minimum
        act, body = ActuatorParams(max_voltage_v=plant.actuator.max_voltage_v,
                                   travel_mm=plant.actuator.travel_mm), BodyParams()
    model = LinearModel(act, body, plant.neutral_offset_mm, plant.neutral_drift_mm_per_m)
    p = fastest(model, (0.0, model.neutral_at(start_m), 0.0, start_m), target_m,
                PlanLimits(act.max_voltage_v, act.travel_mm, no_overshoot=False), dt_s=BOUND_DT_S)
    return p.duration_s if p else math.nan


def _bound_key(plant: dict, start_m: float, target_m: float) -> tuple[str, float, float]:
    keys = {k: v for k, v in plant.items() if k not in ("faults", "sensors")}
    return json.dumps(keys, sort_keys=True), round(start_m, 3), round(target_m, 3)


def bound_s(plant: dict, start_m: float, target_m: float) -> float:
    """Minimum rest-to-rest time, s, on the plant's own linear model (as benchmarks/control.py):
    full voltage and travel, overshoot allowed, from rest at neutral."""
    return _bound(*_bound_key(plant, start_m, target_m))


def _bound_job(job: RunJob) -> tuple:
    return job.plant, _bound(*job.plant)


def add_bounds(rows: list[dict], cases: list[dict], workers: int) -> None:
    """Each dive's bound_s and ratio (settling / bound), each distinct (plant, move) solved once."""
    plant_of = {i: c["plant"] for i, c in enumerate(cases)}
    keys = sorted({_bound_key(plant_of[r["index"]], d["start_m"], d["target_m"])
                   for r in rows for d in r.get("dives", [])})
    jobs = [RunJob(i, 0, k, "", SweepInputs("", "")) for i, k in enumerate(keys)]
    table = {}
    with LocalRuns(_bound_job, jobs, workers) as runs:
        for res in runs:
            if isinstance(res, tuple):
                table[res[0]] = res[1]
    for r in rows:
        for d in r.get("dives", []):
            b = table.get(_bound_key(plant_of[r["index"]], d["start_m"], d["target_m"]), math.nan)
            d["bound_s"] = _r(b, 2)
            sett = d["settling_s"]
            d["ratio"] = _r(sett / b, 3) if sett is not None and b and math.isfinite(b) else None


def _r(x: float | None, nd: int = 6) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), nd)


def run_job(job: RunJob) -> dict:
    """Fly one case (job.plant holds the case dict); never raises: an error is a row with
    status "failed"."""
    case = job.plant
    wall0 = time.perf_counter()
    try:
        row = fly_case(case)
    except Exception as e:  # noqa: BLE001 - a failed run is a row, not a crash
        import traceback
        row = {**_case_fields(case), "status": "failed", "exit_status": 1,
               "reason": f"{type(e).__name__}: {e}", "error": traceback.format_exc()}
    row["index"] = job.index
    row["wall_s"] = round(time.perf_counter() - wall0, 3)
    return row


def _case_fields(case: dict) -> dict:
    return {k: case[k] for k in ("controller", "float", "class", "band", "mission", "seed")}


def fly_case(case: dict) -> dict:
    """One run as `profiler simulate` flies it; the row of the campaign."""
    from common import yamlfile
    from profiler.cli import build_brain
    from profiler.brain.config import FloatConfig
    from profiler.brain.mission import parse_mission
    from profiler.flight.runner import fly
    from sim.plant import PlantConfig
    from sim.simhal import SimHal

    config = FloatConfig()
    text = mission_text(case["mission"], case["controller"])
    mission = parse_mission(yamlfile.parse(text, f"<{case['mission']}>"), config)
    brain = build_brain(mission, config)
    plant = PlantConfig.model_validate_json(json.dumps(case["plant"]))  # JSON mode: lists as tuples
    trace = _Trace()
    with SimHal(plant, seed=case["seed"]) as hal:
        outcome = fly(hal, brain, trace)
    return {**_case_fields(case), **_outcome_fields(outcome, trace), **_segment_rows(outcome.segments, trace)}


def _outcome_fields(outcome: Any, trace: _Trace) -> dict:
    """The run's status, exit status (profiler simulate's), reason, faults and drop weight."""
    state = outcome.state.value
    status = {"done": "completed", "aborted": "aborted"}.get(state, "unfinished")
    reason = outcome.reason
    if status == "aborted":  # the cause, not the `surfaced` event that ended the run (profiler/cli/sweep_worker.py)
        reason = next((s.reason for s in outcome.segments if s.outcome == "aborted"),
                      reason.removeprefix("surfaced after abort: "))
    drops = [e for e in trace.events if e["kind"] == "drop_weight"]
    return {"status": status,
            "exit_status": 0 if status == "completed" else 3,  # profiler simulate's
            "reason": reason, "abort_reason": reason if status == "aborted" else None,
            "duration_s": round(outcome.duration_s, 2),
            "faults": [e for e in trace.events if e["kind"] == "fault"],
            "drop_weight": bool(drops), "drop_weight_t_s": drops[0]["t_s"] if drops else None}


def _segment_rows(segments: list, trace: _Trace) -> dict:
    """{"dives", "holds", "profiles"}: each segment's figures; a move starts at the last target."""
    import numpy as np

    t = np.asarray(trace.t_s)
    seg = np.asarray(trace.segment)
    z = np.asarray(trace.depth_m)
    rows: dict[str, list[dict]] = {"dives": [], "holds": [], "profiles": []}
    previous_target = 0.0
    for s in segments:
        m = segment_metrics(s)
        target = s.target_m
        if s.kind == "dive" and s.step is not None and target is not None:
            rows["dives"].append(_dive_row(s, m, previous_target))
        elif s.kind == "profile" and s.step is not None:
            rows["profiles"].append({"segment": s.index, "start_m": previous_target, "target_m": target,
                                     "outcome": s.outcome, "overshoot_pct": _r(s.step.overshoot_pct, 2),
                                     "rms_error_m": _r(m["rms_error_m"]),
                                     "final_error_m": _r(m["final_error_m"])})
        elif s.kind == "hold" and target is not None:
            rows["holds"].append(_hold_row(s, m, _steady_offset_m(t, seg, z, s.index, target)))
        if s.kind == "surface":
            previous_target = 0.0
        elif target is not None:
            previous_target = target
    return rows


def _dive_row(s: Any, m: dict, start_m: float) -> dict:
    sett = m["settling_s"] if s.outcome == "done" else None
    return {  # bound_s and ratio: add_bounds, once per plant and move
        "segment": s.index, "start_m": start_m, "target_m": s.target_m,
        "outcome": s.outcome, "settling_s": _r(sett, 2), "bound_s": None, "ratio": None,
        "overshoot_pct": _r(s.step.overshoot_pct, 2),
        "final_error_m": _r(s.step.final_error_m)}


def _steady_offset_m(t: Any, seg: Any, z: Any, index: int, target_m: float) -> float | None:
    """The mean true error over the hold's last half, m (None: the hold has no tick)."""
    import numpy as np

    k = np.nonzero(seg == index)[0]
    if not k.size:
        return None
    tk = t[k]
    return float(np.mean(z[k[tk >= tk[0] + 0.5 * (tk[-1] - tk[0])]] - target_m))


def _hold_row(s: Any, m: dict, steady_m: float | None) -> dict:
    return {"segment": s.index, "target_m": s.target_m, "outcome": s.outcome,
            "duration_s": _r(s.duration_s, 2), "rms_error_m": _r(m["rms_error_m"]),
            "final_error_m": _r(m["final_error_m"]),
            "steady_offset_m": _r(steady_m),
            "travel_mm_per_min": _r(m["piston_travel_mm_per_min"], 2)}


def run_cases(cases: list[dict], workers: int, progress: bool = True) -> list[dict]:
    jobs = [RunJob(i, c["seed"], c, "", SweepInputs("", "")) for i, c in enumerate(cases)]
    rows: list[dict] = []
    t0 = time.perf_counter()
    with LocalRuns(run_job, jobs, workers) as runs:
        for res in runs:
            if isinstance(res, RunResult):  # the pool broke: LocalRuns' failed result
                res = {**_case_fields(cases[res.index]), "index": res.index, "status": "failed",
                       "exit_status": 1, "reason": res.reason}
            rows.append(res)
            if progress and (len(rows) % 50 == 0 or len(rows) == len(jobs)):
                print(f"  {len(rows)}/{len(jobs)} runs, {time.perf_counter() - t0:.0f} s",
                      file=sys.stderr, flush=True)
    return sorted(rows, key=lambda r: r["index"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="a small subset (6 floats, 2 missions, 1 seed)")
    ap.add_argument("--controllers", default=",".join(CONTROLLERS), help="comma-separated (tracking,pi,pid)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "campaign.json",
                    help="the JSON results; the Markdown table goes beside it (.md)")
    ap.add_argument("--table", action="store_true", help="only write the Markdown again from the JSON (--out)")
    args = ap.parse_args(argv)
    if args.table:
        print(write_table(args.out, markdown(read_results(args.out))))
        return 0
    controllers = tuple(c.strip() for c in args.controllers.split(",") if c.strip())
    cases = plan(args.quick, controllers)
    command = "python benchmarks/campaign.py " + " ".join(argv if argv is not None else sys.argv[1:])
    head, ref = commit(), reference_loop_s()
    t0 = time.perf_counter()
    rows = run_cases(cases, args.workers)
    add_bounds(rows, cases, args.workers)
    wall = time.perf_counter() - t0
    results = {"command": command.strip(), "commit": head, "workers": args.workers,
               "quick": args.quick, "reference_loop_s": ref, "wall_s": round(wall, 1), "runs": len(rows),
               "summary": summarise(rows), "criteria": {c: criteria(rows, c) for c in controllers},
               "rows": rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1, ensure_ascii=False) + "\n")
    print(write_table(args.out, markdown(results)).read_text(encoding="utf-8"))
    return 0

if __name__ == "__main__":
    sys.exit(main())
