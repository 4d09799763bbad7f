"""The tick loop: HAL -> brain -> HAL -> log, until the mission ends (docs/design.md#the-tick).

`fly` owns no resources: the caller opens the HAL and the log as context managers, so both
are released on every path. On any exception inside the loop the HAL's failsafe is
commanded before the exception goes on. A log that cannot be written (LogError, or an
OSError from a writer of another kind) is not such an exception: the run goes on without
it, the mission is aborted to the surface under full supervision, and the Outcome says why.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Protocol

from common.errors import ProfilerError
from hal.types import Hal
from profiler.brain import TICK_STATE_FIELDS, Brain, Tick
from profiler.executive import State
from profiler.link import LinkMonitor
from profiler.log import LogError
from profiler.metrics import MetricsRecorder, MissionMetrics, SegmentReport
from profiler.timing import TickTimer


class StateLog(Protocol):
    """What fly writes to (profiler.log.RunLog's calls). fly wraps it with the metrics
    recorder (_recording), which gives `ticks`: a tick's state and truth in one call."""

    def state(self, *fields: object) -> None: ...
    def truth(self, t_s: float, depth_m: float, velocity_m_s: float, piston_mm: float,
              neutral_piston_mm: float) -> None: ...
    def event(self, t_s: float, kind: str, from_state: str, to_state: str, reason: str,
              segment: int | None) -> None: ...


class _NoLog:
    """Where the calls go once the log could not be written."""

    def state(self, *_: Any) -> None: ...
    def truth(self, *_: Any) -> None: ...
    def event(self, *_: Any) -> None: ...
    def timing(self, *_: Any) -> None: ...
    def link(self, *_: Any) -> None: ...


class _Recorded:
    """The log, and the metrics recorder beside it in this process."""

    def __init__(self, log: StateLog, recorder: MetricsRecorder):
        self._log, self._recorder = log, recorder
        self.segments = recorder.segments

    def state(self, *args: Any) -> None:
        self._log.state(*args)
        self._recorder.state(*args)

    def truth(self, *args: Any) -> None:
        self._log.truth(*args)
        self._recorder.truth(*args)

    def ticks(self, *ticks: tuple[tuple | None, tuple | None]) -> None:
        log = self._log
        for state, truth in ticks:
            if state is not None:
                log.state(*state)
            if truth is not None:
                log.truth(*truth)
        self._recorder.ticks(*ticks)

    def event(self, *args: Any) -> None:
        self._log.event(*args)
        self._recorder.event(*args)

    def timing(self, *args: Any) -> None:
        self._log.timing(*args)

    def link(self, *args: Any) -> None:
        self._log.link(*args)


def _recording(log: StateLog, recorder: MetricsRecorder) -> Any:
    """`log` with the metrics recorded from its calls: by the log's own writer process
    (profiler.log.background, off the tick loop) if it offers, else here."""
    start = getattr(log, "start_recording", None)
    if start is not None:
        start(recorder)
        return log
    return _Recorded(log, recorder)


class EndOfSamples(ProfilerError):
    """Raised by `read()` of a HAL that plays recorded samples back, once they run out:
    `fly` then ends the run where it is (profiler.replay)."""


@dataclass(frozen=True)
class Outcome:
    state: State                 # DONE or ABORTED (another state: the samples ran out)
    reason: str                  # why it ended
    duration_s: float
    ticks: int
    segments: list[SegmentReport]
    log_error: str | None = None  # why the log stopped being written, when it did

    @property
    def completed(self) -> bool:
        return self.state == State.DONE


def fly(hal: Hal, brain: Brain, log: StateLog, *,
        stop_requested: Callable[[], str | None] = lambda: None,
        on_tick: Callable[[Tick], None] | None = None,
        timer: TickTimer | None = None) -> Outcome:
    """Run `brain` on `hal` until its mission is done or aborted and surfaced.

    `stop_requested` is polled every tick; a reason it returns aborts the mission (SIGINT).
    A sample that carries a LinkStatus (a serial HAL) is checked by a LinkMonitor, which
    aborts when the link cannot be trusted; its counters go to /float/link. With a `timer`
    (real-time runs) each tick's latency and jitter go to /float/timing.
    """
    link_monitor: LinkMonitor | None = None
    # The metrics read the same calls the log gets, as a report reads the log.
    def recorder() -> MetricsRecorder:
        return MetricsRecorder(MissionMetrics(
            brain.config.settle.band_fraction, [(s.kind, s.describe()) for s in brain.mission.segments]))
    given = log
    log = _recording(log, recorder())
    log_error: str | None = None
    t0: float | None = None
    ticks = 0
    last_event_reason = ""
    tick: Tick | None = None
    try:
        while not brain.finished:
            try:
                sample = hal.read()
            except EndOfSamples:
                last_event_reason = "the recorded samples ended"
                break
            if timer is not None:
                timer.read_returned()
            if t0 is None:
                t0 = sample.t_s
            if t0:
                sample = sample._replace(t_s=sample.t_s - t0)
            reason = stop_requested()
            link = sample.link
            if link is not None and not reason:
                if link_monitor is None:
                    link_monitor = LinkMonitor(brain.config.link, hal.sample_period_s)
                reason = link_monitor.check(sample.t_s, link)
            if reason:
                brain.request_abort(reason)
            tick = brain.tick(sample)
            hal.command(tick.voltage_v)
            if tick.drop_weight:
                hal.drop_weight()
            ticks += 1
            tt = None
            if timer is not None:
                tt = timer.commanded(getattr(hal, "received_s", None), sample.missing)
            try:
                if tt is not None:
                    log.timing(tick.t_s, tt.period_s, tt.jitter_s, tt.compute_s, tt.latency_s,
                               tt.missed, sample.missing)
                if link is not None and link_monitor is not None and link_monitor.should_log(tick.t_s, link):
                    log.link(tick.t_s, link)
                # A Tick opens with /float/state's fields in its order (TICK_STATE_FIELDS), a
                # Truth with /sim/truth's, an Event is /mission/event's: no field by field copy.
                truth = hal.truth()
                log.ticks((tick[:TICK_STATE_FIELDS], None if truth is None else (tick.t_s,) + truth[1:]))
                if tick.events:
                    for ev in tick.events:
                        log.event(*ev)
            except (LogError, OSError) as e:
                # Storage is not a reason to stop supervising: fly on without the log, and
                # bring the float up. What the log had (a background writer's metrics) is lost.
                log_error = e.cause if isinstance(e, LogError) else f"{type(e).__name__}: {e}"
                abandon = getattr(given, "abandon", None)
                if abandon is not None:
                    abandon()
                log = _Recorded(_NoLog(), log._recorder if isinstance(log, _Recorded) else recorder())
                brain.request_abort(f"log: cannot write the log: {log_error}")
            if tick.events:
                last_event_reason = tick.events[-1].reason
            if on_tick is not None:
                on_tick(tick)
    except BaseException:
        hal.failsafe()
        raise
    try:
        segments = log.segments()
    except (LogError, OSError) as e:
        log_error = log_error or (e.cause if isinstance(e, LogError) else f"{type(e).__name__}: {e}")
        segments = []
    return Outcome(brain.state, last_event_reason, tick.t_s if tick else 0.0, ticks, segments, log_error)
