"""What the commands share: exit statuses, stop requests, the summary table, reading a log."""
from __future__ import annotations

import argparse
import math
import signal
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import datetime, timezone
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Iterator, TextIO

from common.errors import InputError, Problem
from profiler.brain.config import FloatConfig
from profiler.brain.mission import Mission

if TYPE_CHECKING:
    from profiler.brain import Brain
    from profiler.log import LogContents
    from profiler.tools.calibration import CalibrationFile
    from profiler.flight.runner import Outcome

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT, EXIT_ABORTED, EXIT_NO_RESULT, EXIT_NOT_SURFACED = 0, 1, 2, 3, 4, 5
#: What each exit status means, whatever the command (docs/commands.md has the details).
EXIT_STATUSES: dict[int, str] = {
    EXIT_OK: "completed (the mission, or what the command does)",
    EXIT_INTERNAL: "an internal error (a bug): the HAL's failsafe was commanded first, the traceback is printed",
    EXIT_INPUT: "bad input, nothing started: a file, key or value (FILE:LINE:COLUMN: message on stderr), a log "
                "that cannot be written or read, a pre-flight refusal; on the float a port, a board or a "
                "hardware check that failed, or a run not confirmed",
    EXIT_ABORTED: "the mission was aborted and the float surfaced (or, on the float, the link was lost for good: "
                  "the board's own watchdog surfaces it)",
    EXIT_NO_RESULT: "finished without a result: a calibration that did not converge, a replay whose recorded "
                    "samples ended before its mission did",
    EXIT_NOT_SURFACED: "the mission was aborted and no surfacing was confirmed: the float may be lost (the "
                       "summary says where it was last known)",
}
DEFAULT_PORT = "/dev/ttyACM0"  # an Uno on USB (its ATmega16U2 is a CDC ACM device)
CALIBRATION_HELP = ("start at the neutral position of this calibration file (profiler calibrate; "
                    "default: the float configuration's calibration:, else none)")
PORT_HELP = f"the board's serial port (default {DEFAULT_PORT}) or a pyserial URL"


@dataclass(frozen=True)
class LoadedCalibration:
    """A calibration file a run starts from, and where it came from (the composition loads
    it, the checks read it)."""

    file: "CalibrationFile"
    text: str
    source: str      # its path, or LOG:calibration.yaml
    how: str         # --calibration | the float configuration | embedded in the log


# -- the options several commands take, with the same help -----------------------------------

def add_sim_plant(p: argparse.ArgumentParser) -> None:
    p.add_argument("--plant", metavar="PLANT.yaml", help="the simulated float, with --hal sim (default: the paper's)")


def add_config(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FLOAT.yaml", help="what the brain believes (default: the paper's float)")


def add_calibration(p: argparse.ArgumentParser) -> None:
    p.add_argument("--calibration", metavar="CAL.yaml", help=CALIBRATION_HELP)


def add_log(p: argparse.ArgumentParser) -> None:
    p.add_argument("--log", metavar="OUT.mcap", help="log file (default logs/<mission>-<UTC time>.mcap)")


def package_version() -> str:
    try:
        return version("profiler")
    except PackageNotFoundError:
        return "unknown"


def flight_status(outcome: "Outcome", brain: "Brain") -> int:
    """0 completed, 3 aborted and surfaced, 5 aborted and the surfacing never confirmed (the
    float may be lost: the summary says where it was last known)."""
    if outcome.completed:
        return EXIT_OK
    return EXIT_NOT_SURFACED if brain.executive.surfacing_unconfirmed else EXIT_ABORTED


def report_problems(e: InputError, out: TextIO) -> None:
    for problem in e.problems:
        print(problem, file=out)


def utc_stamp() -> str:
    return datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")


def default_log_path(mission: Mission) -> Path:
    return Path("logs") / f"{mission.name}-{utc_stamp()}.mcap"


def check_seed(args: argparse.Namespace) -> None:
    seed = getattr(args, "seed", None)
    if seed is not None and not 0 <= seed < 2 ** 63:
        raise InputError(f"--seed {seed}: must be a whole number from 0 to 2**63 - 1")


def hal_kind(args: argparse.Namespace) -> str:
    """"sim" or "serial" for run and calibrate (docs/commands.md: --plant implies --hal sim)."""
    kind = args.hal or ("sim" if args.plant else "serial")
    if args.plant and kind != "sim":
        raise InputError("--plant is the simulated float: it needs --hal sim (or no --hal)")
    if args.port and kind != "serial":
        raise InputError("--port is the board's serial port: it needs --hal serial")
    return kind


@contextmanager
def stop_on_signals(second_interrupts: bool = False) -> Iterator[list[str]]:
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


def first_request(stops: list[str]) -> Callable[[], str | None]:
    """stop_requested for fly: the first stop request, if any."""
    return lambda: stops[0] if stops else None


def acknowledging(stops: list[str], what_next: str) -> Callable[[], str | None]:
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
def opened(hal, ready: Callable[[], None] | None = None) -> Iterator[object]:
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


def print_ending(brain: "Brain") -> None:
    from profiler.flight.status import ending

    for line in ending(brain):
        print(line)


def print_lines(lines: list[str], out: TextIO) -> None:
    for line in lines:
        print(line, file=out)
    out.flush()


def read_run_log(path: str, *topics: str) -> "LogContents":
    """Read a log; say where a truncated one ends; InputError if a needed topic is empty."""
    from profiler.log import read_log
    from profiler.tools.report import require_topics, truncation_note

    contents = read_log(path)
    note = truncation_note(contents)
    if note:
        print(f"{path}: warning: {note}", file=sys.stderr)
    require_topics(contents, *topics)
    return contents


def embedded(contents: "LogContents", need_mission: bool) -> tuple[FloatConfig, Mission | None]:
    """The log's float configuration and mission. A report or plot goes on without them
    (defaults, a warning); a replay cannot."""
    from profiler.tools.report import embedded_config, embedded_mission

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


def matplotlib_missing(e: ModuleNotFoundError, command: str) -> bool:
    """For a command that draws: True (and the advice printed) when it is matplotlib that is
    missing; False for any other missing module, which the caller re-raises."""
    if (e.name or "").split(".")[0] != "matplotlib":
        return False
    print(f"profiler {command}: needs matplotlib, which is not installed: pip install 'profiler[plot]'",
          file=sys.stderr)
    return True
