"""`profiler sweep`: one mission over many simulated plants drawn from distributions.

By job:

- `distributions`  what a plant spec may give instead of a number (uniform, loguniform, ...)
- `spec`           the plant spec parsed, and the runs planned from it (their plants, seeds)
- `runs`           what a run is given and gives back, and the runs on local processes or Dask
- `summary`        the sweep's summary: per segment percentiles, outcomes, abort causes, worst runs
- `files`          what a sweep writes: summary.json, runs.csv, the worst runs' plant files

The package plans the runs, hands them to a per-run worker function on local processes or on
a Dask cluster, and summarises the results. It never imports the simulator: the worker (which
does) is given by the CLI (profiler.cli.sweep_worker.run_one). Everything is importable from
`profiler.tools.sweep` itself.
"""
from __future__ import annotations

from profiler.tools.sweep.distributions import DISTRIBUTIONS, Choice, LogUniform, Normal, Uniform
from profiler.tools.sweep.files import SWEEP_FILES, prepare_out, run_name, runs_csv, write_results
from profiler.tools.sweep.runs import (
    DaskRuns,
    LocalRuns,
    RunJob,
    RunResult,
    SweepInputs,
    Worker,
    failed_result,
    segment_metrics,
)
from profiler.tools.sweep.spec import (
    Draw,
    PlantSpec,
    RunPlan,
    check_plants,
    dotted,
    load_spec,
    parse_spec,
    plan_runs,
    plant_yaml,
    sensor_seed,
)
from profiler.tools.sweep.summary import (
    MAX_LISTED_PER_KIND,
    PERCENTILES,
    SEGMENT_METRICS,
    WORST_CRITERIA,
    format_summary,
    reason_group,
    summarise,
)

__all__ = ["DISTRIBUTIONS", "MAX_LISTED_PER_KIND", "PERCENTILES", "SEGMENT_METRICS", "SWEEP_FILES",
           "WORST_CRITERIA", "Choice", "DaskRuns", "Draw", "LocalRuns", "LogUniform", "Normal",
           "PlantSpec", "RunJob", "RunPlan", "RunResult", "SweepInputs", "Uniform", "Worker",
           "check_plants", "dotted", "failed_result", "format_summary", "load_spec", "parse_spec",
           "plan_runs", "plant_yaml", "prepare_out", "reason_group", "run_name", "runs_csv",
           "segment_metrics", "sensor_seed", "summarise", "write_results"]
