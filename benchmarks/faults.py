"""The fault matrix: each fault of the plant file, while diving and while holding, flown
through `profiler simulate` over a population (three onsets within the phase, three seeds of
the sensor noise), and what the float did (docs/faults.md).

For each run: when the fault was first detected (the first `fault` or `abort` event at or
after its onset), what the float did (rode through or aborted, exit status, the drop weight),
whether it was at the surface at the end (the simulator's truth) and whether the log passes
the log checker. Per fault and scenario: how many runs detected it, the median and the worst
delay, the single run of the matrix as it was (the scenario's at_s, seed 0), and the
failures: a missed detection (that single run detects the fault, this run does not), an early
detection (a `fault` or `abort` before the onset) and a needless drop (the weight released
while, by the simulator's truth, the most buoyant piston position the float could reach was
above neutral by what the brain calls rising, as benchmarks/safety.py judges it).
Writes benchmarks/results/faults.json and .md, docs/faults.md's table.

    python benchmarks/faults.py --workers 1        # 13 faults x 2 scenarios x 3 onsets x 3 seeds
    python benchmarks/faults.py --quick            # the single-run matrix as before: one onset, seed 0
    python benchmarks/faults.py --only leak-3.0-180s-seed1 --keep DIR   # one run, its files kept
    python benchmarks/faults.py --table            # the .md again from the .json
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's profiler, whatever the editable install points at
sys.path.insert(0, str(ROOT / "benchmarks"))  # stamp, when loaded by path (tests/test_faults.py)

from profiler.brain.config import FloatConfig  # noqa: E402
from profiler.cli import main as profiler  # noqa: E402
from profiler.log import read_log  # noqa: E402
from sim.plant import PlantConfig  # noqa: E402
from safety import rising_margin_mm as safety_rising_margin_mm  # noqa: E402
from stamp import document, read_results, stamp, write_table  # noqa: E402

CHECK_LOG = ROOT.parent / "shared" / "tools" / "check_log.py"
SURFACE_M = 0.2  # "at the surface": true depth under this, m

#: (kind, parameters) as written in a plant file; at_s is added per run.
FAULTS = [
    ("depth_dropout", {"duration_s": 30}),
    ("depth_frozen", {}),
    ("depth_spike", {"magnitude_m": 1.0}),
    ("depth_drift", {"rate_m_per_s": 0.001}),
    ("piston_frozen", {}),
    ("piston_stall", {}),
    ("leak", {"rate_mm_per_min": 3.0}),
    ("leak", {"rate_mm_per_min": 0.5}),
    ("link_silence", {"duration_s": 5}),
    ("piston_noise_burst", {"duration_s": 10, "std_mm": 3.0}),
    ("piston_noise_burst", {"duration_s": 10, "std_mm": 20.0}),
    ("sample_corrupt", {"duration_s": 1}),
    ("density_layer", {"neutral_step_mm": -2.0}),
]


class Scenario(NamedTuple):
    """A phase of the mission and when, s on the HAL clock, its faults start: at_s, the single
    onset of the matrix before it was flown over a population, is one of onsets_s."""

    name: str
    depth_m: float
    at_s: float
    onsets_s: tuple[float, ...]


#: On a fault-free flight the dive to 3 m descends from about 1 s to 24 s (settled at 35 s);
#: the hold of 2 m runs from 31 s to 271 s. The onsets cover the descent (accelerating, at
#: full speed, braking) and the first three quarters of the hold.
SCENARIOS = [
    Scenario("diving to 3 m", 3.0, 8.0, (4.0, 8.0, 18.0)),
    Scenario("holding 2 m", 2.0, 60.0, (60.0, 120.0, 180.0)),
]
SEEDS = (0, 1, 2)  # profiler simulate --seed: the sensor noise


def mission(depth_m: float) -> str:
    return (f"name: faults\nlimits: {{max_depth_m: 4.5}}\nsegments:\n  - dive: {{depth_m: {depth_m}}}\n"
            "  - hold: {duration_s: 240}\n  - surface: {}\n")


def run_name(kind: str, params: dict, at_s: float, seed: int) -> str:
    """A run's name (its files', and --only's): kind, parameter values, onset, seed."""
    return "-".join([kind, *(f"{v}" for v in params.values()), f"{at_s:g}s", f"seed{seed}"])


