"""`profiler validate`: check a mission file against the float configuration, flying nothing."""
from __future__ import annotations

import argparse

from profiler.cli import compose
from profiler.cli.checks import add_water_depth, plan
from profiler.cli.common import EXIT_OK, add_config


def add_parser(sub: "argparse._SubParsersAction") -> None:
    v = sub.add_parser("validate", help="check a mission file against the float configuration")
    v.add_argument("mission", metavar="MISSION.yaml", help="the mission file")
    add_config(v)
    v.add_argument("--calibration", metavar="CAL.yaml", help="the calibration the mission would start from")
    add_water_depth(v)
    v.set_defaults(command_fn=command)


def command(args: argparse.Namespace) -> int:
    # --calibration, else the configuration's
    config, config_text, calibration, mission = compose.load_inputs(args)
    flight = plan(args, config, config_text, calibration, mission)
    print(f"{args.mission}: mission {mission.name} is valid: {len(mission.segments)} segments, "
          f"controller {flight.controller}, max depth {mission.limits.max_depth_m:g} m, "
          f"max duration {mission.limits.max_duration_s:g} s, expected {flight.expected_s:.0f} s")
    return EXIT_OK
