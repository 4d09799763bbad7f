"""Speed (docs/design.md#targets, docs/speed.md): the cost of one tick of the brain and the speed of a whole
simulated mission with full logging.

- tick: `Brain.tick` (estimate, decide, control) timed alone, every tick of the one-hour
  mission missions/hour.yaml on the simulator, median and 99th percentile;
- whole process: `profiler simulate missions/hour.yaml` as a subprocess (start-up, planning,
  plant, brain, log), simulated time divided by wall time; RUNS runs, as this shared 2-core
  machine's speed varies from run to run by about 10 %: median, fastest and slowest;
- the logs of the runs must be the same bytes (the run is deterministic). Whether an
  optimisation changed behaviour is tests/test_reference.py's question (the reference
  simulation's messages, decoded): a log's bytes differ between machines with other versions
  of numpy, scipy or zstandard, so no hash of them is committed.

    python benchmarks/speed.py          # writes benchmarks/results/speed.json and .md
    python benchmarks/speed.py --table  # the .md again from the .json
"""
from __future__ import annotations

import argparse
import hashlib
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# first: profiler.cli limits the BLAS threads to one before numpy loads, as in `profiler simulate`
from profiler.cli import compose

import numpy as np

from profiler.brain.config import FloatConfig
from profiler.brain.mission import load_mission
from sim import PlantConfig
from stamp import commit, document, read_results, reference_loop_s, write_table

ROOT = Path(__file__).resolve().parents[1]
MISSION = ROOT / "missions" / "hour.yaml"
RUNS = 7


def tick_costs(controller: str | None) -> dict:
    """Each call of Brain.tick timed, on the brain and simulator the composition builds for
    `profiler simulate`.

    The loop is this one, not runner.fly: fly records the metrics and reads the truth
    between ticks, and the tick, run colder, measures slower there although it does the
    same work (docs/speed.md); this loop keeps the figure comparable with the earlier ones."""
    config = FloatConfig()
    mission = load_mission(MISSION, config)
    if controller:
        import dataclasses
        mission = dataclasses.replace(mission, controller=controller)
    t0 = time.perf_counter()
    brain = compose.build_brain(mission, config)
    setup_s = time.perf_counter() - t0
    costs = []
    clock = time.perf_counter_ns
    with compose.sim_hal(PlantConfig(), 0) as hal:
        while not brain.finished:
            sample = hal.read()
            a = clock()
            tick = brain.tick(sample)
            costs.append(clock() - a)
            hal.command(tick.voltage_v)
    c = np.array(costs) / 1000.0
    return {"controller": controller or "tracking (default)", "ticks": len(c),
            "median_us": round(float(np.median(c)), 1), "p99_us": round(float(np.percentile(c, 99)), 1),
            "max_us": round(float(c.max()), 1), "setup_s": round(setup_s, 3)}


def one_run(log: Path) -> tuple[float, float, str, int]:
    """(simulated s, wall s, log sha256, log bytes) of one `profiler simulate` process."""
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "profiler.cli", "simulate", str(MISSION), "--log", str(log)],
                       capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(r.stdout + r.stderr)
    simulated = float(r.stdout.strip().splitlines()[-1].split(": ")[1].split(" s simulated")[0])
    data = log.read_bytes()
    return simulated, wall, hashlib.sha256(data).hexdigest(), len(data)


def whole_process() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        runs = [one_run(Path(tmp) / f"hour-{k}.mcap") for k in range(RUNS)]
    simulated = runs[0][0]
    walls = sorted(r[1] for r in runs)
    hashes = {r[2] for r in runs}
    return {"runs": RUNS, "simulated_s": simulated, "wall_s_median": round(statistics.median(walls), 2),
            "wall_s_fastest": round(walls[0], 2), "wall_s_slowest": round(walls[-1], 2),
            "times_real_time_median": round(simulated / statistics.median(walls), 1),
            "times_real_time_range": [round(simulated / walls[-1], 1), round(simulated / walls[0], 1)],
            "log_bytes": runs[0][3], "log_sha256": sorted(hashes),
            "logs_agree": len(hashes) == 1}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", action="store_true", help="only write the .md again from the .json (runs nothing)")
    args = ap.parse_args(argv)
    out = Path(__file__).parent / "results" / "speed.json"
    if args.table:
        print(write_table(out, markdown(read_results(out))))
        return 0
    head, before = commit(), reference_loop_s()
    results = {"command": "python benchmarks/speed.py", "commit": head,
               "ticks": [tick_costs(None), tick_costs("pi"), tick_costs("pid")],
               "simulate": whole_process()}
    results["reference_loop_s"] = [before, reference_loop_s()]  # before and after the runs
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(write_table(out, markdown(results)).read_text(encoding="utf-8"))
    return 0


def _log_words(s: dict) -> str:
    """What the runs' logs were (results before logs_agree checked them against a hash)."""
    if "log_unchanged" in s:
        return "the expected bytes" if s["log_unchanged"] else "LOG CHANGED"
    return "every run's log the same bytes" if s["logs_agree"] else "THE RUNS' LOGS DIFFER"


def markdown(results: dict) -> str:
    """benchmarks/results/speed.md (docs/speed.md's table), from the results alone."""
    lines = ["| controller | ticks | median | p99 | max | planning before the first tick |",
             "|---|---|---|---|---|---|"]
    for t in results["ticks"]:
        lines.append(f"| {t['controller']} | {t['ticks']} | {t['median_us']} µs | {t['p99_us']} µs | "
                     f"{t['max_us']} µs | {t['setup_s']} s |")
    s = results["simulate"]
    lo, hi = s["times_real_time_range"]
    lines += ["", f"`profiler simulate missions/hour.yaml`, {s['runs']} runs: {s['simulated_s']:.0f} s simulated "
                  f"in {s['wall_s_median']} s of wall time (median; {s['wall_s_fastest']}-{s['wall_s_slowest']} s), "
                  f"{s['times_real_time_median']}x real time (median; {lo}-{hi}x), log {s['log_bytes'] / 1e6:.1f} MB, "
                  f"{_log_words(s)}"]
    return document("Speed", results, "\n".join(lines))

if __name__ == "__main__":
    sys.exit(main())