def cases(quick: bool = False) -> list[dict]:
    """Every run of the population, in table order; quick: each scenario's at_s, seed 0."""
    out = []
    for kind, params in FAULTS:
        for sc in SCENARIOS:
            for at_s in (sc.at_s,) if quick else sc.onsets_s:
                for seed in SEEDS[:1] if quick else SEEDS:
                    out.append({"name": run_name(kind, params, at_s, seed), "fault": kind, "parameters": params,
                                "scenario": sc.name, "at_s": at_s, "depth_m": sc.depth_m, "seed": seed})
    return out


def run(workdir: Path, kind: str, params: dict, at_s: float, depth_m: float, seed: int = 0) -> dict:
    name = run_name(kind, params, at_s, seed)
    m = workdir / f"{name}.yaml"
    m.write_text(mission(depth_m))
    p = workdir / f"{name}.plant.yaml"
    p.write_text(json.dumps({"faults": [{"kind": kind, "at_s": at_s, **params}]}))
    log = workdir / f"{name}.mcap"
    with contextlib.redirect_stdout(io.StringIO()):
        status = profiler(["simulate", str(m), "--plant", str(p), "--seed", str(seed), "--log", str(log)])
    c = read_log(log)
    truth = c.topic("/sim/truth")
    stall = (at_s, at_s + params.get("duration_s", float("inf"))) if kind == "piston_stall" else None
    return {
        "fault": kind, "parameters": params, "at_s": at_s, "depth_m": depth_m, "seed": seed,
        "exit_status": status, **_events(c.topic("/mission/event"), at_s, truth, stall),
        "surfaced": truth[-1]["depth_m"] < SURFACE_M,
        "end_t_s": round(truth[-1]["t_s"], 2), "end_depth_m": round(truth[-1]["depth_m"], 3),
        "end_velocity_m_s": round(truth[-1]["velocity_m_s"], 4),
        "log_complete": not c.truncated, "check_log_ok": check_log(log),
    }


def _events(events: list[dict], at_s: float, truth: list[dict], stall: tuple[float, float] | None) -> dict:
    """What the log's events say: the first detection at or after the onset, any before it,
    the abort, the drop weight and, by the truth, whether the float needed it."""
    alarms = [e for e in events if e["kind"] in ("fault", "abort")]
    first = next((e for e in alarms if e["t_s"] >= at_s - 1e-9), None)
    early = next((e for e in alarms if e["t_s"] < at_s - 1e-9), None)
    abort = next((e for e in events if e["kind"] == "abort"), None)
    drop_t_s = next((e["t_s"] for e in events if e["kind"] == "drop_weight"), None)
    spare_mm = None if drop_t_s is None else spare_buoyancy_mm(truth, stall, drop_t_s)
    return {
        "detected_after_s": round(first["t_s"] - at_s, 2) if first else None,
        "detected_as": _detected_as(first),
        "early_detection": {"t_s": round(early["t_s"], 2), "reason": early["reason"]} if early else None,
        "aborted": abort is not None, "abort_reason": abort["reason"] if abort else None,
        "abort_t_s": round(abort["t_s"], 2) if abort else None,
        "drop_weight": drop_t_s is not None,
        "drop_weight_t_s": None if drop_t_s is None else round(drop_t_s, 2),
        "spare_buoyancy_at_drop_mm": spare_mm,
        "needless_drop": spare_mm is not None and spare_mm >= rising_margin_mm(),
    }


def spare_buoyancy_mm(truth: list[dict], stall: tuple[float, float] | None, t_s: float) -> float:
    """At the last truth tick before t_s (the weight's, which moves the neutral position): the
    most buoyant piston position the float can reach (the high stop; the stuck position while
    stalled) less the true neutral position, mm. Full buoyancy lifts the float when this is at
    least what the brain calls rising (rising_margin_mm)."""
    r = next((r for r in reversed(truth) if r["t_s"] < t_s - 1e-9), truth[0])
    stalled = stall is not None and stall[0] - 1e-9 <= r["t_s"] < stall[1]
    return round((r["piston_mm"] if stalled else PlantConfig().actuator.travel_mm[1]) - r["neutral_piston_mm"], 2)


