"""`profiler replay`: today's brain over the samples recorded in a log."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from common.errors import InputError, Problem
from profiler.cli import compose
from profiler.cli.common import (
    EXIT_NO_RESULT,
    embedded,
    flight_status,
    package_version,
    print_summary,
    read_run_log,
)


def add_parser(sub: "argparse._SubParsersAction") -> None:
    rp = sub.add_parser("replay", help="run today's brain over the samples recorded in a log")
    rp.add_argument("source", metavar="LOG.mcap", help="the run log")
    rp.add_argument("--log", metavar="OUT.mcap", help="the replay's log (default: LOG.replay.mcap beside it)")
    rp.add_argument("--quiet", action="store_true", help="print nothing on success")
    rp.set_defaults(command_fn=command)


def _start_log(log, args: argparse.Namespace, contents, mission, brain) -> None:
    """The replay's metadata, and the original's files, so that the replay replays too."""
    original = contents.metadata.get("run", {})
    log.metadata("run", {"command": "replay", "source": str(args.source), "profiler": package_version(),
                         "mission": mission.name, "controller": brain.controller,
                         "seed": original.get("seed", ""), "source_command": original.get("command", "")})
    for name, text in contents.attachments.items():
        log.attach(name, text, contents.attachment_media_types.get(name, "application/yaml"))
    if "calibration" in contents.metadata:
        log.metadata("calibration", contents.metadata["calibration"])


def command(args: argparse.Namespace) -> int:
    from profiler.log import FLOAT_STATE, check_log_path
    from profiler.flight.runner import fly

    contents = read_run_log(args.source, FLOAT_STATE)
    config, mission = embedded(contents, need_mission=True)
    assert mission is not None
    out = Path(args.log) if args.log else Path(args.source).with_suffix(".replay.mcap")
    if out.resolve() == Path(args.source).resolve():
        raise InputError(Problem("the replay's log would overwrite the log it replays", str(out)))
    check_log_path(out)
    calibration = compose.embedded_calibration(contents)
    brain = compose.build_brain(mission, config, calibration.file if calibration else None)
    # simulated=True: the replay's log_time is t_s, so equal replays give equal files
    with compose.replay_hal(contents) as hal, compose.run_log(out, simulated=True) as log:
        _start_log(log, args, contents, mission, brain)
        outcome = fly(hal, brain, log, stop_requested=hal.stop_request)
    recorded = len(contents.topic(FLOAT_STATE))
    count, first, largest = hal.differences()
    same = ("the voltage is the recorded one at every tick" if not count else
            f"the voltage differs from the recording at {count} ticks, first at t = {first:.2f} s, "
            f"by up to {largest:.3g} V")
    if not args.quiet or not outcome.completed:
        print_summary(outcome, sys.stdout)
        what = {"done": "completed", "aborted": f"ABORTED ({outcome.reason})"}.get(
            outcome.state.value, f"not finished when the samples ended (state {outcome.state.value})")
        print(f"replayed {outcome.ticks} of {recorded} samples of {args.source}: mission {mission.name} "
              f"{what}, controller {brain.controller}; {same}; log {out}")
    if outcome.completed or outcome.state.value == "aborted":
        return flight_status(outcome, brain)
    return EXIT_NO_RESULT
