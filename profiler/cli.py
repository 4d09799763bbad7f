"""The `profiler` command (docs/commands.md). The only place that builds concrete objects.

Exit status: 0 completed; 2 bad input (FILE:LINE:COLUMN: message on stderr, nothing
started); 3 aborted (safety, SIGINT/SIGTERM) and surfaced; 4 finished without a result;
1 internal error, after the HAL's failsafe has been commanded.
"""
from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import time
import traceback
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import datetime, timezone
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Iterator, TextIO

# SIGINT and SIGTERM are handled from the first instant of the program, before the slow
# imports and the files: a signal then ends the process with a message (main() reports it),
# never silently (SIGTERM's default) and never with a log writer left behind. Runs install
# their own handler (_stop_on_signals) and put this one back. A process that only imports
# this module (a sweep worker) keeps its own signal handling.
_signals_before_main: list[str] = []
_main_started = [False]


def _early_signal(signum: int, _frame: object) -> None:
    name = signal.Signals(signum).name
    if not _main_started[0]:
        _signals_before_main.append(name)
        return
    raise KeyboardInterrupt(f"stopped by {name}")


def _install_signal_handlers() -> None:
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, _early_signal)


if __name__ == "__main__" or os.path.basename(sys.argv[0] if sys.argv else "") == "profiler":
    _install_signal_handlers()

# The float's matrices are a few states wide: a BLAS thread pool buys nothing and its idle
# threads spin against the tick loop and the log writer for this machine's cores (issue 9:
# one OpenBLAS thread made `profiler simulate` about 10 % slower on 2 cores). Before numpy
# loads; a value already in the environment is kept.
for _threads in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_threads, "1")

# (E402: these come after the thread limits on purpose)
from hal.errors import InputError, Problem, ProfilerError  # noqa: E402
from profiler.config import FloatConfig, load_config  # noqa: E402
from profiler.mission import Mission, load_mission  # noqa: E402

if TYPE_CHECKING:
    from profiler.brain import Brain, Tick
    from profiler.calibration import CalibrationFile
    from profiler.log import LogContents
    from profiler.runner import Outcome

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT, EXIT_ABORTED, EXIT_NO_RESULT, EXIT_NOT_SURFACED = 0, 1, 2, 3, 4, 5


def _flight_status(outcome: "Outcome", brain: "Brain") -> int:
    """0 completed, 3 aborted and surfaced, 5 aborted and the surfacing never confirmed (the
    float may be lost: the summary says where it was last known)."""
    if outcome.completed:
        return EXIT_OK
    return EXIT_NOT_SURFACED if brain.executive.surfacing_unconfirmed else EXIT_ABORTED
DEFAULT_PORT = "/dev/ttyACM0"  # an Uno on USB (its ATmega16U2 is a CDC ACM device)
CALIBRATION_HELP = ("start at the neutral position of this calibration file (profiler calibrate; "
                    "default: the float configuration's calibration:, else none)")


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
    s.add_argument("--calibration", metavar="CAL.yaml", help=CALIBRATION_HELP)
    s.add_argument("--seed", type=int, default=0, help="random seed of the sensor noise (default 0)")
    s.add_argument("--log", metavar="OUT.mcap", help="log file (default logs/<mission>-<UTC time>.mcap)")
    s.add_argument("--quiet", action="store_true", help="print nothing on success")

    r = sub.add_parser("run", help="fly a mission in real time: on the float (--hal serial, the default) "
                                   "or on the simulator paced as on the float (--hal sim)")
    r.add_argument("mission", metavar="MISSION.yaml")
    r.add_argument("--hal", choices=("serial", "sim"),
                   help="serial: the Arduino I/O board (default); sim: the simulator in real time (--plant implies it)")
    r.add_argument("--port", metavar="DEVICE",
                   help=f"the board's serial port (default {DEFAULT_PORT}) or a pyserial URL")
    r.add_argument("--plant", metavar="PLANT.yaml", help="the simulated float, with --hal sim (default: the paper's)")
    r.add_argument("--config", metavar="FLOAT.yaml", help="what the brain believes (default: the paper's float)")
    r.add_argument("--calibration", metavar="CAL.yaml", help=CALIBRATION_HELP)
    r.add_argument("--seed", type=int, default=0, help="with --hal sim: random seed of the sensor noise (default 0)")
    r.add_argument("--log", metavar="OUT.mcap", help="log file (default logs/<mission>-<UTC time>.mcap)")
    r.add_argument("--quiet", action="store_true", help="no live status line, no summary on success")
    r.add_argument("--yes", action="store_true",
                   help="fly without asking (with --hal serial the run asks for confirmation on a terminal, "
                        "and refuses without --yes when standard input is not one)")
    from profiler import cli_preflight

    cli_preflight.add_water_depth(r)
    r.add_argument("--foxglove", nargs="?", type=int, const=8765, metavar="PORT",
                   help="serve the log's topics live over the Foxglove WebSocket protocol on PORT (default "
                        "8765; the live extra: foxglove-sdk); open ws://HOST:PORT in the Foxglove app")
    r.add_argument("--foxglove-host", default="127.0.0.1", metavar="HOST",
                   help="address the live view listens on (default 127.0.0.1, this computer only; "
                        "0.0.0.0 lets a laptop on the float's network connect)")

    v = sub.add_parser("validate", help="check a mission file against the float configuration")
    v.add_argument("mission", metavar="MISSION.yaml")
    v.add_argument("--config", metavar="FLOAT.yaml")
    v.add_argument("--calibration", metavar="CAL.yaml", help="the calibration the mission would start from")
    cli_preflight.add_water_depth(v)
    cli_preflight.add_parsers(sub, CALIBRATION_HELP, DEFAULT_PORT)
    _calibrate_parser(sub)
    _log_tool_parsers(sub)
    _sweep_parser(sub)
    _identify_parser(sub)
    return p


def _report_problems(e: InputError, out: TextIO) -> None:
    for problem in e.problems:
        print(problem, file=out)


def _default_log_path(mission: Mission) -> Path:
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return Path("logs") / f"{mission.name}-{stamp}.mcap"


@contextmanager
def _stop_on_signals(second_interrupts: bool = False) -> Iterator[list[str]]:
    """SIGINT and SIGTERM become a stop request (abort to the surface), not a crash. With
    second_interrupts (a real-time run, where surfacing takes a while) a second signal stops
    at once: KeyboardInterrupt, the failsafe, the log closed, exit 3."""
    requests: list[str] = []

    def handler(signum: int, _frame: object) -> None:
        if second_interrupts and requests:
            raise KeyboardInterrupt(f"{signal.Signals(signum).name} while surfacing")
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
    """One line per segment: what it asked and what happened. `outcome` is a runner.Outcome or
    a report.LogReport: anything with the SegmentReports as `.segments`."""
    print(f"{'seg':>3}  {'segment':<34} {'result':<8} {'time':>8} {'settle':>8} {'overshoot':>9} "
          f"{'final err':>9} {'rms err':>8} {'piston':>10} {'neutral':>8}", file=out)
    for s in outcome.segments:
        step = s.step
        final_err = s.final_depth_m - s.target_m if s.target_m is not None else None
        print(f"{s.index:>3}  {s.description:<34} {s.result:<8} {_fmt(s.duration_s, '.1f', ' s'):>8} "
              f"{_fmt(step.settling_s if step else None, '.1f', ' s'):>8} "
              f"{_fmt(step.overshoot_pct if step else None, '.1f', ' %'):>9} "
              f"{_fmt(final_err * 1000 if final_err is not None else None, '+.0f', ' mm'):>9} "
              f"{_fmt(s.rms_error_m * 1000 if s.target_m is not None else None, '.1f', ' mm'):>8} "
              f"{_fmt(s.travel_mm_per_min, '.1f', ' mm/min'):>10} "
              f"{_fmt(s.final_integrator_mm, '+.2f', ' mm'):>8}", file=out)
    log_error = getattr(outcome, "log_error", None)
    if log_error:
        print(f"log: could not be written ({log_error}); the run went on without it, the file "
              "holds what was written before", file=out)


