"""`profiler run`: a mission in real time, on the float or on the simulator paced as on the float."""
from __future__ import annotations

import argparse
import sys
import time
from contextlib import contextmanager
from typing import Iterator

from profiler.cli import compose
from profiler.cli.checks import add_water_depth, confirm, require_confirmation
from profiler.cli.common import (
    EXIT_ABORTED,
    PORT_HELP,
    acknowledging,
    add_calibration,
    add_config,
    add_log,
    add_sim_plant,
    flight_status,
    hal_kind,
    opened,
    print_ending,
    print_lines,
    print_summary,
    stop_on_signals,
)
from profiler.cli.terminal import live_status

_WHAT_NEXT = ("full buoyancy, logging on, until the float has surfaced (the run then exits 3); "
              "Ctrl-C again stops at once: the board's watchdog then surfaces the float, unconfirmed")


def add_parser(sub: "argparse._SubParsersAction") -> None:
    r = sub.add_parser("run", help="fly a mission in real time: on the float (--hal serial, the default) "
                                   "or on the simulator paced as on the float (--hal sim)")
    r.add_argument("mission", metavar="MISSION.yaml", help="the mission file")
    r.add_argument("--hal", choices=("serial", "sim"),
                   help="serial: the Arduino I/O board (default); sim: the simulator in real time (--plant implies it)")
    r.add_argument("--port", metavar="DEVICE", help=PORT_HELP)
    add_sim_plant(r)
    add_config(r)
    add_calibration(r)
    r.add_argument("--seed", type=int, default=0, help="with --hal sim: random seed of the sensor noise (default 0)")
    add_log(r)
    r.add_argument("--quiet", action="store_true", help="no live status line, no summary on success")
    r.add_argument("--yes", action="store_true",
                   help="fly without asking (with --hal serial the run asks for confirmation on a terminal, "
                        "and refuses without --yes when standard input is not one)")
    add_water_depth(r)
    r.add_argument("--foxglove", nargs="?", type=int, const=8765, metavar="PORT",
                   help="serve the log's topics live over the Foxglove WebSocket protocol on PORT (default "
                        "8765; the live extra: foxglove-sdk); open ws://HOST:PORT in the Foxglove app")
    r.add_argument("--foxglove-host", default="127.0.0.1", metavar="HOST",
                   help="address the live view listens on (default 127.0.0.1, this computer only; "
                        "0.0.0.0 lets a laptop on the float's network connect)")
    r.set_defaults(command_fn=command)


@contextmanager
def _live_view(args: argparse.Namespace) -> Iterator[object | None]:
    """The Foxglove live view when --foxglove is given (profiler.flight.live), else None."""
    if args.foxglove is None:
        yield None
        return
    from profiler.flight.live import LiveView

    with LiveView(args.foxglove, args.foxglove_host) as view:
        print(f"live view: {view.url} (Foxglove: Open connection, Foxglove WebSocket; layout "
              f"foxglove/profiler-layout.json)", file=sys.stderr, flush=True)
        yield view


def _status_extra(hal, kind: str, timer) -> str:
    """The live status line's tail: the link's counters on the float, the late ticks."""
    link = hal.link_status() if kind == "serial" else None
    text = f"late {timer.missed}"
    if link is not None:
        text = (f"link {'up' if link.connected else 'DOWN'} bad {link.frames_bad} lost {link.frames_lost}"
                f"{' FAILSAFE' if link.failsafe else ''}  " + text)
    return text


def _print_link(hal) -> None:
    ls = hal.link_status()
    lat = "-" if ls.loop_latency_s is None else f"{ls.loop_latency_s * 1e3:.2f} ms"
    print(f"link: {ls.frames_ok} frames ok, {ls.frames_bad} bad, {ls.frames_lost} lost, "
          f"{ls.frames_late} late, {ls.samples_missing} samples missing; the board rejected "
          f"{ls.remote_bad} frames; {ls.reconnects} reconnects, {ls.device_resets} firmware "
          f"restarts, {ls.watchdog_trips} watchdog trips; last loop latency {lat}")


def command(args: argparse.Namespace) -> int:
    from hal.errors import LinkLost
    from profiler.tools import preflight
    from profiler.flight.runner import fly
    from profiler.flight.timing import TickTimer

    kind = hal_kind(args)
    setup = compose.setup(args, simulated_plant=kind == "sim")
    if kind == "serial":
        require_confirmation(args)
    mission, brain, config, log_path = setup.mission, setup.brain, setup.config, setup.log_path
    if not args.quiet:
        print_lines(preflight.describe(setup.flight, config), sys.stdout)
    if kind == "sim":
        hal = compose.paced_sim_hal(setup.plant, args.seed)
        run_meta = {"command": "run", "hal": "sim", "seed": str(args.seed)}
    else:
        hal = compose.serial_hal(args.port, config)
        run_meta = {"command": "run", "hal": "serial", "port": hal.port}
    timer = TickTimer(config.sensors.dt_s)
    outcome = None
    lost: LinkLost | None = None
    wall0 = time.monotonic()

    # the HAL first: a port that cannot be opened or a board that does not answer is bad
    # input, with nothing started and no log
    def ready() -> None:
        if kind == "serial":  # the board, the readings; then the one question; then a bench move
            from profiler.tools import bench

            print_lines(bench.check_board(hal, config, hal.port), sys.stdout)
            confirm(args, stops)
            moved, _ = bench.check_moves(hal, config, hal.port)
            if not args.quiet:
                print_lines(moved, sys.stdout)

    with stop_on_signals(second_interrupts=True) as stops, _live_view(args) as view, opened(hal, ready), \
            compose.run_log(log_path, simulated=False) as log, \
            live_status(mission, not args.quiet, lambda: _status_extra(hal, kind, timer)) as on_tick:
        if kind == "serial":
            info = hal.info
            run_meta |= {"surface_pressure_pa": f"{hal.surface_pressure_pa:.0f}",
                         "firmware": f"{info.firmware_version >> 8}.{info.firmware_version & 0xFF}"
                         if info else "?"}
        compose.start_log(log, setup, run_meta)
        extra_kw = {"on_tick": on_tick} if on_tick else {}
        try:
            if view is not None:
                from profiler.flight.live import LiveLog

                log = LiveLog(log, view)
            outcome = fly(hal, brain, log, stop_requested=acknowledging(stops, _WHAT_NEXT), timer=timer, **extra_kw)
        except LinkLost as e:
            lost = e
    wall = time.monotonic() - wall0
    summary = timer.summary()
    if lost is not None:
        print(f"profiler: {lost}: the firmware's watchdog drives the float to full buoyancy; "
              f"surfacing not confirmed; timing: {summary.describe()}; log {log_path}", file=sys.stderr)
        return EXIT_ABORTED
    assert outcome is not None
    if not args.quiet or not outcome.completed:
        print_summary(outcome, sys.stdout)
        what = "completed" if outcome.completed else f"ABORTED ({outcome.reason})"
        where = "the simulator in real time" if kind == "sim" else f"the float on {run_meta['port']}"
        print(f"mission {mission.name} {what}: {outcome.duration_s:.1f} s on {where} in {wall:.1f} s, "
              f"controller {brain.controller}; log {log_path}")
        print_ending(brain)
        print(f"timing: {summary.describe()}")
        if kind == "serial":
            _print_link(hal)
    return flight_status(outcome, brain)
