"""Where a flight's records go: the `Sink` protocol, and the sinks that are no one module's.

`runner.fly` hands every tick's records to one sink, in this order per tick: the timing
(real-time runs), the link status (serial runs, when it is due), the tick's state with its
truth (simulation), then the tick's events. The sinks:

- `profiler.log.RunLog`                      writes the MCAP log
- `profiler.log.BackgroundLog`               the same, from a child process
- `profiler.flight.metrics.MetricsRecorder`  how each segment went
- `profiler.flight.live.LiveLog`             a sink that also publishes on the live view
- `NullSink`                                 keeps nothing (a sweep's runs without logs, a lost log)
- `Tee`                                      hands every record to several sinks (the log and the metrics)

The protocol is the log's because the log's writers are its first sinks and the flight loop
imports the log, not the other way round.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:
    from hal.types import LinkStatus, Truth
    from profiler.brain.records import LoopTiming, MissionEvent, Tick

__all__ = ["NullSink", "Sink", "Tee"]


@runtime_checkable
class Sink(Protocol):
    """What takes a flight's records (profiler.brain.records)."""

    def tick(self, tick: Tick, truth: Truth | None = None) -> None:
        """One tick (its /float/state) and, in simulation, the plant's truth at the same instant."""
        ...

    def event(self, event: MissionEvent) -> None:
        """A transition, fault or trial mark; a tick's events come after its state."""
        ...

    def timing(self, timing: LoopTiming) -> None:
        """A real-time tick's timing."""
        ...

    def link(self, t_s: float, status: LinkStatus) -> None:
        """The serial link's counters at `t_s`."""
        ...

    def close(self) -> None:
        """No more records (idempotent)."""
        ...


class NullSink:
    """A sink that keeps nothing."""

    def tick(self, tick: Tick, truth: Truth | None = None) -> None:
        pass

    def event(self, event: MissionEvent) -> None:
        pass

    def timing(self, timing: LoopTiming) -> None:
        pass

    def link(self, t_s: float, status: LinkStatus) -> None:
        pass

    def close(self) -> None:
        pass


class Tee:
    """A sink that hands every record to each of `sinks`, in their order. `close` closes them
    all, also when one raises (the first error is raised after)."""

    def __init__(self, *sinks: Sink):
        self.sinks = sinks
        self._ticks = tuple(s.tick for s in sinks)  # the per-tick call, bound once

    def tick(self, tick: Tick, truth: Truth | None = None) -> None:
        for sink_tick in self._ticks:
            sink_tick(tick, truth)

    def event(self, event: MissionEvent) -> None:
        for s in self.sinks:
            s.event(event)

    def timing(self, timing: LoopTiming) -> None:
        for s in self.sinks:
            s.timing(timing)

    def link(self, t_s: float, status: LinkStatus) -> None:
        for s in self.sinks:
            s.link(t_s, status)

    def close(self) -> None:
        error: BaseException | None = None
        for s in self.sinks:
            try:
                s.close()
            except BaseException as e:  # noqa: BLE001 - raised once the others are closed
                error = error or e
        if error is not None:
            raise error
