"""The `profiler` command (DESIGN.md §4). The only place that builds concrete objects.

Exit status: 0 completed; 2 bad input (FILE:LINE:COLUMN: message on stderr, nothing
started); 3 aborted (safety, SIGINT/SIGTERM) and surfaced; 4 finished without a result;
1 internal error, after the HAL's failsafe has been commanded.
"""
from __future__ import annotations

import argparse
import math
import signal
import sys
import time
import traceback
from contextlib import contextmanager
from datetime import datetime, timezone
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Iterator, TextIO

from hal.errors import InputError, Problem, ProfilerError
from profiler.config import FloatConfig, load_config
from profiler.mission import Mission, load_mission

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT, EXIT_ABORTED, EXIT_NO_RESULT = 0, 1, 2, 3, 4


def _version() -> str:
    try:
        return version("profiler")
    except PackageNotFoundError:
        return "unknown"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="profiler", description="Run and simulate profiling float missions.")
    p.add_argument("--version", action="version", version=f"profiler {_version()}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    s = sub.add_parser("simulate", help="fly a mission on the simulator, as fast as the CPU allows")
    s.add_argument("mission", metavar="MISSION.yaml")
    s.add_argument("--plant", metavar="PLANT.yaml", help="the simulated float (default: the paper's)")
    s.add_argument("--config", metavar="FLOAT.yaml", help="what the brain believes (default: the paper's float)")
    s.add_argument("--seed", type=int, default=0, help="random seed of the sensor noise (default 0)")
    s.add_argument("--log", metavar="OUT.mcap", help="log file (default logs/<mission>-<UTC time>.mcap)")
    s.add_argument("--quiet", action="store_true", help="print nothing on success")

    v = sub.add_parser("validate", help="check a mission file against the float configuration")
    v.add_argument("mission", metavar="MISSION.yaml")
    v.add_argument("--config", metavar="FLOAT.yaml")
    return p


def _report_problems(e: InputError, out: TextIO) -> None:
    for problem in e.problems:
        print(problem, file=out)


def _default_log_path(mission: Mission) -> Path:
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return Path("logs") / f"{mission.name}-{stamp}.mcap"


@contextmanager
def _stop_on_signals() -> Iterator[list[str]]:
    """SIGINT and SIGTERM become a stop request (abort to the surface), not a crash."""
    requests: list[str] = []

    def handler(signum: int, _frame: object) -> None:
        requests.append(f"stopped by {signal.Signals(signum).name}")

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield requests
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def _fmt(value: float | None, spec: str = ".2f", unit: str = "") -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:{spec}}{unit}"


def print_summary(outcome, out: TextIO) -> None:
    """One line per segment: what it asked and what happened."""
    print(f"{'seg':>3}  {'segment':<34} {'result':<8} {'time':>8} {'settle':>8} {'overshoot':>9} "
          f"{'final err':>9} {'rms err':>8} {'piston':>10}", file=out)
    for s in outcome.segments:
        step = s.step
        final_err = s.final_depth_m - s.target_m if s.target_m is not None else None
        result = {"done": "reached" if s.kind in ("dive", "profile") else "done"}.get(s.outcome, s.outcome)
        if s.kind == "surface" and s.outcome == "done":
            result = "surfaced"
        print(f"{s.index:>3}  {s.description:<34} {result:<8} {_fmt(s.duration_s, '.1f', ' s'):>8} "
              f"{_fmt(step.settling_s if step else None, '.1f', ' s'):>8} "
              f"{_fmt(step.overshoot_pct if step else None, '.1f', ' %'):>9} "
              f"{_fmt(final_err * 1000 if final_err is not None else None, '+.0f', ' mm'):>9} "
              f"{_fmt(s.rms_error_m * 1000 if s.target_m is not None else None, '.1f', ' mm'):>8} "
              f"{_fmt(s.travel_mm_per_min, '.1f', ' mm/min'):>10}", file=out)


def _simulate(args: argparse.Namespace) -> int:
    from profiler import yamlfile
    from profiler.brain import Brain
    from profiler.log import RunLog
    from profiler.runner import fly
    from sim.plant import PlantConfig  # only the CLI may import the simulator
    from sim.simhal import SimHal

    config, config_text = load_config(args.config)
    mission = load_mission(args.mission, config)
    plant_text = ""
    if args.plant:
        doc = yamlfile.load(args.plant)
        plant = yamlfile.validate(PlantConfig, doc, {} if doc.data is None else doc.data)
        plant_text = doc.text
    else:
        plant = PlantConfig()
    log_path = Path(args.log) if args.log else _default_log_path(mission)
    try:
        log_path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(Problem(f"cannot create the log's folder: {e}", str(log_path))) from None

    brain = Brain(mission, config)
    wall0 = time.perf_counter()
    with _stop_on_signals() as stops, SimHal(plant, seed=args.seed) as hal, \
            RunLog(log_path, simulated=True) as log:
        log.metadata("run", {"command": "simulate", "seed": str(args.seed), "profiler": _version(),
                             "mission": mission.name, "controller": brain.controller})
        log.attach("mission.yaml", mission.text)
        log.attach("float.yaml", config_text or "# the default float configuration (the paper's float)\n")
        log.attach("plant.yaml", plant_text or "# the default plant (the paper's identified float)\n")
        outcome = fly(hal, brain, log, stop_requested=lambda: stops[0] if stops else None)
    wall = time.perf_counter() - wall0
    if not args.quiet or not outcome.completed:
        print_summary(outcome, sys.stdout)
        what = "completed" if outcome.completed else f"ABORTED ({outcome.reason})"
        speed = outcome.duration_s / wall if wall > 0 else math.inf
        print(f"mission {mission.name} {what}: {outcome.duration_s:.1f} s simulated in {wall:.2f} s "
              f"({speed:.0f}x real time), controller {brain.controller}, seed {args.seed}; log {log_path}")
    return EXIT_OK if outcome.completed else EXIT_ABORTED


def _validate(args: argparse.Namespace) -> int:
    config, _ = load_config(args.config)
    mission = load_mission(args.mission, config)
    print(f"{args.mission}: mission {mission.name} is valid: {len(mission.segments)} segments, "
          f"controller {mission.controller or 'default'}, max depth {mission.limits.max_depth_m:g} m, "
          f"max duration {mission.limits.max_duration_s:g} s")
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "simulate":
            return _simulate(args)
        if args.command == "validate":
            return _validate(args)
        raise AssertionError(args.command)
    except InputError as e:
        _report_problems(e, sys.stderr)
        return EXIT_INPUT
    except ProfilerError as e:
        print(f"profiler: {e}", file=sys.stderr)
        return EXIT_INTERNAL
    except KeyboardInterrupt:
        print("profiler: interrupted", file=sys.stderr)
        return EXIT_ABORTED
    except Exception:
        traceback.print_exc()
        print("profiler: internal error (a bug: please report it with the log); the failsafe "
              "was commanded", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
