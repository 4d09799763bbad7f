"""`profiler calibrate`: find the piston position of neutral buoyancy: dive, hold until the
estimate has converged, surface, write the calibration file."""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any

from common.errors import InputError, Problem
from common import yamlfile
from profiler.cli import compose
from profiler.cli.checks import hardware, plan
from profiler.cli.common import (
    EXIT_NO_RESULT,
    EXIT_OK,
    PORT_HELP,
    add_sim_plant,
    check_seed,
    default_log_path,
    first_request,
    flight_status,
    hal_kind,
    opened,
    package_version,
    stop_on_signals,
)
from profiler.cli.terminal import progress
from profiler.brain.config import FloatConfig, load_config

if TYPE_CHECKING:
    from profiler.brain.records import Tick
    from profiler.tools.calibration import Calibrator


def add_parser(sub: "argparse._SubParsersAction") -> None:
    c = sub.add_parser("calibrate", help="find the piston position of neutral buoyancy: dive, hold until "
                                         "the estimate has converged, surface, write the calibration file")
    c.add_argument("--hal", choices=("serial", "sim"),
                   help="serial: the float (default); sim: the simulator, as fast as the CPU allows "
                        "(--plant implies it)")
    c.add_argument("--port", metavar="DEVICE", help=PORT_HELP)
    add_sim_plant(c)
    c.add_argument("--config", metavar="FLOAT.yaml", help="what the brain believes (default: the paper's float); "
                                                          "its calibrate: section tunes the routine")
    c.add_argument("--depth", type=float, action="extend", nargs="+", metavar="M",
                   help="depth to calibrate at, m (default: the configuration's calibrate.depth_m, 2 m); "
                        "several depths (--depth 1 4, or --depth 1 --depth 4) also measure the drift with depth")
    c.add_argument("--controller", choices=("tracking", "pi", "pid"),
                   help="hold with the paper's PI or PID instead of the default controller (tracking)")
    c.add_argument("--seed", type=int, default=0, help="with --hal sim: random seed of the sensor noise (default 0)")
    c.add_argument("--out", metavar="CAL.yaml", default="calibration.yaml",
                   help="the calibration file to write (default calibration.yaml); written only on success, atomically")
    c.add_argument("--force", action="store_true", help="replace the --out file if it exists (default: refuse)")
    c.add_argument("--log", metavar="OUT.mcap", help="log file (default logs/calibrate-<UTC time>.mcap)")
    c.add_argument("--quiet", action="store_true", help="print nothing on success")
    c.set_defaults(command_fn=command)


def _calibration_depths(args: argparse.Namespace, config: FloatConfig) -> list[float]:
    params = config.calibrate
    depths = list(args.depth) if args.depth else [params.depth_m]
    shallowest = config.surface_threshold_m + params.hold_tolerance_m
    for d in depths:
        if not math.isfinite(d) or d <= shallowest:
            raise InputError(f"--depth {d:g}: must be deeper than {shallowest:g} m (the surface threshold "
                             f"plus calibrate.hold_tolerance_m)")
        if d > config.limits.max_depth_m:
            raise InputError(f"--depth {d:g}: beyond the float configuration's max_depth_m "
                             f"{config.limits.max_depth_m:g} m")
    for a, b in zip(sorted(depths), sorted(depths)[1:]):
        if b - a < 0.1:
            raise InputError(f"--depth: {a:g} m and {b:g} m are closer than 0.1 m: give distinct depths")
    return depths