def build_brain(mission: Mission, config: FloatConfig,
                calibration: "CalibrationFile | None" = None) -> "Brain":
    """The brain for a mission: the one place where simulate, run, replay and calibrate build
    it, so a replay runs exactly what a live run runs. With a calibration the brain starts at
    the calibrated neutral position: x_n(z) = neutral_piston_mm + drift (z - depth_m) becomes
    the configuration's surface-referenced neutral_offset_mm and neutral_drift_mm_per_m, which
    start the integrator, the feedforward and the depth filter's neutral state."""
    from profiler.brain import Brain

    if calibration is None:
        return Brain(mission, config)
    from profiler.calibration import apply_calibration

    config = apply_calibration(config, calibration)
    return Brain(mission, config, neutral_mm=config.neutral_offset_mm)


def _terminal_tqdm(enabled: bool):
    """tqdm when a bar is wanted, stderr is a terminal and tqdm (the `progress` extra) is
    installed; else None: no bar, nothing printed."""
    if not enabled or not sys.stderr.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm


@contextmanager
def _progress(mission: Mission, enabled: bool) -> Iterator[Callable[["Tick"], None] | None]:
    """A progress bar on stderr when it is a terminal and tqdm (the `progress` extra) is
    installed; otherwise None: no bar, nothing printed, no cost per tick."""
    tqdm = _terminal_tqdm(enabled)
    if tqdm is None:
        yield None
        return
    from profiler.status import status_line

    total = len(mission.segments)
    with tqdm(total=total, desc=mission.name, file=sys.stderr, leave=False, dynamic_ncols=True,
              bar_format="{desc} {percentage:3.0f}%|{bar:24}| segment {n_fmt}/{total_fmt} "
                         "[{elapsed}]{postfix}") as bar:
        next_t_s, next_wall_s = 0.0, 0.0

        def on_tick(tick: "Tick") -> None:
            nonlocal next_t_s, next_wall_s
            if tick.t_s < next_t_s:
                return  # look at the wall clock once per simulated second, not every tick
            next_t_s = tick.t_s + 1.0
            now = time.monotonic()
            if now < next_wall_s and tick.state not in ("done", "aborted"):
                return  # redraw at most 10 times a second
            next_wall_s = now + 0.1
            bar.n = total if tick.state in ("done", "aborted") else (tick.segment or 0)
            bar.set_postfix_str(f"t {tick.t_s:.0f} s  {status_line(tick, total)}", refresh=False)
            bar.refresh()

        yield on_tick


@dataclass
class _Setup:
    """What simulate and run both start from: validated inputs, the log's path, the brain."""

    config: FloatConfig
    config_text: str
    mission: Mission
    plant: object | None        # sim.plant.PlantConfig when the simulator flies, else None
    plant_text: str
    log_path: Path
    brain: "Brain"
    calibration: "LoadedCalibration | None" = None
    flight: object | None = None  # profiler.preflight.FlightPlan: what the checks found


def _setup(args: argparse.Namespace, *, simulated_plant: bool) -> _Setup:
    """Load and check every input (InputError, nothing started) and prepare the log folder."""
    from profiler import yamlfile

    config, config_text = load_config(args.config)
    calibration = _load_calibration(args, config, config_text)
    mission = load_mission(args.mission, config)
    plant, plant_text = None, ""
    if simulated_plant:
        from sim.plant import PlantConfig  # only the CLI may import the simulator

        if args.plant:
            doc = yamlfile.load(args.plant)
            plant = yamlfile.validate(PlantConfig, doc, {} if doc.data is None else doc.data)
            plant_text = doc.text
        else:
            plant = PlantConfig()
    from profiler import cli_preflight

    _check_seed(args)
    flight = cli_preflight.plan(args, config, config_text, calibration, mission, plant)
    log_path = Path(args.log) if args.log else _default_log_path(mission)
    from profiler.log import check_log_path

    check_log_path(log_path)  # before anything moves
    brain = build_brain(mission, config, calibration.file if calibration else None)
    return _Setup(config, config_text, mission, plant, plant_text, log_path, brain, calibration, flight)


def _check_seed(args: argparse.Namespace) -> None:
    seed = getattr(args, "seed", None)
    if seed is not None and not 0 <= seed < 2 ** 63:
        raise InputError(f"--seed {seed}: must be a whole number from 0 to 2**63 - 1")


def _start_log(log, setup: _Setup, run: dict[str, str]) -> None:
    """The run's metadata and the files that let the log be replayed alone."""
    log.metadata("run", {**run, "profiler": _version(), "mission": setup.mission.name,
                         "controller": setup.brain.controller})
    log.attach("mission.yaml", setup.mission.text)
    log.attach("float.yaml", setup.config_text or "# the default float configuration (the paper's float)\n")
    if setup.plant is not None:
        log.attach("plant.yaml", setup.plant_text or "# the default plant (the paper's identified float)\n")
    if setup.calibration is not None:
        _log_calibration(log, setup.calibration)


def _simulate(args: argparse.Namespace) -> int:
    from profiler.background_log import open_log
    from profiler.runner import fly
    from sim.simhal import SimHal  # only the CLI may import the simulator

    setup = _setup(args, simulated_plant=True)
    mission, brain, plant, log_path = setup.mission, setup.brain, setup.plant, setup.log_path
    wall0 = time.perf_counter()
    # The log is written by a second process (same bytes): the tick loop does not wait for it.
    with _stop_on_signals() as stops, SimHal(plant, seed=args.seed) as hal, \
            open_log(log_path, simulated=True, background=True) as log, \
            _progress(mission, enabled=not args.quiet) as on_tick:
        _start_log(log, setup, {"command": "simulate", "seed": str(args.seed)})
        extra = {"on_tick": on_tick} if on_tick else {}  # no bar: no per-tick call at all
        outcome = fly(hal, brain, log, stop_requested=lambda: stops[0] if stops else None, **extra)
    wall = time.perf_counter() - wall0
    if not args.quiet or not outcome.completed:
        print_summary(outcome, sys.stdout)
        what = "completed" if outcome.completed else f"ABORTED ({outcome.reason})"
        speed = outcome.duration_s / wall if wall > 0 else math.inf
        print(f"mission {mission.name} {what}: {outcome.duration_s:.1f} s simulated in {wall:.2f} s "
              f"({speed:.0f}x real time), controller {brain.controller}, seed {args.seed}; log {log_path}")
        _print_ending(brain)
    return _flight_status(outcome, brain)