def rising_margin_mm() -> float:
    """benchmarks/safety.py's margin, on the plant and float these runs fly (the defaults), mm."""
    return safety_rising_margin_mm(PlantConfig(), FloatConfig())


def _detected_as(first: dict | None) -> str | None:
    """The detector that fired first (a fault's name), or the abort's reason; None: nothing."""
    if first is None:
        return None
    return first["reason"].split(":")[0] if first["kind"] == "fault" else first["reason"]


def check_log(log: Path) -> str | None:
    """The log checker's verdict ("ok", "ok (null readings)" or its problems); None without it."""
    if not CHECK_LOG.exists():
        return None
    r = subprocess.run([sys.executable, str(CHECK_LOG), str(log), "--sim"], capture_output=True, text=True)
    problems = [line for line in r.stdout.splitlines() if not line.startswith(str(log))]
    # The checker does not yet accept docs/log.md's null for a missing reading.
    known = all("=None has the wrong type" in line and ("depth_m" in line or "piston_mm" in line)
                for line in problems)
    return "ok" if r.returncode == 0 else "ok (null readings)" if known else "; ".join(problems)


def fly(job: tuple[str, dict]) -> dict:
    """One case in workdir (a worker's job): run()'s row with the case's name and scenario."""
    workdir, case = job
    row = run(Path(workdir), case["fault"], case["parameters"], case["at_s"], case["depth_m"], case["seed"])
    return {"name": case["name"], "scenario": case["scenario"], **row}


