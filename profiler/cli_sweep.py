"""The CLI's per-run worker of `profiler sweep`: one simulation, as `profiler simulate` flies it.

Part of the CLI layer, like profiler/cli.py: it builds the concrete objects (the simulator,
the brain) and is the one other module allowed to import `sim`, lazily (pyproject.toml's
import-linter contract lists it with the reason). It is a module of its own, rather than a
function in profiler/sweep.py, because the orchestration must not import the simulator; and
`run_one` is a module-level function so that local processes and Dask workers can unpickle
it by name (`profiler` must be installed where the workers run).
"""
from __future__ import annotations

import hashlib
import os
import tempfile
import time
import traceback
from pathlib import Path

from profiler.sweep import NoLog, RunJob, RunResult, failed_result, segment_metrics


def run_one(job: RunJob) -> RunResult:
    """Fly job's mission on job's plant with job's sensor seed. Never raises an Exception: a
    run that fails comes back as a failed RunResult with its error and traceback."""
    wall0 = time.perf_counter()
    try:
        return _fly(job, wall0)
    except Exception as e:
        return failed_result(job, f"{type(e).__name__}: {e}", traceback.format_exc(),
                             time.perf_counter() - wall0)


def _fly(job: RunJob, wall0: float) -> RunResult:
    from profiler import yamlfile
    from profiler.cli import _version, build_brain
    from profiler.config import parse_config
    from profiler.mission import parse_mission
    from profiler.runner import fly
    from sim.plant import PlantConfig  # only the CLI may import the simulator
    from sim.simhal import SimHal

    inp = job.inputs
    config, _ = parse_config(yamlfile.parse(inp.config_text, inp.config_file))
    mission = parse_mission(yamlfile.parse(inp.mission_text, inp.mission_file), config)
    calibration = None
    if inp.calibration_text is not None:
        from profiler.calibration import parse_calibration

        calibration = parse_calibration(yamlfile.parse(inp.calibration_text, inp.calibration_file))
    brain = build_brain(mission, config, calibration)
    plant = PlantConfig.model_validate(job.plant)
    log_bytes = None
    with SimHal(plant, seed=job.sensor_seed) as hal:
        if job.log_path is None and not job.return_log:
            outcome = fly(hal, brain, NoLog())
        else:
            from profiler.log import RunLog

            tmp = None
            if job.return_log:
                fd, tmp = tempfile.mkstemp(suffix=".mcap", prefix=f"profiler-sweep-{job.index}-")
                os.close(fd)
            path = Path(tmp or job.log_path)  # type: ignore[arg-type]
            try:
                with RunLog(path, simulated=True) as log:
                    log.metadata("run", {"command": "sweep", "seed": str(job.sensor_seed),
                                         "sweep_seed": str(inp.sweep_seed), "sweep_run": str(job.index),
                                         "plants": inp.spec_file, "profiler": _version(),
                                         "mission": mission.name, "controller": brain.controller})
                    log.attach("mission.yaml", mission.text)
                    log.attach("float.yaml", inp.config_text or
                               "# the default float configuration (the paper's float)\n")
                    log.attach("plant.yaml", job.plant_text)
                    if inp.calibration_text is not None:
                        log.attach("calibration.yaml", inp.calibration_text)
                    outcome = fly(hal, brain, log)
                if tmp is not None:
                    log_bytes = path.read_bytes()
            finally:
                if tmp is not None:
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
    """sha256 over the source of the profiler, hal and sim packages: the same on every Dask
    worker as on the client, or their results are not this code's."""
    import hal.errors
    import profiler.sweep
    import sim.plant  # only the CLI may import the simulator

    h = hashlib.sha256()
    for module in (hal.errors, profiler, sim.plant):
        root = Path(module.__file__).parent
        for p in sorted(root.rglob("*.py")):
            h.update(str(p.relative_to(root.parent)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()