# -- profiler run: real time, on the float or on the simulator paced like it ----------------

@contextmanager
def _live_status(mission: Mission, enabled: bool,
                 extra: Callable[[], str]) -> Iterator[Callable[["Tick"], None] | None]:
    """On stderr: a line for each event (a transition, a fault, the drop weight), and on a
    terminal a status line rewritten in place: state, depth, piston, `extra()` (the link, the
    loop's timing), with the values that are estimates marked and the age of the last
    reading. At most 5 redraws a second."""
    if not enabled:
        yield None
        return
    from profiler.status import reading_ages, status_line

    tty = sys.stderr.isatty()
    total = len(mission.segments)
    next_wall_s = 0.0
    width = [0]
    last = [None, None]  # t_s of the last depth and piston readings

    def on_tick(tick: "Tick") -> None:
        nonlocal next_wall_s
        if tick.depth_m is not None:
            last[0] = tick.t_s
        if tick.piston_mm is not None:
            last[1] = tick.t_s
        if tick.events:
            if width[0]:
                sys.stderr.write("\r" + " " * width[0] + "\r")
                width[0] = 0
            for ev in tick.events:
                seg = f" segment {ev.segment + 1}/{total}" if ev.segment is not None else ""
                kind = ev.kind.upper() if ev.kind in ('fault', 'abort', 'drop_weight') else ev.kind
                sys.stderr.write(f"t {ev.t_s:7.1f} s  {kind}{seg}: {ev.reason}\n")
            next_wall_s = 0.0
        if not tty:
            return
        now = time.monotonic()
        if now < next_wall_s:
            return
        next_wall_s = now + 0.2
        ages = reading_ages(tick, last[0], last[1])
        line = (f"t {tick.t_s:7.1f} s  {status_line(tick, total)}  u {tick.voltage_v:+5.1f} V  {extra()}"
                + (f"  [{ages}]" if ages else ""))
        sys.stderr.write("\r" + line.ljust(width[0]))
        width[0] = len(line)
        sys.stderr.flush()

    try:
        yield on_tick
    finally:
        if width[0]:
            sys.stderr.write("\r" + " " * width[0] + "\r")
            sys.stderr.flush()


@contextmanager
def _live_view(args: argparse.Namespace) -> Iterator[object | None]:
    """The Foxglove live view when --foxglove is given (profiler.live), else None."""
    if args.foxglove is None:
        yield None
        return
    from profiler.live import LiveView

    with LiveView(args.foxglove, args.foxglove_host) as view:
        print(f"live view: {view.url} (Foxglove: Open connection, Foxglove WebSocket; layout "
              f"foxglove/profiler-layout.json)", file=sys.stderr, flush=True)
        yield view


def _acknowledging(stops: list[str], what_next: str) -> Callable[[], str | None]:
    """stop_requested for fly: the first stop request is acknowledged on stderr, once."""
    told = [False]

    def stop_requested() -> str | None:
        if not stops:
            return None
        if not told[0]:
            told[0] = True
            print(f"\nprofiler: {stops[0]}: aborting the mission: {what_next}", file=sys.stderr, flush=True)
        return stops[0]

    return stop_requested


@contextmanager
def _opened(hal, ready: Callable[[], None] | None = None) -> Iterator[object]:
    """Enter a HAL; a link that cannot be set up (hal.errors.LinkError) is bad input. `ready`
    runs once it is open, before whatever comes next is entered (the pre-flight checks of
    the hardware, before a log is opened)."""
    from hal.errors import LinkError

    try:
        hal.__enter__()  # a serial HAL opens the port, configures the board, measures the surface
    except LinkError as e:
        raise InputError(Problem(str(e).removeprefix(f"{e.port}: "), e.port)) from None
    try:
        if ready is not None:
            ready()
        yield hal
    finally:
        hal.__exit__(None, None, None)


def _serial_hal(args: argparse.Namespace, config: FloatConfig):
    from hal.serial_hal import SerialHal

    return SerialHal(args.port or DEFAULT_PORT, config.serial,
                     water_density_kg_m3=config.water_density_kg_m3,
                     sample_period_s=config.sensors.dt_s, travel_mm=config.actuator.travel_mm,
                     max_voltage_v=config.actuator.max_voltage_v)


def _hal_kind(args: argparse.Namespace) -> str:
    """"sim" or "serial" for run and calibrate (docs/commands.md: --plant implies --hal sim)."""
    kind = args.hal or ("sim" if args.plant else "serial")
    if args.plant and kind != "sim":
        raise InputError("--plant is the simulated float: it needs --hal sim (or no --hal)")
    if args.port and kind != "serial":
        raise InputError("--port is the board's serial port: it needs --hal serial")
    return kind


def _run(args: argparse.Namespace) -> int:
    from hal.errors import LinkLost
    from profiler.log import RunLog
    from profiler.runner import fly
    from profiler.timing import TickTimer

    from profiler import cli_preflight, preflight

    kind = _hal_kind(args)
    setup = _setup(args, simulated_plant=kind == "sim")
    if kind == "serial":
        cli_preflight.require_confirmation(args)
    mission, brain, config, log_path = setup.mission, setup.brain, setup.config, setup.log_path
    if not args.quiet:
        cli_preflight.show(preflight.describe(setup.flight, config), sys.stdout)
    if kind == "sim":
        from hal.paced import PacedHal
        from sim.simhal import SimHal  # only the CLI may import the simulator

        hal = PacedHal(SimHal(setup.plant, seed=args.seed))
        run_meta = {"command": "run", "hal": "sim", "seed": str(args.seed)}
    else:
        hal = _serial_hal(args, config)
        run_meta = {"command": "run", "hal": "serial", "port": hal.port}
    timer = TickTimer(config.sensors.dt_s)

    def extra() -> str:
        link = hal.link_status() if kind == "serial" else None
        text = f"late {timer.missed}"
        if link is not None:
            text = (f"link {'up' if link.connected else 'DOWN'} bad {link.frames_bad} lost {link.frames_lost}"
                    f"{' FAILSAFE' if link.failsafe else ''}  " + text)
        return text

    outcome = None
    lost: LinkLost | None = None
    wall0 = time.monotonic()
    # the HAL first: a port that cannot be opened or a board that does not answer is bad
    # input, with nothing started and no log
    def ready() -> None:
        if kind == "serial":  # the board, the readings; then the one question; then a bench move
            from profiler import bench

            cli_preflight.show(bench.check_board(hal, config, hal.port), sys.stdout)
            cli_preflight.confirm(args, stops)
            moved, _ = bench.check_moves(hal, config, hal.port)
            if not args.quiet:
                cli_preflight.show(moved, sys.stdout)

    with _stop_on_signals(second_interrupts=True) as stops, _live_view(args) as view, _opened(hal, ready), \
            RunLog(log_path, simulated=False) as log, \
            _live_status(mission, not args.quiet, extra) as on_tick:
        if kind == "serial":
            info = hal.info
            run_meta |= {"surface_pressure_pa": f"{hal.surface_pressure_pa:.0f}",
                         "firmware": f"{info.firmware_version >> 8}.{info.firmware_version & 0xFF}"
                         if info else "?"}
        _start_log(log, setup, run_meta)
        extra_kw = {"on_tick": on_tick} if on_tick else {}
        try:
            if view is not None:
                from profiler.live import LiveLog

                log = LiveLog(log, view)
            outcome = fly(hal, brain, log, stop_requested=_acknowledging(
                stops, "full buoyancy, logging on, until the float has surfaced (the run then exits 3); "
                       "Ctrl-C again stops at once: the board's watchdog then surfaces the float, unconfirmed"),
                timer=timer, **extra_kw)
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
        _print_ending(brain)
        print(f"timing: {summary.describe()}")
        if kind == "serial":
            ls = hal.link_status()
            lat = "-" if ls.loop_latency_s is None else f"{ls.loop_latency_s * 1e3:.2f} ms"
            print(f"link: {ls.frames_ok} frames ok, {ls.frames_bad} bad, {ls.frames_lost} lost, "
                  f"{ls.frames_late} late, {ls.samples_missing} samples missing; the board rejected "
                  f"{ls.remote_bad} frames; {ls.reconnects} reconnects, {ls.device_resets} firmware "
                  f"restarts, {ls.watchdog_trips} watchdog trips; last loop latency {lat}")
    return _flight_status(outcome, brain)


