"""The tick loop: HAL -> brain -> HAL -> sink, until the mission ends (docs/design.md#the-tick).

`fly` owns no resources: the caller opens the HAL and the sink (the log) as context
managers, so both are released on every path. On any exception inside the loop the HAL's
failsafe is commanded before the exception goes on. A sink that cannot be written
(LogError, or an OSError from a writer of another kind) is not such an exception: the run
goes on without it, the mission is aborted to the surface under full supervision, and the
Outcome says why.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from common.errors import ProfilerError
from hal.types import Hal, Sample
from profiler.brain import Brain
from profiler.brain.executive import State
from profiler.brain.link import LinkMonitor
from profiler.log import LogError
from profiler.flight.metrics import MetricsRecorder, MissionMetrics, SegmentReport
from profiler.brain.records import Tick
from profiler.log.sink import NullSink, Sink, Tee
from profiler.flight.timing import TickTimer


class EndOfSamples(ProfilerError):
    """Raised by `read()` of a HAL that plays recorded samples back, once they run out:
    `fly` then ends the run where it is (profiler.tools.replay)."""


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


def fly(hal: Hal, brain: Brain, sink: Sink, *,
        stop_requested: Callable[[], str | None] = lambda: None,
        on_tick: Callable[[Tick], None] | None = None,
        timer: TickTimer | None = None) -> Outcome:
    """Run `brain` on `hal` until its mission is done or aborted and surfaced; every record
    goes to `sink` (profiler.log.sink), and to the metrics recorder beside it.

    `stop_requested` is polled every tick; a reason it returns aborts the mission (SIGINT).
    A sample that carries a LinkStatus (a serial HAL) is checked by a LinkMonitor, which
    aborts when the link cannot be trusted; its counters go to /float/link. With a `timer`
    (real-time runs) each tick's latency and jitter go to /float/timing. `sink` is not
    closed here: its owner closes it.
    """
    flight = _Flight(hal, brain, sink, timer)
    tick: Tick | None = None
    try:
        while not brain.finished:
            sample = flight.read()
            if sample is None:
                break
            reason = stop_requested()
            if reason or sample.link is not None:
                flight.check(sample, reason)
            tick = brain.tick(sample)
            hal.command(tick.voltage_v)
            if tick.drop_weight:
                hal.drop_weight()
            flight.record(tick, sample)
            if on_tick is not None:
                on_tick(tick)
    except BaseException:
        hal.failsafe()
        raise
    return flight.outcome(tick)


class _Flight:
    """fly's steps, and what they keep between ticks."""

    def __init__(self, hal: Hal, brain: Brain, sink: Sink, timer: TickTimer | None):
        self.hal, self.brain, self.sink, self.timer = hal, brain, sink, timer
        # The metrics read the same records the log gets, as a report reads the log: beside
        # a background log's writer, off the tick loop (the busier of the two processes),
        # where the sink offers, else here.
        self.recorder = MetricsRecorder(MissionMetrics(
            brain.config.settle.band_fraction, [(s.kind, s.describe()) for s in brain.mission.segments]))
        beside = getattr(sink, "beside", None)
        if beside is not None:
            beside(self.recorder)
            self.out: Sink = sink
        else:
            self.out = Tee(sink, self.recorder)
        self.recorded_beside = beside is not None
        self.log_error: str | None = None
        self.link_monitor: LinkMonitor | None = None
        self.t0: float | None = None
        self.ticks = 0
        self.last_reason = ""

    def read(self) -> Sample | None:
        """The next sample, its time counted from the first; None once recorded samples end."""
        try:
            sample = self.hal.read()
        except EndOfSamples:
            self.last_reason = "the recorded samples ended"
            return None
        if self.timer is not None:
            self.timer.read_returned()
        if self.t0 is None:
            self.t0 = sample.t_s
        if self.t0:
            sample = sample._replace(t_s=sample.t_s - self.t0)
        return sample

    def check(self, sample: Sample, reason: str | None) -> None:
        """Abort on a stop request, or on a serial link that cannot be trusted."""
        link = sample.link
        if link is not None and not reason:
            if self.link_monitor is None:
                self.link_monitor = LinkMonitor(self.brain.config.link, self.hal.sample_period_s)
            reason = self.link_monitor.check(sample.t_s, link)
        if reason:
            self.brain.request_abort(reason)

    def record(self, tick: Tick, sample: Sample) -> None:
        """The tick's records to the sink: timing, link, state and truth, events. A sink that
        cannot write (LogError, or an OSError from a writer of another kind) is not a reason
        to stop supervising: the flight goes on without it and brings the float up."""
        self.ticks += 1
        out, events = self.out, tick.events
        if events:
            self.last_reason = events[-1].reason
        try:
            if self.timer is not None:
                out.timing(self.timer.commanded(tick.t_s, getattr(self.hal, "received_s", None),
                                                sample.missing))
            link = sample.link
            if link is not None and self.link_monitor is not None and self.link_monitor.should_log(tick.t_s, link):
                out.link(tick.t_s, link)
            out.tick(tick, self.hal.truth())
            for event in events:
                out.event(event)
        except (LogError, OSError) as e:
            self._lost(e)

    def _lost(self, e: BaseException) -> None:
        """The sink cannot be written: abandon it, go on with the metrics alone, and abort."""
        self.log_error = e.cause if isinstance(e, LogError) else f"{type(e).__name__}: {e}"
        abandon = getattr(self.sink, "abandon", None)
        if abandon is not None:
            abandon()
        if self.recorded_beside:  # what the writer's recorder had is lost with it
            self.recorder = MetricsRecorder(MissionMetrics(self.recorder.metrics.band_fraction,
                                                           self.recorder.metrics.names))
            self.recorded_beside = False
        self.out = Tee(NullSink(), self.recorder)
        self.brain.request_abort(f"log: cannot write the log: {self.log_error}")

    def segments(self) -> list[SegmentReport]:
        """How each segment went: from the recorder here, or the copy beside the writer."""
        if not self.recorded_beside:
            return self.recorder.segments()
        try:
            recorder, = self.sink.fetch_beside()  # type: ignore[attr-defined]
        except (LogError, OSError) as e:
            self.log_error = self.log_error or (e.cause if isinstance(e, LogError) else f"{type(e).__name__}: {e}")
            return []
        return recorder.segments()

    def outcome(self, tick: Tick | None) -> Outcome:
        brain = self.brain
        segments = self.segments()
        return Outcome(brain.state, self.last_reason, tick.t_s if tick else 0.0, self.ticks,
                       segments, self.log_error)
