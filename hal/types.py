"""What crosses the hardware boundary: samples in, a voltage out, and the Hal protocol."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable


@dataclass(frozen=True, slots=True)
class Sample:
    """One reading of the sensors, at HAL time t_s (s).

    A reading that is missing or invalid is None; a whole sample that did not arrive in its
    period has `missing` set and both readings None, so the brain sees silence.
    """

    t_s: float
    depth_m: float | None
    piston_mm: float | None
    missing: bool = False


@dataclass(frozen=True, slots=True)
class Truth:
    """The simulated world at the same instant as the last Sample (simulation only)."""

    t_s: float
    depth_m: float
    velocity_m_s: float
    piston_mm: float
    neutral_piston_mm: float


@runtime_checkable
class Hal(Protocol):
    """The boundary to the hardware. The HAL is the clock: `read()` returns once per sample
    period of HAL time, with the sample marked missing when none arrived."""

    @property
    def sample_period_s(self) -> float: ...

    def read(self) -> Sample:
        """The next sample; blocks at most about one sample period."""
        ...

    def command(self, voltage_v: float) -> None:
        """Motor voltage, V (positive pushes the piston out: more volume, the float rises)."""
        ...

    def failsafe(self) -> None:
        """Drive to full buoyancy without the brain (the firmware's own watchdog action)."""
        ...

    def truth(self) -> Truth | None:
        """The simulator's truth for the last sample; None on real hardware."""
        ...

    def close(self) -> None: ...

    def __enter__(self) -> "Hal": ...

    def __exit__(self, *exc: object) -> None: ...