def _print_ending(brain: "Brain") -> None:
    from profiler.status import ending

    for line in ending(brain):
        print(line)


def _validate(args: argparse.Namespace) -> int:
    from profiler import cli_preflight

    config, config_text = load_config(args.config)
    calibration = _load_calibration(args, config, config_text)  # --calibration, else the configuration's
    mission = load_mission(args.mission, config)
    flight = cli_preflight.plan(args, config, config_text, calibration, mission)
    print(f"{args.mission}: mission {mission.name} is valid: {len(mission.segments)} segments, "
          f"controller {flight.controller}, max depth {mission.limits.max_depth_m:g} m, "
          f"max duration {mission.limits.max_duration_s:g} s, expected {flight.expected_s:.0f} s")
    return EXIT_OK


# -- looking at logs: plot, report, export, replay (issue 8) ---------------------------------

def _log_tool_parsers(sub: "argparse._SubParsersAction") -> None:
    pl = sub.add_parser("plot", help="figures of a run log: depth, piston, voltage, integrator, states")
    pl.add_argument("source", metavar="LOG.mcap")
    pl.add_argument("-o", "--out", metavar="FIG.png",
                    help="figure file, format from its suffix (default: LOG.png beside the log)")
    pl.add_argument("--split", action="store_true",
                    help="one file per panel (FIG-depth.png, FIG-piston.png, ...) instead of one page")
    pl.add_argument("--start", type=float, metavar="S", help="from this time (s since the first sample)")
    pl.add_argument("--end", type=float, metavar="S", help="up to this time (s)")

    r = sub.add_parser("report", help="per segment, what a logged mission asked and what happened")
    r.add_argument("source", metavar="LOG.mcap")
    r.add_argument("--json", action="store_true", help="print the report as JSON")

    e = sub.add_parser("export", help="write one CSV file per topic of a run log")
    e.add_argument("source", metavar="LOG.mcap")
    e.add_argument("--csv", required=True, metavar="DIR", help="folder for the CSV files (created)")

    rp = sub.add_parser("replay", help="run today's brain over the samples recorded in a log")
    rp.add_argument("source", metavar="LOG.mcap")
    rp.add_argument("--log", metavar="OUT.mcap", help="the replay's log (default: LOG.replay.mcap beside it)")
    rp.add_argument("--quiet", action="store_true", help="print nothing on success")


def _read_run_log(path: str, *topics: str) -> "LogContents":
    """Read a log; say where a truncated one ends; InputError if a needed topic is empty."""
    from profiler.log import read_log
    from profiler.report import require_topics, truncation_note

    contents = read_log(path)
    note = truncation_note(contents)
    if note:
        print(f"{path}: warning: {note}", file=sys.stderr)
    require_topics(contents, *topics)
    return contents


def _embedded(contents: "LogContents", need_mission: bool) -> tuple[FloatConfig, Mission | None]:
    """The log's float configuration and mission. A report or plot goes on without them
    (defaults, a warning); a replay cannot."""
    from profiler.report import embedded_config, embedded_mission

    try:
        config, _ = embedded_config(contents)
    except InputError as e:
        if need_mission:
            raise
        print(f"{contents.path}: warning: the embedded float.yaml is not valid today, using the "
              f"default float: {e.problems[0]}", file=sys.stderr)
        config = FloatConfig()
    try:
        mission = embedded_mission(contents, config)
    except InputError as e:
        if need_mission:
            raise
        print(f"{contents.path}: warning: the embedded mission.yaml is not valid today, segments "
              f"are named by state: {e.problems[0]}", file=sys.stderr)
        mission = None
    if mission is None and need_mission:
        raise InputError(Problem("no mission.yaml attachment: cannot replay", contents.path))
    return config, mission


def _plot(args: argparse.Namespace) -> int:
    try:
        from profiler import plot
    except ModuleNotFoundError as e:
        if (e.name or "").split(".")[0] != "matplotlib":
            raise
        print("profiler plot: needs matplotlib, which is not installed: pip install 'profiler[plot]'",
              file=sys.stderr)
        return EXIT_INPUT
    from profiler.log import FLOAT_STATE

    if args.start is not None and args.end is not None and args.start >= args.end:
        raise InputError(f"--start {args.start:g} must be before --end {args.end:g}")
    contents = _read_run_log(args.source, FLOAT_STATE)
    config, _ = _embedded(contents, need_mission=False)
    out = Path(args.out) if args.out else Path(args.source).with_suffix(".png")
    for path in plot.save(contents, out, config, split=args.split, start_s=args.start, end_s=args.end):
        print(f"wrote {path}")
    return EXIT_OK


def _report(args: argparse.Namespace) -> int:
    import json

    from profiler.log import FLOAT_STATE
    from profiler.report import report

    contents = _read_run_log(args.source, FLOAT_STATE)
    config, mission = _embedded(contents, need_mission=False)
    rep = report(contents, config, mission)
    if args.json:
        print(json.dumps(rep.as_dict(), indent=1))
        return EXIT_OK
    print(f"{rep.path}: mission {rep.mission or '?'}, controller {rep.controller or '?'}, "
          + (f"simulated, seed {rep.seed}" if rep.simulated else "on the float")
          + f", {rep.ticks} ticks")
    print_summary(rep, sys.stdout)
    cal = contents.metadata.get("calibration")
    if cal:
        print(f"started calibrated ({cal.get('from', '?')}, {cal.get('file', '?')}): neutral piston "
              f"{float(cal['neutral_piston_mm']):+.4f} mm at {float(cal['depth_m']):g} m, drift "
              f"{float(cal['neutral_drift_mm_per_m']):+.4f} mm/m, uncertainty {float(cal['uncertainty_mm']):.4f} mm")
    for ev in rep.events:
        seg = f" in segment {ev['segment']}" if ev.get("segment") is not None else ""
        print(f"{ev['kind']} at {ev['t_s']:.2f} s{seg}: {ev.get('reason', '')}")
    for f in rep.faults:
        rest = ", ".join(f"{k} {v}" for k, v in f.items() if k not in ("kind", "at_s"))
        print(f"injected fault: {f.get('kind')} at {f.get('at_s')} s" + (f" ({rest})" if rest else ""))
    what = {"done": "completed", "aborted": f"ABORTED ({rep.reason})"}.get(
        rep.final_state, f"did not finish, last state {rep.final_state} ({rep.reason})")
    print(f"mission {rep.mission or '?'} {what}: {rep.duration_s:.1f} s"
          + (" [truncated log]" if rep.truncated else ""))
    return EXIT_OK


