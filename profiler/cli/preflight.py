"""`profiler preflight`: the checks before a flight, alone, and what the float will fly with."""
from __future__ import annotations

import argparse
import sys

from profiler.tools import preflight
from profiler.cli import compose
from profiler.cli.checks import add_water_depth, hardware, plan
from profiler.cli.common import (
    DEFAULT_PORT,
    EXIT_OK,
    add_calibration,
    add_config,
    add_sim_plant,
    hal_kind,
    opened,
    print_lines,
)


def add_parser(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("preflight", help="check a mission, the float configuration, the calibration (and on the "
                                         "float the board, its readings and a short bench move) before flying")
    p.add_argument("mission", metavar="MISSION.yaml", help="the mission file")
    p.add_argument("--hal", choices=("serial", "sim"),
                   help="serial: also check the float's board (default); sim: the simulator (--plant implies it)")
    p.add_argument("--port", metavar="DEVICE", help=f"the board's serial port (default {DEFAULT_PORT})")
    add_sim_plant(p)
    add_config(p)
    add_calibration(p)
    add_water_depth(p)
    p.set_defaults(command_fn=command)


def command(args: argparse.Namespace) -> int:
    kind = hal_kind(args)
    config, config_text, calibration, mission = compose.load_inputs(args)
    plant = compose.load_plant(args.plant)[0] if kind == "sim" else None
    flight = plan(args, config, config_text, calibration, mission, plant)
    print_lines(preflight.describe(flight, config), sys.stdout)
    if kind == "serial":
        hal = compose.serial_hal(args.port, config)
        with opened(hal):
            hardware(hal, config, hal.port, sys.stdout)
        where = f"the float on {hal.port}"
    else:
        where = f"the simulator ({args.plant or 'the default plant'})"
    print(f"preflight passed: mission {mission.name} is ready to fly on {where}")
    return EXIT_OK
