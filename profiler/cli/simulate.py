"""`profiler simulate`: a mission on the simulator, as fast as the CPU allows."""
from __future__ import annotations

import argparse
import math
import sys
import time

from profiler.cli import compose
from profiler.cli.common import (
    add_calibration,
    add_config,
    add_log,
    first_request,
    flight_status,
    print_ending,
    print_summary,
    stop_on_signals,
)
from profiler.cli.terminal import progress


def add_parser(sub: "argparse._SubParsersAction") -> None:
    s = sub.add_parser("simulate", help="fly a mission on the simulator, as fast as the CPU allows")
    s.add_argument("mission", metavar="MISSION.yaml", help="the mission file")
    s.add_argument("--plant", metavar="PLANT.yaml", help="the simulated float (default: the paper's)")
    add_config(s)
    add_calibration(s)
    s.add_argument("--seed", type=int, default=0, help="random seed of the sensor noise (default 0)")
    add_log(s)
    s.add_argument("--quiet", action="store_true", help="print nothing on success")
    s.set_defaults(command_fn=command)


def command(args: argparse.Namespace) -> int:
    from profiler.flight.runner import fly

    setup = compose.setup(args, simulated_plant=True)
    mission, brain, log_path = setup.mission, setup.brain, setup.log_path
    wall0 = time.perf_counter()
    with stop_on_signals() as stops, compose.sim_hal(setup.plant, args.seed) as hal, \
            compose.simulation_log(log_path) as log, \
            progress(mission, enabled=not args.quiet) as on_tick:
        compose.start_log(log, setup, {"command": "simulate", "seed": str(args.seed)})
        extra = {"on_tick": on_tick} if on_tick else {}  # no bar: no per-tick call at all
        outcome = fly(hal, brain, log, stop_requested=first_request(stops), **extra)
    wall = time.perf_counter() - wall0
    if not args.quiet or not outcome.completed:
        print_summary(outcome, sys.stdout)
        what = "completed" if outcome.completed else f"ABORTED ({outcome.reason})"
        speed = outcome.duration_s / wall if wall > 0 else math.inf
        print(f"mission {mission.name} {what}: {outcome.duration_s:.1f} s simulated in {wall:.2f} s "
              f"({speed:.0f}x real time), controller {brain.controller}, seed {args.seed}; log {log_path}")
        print_ending(brain)
    return flight_status(outcome, brain)