def _export(args: argparse.Namespace) -> int:
    from profiler.export import write_csv

    contents = _read_run_log(args.source)
    if not contents.messages:
        raise InputError(Problem("no messages to export", contents.path))
    for topic, path, rows in write_csv(contents, args.csv):
        print(f"wrote {path}: {rows} rows of {topic}")
    return EXIT_OK


def _replay(args: argparse.Namespace) -> int:
    from profiler.log import FLOAT_STATE, RunLog
    from profiler.replay import LogHal
    from profiler.runner import fly

    contents = _read_run_log(args.source, FLOAT_STATE)
    config, mission = _embedded(contents, need_mission=True)
    assert mission is not None
    out = Path(args.log) if args.log else Path(args.source).with_suffix(".replay.mcap")
    if out.resolve() == Path(args.source).resolve():
        raise InputError(Problem("the replay's log would overwrite the log it replays", str(out)))
    from profiler.log import check_log_path

    check_log_path(out)
    calibration = _embedded_calibration(contents)
    brain = build_brain(mission, config, calibration.file if calibration else None)
    original = contents.metadata.get("run", {})
    with LogHal(contents) as hal, RunLog(out, simulated=True) as log:
        # simulated=True: the replay's log_time is t_s, so equal replays give equal files
        log.metadata("run", {"command": "replay", "source": str(args.source), "profiler": _version(),
                             "mission": mission.name, "controller": brain.controller,
                             "seed": original.get("seed", ""), "source_command": original.get("command", "")})
        for name, text in contents.attachments.items():
            log.attach(name, text, contents.attachment_media_types.get(name, "application/yaml"))
        if "calibration" in contents.metadata:
            log.metadata("calibration", contents.metadata["calibration"])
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
        return _flight_status(outcome, brain)
    return EXIT_NO_RESULT


_LOG_TOOLS = {"plot": _plot, "report": _report, "export": _export, "replay": _replay}

# -- end of the log tools -------------------------------------------------------------------


# -- profiler calibrate, and the calibration a run starts from (issue 4) --------------------

@dataclass(frozen=True)
class LoadedCalibration:
    """A calibration file a run starts from, and where it came from."""

    file: "CalibrationFile"
    text: str
    source: str      # its path, or LOG:calibration.yaml
    how: str         # --calibration | the float configuration | embedded in the log


def _load_calibration(args: argparse.Namespace, config: FloatConfig,
                      config_text: str) -> LoadedCalibration | None:
    """--calibration, else the float configuration's `calibration:` (relative to that file),
    else none: a calibration is never picked up silently. Bad files are InputErrors."""
    from profiler import yamlfile
    from profiler.calibration import load_calibration

    given = getattr(args, "calibration", None)
    if given:
        cal, text = load_calibration(given)
        return LoadedCalibration(cal, text, str(given), "--calibration")
    if config.calibration is None:
        return None
    path = Path(args.config).parent / config.calibration
    if not path.is_file():
        doc = yamlfile.parse(config_text, str(args.config))
        what = "is not a file" if path.exists() else "no such file"
        raise InputError(doc.problem(("calibration",), f"calibration: {path}: {what} (the path is "
                                                        f"relative to the float configuration)"))
    cal, text = load_calibration(path)
    return LoadedCalibration(cal, text, str(path), "the float configuration")


def _embedded_calibration(contents: "LogContents") -> LoadedCalibration | None:
    """The calibration a logged run started from (attachment calibration.yaml): a replay
    starts from it too, whatever the embedded float.yaml's calibration: names."""
    from profiler import yamlfile
    from profiler.calibration import parse_calibration

    text = contents.attachments.get("calibration.yaml")
    if text is None:
        return None
    name = f"{contents.path}:calibration.yaml"
    return LoadedCalibration(parse_calibration(yamlfile.parse(text, name)), text, name, "embedded in the log")


def _log_calibration(log, loaded: LoadedCalibration) -> None:
    """Embed the calibration a run starts from: attachment calibration.yaml, metadata calibration."""
    c = loaded.file
    log.attach("calibration.yaml", loaded.text)
    log.metadata("calibration", {"file": loaded.source, "from": loaded.how, "depth_m": repr(c.depth_m),
                                 "neutral_piston_mm": repr(c.neutral_piston_mm),
                                 "neutral_drift_mm_per_m": repr(c.neutral_drift_mm_per_m),
                                 "uncertainty_mm": repr(c.uncertainty_mm),
                                 "surface_neutral_mm": repr(c.surface_neutral_mm)})


def _calibrate_parser(sub: "argparse._SubParsersAction") -> None:
    c = sub.add_parser("calibrate", help="find the piston position of neutral buoyancy: dive, hold until "
                                         "the estimate has converged, surface, write the calibration file")
    c.add_argument("--hal", choices=("serial", "sim"),
                   help="serial: the float (default); sim: the simulator, as fast as the CPU allows "
                        "(--plant implies it)")
    c.add_argument("--port", metavar="DEVICE",
                   help=f"the board's serial port (default {DEFAULT_PORT}) or a pyserial URL")
    c.add_argument("--plant", metavar="PLANT.yaml", help="the simulated float, with --hal sim (default: the paper's)")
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


def _load_plant(path: str | None) -> tuple[object, str]:
    from profiler import yamlfile
    from sim.plant import PlantConfig  # only the CLI may import the simulator

    if not path:
        return PlantConfig(), ""
    doc = yamlfile.load(path)
    return yamlfile.validate(PlantConfig, doc, {} if doc.data is None else doc.data), doc.text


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


