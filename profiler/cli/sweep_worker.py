"""The per-run worker of `profiler sweep`: one simulation, as `profiler simulate` flies it.

`run_one` is a module-level function so that local processes and Dask workers can unpickle
it by name (`profiler` must be installed where the workers run). It gets its brain, its
simulator and its log from the composition (profiler/cli/compose.py), like every other flight;
profiler/tools/sweep, which plans the runs and summarises them, never touches the simulator.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import tempfile
import time
import traceback
from pathlib import Path

from profiler.cli import compose
from profiler.cli.common import package_version
from profiler.log.sink import NullSink
from profiler.tools.sweep import RunJob, RunResult, failed_result, segment_metrics


def run_one(job: RunJob) -> RunResult:
    """Fly job's mission on job's plant with job's sensor seed. Never raises an Exception: a
    run that fails comes back as a failed RunResult with its error and traceback."""
    wall0 = time.perf_counter()
    try:
        return _fly(job, wall0)
    except Exception as e:
        return failed_result(job, f"{type(e).__name__}: {e}", traceback.format_exc(),
                             time.perf_counter() - wall0)


def _mission_and_brain(job: RunJob):
    """The mission, and the brain `profiler simulate` would build from the sweep's files."""
    from common import yamlfile
    from profiler.brain.config import parse_config
    from profiler.brain.mission import parse_mission

    inp = job.inputs
    config, _ = parse_config(yamlfile.parse(inp.config_text, inp.config_file))
    mission = parse_mission(yamlfile.parse(inp.mission_text, inp.mission_file), config)
    calibration = None
    if inp.calibration_text is not None:
        from profiler.tools.calibration import parse_calibration

        calibration = parse_calibration(yamlfile.parse(inp.calibration_text, inp.calibration_file))
    return mission, compose.build_brain(mission, config, calibration)


def _fly_logged(job: RunJob, hal, mission, brain, path: Path):
    """Fly with a log at path, with the run's metadata and the files to re-run it alone."""
    from profiler.flight.runner import fly

    inp = job.inputs
    with compose.run_log(path, simulated=True) as log:
        log.metadata("run", {"command": "sweep", "seed": str(job.sensor_seed),
                             "sweep_seed": str(inp.sweep_seed), "sweep_run": str(job.index),
                             "plants": inp.spec_file, "profiler": package_version(),
                             "mission": mission.name, "controller": brain.controller})
        log.attach("mission.yaml", mission.text)
        log.attach("float.yaml", inp.config_text or
                   "# the default float configuration (the paper's float)\n")
        log.attach("plant.yaml", job.plant_text)
        if inp.calibration_text is not None:
            log.attach("calibration.yaml", inp.calibration_text)
        return fly(hal, brain, log)


def _fly(job: RunJob, wall0: float) -> RunResult:
    from profiler.flight.runner import fly

    mission, brain = _mission_and_brain(job)
    plant = compose.plant_from_data(job.plant)
    log_bytes = None
    with compose.sim_hal(plant, job.sensor_seed) as hal:
        if job.log_path is None and not job.return_log:
            outcome = fly(hal, brain, NullSink())
        elif not job.return_log:
            outcome = _fly_logged(job, hal, mission, brain, Path(job.log_path))  # type: ignore[arg-type]
        else:
            fd, tmp = tempfile.mkstemp(suffix=".mcap", prefix=f"profiler-sweep-{job.index}-")
            os.close(fd)
            try:
                outcome = _fly_logged(job, hal, mission, brain, Path(tmp))
                log_bytes = Path(tmp).read_bytes()
            finally:
                Path(tmp).unlink(missing_ok=True)
    status = {"done": "completed", "aborted": "aborted"}.get(outcome.state.value, "unfinished")
    reason = outcome.reason
    if status == "aborted":  # the cause, not the `surfaced` event that ended the run
        reason = next((s.reason for s in outcome.segments if s.outcome == "aborted"),
                      reason.removeprefix("surfaced after abort: "))
    return RunResult(job.index, job.sensor_seed, status, reason, outcome.duration_s,  # type: ignore[arg-type]
                     outcome.ticks, tuple(segment_metrics(s) for s in outcome.segments),
                     wall_s=time.perf_counter() - wall0, log_bytes=log_bytes)


def code_fingerprint() -> str:
    """sha256 over the source of our packages (common, hal, profiler, sim): the same on every
    Dask worker as on the client, or their results are not this code's. The files are read
    where the packages are found; none of them is imported for it."""
    h = hashlib.sha256()
    for package in ("common", "hal", "profiler", "sim"):
        spec = importlib.util.find_spec(package)
        assert spec is not None and spec.submodule_search_locations, package
        root = Path(list(spec.submodule_search_locations)[0])
        for p in sorted(root.rglob("*.py")):
            h.update(str(p.relative_to(root.parent)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()