def _writable(path: Path, what: str) -> None:
    """InputError unless a file can be written at path (its folder is created)."""
    if path.is_dir():
        raise InputError(Problem(f"{what} is a directory", str(path)))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(Problem(f"cannot create the folder of the {what}: {e}", str(path))) from None
    if not os.access(path.parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise InputError(Problem(f"cannot write the {what} (permission denied)", str(path)))


def _output(args: argparse.Namespace) -> Path:
    """The calibration file to write: refused before anything moves unless it can be."""
    from common.outfile import output_target

    out = Path(args.out)
    if not args.force and (out.exists() or out.is_symlink()):
        raise InputError(Problem("the calibration file exists: give --force to replace it, or another --out",
                                 str(out)))
    _writable(out, "calibration file")
    output_target(out, "calibration file")  # a regular file only: refused before anything moves
    return out


def _setup(args: argparse.Namespace, kind: str) -> tuple[list[float], Path, compose.Setup]:
    """Every input checked (InputError, nothing started): the depths, the output, the brain."""
    from profiler.tools.calibration import calibration_mission_text
    from profiler.log import check_log_path
    from profiler.brain.mission import parse_mission

    check_seed(args)
    config, config_text = load_config(args.config)
    start = compose.load_calibration(getattr(args, "calibration", None), config, config_text, args.config)
    depths = _calibration_depths(args, config)
    out = _output(args)
    mission = parse_mission(yamlfile.parse(calibration_mission_text(depths, config.calibrate, args.controller),
                                           "<calibration mission>"), config)
    plant, plant_text = compose.load_plant(args.plant) if kind == "sim" else (None, "")
    plan(args, config, config_text, start, mission, plant)
    log_path = Path(args.log) if args.log else default_log_path(mission)
    check_log_path(log_path)
    brain = compose.build_brain(mission, config, start.file if start else None)
    return depths, out, compose.Setup(config, config_text, mission, plant, plant_text, log_path, brain, start)


@dataclass
class _Run:
    """What the calibration flight gave: its outcome, the calibrator, the file's text (None:
    no result), and in simulation the truth's neutral position at each tick."""

    outcome: Any = None
    calibrator: "Calibrator | None" = None
    result: Any = None
    text: str | None = None
    truth_t: list[float] = field(default_factory=list)
    truth_n: list[float] = field(default_factory=list)


def _result_text(run: _Run, args: argparse.Namespace, kind: str, where: str, setup: compose.Setup,
                 depths: list[float]) -> str:
    from profiler.tools.calibration import calibration_text

    brain = setup.brain
    n = len(depths)
    drift = (f"fitted over {n} depths" if n > 1 else
             "not measured (one depth): the float configuration's")
    header = [f"neutral-buoyancy calibration written by profiler calibrate (profiler {package_version()})"
              + ("" if kind == "sim" else
                 f" at {datetime.now(timezone.utc).strftime('%Y-%m-%dT%H:%M:%SZ')}"),
              f"float configuration: {args.config or 'the default (the paper float)'}; hal: {where}; "
              f"controller {brain.controller}; log {setup.log_path}",
              "x_n(z) = neutral_piston_mm + neutral_drift_mm_per_m (z - depth_m); uncertainty_mm is "
              "one standard uncertainty",
              f"neutral_drift_mm_per_m: {drift}"]
    return calibration_text(run.result, header)


def _record_result(log, run: _Run) -> None:
    result = run.result
    log.attach("calibration-result.yaml", run.text)
    log.metadata("calibration_result", {"depth_m": repr(result.depth_m),
                                        "neutral_piston_mm": repr(result.neutral_piston_mm),
                                        "neutral_drift_mm_per_m": repr(result.neutral_drift_mm_per_m),
                                        "uncertainty_mm": repr(result.uncertainty_mm)})


def _fly(args: argparse.Namespace, kind: str, hal, run_meta: dict[str, str], where: str,
         setup: compose.Setup, depths: list[float]) -> _Run:
    from profiler.tools.calibration import Calibrator
    from profiler.flight.runner import fly
    from profiler.flight.timing import TickTimer

    config, brain, run = setup.config, setup.brain, _Run()

    def ready() -> None:
        if kind == "serial":
            hardware(hal, config, hal.port, None if args.quiet else sys.stdout)

    with stop_on_signals(second_interrupts=kind == "serial") as stops, opened(hal, ready), \
            compose.run_log(setup.log_path, simulated=kind == "sim") as log, \
            progress(setup.mission, enabled=not args.quiet) as bar:
        compose.start_log(log, setup, run_meta)
        run.calibrator = calibrator = Calibrator(brain.config, depths, brain.executive, log)

        def on_tick(tick: "Tick") -> None:
            calibrator.on_tick(tick)
            truth = hal.truth()
            if truth is not None:
                run.truth_t.append(tick.t_s)
                run.truth_n.append(truth.neutral_piston_mm)
            if bar is not None:
                bar(tick)

        timer = TickTimer(config.sensors.dt_s) if kind == "serial" else None
        run.outcome = fly(hal, brain, log, stop_requested=first_request(stops), on_tick=on_tick, timer=timer)
        if run.outcome.completed and calibrator.converged:
            run.result = calibrator.result(learnt=brain.learner.model if brain.learner is not None else None)
            run.text = _result_text(run, args, kind, where, setup, depths)
            _record_result(log, run)
    return run


def _print_estimates(run: _Run) -> None:
    from profiler.tools.calibration import window_mean

    for r in run.calibrator.results:
        e = r.estimate
        print(f"calibrated at {r.target_m:g} m: neutral piston {e.neutral_mm:+.4f} mm ± "
              f"{e.uncertainty_mm:.4f} mm at {e.depth_m:.3f} m after {r.hold_s:.1f} s of hold "
              f"(window {e.window_s:.1f} s); the controller's own estimate then {r.controller_neutral_mm:+.3f} mm")
        if run.truth_t:
            true = window_mean(run.truth_t, run.truth_n, e.start_s, e.end_s)
            print(f"  the simulator's truth over the window: {true:+.4f} mm (error {e.neutral_mm - true:+.4f} mm)")


def _no_result(run: _Run, out: Path, speed: str, setup: compose.Setup) -> int:
    """A calibration that failed or did not finish: say why, the file left untouched."""
    outcome, log_path = run.outcome, setup.log_path
    if run.calibrator.failure is not None:
        surfaced = "surfacing not confirmed" if "not confirmed" in outcome.reason else "the float surfaced"
        print(f"profiler calibrate: FAILED: {run.calibrator.failure}; {surfaced}; {out} left untouched; "
              f"{speed}; log {log_path}", file=sys.stderr)
        return EXIT_NO_RESULT
    aborted = outcome.state.value == "aborted"
    what = f"ABORTED ({outcome.reason})" if aborted else f"not finished ({outcome.reason})"
    print(f"profiler calibrate: {what}; {out} left untouched; {speed}; log {log_path}", file=sys.stderr)
    return flight_status(outcome, setup.brain) if aborted else EXIT_NO_RESULT


def command(args: argparse.Namespace) -> int:
    from profiler.tools.calibration import write_atomically

    kind = hal_kind(args)
    depths, out, setup = _setup(args, kind)
    if kind == "sim":
        hal = compose.sim_hal(setup.plant, args.seed)
        run_meta = {"command": "calibrate", "hal": "sim", "seed": str(args.seed)}
        where = f"sim ({args.plant or 'the default plant'}, seed {args.seed})"
    else:
        hal = compose.serial_hal(args.port, setup.config)
        run_meta = {"command": "calibrate", "hal": "serial", "port": hal.port}
        where = f"serial {hal.port}"
    run_meta["depths_m"] = " ".join(f"{d:g}" for d in depths)
    wall0 = time.monotonic()
    run = _fly(args, kind, hal, run_meta, where, setup, depths)
    wall = time.monotonic() - wall0
    speed = f"{run.outcome.duration_s:.1f} s {'simulated' if kind == 'sim' else 'on the float'} in {wall:.1f} s"
    if not args.quiet or run.text is None:
        _print_estimates(run)
    if run.calibrator.failure is not None or run.text is None:
        return _no_result(run, out, speed, setup)
    written = write_atomically(out, run.text)
    if written != out:
        print(f"profiler calibrate: {out} is a symlink: wrote its target {written}", file=sys.stderr)
    if not args.quiet:
        c = run.result
        drift = (f"{c.neutral_drift_mm_per_m:+.4f} mm/m (fitted over {len(depths)} depths)" if len(depths) > 1
                 else f"{c.neutral_drift_mm_per_m:+.4f} mm/m (not measured: the configuration's)")
        print(f"wrote {out}: neutral_piston_mm {c.neutral_piston_mm:+.4f} at depth_m {c.depth_m:g}, "
              f"uncertainty_mm {c.uncertainty_mm:.4f}, neutral_drift_mm_per_m {drift}; {speed}; log {setup.log_path}")
    return EXIT_OK