def _calibrate(args: argparse.Namespace) -> int:
    from profiler import yamlfile
    from profiler.calibration import (
        Calibrator,
        calibration_mission_text,
        calibration_text,
        window_mean,
        write_atomically,
    )
    from profiler.log import RunLog
    from profiler.mission import parse_mission
    from profiler.runner import fly

    from profiler import cli_preflight

    kind = _hal_kind(args)
    _check_seed(args)
    config, config_text = load_config(args.config)
    start = _load_calibration(args, config, config_text)
    depths = _calibration_depths(args, config)
    out = Path(args.out)
    if not args.force and (out.exists() or out.is_symlink()):
        raise InputError(Problem("the calibration file exists: give --force to replace it, or another --out",
                                 str(out)))
    _writable(out, "calibration file")
    from profiler.outfile import output_target

    output_target(out, "calibration file")  # a regular file only: refused before anything moves
    mission = parse_mission(yamlfile.parse(calibration_mission_text(depths, config.calibrate, args.controller),
                                           "<calibration mission>"), config)
    plant, plant_text = _load_plant(args.plant) if kind == "sim" else (None, "")
    cli_preflight.plan(args, config, config_text, start, mission, plant)
    log_path = Path(args.log) if args.log else _default_log_path(mission)
    from profiler.log import check_log_path

    check_log_path(log_path)
    brain = build_brain(mission, config, start.file if start else None)
    setup = _Setup(config, config_text, mission, plant, plant_text, log_path, brain, start)
    if kind == "sim":
        from sim.simhal import SimHal  # only the CLI may import the simulator

        hal = SimHal(plant, seed=args.seed)
        run_meta = {"command": "calibrate", "hal": "sim", "seed": str(args.seed)}
        where = f"sim ({args.plant or 'the default plant'}, seed {args.seed})"
    else:
        hal = _serial_hal(args, config)
        run_meta = {"command": "calibrate", "hal": "serial", "port": hal.port}
        where = f"serial {hal.port}"
    run_meta["depths_m"] = " ".join(f"{d:g}" for d in depths)
    truth_t: list[float] = []
    truth_n: list[float] = []
    text = None
    wall0 = time.monotonic()
    def ready() -> None:
        if kind == "serial":
            cli_preflight.hardware(hal, config, hal.port, None if args.quiet else sys.stdout)

    with _stop_on_signals(second_interrupts=kind == "serial") as stops, _opened(hal, ready), \
            RunLog(log_path, simulated=kind == "sim") as log, \
            _progress(mission, enabled=not args.quiet) as progress:
        _start_log(log, setup, run_meta)
        calibrator = Calibrator(brain.config, depths, brain.executive, log)

        def on_tick(tick: "Tick") -> None:
            calibrator.on_tick(tick)
            truth = hal.truth()
            if truth is not None:
                truth_t.append(tick.t_s)
                truth_n.append(truth.neutral_piston_mm)
            if progress is not None:
                progress(tick)

        timer = None
        if kind == "serial":
            from profiler.timing import TickTimer

            timer = TickTimer(config.sensors.dt_s)
        outcome = fly(hal, brain, log, stop_requested=lambda: stops[0] if stops else None,
                      on_tick=on_tick, timer=timer)
        if outcome.completed and calibrator.converged:
            result = calibrator.result(learnt=brain.learner.model if brain.learner is not None else None)
            n = len(depths)
            drift = (f"fitted over {n} depths" if n > 1 else
                     "not measured (one depth): the float configuration's")
            header = [f"neutral-buoyancy calibration written by profiler calibrate (profiler {_version()})"
                      + ("" if kind == "sim" else
                         f" at {datetime.now(timezone.utc).strftime('%Y-%m-%dT%H:%M:%SZ')}"),
                      f"float configuration: {args.config or 'the default (the paper float)'}; hal: {where}; "
                      f"controller {brain.controller}; log {log_path}",
                      "x_n(z) = neutral_piston_mm + neutral_drift_mm_per_m (z - depth_m); uncertainty_mm is "
                      "one standard uncertainty",
                      f"neutral_drift_mm_per_m: {drift}"]
            text = calibration_text(result, header)
            log.attach("calibration-result.yaml", text)
            log.metadata("calibration_result", {"depth_m": repr(result.depth_m),
                                                "neutral_piston_mm": repr(result.neutral_piston_mm),
                                                "neutral_drift_mm_per_m": repr(result.neutral_drift_mm_per_m),
                                                "uncertainty_mm": repr(result.uncertainty_mm)})
    wall = time.monotonic() - wall0
    speed = f"{outcome.duration_s:.1f} s {'simulated' if kind == 'sim' else 'on the float'} in {wall:.1f} s"
    if not args.quiet or text is None:
        for r in calibrator.results:
            e = r.estimate
            print(f"calibrated at {r.target_m:g} m: neutral piston {e.neutral_mm:+.4f} mm ± "
                  f"{e.uncertainty_mm:.4f} mm at {e.depth_m:.3f} m after {r.hold_s:.1f} s of hold "
                  f"(window {e.window_s:.1f} s); the controller's own estimate then {r.controller_neutral_mm:+.3f} mm")
            if truth_t:
                true = window_mean(truth_t, truth_n, e.start_s, e.end_s)
                print(f"  the simulator's truth over the window: {true:+.4f} mm (error {e.neutral_mm - true:+.4f} mm)")
    if calibrator.failure is not None:
        surfaced = "surfacing not confirmed" if "not confirmed" in outcome.reason else "the float surfaced"
        print(f"profiler calibrate: FAILED: {calibrator.failure}; {surfaced}; {out} left untouched; "
              f"{speed}; log {log_path}", file=sys.stderr)
        return EXIT_NO_RESULT
    if text is None:
        what = f"ABORTED ({outcome.reason})" if outcome.state.value == "aborted" else \
            f"not finished ({outcome.reason})"
        print(f"profiler calibrate: {what}; {out} left untouched; {speed}; log {log_path}", file=sys.stderr)
        return _flight_status(outcome, brain) if outcome.state.value == "aborted" else EXIT_NO_RESULT
    written = write_atomically(out, text)
    if written != out:
        print(f"profiler calibrate: {out} is a symlink: wrote its target {written}", file=sys.stderr)
    if not args.quiet:
        c = result
        drift = (f"{c.neutral_drift_mm_per_m:+.4f} mm/m (fitted over {len(depths)} depths)" if len(depths) > 1
                 else f"{c.neutral_drift_mm_per_m:+.4f} mm/m (not measured: the configuration's)")
        print(f"wrote {out}: neutral_piston_mm {c.neutral_piston_mm:+.4f} at depth_m {c.depth_m:g}, "
              f"uncertainty_mm {c.uncertainty_mm:.4f}, neutral_drift_mm_per_m {drift}; {speed}; log {log_path}")
    return EXIT_OK


# -- profiler sweep: one mission over many simulated plants (issue 9) -----------------------

def _sweep_parser(sub: "argparse._SubParsersAction") -> None:
    w = sub.add_parser("sweep", help="fly a mission over many simulated plants drawn from distributions, "
                                     "in parallel (local processes or a Dask cluster), and summarise")
    w.add_argument("mission", metavar="MISSION.yaml")
    w.add_argument("--plants", required=True, metavar="SPEC.yaml",
                   help="a plant file whose values may be distributions: {uniform: [LOW, HIGH]}, "
                        "{loguniform: [LOW, HIGH]}, {normal: {mean: M, std: S, min: A, max: B}}, {choice: [A, B]}")
    w.add_argument("--runs", type=int, default=100, help="number of runs (default 100)")
    w.add_argument("--seed", type=int, default=0,
                   help="sweep seed: run i's plant and sensor seed derive from it and i alone (default 0)")
    w.add_argument("--workers", type=int, help="local worker processes (default: the CPUs available)")
    w.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on this Dask cluster (tcp://HOST:8786) instead of local processes "
                        "(the dask extra; profiler installed on the workers)")
    w.add_argument("--out", metavar="DIR", help="results folder (default sweeps/<mission>-<UTC time>)")
    w.add_argument("--config", metavar="FLOAT.yaml", help="what the brain believes (default: the paper's float)")
    w.add_argument("--calibration", metavar="CAL.yaml", help=CALIBRATION_HELP)
    w.add_argument("--logs", action="store_true", help="keep an MCAP log per run in DIR (default: none, faster)")
    w.add_argument("--worst", type=int, default=3, metavar="N",
                   help="plant files for the N worst completed runs per criterion, besides every aborted "
                        "and failed one (default 3)")
    w.add_argument("--quiet", action="store_true", help="no progress bar, print only the last line")


