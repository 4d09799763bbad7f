"""What a sweep writes in its folder: summary.json, runs.csv, a plant file for each of the
worst runs, and the logs the runs carried back."""
from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from common.errors import InputError, Problem
from profiler.tools.sweep.runs import RunResult
from profiler.tools.sweep.spec import PlantSpec, RunPlan, plant_yaml

__all__ = ["SWEEP_FILES", "prepare_out", "run_name", "runs_csv", "write_results"]

CSV_SEGMENT_FIELDS = ("outcome", "duration_s", "settling_s", "overshoot_pct", "rms_error_m",
                      "max_abs_error_m", "final_error_m", "piston_travel_mm")


def _json_safe(x: Any) -> Any:
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    return x


def _cell(x: Any) -> str:
    if x is None:
        return ""
    if isinstance(x, float):
        return repr(x) if math.isfinite(x) else ""
    if isinstance(x, (dict, list, tuple)):
        return json.dumps(_json_safe(x))
    return str(x)


def runs_csv(plans: Sequence[RunPlan], results: Sequence[RunResult], spec: PlantSpec,
             segment_count: int) -> str:
    """One row per planned run: outcome, every drawn value, every segment's numbers."""
    by_index = {r.index: r for r in results}
    head = ["run", "sensor_seed", "status", "reason", "duration_s", "ticks",
            *(d.name for d in spec.draws),
            *(f"seg{i}_{f}" for i in range(segment_count) for f in CSV_SEGMENT_FIELDS)]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(head)
    for p in plans:
        r = by_index.get(p.index)
        segs = {s["segment"]: s for s in r.segments} if r else {}
        reason = (r.reason.splitlines()[0] if r.reason else "") if r else "not run"
        row = [p.index, p.sensor_seed, r.status if r else "not_run", reason,
               r.duration_s if r else None, r.ticks if r else None, *p.drawn]
        for i in range(segment_count):
            s = segs.get(i, {})
            row.extend(s.get(f) for f in CSV_SEGMENT_FIELDS)
        w.writerow([_cell(c) for c in row])
    return buf.getvalue()


def run_name(index: int, runs: int) -> str:
    return f"run-{index:0{max(4, len(str(max(runs - 1, 0))))}d}"


SWEEP_FILES = ("summary.json", "runs.csv")


def prepare_out(out: Path) -> None:
    """Create DIR, or clear an earlier sweep's files from it. A folder that is not empty and
    holds no summary.json is not ours: InputError."""
    if out.exists() and not out.is_dir():
        raise InputError(Problem("--out must be a folder, this is a file", str(out)))
    if out.is_dir() and any(out.iterdir()):
        if not (out / "summary.json").is_file():
            raise InputError(Problem("--out: this folder is not empty and holds no earlier sweep "
                                     "(summary.json): choose another", str(out)))
        for p in out.iterdir():
            if p.name in SWEEP_FILES or (p.name.startswith("run-") and
                                         p.name.endswith((".plant.yaml", ".mcap"))):
                p.unlink()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(Problem(f"cannot create the folder: {e}", str(out))) from None


def write_results(out: Path, summary: dict[str, Any], plans: Sequence[RunPlan],
                  results: Sequence[RunResult], spec: PlantSpec, segment_count: int,
                  plant_header: Callable[[RunPlan], list[str]], rerun: Callable[[RunPlan, Path], str]) -> None:
    """summary.json, runs.csv, a plant file for each of the worst runs (summary['worst'] gets
    each one's file and re-run command), and the logs the results carry back."""
    by_plan = {p.index: p for p in plans}
    runs = len(plans)
    for entry in summary["worst"]:
        plan = by_plan[entry["run"]]
        path = out / f"{run_name(plan.index, runs)}.plant.yaml"
        path.write_text(plant_yaml(plan.plant, plant_header(plan)), encoding="utf-8")
        entry["plant_file"] = path.name
        entry["command"] = rerun(plan, path)
    for r in results:
        if r.log_bytes is not None:
            (out / f"{run_name(r.index, runs)}.mcap").write_bytes(r.log_bytes)
    (out / "runs.csv").write_text(runs_csv(plans, results, spec, segment_count), encoding="utf-8")
    (out / "summary.json").write_text(json.dumps(_json_safe(summary), indent=1, allow_nan=False) + "\n",
                                      encoding="utf-8")
