"""Holding a depth with and without the piston filter's load state (docs/controller.md).

On the identified and the physical plant, our controller, default noise, seeds 0-3:

- at rest at 2 m, 12 minutes of hold: true RMS depth error and piston travel over the last 10;
- a dive from the surface to 3 m, then 10 minutes of hold: the same over the hold after its
  first minute (the load on the piston has just changed with the depth);

each with `estimation.piston_load_psd_v2_s` at its default (the load state) and at 0 (eq. 9
alone, the filter before the load state).

    python benchmarks/holding.py            # writes benchmarks/results/holding.json and .md
    python benchmarks/holding.py --table    # the .md again from the .json
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from control import fly
from profiler.brain.config import FloatConfig
from sim import PlantConfig
from stamp import document, read_results, stamp, write_table

SEEDS = range(4)
PLANTS = {"identified": {}, "physical": {"model": "physical"}}
CASES = {
    "hold at 2 m": ("name: hold\nsegments:\n  - hold: {depth_m: 2.0, duration_s: 720}\n",
                    {"initial": {"depth_m": 2.0}}, 0, 120.0),
    "hold after a dive to 3 m": ("name: dive-hold\nlimits: {max_depth_m: 4.5}\nsegments:\n"
                                 "  - dive: {depth_m: 3.0}\n  - hold: {duration_s: 600}\n", {}, 1, 60.0),
}


def run(args: tuple[str, str, bool, int]) -> dict:
    case, plant_name, load, seed = args
    mission_text, initial, segment, skip_s = CASES[case]
    config = FloatConfig() if load else FloatConfig.model_validate({"estimation": {"piston_load_psd_v2_s": 0.0}})
    plant = PlantConfig.model_validate({**PLANTS[plant_name], **initial})
    target = 2.0 if case == "hold at 2 m" else 3.0
    t, z, x, seg = fly(plant, mission_text, seed, config)
    start = t[seg == segment][0]
    k = (seg == segment) & (t >= start + skip_s)
    minutes = (t[k][-1] - t[k][0]) / 60.0
    return {"case": case, "plant": plant_name, "load_state": load, "seed": seed,
            "rms_mm": round(1000 * float(np.sqrt(np.mean((z[k] - target) ** 2))), 3),
            "travel_mm_per_min": round(float(np.sum(np.abs(np.diff(x[k])))) / minutes, 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", action="store_true", help="only write the .md again from the .json (runs nothing)")
    args = ap.parse_args(argv)
    out = Path(__file__).parent / "results" / "holding.json"
    if args.table:
        print(write_table(out, markdown(read_results(out))))
        return 0
    head = stamp()
    t0 = time.perf_counter()
    jobs = [(c, p, load, s) for c in CASES for p in PLANTS for load in (True, False) for s in SEEDS]
    with Pool(2) as pool:
        runs = pool.map(run, jobs)
    rows = []
    for c in CASES:
        for p in PLANTS:
            for load in (True, False):
                sel = [r for r in runs if (r["case"], r["plant"], r["load_state"]) == (c, p, load)]
                rms = [r["rms_mm"] for r in sel]
                rows.append({"case": c, "plant": p, "load_state": load, "rms_mm_mean": round(statistics.mean(rms), 2),
                             "rms_mm_range": [min(rms), max(rms)],
                             "travel_mm_per_min_mean": round(statistics.mean(r["travel_mm_per_min"] for r in sel), 2)})
    results = {"command": "python benchmarks/holding.py", **head, "seeds": list(SEEDS), "summary": rows,
               "runs": runs, "elapsed_s": round(time.perf_counter() - t0, 1)}
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(write_table(out, markdown(results)).read_text(encoding="utf-8"))
    print(f"written to {out}")
    return 0


def markdown(results: dict) -> str:
    """benchmarks/results/holding.md (docs/controller.md's table), from the results alone."""
    lines = ["| case | plant | load state | true RMS error: mean (range) | piston travel |",
             "|---|---|---|---|---|"]
    for r in results["summary"]:
        lo, hi = r["rms_mm_range"]
        lines.append(f"| {r['case']} | {r['plant']} | {'yes' if r['load_state'] else 'no'} | "
                     f"{r['rms_mm_mean']:.2f} mm ({lo:.2f} to {hi:.2f}) | {r['travel_mm_per_min_mean']:.1f} mm/min |")
    seeds = results["seeds"]
    return document("Holding with and without the piston filter's load state", results,
                    f"Our controller, default noise, seeds {seeds[0]}-{seeds[-1]}:", "\n".join(lines))

if __name__ == "__main__":
    sys.exit(main())