@contextmanager
def _sweep_progress(total: int, enabled: bool) -> Iterator[Callable[[object], None] | None]:
    """A bar of runs done on stderr when it is a terminal and tqdm is installed; else None."""
    tqdm = _terminal_tqdm(enabled)
    if tqdm is None:
        yield None
        return
    counts = {"aborted": 0, "failed": 0}
    with tqdm(total=total, desc="sweep", unit="run", file=sys.stderr, leave=False, dynamic_ncols=True) as bar:
        def update(result) -> None:
            if result.status in counts:
                counts[result.status] += 1
            bar.set_postfix_str(f"aborted {counts['aborted']}, failed {counts['failed']}", refresh=False)
            bar.update(1)

        yield update


def _dask_client(address: str):
    """A Client to the cluster, whose workers must run this very code (InputError otherwise)."""
    try:
        from distributed import Client
    except ImportError:
        raise InputError("--scheduler needs dask.distributed, which is not installed: "
                         "pip install 'profiler[dask]'") from None
    from profiler.cli_sweep import code_fingerprint

    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as e:
        raise InputError(f"--scheduler {address}: cannot connect to the Dask scheduler: {e}") from None
    try:
        theirs = client.run(code_fingerprint)
    except Exception as e:
        client.close()
        raise InputError(f"--scheduler {address}: the workers cannot run profiler ({type(e).__name__}: {e}): "
                         "install the same profiler on them") from None
    ours = code_fingerprint()
    other = sorted(addr for addr, fp in theirs.items() if fp != ours)
    if not theirs or other:
        client.close()
        raise InputError(f"--scheduler {address}: " + (
            "the cluster has no workers" if not theirs else
            f"{len(other)} of {len(theirs)} workers run other profiler code than this client "
            f"(e.g. {other[0]}): install the same version on them"))
    return client


