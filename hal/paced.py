"""PacedHal: any Hal paced in real time, so that `profiler run --hal sim` runs as on the float
(docs/commands.md): sample k is handed out no earlier than its time t_s after the first sample on
the host's monotonic clock. The inner HAL computes the sample at once; the wait is here."""
from __future__ import annotations

import time
from typing import Callable

from hal.types import Hal, Sample, Truth


class PacedHal:
    def __init__(self, inner: Hal, *, speed: float = 1.0, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep):
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed!r}")
        self.inner = inner
        self.speed = speed
        self._clock = clock
        self._sleep = sleep
        self._t0_s: float | None = None
        self._wall0_s = 0.0
        self.received_s: float | None = None  # when the last sample was due, host clock

    @property
    def sample_period_s(self) -> float:
        return self.inner.sample_period_s

    def read(self) -> Sample:
        s = self.inner.read()
        if self._t0_s is None:
            self._t0_s, self._wall0_s = s.t_s, self._clock()
        due = self._wall0_s + (s.t_s - self._t0_s) / self.speed
        wait = due - self._clock()
        if wait > 0:
            self._sleep(wait)
        self.received_s = due
        return s

    def command(self, voltage_v: float) -> None:
        self.inner.command(voltage_v)

    def drop_weight(self) -> None:
        self.inner.drop_weight()

    def failsafe(self) -> None:
        self.inner.failsafe()

    def truth(self) -> Truth | None:
        return self.inner.truth()

    def close(self) -> None:
        self.inner.close()

    def __enter__(self) -> "PacedHal":
        self.inner.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.inner.__exit__(*exc)
