"""What a command shows on stderr while it runs: progress bars, the live status line."""
from __future__ import annotations

import sys
import time
from contextlib import contextmanager
from typing import TYPE_CHECKING, Callable, Iterator

from profiler.brain.mission import Mission

if TYPE_CHECKING:
    from profiler.brain.records import Tick

_LOUD_EVENTS = ("fault", "abort", "drop_weight")


def terminal_tqdm(enabled: bool):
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
def progress(mission: Mission, enabled: bool) -> Iterator[Callable[["Tick"], None] | None]:
    """A progress bar on stderr when it is a terminal and tqdm (the `progress` extra) is
    installed; otherwise None: no bar, nothing printed, no cost per tick."""
    tqdm = terminal_tqdm(enabled)
    if tqdm is None:
        yield None
        return
    from profiler.flight.status import status_line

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


class _StatusLine:
    """The live status of `profiler run`: a line per event, and on a terminal one line
    rewritten in place, at most 5 times a second."""

    def __init__(self, total: int, extra: Callable[[], str]):
        from profiler.flight.status import reading_ages, status_line

        self.reading_ages, self.status_line = reading_ages, status_line
        self.total = total
        self.extra = extra
        self.tty = sys.stderr.isatty()
        self.next_wall_s = 0.0
        self.width = 0
        self.last_depth_s: float | None = None   # t_s of the last depth and piston readings
        self.last_piston_s: float | None = None

    def clear(self) -> None:
        if self.width:
            sys.stderr.write("\r" + " " * self.width + "\r")
            self.width = 0

    def events(self, tick: "Tick") -> None:
        self.clear()
        for ev in tick.events:
            seg = f" segment {ev.segment + 1}/{self.total}" if ev.segment is not None else ""
            kind = ev.kind.upper() if ev.kind in _LOUD_EVENTS else ev.kind
            sys.stderr.write(f"t {ev.t_s:7.1f} s  {kind}{seg}: {ev.reason}\n")
        self.next_wall_s = 0.0

    def __call__(self, tick: "Tick") -> None:
        if tick.depth_m is not None:
            self.last_depth_s = tick.t_s
        if tick.piston_mm is not None:
            self.last_piston_s = tick.t_s
        if tick.events:
            self.events(tick)
        if not self.tty:
            return
        now = time.monotonic()
        if now < self.next_wall_s:
            return
        self.next_wall_s = now + 0.2
        ages = self.reading_ages(tick, self.last_depth_s, self.last_piston_s)
        line = (f"t {tick.t_s:7.1f} s  {self.status_line(tick, self.total)}  u {tick.voltage_v:+5.1f} V  "
                f"{self.extra()}" + (f"  [{ages}]" if ages else ""))
        sys.stderr.write("\r" + line.ljust(self.width))
        self.width = len(line)
        sys.stderr.flush()


@contextmanager
def live_status(mission: Mission, enabled: bool,
                extra: Callable[[], str]) -> Iterator[Callable[["Tick"], None] | None]:
    """On stderr: a line for each event (a transition, a fault, the drop weight), and on a
    terminal a status line rewritten in place: state, depth, piston, `extra()` (the link, the
    loop's timing), with the values that are estimates marked and the age of the last
    reading. At most 5 redraws a second."""
    if not enabled:
        yield None
        return
    status = _StatusLine(len(mission.segments), extra)
    try:
        yield status
    finally:
        if status.width:
            status.clear()
            sys.stderr.flush()


@contextmanager
def sweep_progress(total: int, enabled: bool) -> Iterator[Callable[[object], None] | None]:
    """A bar of runs done on stderr when it is a terminal and tqdm is installed; else None."""
    tqdm = terminal_tqdm(enabled)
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