def fly_all(todo: list[dict], workdir: Path, workers: int) -> list[dict]:
    """The rows of todo, in its order, on `workers` processes (1: in this one)."""
    jobs = [(str(workdir), c) for c in todo]
    rows: list[dict] = []
    t0 = time.perf_counter()
    with contextlib.ExitStack() as stack:
        pool_map = map if workers <= 1 else stack.enter_context(ProcessPoolExecutor(workers)).map
        for row in pool_map(fly, jobs):
            rows.append(row)
            if len(rows) % 20 == 0 or len(rows) == len(jobs):
                print(f"  {len(rows)}/{len(jobs)} runs, {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    return rows


def _group_key(r: dict) -> tuple[str, str, str]:
    return r["fault"], json.dumps(r["parameters"]), r["scenario"]


def summarise(rows: list[dict]) -> list[dict]:
    """Per (fault, parameters, scenario), in table order: the population's figures."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(_group_key(r), []).append(r)
    return [_summary(rs) for rs in groups.values()]


def _summary(rs: list[dict]) -> dict:
    onsets = {sc.name: sc.at_s for sc in SCENARIOS}
    ref = next((r for r in rs if r["seed"] == 0 and r["at_s"] == onsets.get(r["scenario"])), None)
    return {
        "fault": rs[0]["fault"], "parameters": rs[0]["parameters"], "scenario": rs[0]["scenario"],
        **_delays(rs), "as_before_after_s": ref["detected_after_s"] if ref else None,
        "detected_as": _counts(r["detected_as"] or "not detected" for r in rs),
        "did": _counts(_did(r) for r in rs),
        "surfaced": sum(r["surfaced"] for r in rs),
        **_failing(rs, ref),
    }


def _delays(rs: list[dict]) -> dict:
    delays = [r["detected_after_s"] for r in rs if r["detected_after_s"] is not None]
    return {"runs": len(rs), "detected": len(delays),
            "median_after_s": round(statistics.median(delays), 2) if delays else None,
            "worst_after_s": max(delays) if delays else None}


def _failing(rs: list[dict], ref: dict | None) -> dict:
    """The failing runs' names: missed (only when the run as before detects the fault), early
    detections, needless drops, not at the surface at the end, logs the checker refuses; and,
    not failures, the runs whose float did otherwise than in the run as before."""
    detected_as_before = ref is not None and ref["detected_after_s"] is not None
    return {"missed": [r["name"] for r in rs if detected_as_before and r["detected_after_s"] is None],
            "early": [r["name"] for r in rs if r["early_detection"]],
            "needless_drops": [r["name"] for r in rs if r["needless_drop"]],
            "not_surfaced": [r["name"] for r in rs if not r["surfaced"]],
            "log_failures": [r["name"] for r in rs if not _log_ok(r)],
            "did_otherwise": [r["name"] for r in rs if ref is not None and _did(r) != _did(ref)]}


def _counts(items) -> dict[str, int]:
    return dict(Counter(items).most_common())


def _did(r: dict) -> str:
    return (("aborted" if r["aborted"] else "rode through") + (", drop weight" if r["drop_weight"] else "")
            + f" (exit {r['exit_status']})")


def _log_ok(r: dict) -> bool:
    return bool(r["log_complete"]) and r["check_log_ok"] in (None, "ok", "ok (null readings)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=1, help="processes flying the runs (default 1)")
    ap.add_argument("--quick", action="store_true", help="one onset (the one before) and seed 0 per scenario")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="fly only these runs (as the failures name them), "
                    "print their rows; writes no results")
    ap.add_argument("--keep", type=Path, metavar="DIR", help="with --only: leave the mission, plant and log here")
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "faults.json",
                    help="the JSON results; the Markdown beside it (.md)")
    ap.add_argument("--table", action="store_true", help="only write the .md again from the .json (runs nothing)")
    args = ap.parse_args(argv)
    if args.table:
        print(write_table(args.out, markdown(read_results(args.out))))
        return 0
    if args.only:
        return only(args.only, args.keep)
    command = " ".join(["python benchmarks/faults.py", *(argv if argv is not None else sys.argv[1:])])
    results = {"command": command, **stamp(), "workers": args.workers, "quick": args.quick,
               "onsets_s": {sc.name: [sc.at_s] if args.quick else list(sc.onsets_s) for sc in SCENARIOS},
               "as_before_s": {sc.name: sc.at_s for sc in SCENARIOS}, "seeds": list(SEEDS[:1] if args.quick else SEEDS)}
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        rows = fly_all(cases(args.quick), Path(tmp), args.workers)
    results["wall_s"] = round(time.perf_counter() - t0, 1)
    results["summary"] = summarise(rows)
    results["runs"] = rows
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1) + "\n")
    print(write_table(args.out, markdown(results)).read_text(encoding="utf-8"))
    print(f"written to {args.out}", file=sys.stderr)
    return 0


def only(names: list[str], keep: Path | None) -> int:
    """Fly the named runs of the population alone, print each row and its profiler command."""
    by_name = {c["name"]: c for c in cases()}
    unknown = [n for n in names if n not in by_name]
    if unknown:
        print(f"no such run: {', '.join(unknown)} (names: {next(iter(by_name))}, ...)", file=sys.stderr)
        return 2
    with contextlib.ExitStack() as stack:
        workdir = keep or Path(stack.enter_context(tempfile.TemporaryDirectory()))
        workdir.mkdir(parents=True, exist_ok=True)
        for n in names:
            print(json.dumps(fly((str(workdir), by_name[n])), indent=1))
            c = by_name[n]
            print(f"profiler simulate {workdir / n}.yaml --plant {workdir / n}.plant.yaml --seed {c['seed']} "
                  f"--log {workdir / n}.mcap")
    return 0


def _delay(s: float | None) -> str:
    return "-" if s is None else f"{s:g} s"


def _listed(counts: dict[str, int]) -> str:
    """"x" when every run saw x, else "n x, m y"."""
    if len(counts) == 1:
        return next(iter(counts))
    return ", ".join(f"{n} {what}" for what, n in counts.items())


#: (the summary's key, as the tables name it), the failures first
FAILURES = (("missed", "missed"), ("early", "early"), ("needless_drops", "needless drop"),
            ("not_surfaced", "not at the surface"), ("log_failures", "log refused"))


def _false_alarms(s: dict) -> str:
    alarms = [f"{len(s[k])} {what}" for k, what in (("early", "early"), ("needless_drops", "needless drop")) if s[k]]
    return ", ".join(alarms) or "0"


def _times(ts) -> str:
    return ", ".join(f"{t:g}" for t in ts)


def markdown(results: dict) -> str:
    """benchmarks/results/faults.md (docs/faults.md's table), from the results alone."""
    summary, runs = results["summary"], len(results["runs"])
    onsets = "; ".join(f"{name} at {_times(ts)} s" for name, ts in results["onsets_s"].items())
    workers = f"{results['workers']} worker" + "s" * (results["workers"] != 1)
    head = (f"{runs} runs in {results['wall_s']:.0f} s on {workers}. Onsets: {onsets}; seeds "
            f"{_times(results['seeds'])}. \"seed 0, as before\": the single run of the matrix before (onset "
            f"{_times(results['as_before_s'].values())} s, seed 0). Delays run from the onset to the first `fault` "
            "or `abort` event. Failures: missed (not detected, though the run as before is), false alarms: early "
            "(a `fault` or `abort` before the onset) and needless drop (the weight released while, by the "
            "simulator's truth, full buoyancy could lift the float); and a float not at the surface when the "
            "run ends, a log the checker refuses. \"did otherwise\": runs whose float did otherwise than in the "
            "run as before (listed, not counted as failures).")
    counts = {k: sum(len(s[k]) for s in summary) for k, _ in FAILURES}
    head += (f"\n\n**{sum(counts.values())} failures in {runs} runs** ("
             + ", ".join(f"{what} {counts[k]}" for k, what in FAILURES)
             + f"); {sum(len(s['did_otherwise']) for s in summary)} runs did otherwise than the run as before.")
    lines = ["| fault | when | runs | detected | seed 0, as before | median | worst | detected as "
             "| what the float did | surfaced | log | missed | false alarms | did otherwise |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in summary:
        params = ", ".join(f"{k} {v}" for k, v in s["parameters"].items())
        log_ok = "ok" if not s["log_failures"] else f"{len(s['log_failures'])} PROBLEM"
        lines.append(f"| {s['fault']} ({params}) | {s['scenario']} | {s['runs']} | {s['detected']} | "
                     f"{_delay(s['as_before_after_s'])} | {_delay(s['median_after_s'])} | "
                     f"{_delay(s['worst_after_s'])} | {_listed(s['detected_as'])} | {_listed(s['did'])} | "
                     f"{s['surfaced']} | {log_ok} | {len(s['missed'])} | {_false_alarms(s)} | "
                     f"{len(s['did_otherwise'])} |")
    return document("The fault matrix", results, head, "\n".join(lines),
                    run_list(results, FAILURES, "Failing runs"),
                    run_list(results, (("did_otherwise", "did otherwise"),), "Runs that did otherwise"))


def run_list(results: dict, kinds: tuple, title: str) -> str:
    """The runs of these kinds: fault, scenario, onset, seed and what happened."""
    rows = {r["name"]: r for r in results["runs"]}
    lines = ["| run (`--only`) | fault | when | onset | seed | | what happened |", "|---|---|---|---|---|---|---|"]
    for s in results["summary"]:
        for key, what in kinds:
            for name in s[key]:
                lines.append(f"| {name} | {s['fault']} | {s['scenario']} | {rows[name]['at_s']:g} s | "
                             f"{rows[name]['seed']} | {what} | {_happened(rows[name])} |")
    if len(lines) == 2:
        return f"{title}: none."
    return (f"{title} (`python benchmarks/faults.py --only NAME --keep DIR` flies one again and keeps its "
            "files):\n\n" + "\n".join(lines))


def _happened(r: dict) -> str:
    early = r["early_detection"]
    parts = [f"{early['reason']} at {early['t_s']:g} s"] if early else []
    parts.append(f"first detection after the onset: {r['detected_as']} after {r['detected_after_s']:g} s"
                 if r["detected_as"] else "not detected")
    parts.append(_did(r))
    if r["aborted"]:
        parts.append(f"abort at {r['abort_t_s']:g} s: {r['abort_reason']}")
    if r["drop_weight"]:
        parts.append(f"weight at {r['drop_weight_t_s']:g} s, full buoyancy "
                     f"{r['spare_buoyancy_at_drop_mm']:+g} mm from neutral (truth)")
    if not r["surfaced"]:
        parts.append(f"the run ends at {r['end_t_s']:g} s with the float at {r['end_depth_m']:g} m, "
                     f"{r['end_velocity_m_s']:+g} m/s (truth; + is down)")
    return "; ".join(parts)


if __name__ == "__main__":
    sys.exit(main())
