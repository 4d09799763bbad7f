"""The paper's step responses, reproduced through the whole pipeline (docs/design.md#measuring-a-step).

For each trial: a plant file (the identified float, no noise, at rest at the start depth), a
mission holding the target, `profiler simulate` on them, then overshoot and settling time
measured on the log's /sim/truth. Writes benchmarks/results/paper_steps.json and prints a
Markdown table.

    python benchmarks/paper_steps.py            # writes benchmarks/results/paper_steps.json and .md
    python benchmarks/paper_steps.py --table    # the .md again from the .json
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from profiler.cli import main as profiler
from profiler.log import read_log
from profiler.flight.metrics import step_metrics
from stamp import document, read_results, stamp, write_table

TRIALS = [  # (controller, start m, target m, hold s, what the paper or docs/design.md says)
    ("pi", 0.5, 1.5, 300, "about 34 % / 45 s"),
    ("pid", 0.5, 1.5, 300, "about 17 % / 52 s"),
    ("pi", 1.5, 3.5, 300, "Figure 10: overshoot up to about 30 %"),
    ("pid", 1.5, 3.5, 300, "Figure 13"),
    ("pi", 3.7, 1.5, 400, "Figure 11: about 100 s, error within ±0.02 m"),
]
QUIET = "sensors: {depth_noise_m: 0.0, depth_resolution_m: 0.0, piston_noise_mm: 0.0}\n"


def trial(workdir: Path, controller: str, start_m: float, target_m: float, hold_s: float) -> dict:
    name = f"{controller}-{start_m:g}-{target_m:g}"
    plant = workdir / f"{name}-plant.yaml"
    plant.write_text(QUIET + f"initial: {{depth_m: {start_m}, piston_mm: 0.0}}\n")
    config = workdir / "float.yaml"
    config.write_text(QUIET)
    mission = workdir / f"{name}.yaml"
    mission.write_text(f"name: {name}\ncontroller: {controller}\nsegments:\n"
                       f"  - hold: {{depth_m: {target_m}, duration_s: {hold_s}}}\n")
    log = workdir / f"{name}.mcap"
    status = profiler(["simulate", str(mission), "--plant", str(plant), "--config", str(config),
                       "--log", str(log), "--quiet"])
    if status != 0:
        raise SystemExit(f"{name}: profiler simulate exited with {status}")
    truth = read_log(log).topic("/sim/truth")
    t = np.array([m["t_s"] for m in truth])
    z = np.array([m["depth_m"] for m in truth])
    m = step_metrics(t, z, start_m, target_m)
    return {"controller": controller, "start_m": start_m, "target_m": target_m,
            "overshoot_pct": round(m.overshoot_pct, 2), "settling_s": round(m.settling_s, 2),
            "error_after_hold_mm": round(1000 * m.final_error_m, 2), "hold_s": hold_s}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", action="store_true", help="only write the .md again from the .json (runs nothing)")
    args = ap.parse_args(argv)
    out = Path(__file__).parent / "results" / "paper_steps.json"
    if args.table:
        print(write_table(out, markdown(read_results(out))))
        return 0
    results = {"command": "python benchmarks/paper_steps.py", **stamp(),
               "plant": "identified (eq. 9, 10), no sensor noise, from rest"}
    with tempfile.TemporaryDirectory() as tmp:
        results["trials"] = [dict(trial(Path(tmp), c, a, b, h), paper=p) for c, a, b, h, p in TRIALS]
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(write_table(out, markdown(results)).read_text(encoding="utf-8"))
    print(f"written to {out}", file=sys.stderr)
    return 0


def markdown(results: dict) -> str:
    """benchmarks/results/paper_steps.md (docs/controller.md's table), from the results alone."""
    lines = ["| controller | step | overshoot | 5 % settling | error after hold | paper / docs/design.md |",
             "|---|---|---|---|---|---|"]
    for r in results["trials"]:
        lines.append(f"| {r['controller'].upper()} | {r['start_m']:g} m -> {r['target_m']:g} m | "
                     f"{r['overshoot_pct']:.1f} % | {r['settling_s']:.1f} s | "
                     f"{r['error_after_hold_mm']:+.1f} mm after {r['hold_s']} s | {r['paper']} |")
    return document("The paper's step responses", results, f"Plant: {results['plant']}.", "\n".join(lines))

if __name__ == "__main__":
    sys.exit(main())
