"""Speed (DESIGN.md §6, issue 9): the cost of one tick of the brain and the speed of a whole
simulated mission with full logging.

- tick: `Brain.tick` (estimate, decide, control) timed alone, every tick of the one-hour
  mission missions/hour.yaml on the simulator, median and 99th percentile;
- whole process: `profiler simulate missions/hour.yaml` as a subprocess (start-up, planning,
  plant, brain, log), simulated time divided by wall time.

    python benchmarks/speed.py       # writes benchmarks/results/speed.json
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from profiler.brain import Brain
from profiler.config import FloatConfig
from profiler.mission import load_mission
from sim import PlantConfig, SimHal

ROOT = Path(__file__).resolve().parents[1]
MISSION = ROOT / "missions" / "hour.yaml"


def tick_costs(controller: str | None) -> dict:
    config = FloatConfig()
    mission = load_mission(MISSION, config)
    if controller:
        import dataclasses
        mission = dataclasses.replace(mission, controller=controller)
    t0 = time.perf_counter()
    brain = Brain(mission, config)
    setup_s = time.perf_counter() - t0
    costs = []
    clock = time.perf_counter_ns
    with SimHal(PlantConfig()) as hal:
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


def whole_process() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "hour.mcap"
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "profiler.cli", "simulate", str(MISSION), "--log", str(log)],
                           capture_output=True, text=True, cwd=ROOT)
        wall = time.perf_counter() - t0
        if r.returncode != 0:
            raise SystemExit(r.stdout + r.stderr)
        simulated = float(r.stdout.strip().splitlines()[-1].split(": ")[1].split(" s simulated")[0])
        size = log.stat().st_size
    return {"simulated_s": simulated, "wall_s": round(wall, 2), "times_real_time": round(simulated / wall, 1),
            "log_bytes": size}


def main() -> int:
    results = {"command": "python benchmarks/speed.py",
               "ticks": [tick_costs(None), tick_costs("pi"), tick_costs("pid")],
               "simulate": whole_process()}
    out = Path(__file__).parent / "results" / "speed.json"
    out.write_text(json.dumps(results, indent=2) + "\n")
    print("| controller | ticks | median | p99 | max | planning before the first tick |")
    print("|---|---|---|---|---|---|")
    for t in results["ticks"]:
        print(f"| {t['controller']} | {t['ticks']} | {t['median_us']} µs | {t['p99_us']} µs | "
              f"{t['max_us']} µs | {t['setup_s']} s |")
    s = results["simulate"]
    print(f"\n`profiler simulate missions/hour.yaml`: {s['simulated_s']:.0f} s simulated in {s['wall_s']} s "
          f"of wall time, {s['times_real_time']}x real time, log {s['log_bytes'] / 1e6:.1f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