def _sweep(args: argparse.Namespace) -> int:
    import shlex

    from profiler import sweep
    from profiler.cli_sweep import code_fingerprint, run_one
    from sim.plant import PlantConfig  # only the CLI may import the simulator

    for name, low in (("runs", 1), ("seed", 0), ("worst", 0)):
        if getattr(args, name) < low:
            raise InputError(f"--{name} {getattr(args, name)}: must be >= {low}")
    if args.scheduler and args.workers is not None:
        raise InputError("--workers is for local runs; a Dask cluster (--scheduler) has its own workers")
    workers = args.workers if args.workers is not None else len(os.sched_getaffinity(0))
    if workers < 1:
        raise InputError(f"--workers {workers}: must be >= 1")
    config, config_text = load_config(args.config)
    calibration = _load_calibration(args, config, config_text)
    mission = load_mission(args.mission, config)
    controller = build_brain(mission, config, calibration.file if calibration else None).controller
    spec = sweep.load_spec(args.plants)
    plans = sweep.plan_runs(spec, args.seed, args.runs)
    sweep.check_plants(spec, plans, PlantConfig.model_validate)
    out = Path(args.out) if args.out else \
        Path("sweeps") / f"{mission.name}-{datetime.now(timezone.utc).strftime('%Y%m%dT%H%M%SZ')}"
    client = _dask_client(args.scheduler) if args.scheduler else None
    try:
        sweep.prepare_out(out)
    except InputError:
        if client is not None:
            client.close()
        raise

    def plant_path(plan) -> Path:
        return out / f"{sweep.run_name(plan.index, args.runs)}.plant.yaml"

    def rerun(plan, path: Path) -> str:
        extra = [*(["--config", args.config] if args.config else []),
                 *(["--calibration", args.calibration] if args.calibration else [])]
        return shlex.join(["profiler", "simulate", args.mission, "--plant", str(path),
                           "--seed", str(plan.sensor_seed), *extra])

    def header(plan) -> list[str]:
        return [f"run {plan.index} of: profiler sweep {args.mission} --plants {args.plants} --seed {args.seed} "
                f"(profiler {_version()})",
                f"re-run it alone: {rerun(plan, plant_path(plan))}"]

    inputs = sweep.SweepInputs(mission.text, mission.file, config_text,
                               str(args.config) if args.config else "<default float configuration>",
                               calibration.text if calibration else None,
                               calibration.source if calibration else "", args.seed, str(args.plants))
    jobs = [sweep.RunJob(p.index, p.sensor_seed, p.plant,  # the plant text goes into a run's log
                         sweep.plant_yaml(p.plant, [*header(p)[:1], f"sensor seed {p.sensor_seed}"]), inputs,
                         log_path=str(out / f"{sweep.run_name(p.index, args.runs)}.mcap")
                         if args.logs and client is None else None,
                         return_log=args.logs and client is not None) for p in plans]
    if client is not None:
        threads = client.nthreads()
        where = f"Dask cluster {args.scheduler} ({len(threads)} workers, {sum(threads.values())} threads)"
        execution = {"backend": "dask", "scheduler": args.scheduler, "workers": len(threads),
                     "threads": sum(threads.values())}
        runs = sweep.DaskRuns(client, run_one, jobs)
    else:
        where = f"{workers} local process{'es' if workers > 1 else ''}"
        execution = {"backend": "local", "workers": workers}
        runs = sweep.LocalRuns(run_one, jobs, workers)
    if not args.quiet:
        print(f"sweep {mission.name} over {args.plants}: {args.runs} runs, seed {args.seed}, controller "
              f"{controller}, on {where}; results in {out}", flush=True)
    results = []
    interrupted = False
    wall0 = time.perf_counter()
    try:
        with runs, _sweep_progress(len(jobs), not args.quiet) as progress:
            try:
                for result in runs:
                    results.append(result)
                    if progress is not None:
                        progress(result)
            except KeyboardInterrupt:  # stop: keep what has run, and what is running
                interrupted = True
                print("profiler sweep: interrupted: finishing the runs in progress (Ctrl-C again: "
                      "drop them)", file=sys.stderr, flush=True)
                try:
                    results.extend(runs.stop())
                except KeyboardInterrupt:
                    pass
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if client is not None:
            client.close()
    wall = time.perf_counter() - wall0
    meta = {"mission": mission.name, "mission_file": str(args.mission), "plants": str(args.plants),
            "config": args.config, "calibration": calibration.source if calibration else None,
            "controller": controller, "seed": args.seed, "runs": args.runs, "profiler": _version(),
            "code_sha256": code_fingerprint(), "interrupted": interrupted}
    summary = sweep.summarise(plans, results, spec, [(s.kind, s.describe()) for s in mission.segments],
                              meta, worst=args.worst)
    run_walls = [r.wall_s for r in results if math.isfinite(r.wall_s)]
    summary["execution"] = {**execution, "wall_s": wall, "runs_per_s": len(results) / wall if wall > 0 else None,
                            "run_wall_s_median": float(sorted(run_walls)[len(run_walls) // 2]) if run_walls else None,
                            "run_wall_s_max": max(run_walls) if run_walls else None}
    sweep.write_results(out, summary, plans, results, spec, len(mission.segments), header, rerun)
    if not args.quiet:
        for line in sweep.format_summary(summary):
            print(line)
        if summary["worst"]:
            print(f"worst runs (plant files in {out}; each command re-runs one alone):")
            shown = 12
            for w in summary["worst"][:shown]:
                print(f"  run {w['run']}: {'; '.join(w['why'])}")
                print(f"    {w['command']}")
            if len(summary["worst"]) > shown:
                print(f"  ... and {len(summary['worst']) - shown} more in {out / 'summary.json'} (worst)")
    logs = sum(1 for r in results if r.log_bytes is not None) if client is not None else \
        (len(results) if args.logs else 0)
    failed = summary["outcomes"]["failed"]
    what = "INTERRUPTED" if interrupted else "done"
    print(f"sweep {mission.name} {what}: {len(results)} of {args.runs} runs in {wall:.1f} s on {where} "
          f"({len(results) / wall if wall > 0 else math.inf:.2f} runs/s); {summary['outcomes']['aborted']} aborted, "
          f"{failed} failed; wrote {out / 'summary.json'}, {out / 'runs.csv'}, {len(summary['worst'])} plant files"
          + (f", {logs} logs" if logs else ""))
    if failed:
        print(f"profiler sweep: {failed} runs failed with an error (a bug: their tracebacks are in "
              f"{out / 'summary.json'} under failures)", file=sys.stderr)
    return EXIT_ABORTED if interrupted else EXIT_INTERNAL if failed else EXIT_OK


# -- profiler identify: the float's model from experiment logs (issue 7) ---------------------

def _identify_parser(sub: "argparse._SubParsersAction") -> None:
    i = sub.add_parser("identify", help="fit the float's model (eq. 9, 10) to the experiment trials "
                                        "(actuator_step, piston_step) in run logs")
    i.add_argument("logs", nargs="+", metavar="LOG.mcap")
    i.add_argument("--out", metavar="MODEL.yaml",
                   help="write the identified model: a plant file (simulate --plant) and a float "
                        "configuration (--config)")
    i.add_argument("--plot", metavar="FIT.png",
                   help="figures of data and model like the paper's Figures 7 and 8, one per "
                        "experiment: FIT-actuator.png, FIT-body.png (needs matplotlib)")
    i.add_argument("--output", choices=("position", "velocity"), default="position",
                   help="what the simulated model is fitted to: the measured position (piston, depth; "
                        "the default, white sensor noise) or its centred differences (the paper's way)")
    i.add_argument("--json", action="store_true", help="print every number as JSON instead of the report")


def _identify(args: argparse.Namespace) -> int:
    import json

    from profiler import identify
    from profiler.log import FLOAT_STATE, MISSION_EVENT

    plot = None
    if args.plot:
        try:
            from profiler import identify_plot as plot
        except ModuleNotFoundError as e:
            if (e.name or "").split(".")[0] != "matplotlib":
                raise
            print("profiler identify --plot: needs matplotlib, which is not installed: "
                  "pip install 'profiler[plot]'", file=sys.stderr)
            return EXIT_INPUT
    logs = []
    for path in args.logs:
        contents = _read_run_log(path, FLOAT_STATE, MISSION_EVENT)
        config, _ = _embedded(contents, need_mission=False)
        logs.append((contents, config))
    result = identify.identify(logs, output=args.output)
    for problem in result.left_out + result.notes:
        print(f"{problem}", file=sys.stderr)
    if not sum(result.trial_counts.values()) and not result.left_out:
        raise InputError([Problem("no experiment trials in this log (no trial_start / trial_end "
                                  "events of actuator_step or piston_step segments: fly "
                                  "missions/experiment-actuator.yaml and missions/experiment-body.yaml)",
                                  path) for path in args.logs])
    if result.actuator is None and result.body is None:
        raise InputError(Problem(f"every trial was left out ({len(result.left_out)}): nothing to fit",
                                 ", ".join(args.logs)))
    for caution in identify.cautions(result):
        print(f"profiler identify: warning: {caution}", file=sys.stderr)
    if args.json:
        print(json.dumps(identify.as_dict(result), indent=1))
    else:
        print(identify.summary(result))
    if args.out:
        text = identify.model_yaml(result, "profiler identify " + " ".join(args.logs)
                                   + f" --out {args.out}")
        out = Path(args.out)
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(text)
        except OSError as e:
            raise InputError(Problem(f"cannot write the model: {e.strerror or e}", str(out))) from None
        if not args.json:
            print(f"wrote {out}: a plant file (profiler simulate --plant {out}) and a float "
                  f"configuration (--config {out})")
    if plot is not None:
        for path in plot.save(result, args.plot):
            if not args.json:
                print(f"wrote {path}")
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:  # main() called by another program
        _install_signal_handlers()
    _main_started[0] = True
    if _signals_before_main:
        print(f"profiler: stopped by {_signals_before_main[0]} before anything started", file=sys.stderr)
        _signals_before_main.clear()
        return EXIT_ABORTED
    try:
        args = _parser().parse_args(argv)
        if args.command == "simulate":
            return _simulate(args)
        if args.command == "validate":
            return _validate(args)
        if args.command == "run":
            return _run(args)
        if args.command == "calibrate":
            return _calibrate(args)
        if args.command == "sweep":
            return _sweep(args)
        if args.command == "identify":
            return _identify(args)
        if args.command in _LOG_TOOLS:
            return _LOG_TOOLS[args.command](args)
        from profiler.cli_preflight import COMMANDS

        if args.command in COMMANDS:
            return COMMANDS[args.command](args)
        raise AssertionError(args.command)
    except SystemExit:
        raise
    except InputError as e:
        _report_problems(e, sys.stderr)
        return EXIT_INPUT
    except ProfilerError as e:
        print(f"profiler: {e}", file=sys.stderr)
        from profiler.log import LogError

        # a log that could not be completed once the run had ended or stopped: not a bug
        return EXIT_ABORTED if isinstance(e, LogError) else EXIT_INTERNAL
    except KeyboardInterrupt as e:
        print(f"profiler: interrupted{f' ({e})' if str(e) else ''}", file=sys.stderr)
        return EXIT_ABORTED
    except BrokenPipeError:
        # whoever read our output stopped (`profiler report LOG | head`): not a bug of ours
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):
            pass  # a stdout without a file descriptor (tests): nothing will flush to a pipe
        return EXIT_OK
    except Exception:
        traceback.print_exc()
        print("profiler: internal error (a bug: please report it with the log); the failsafe "
              "was commanded", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
