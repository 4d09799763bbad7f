"""Real-time timing of the tick loop (`profiler run`): measured by the runner on the host's
monotonic clock, never by the brain (which reads no clock, docs/design.md#the-tick).

Per tick: `period_s` between successive samples handed to the brain and its `jitter_s`
against the sample period; `compute_s` from read() returning to command() returning;
`latency_s` from the sample's arrival on the host (the HAL's `received_s`, else the moment
read() returned) to its command leaving. A tick misses its deadline when its latency is over
`deadline_s` (one sample period by default): its command left after the next sample was due.
"""
from __future__ import annotations

import time
from array import array
from dataclasses import dataclass
from typing import Callable

from profiler.brain.records import LoopTiming


@dataclass(frozen=True)
class TimingSummary:
    """Percentiles over a run, s (None when there were no ticks)."""

    ticks: int
    missed: int
    missing: int
    latency_p50_s: float | None
    latency_p99_s: float | None
    latency_max_s: float | None
    jitter_p99_s: float | None        # of |jitter|
    jitter_max_s: float | None
    compute_p99_s: float | None
    compute_max_s: float | None

    def describe(self) -> str:
        if not self.ticks:
            return "no ticks"

        def ms(v: float | None) -> str:
            return "-" if v is None else f"{v * 1e3:.2f}"
        return (f"{self.ticks} ticks, {self.missed} missed deadlines, {self.missing} missing samples; "
                f"latency p50 {ms(self.latency_p50_s)} p99 {ms(self.latency_p99_s)} max "
                f"{ms(self.latency_max_s)} ms; jitter p99 {ms(self.jitter_p99_s)} max "
                f"{ms(self.jitter_max_s)} ms; compute p99 {ms(self.compute_p99_s)} ms")


def percentile(values: array | list[float], q: float) -> float | None:
    """The q-quantile (0..1) by nearest rank; None for no values."""
    if not len(values):
        return None
    s = sorted(values)
    return s[min(len(s) - 1, max(0, round(q * (len(s) - 1))))]


class TickTimer:
    """Call `read_returned()` when read() returns and `commanded(...)` when command() has."""

    def __init__(self, period_s: float, deadline_s: float | None = None,
                 clock: Callable[[], float] = time.monotonic):
        self.period_s = period_s
        self.deadline_s = period_s if deadline_s is None else deadline_s
        self._clock = clock
        self._read_s: float | None = None
        self._prev_read_s: float | None = None
        self._latency = array("d")
        self._jitter = array("d")
        self._compute = array("d")
        self.missed = 0
        self.missing = 0

    def read_returned(self) -> None:
        self._prev_read_s, self._read_s = self._read_s, self._clock()

    def commanded(self, t_s: float, received_s: float | None, missing: bool = False) -> LoopTiming:
        """The timing of the tick of sample time `t_s`, whose command has just left."""
        now = self._clock()
        read_s = self._read_s if self._read_s is not None else now
        compute = now - read_s
        latency = now - (received_s if received_s is not None else read_s)
        period = jitter = None
        if self._prev_read_s is not None:
            period = read_s - self._prev_read_s
            jitter = period - self.period_s
            self._jitter.append(abs(jitter))
        missed = latency > self.deadline_s
        self.missed += missed
        self.missing += missing
        self._latency.append(latency)
        self._compute.append(compute)
        return LoopTiming(t_s, period, jitter, compute, latency, missed, missing)

    def summary(self) -> TimingSummary:
        lat, jit, comp = self._latency, self._jitter, self._compute
        return TimingSummary(len(lat), self.missed, self.missing, percentile(lat, 0.5),
                             percentile(lat, 0.99), max(lat) if lat else None,
                             percentile(jit, 0.99), max(jit) if jit else None,
                             percentile(comp, 0.99), max(comp) if comp else None)
