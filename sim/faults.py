"""Fault models of the plant file (docs/faults.md).

Each fault has a `kind` (the discriminator), a start time `at_s` on the HAL clock (the same
clock as the log's t_s) and, for the ones that end, an optional `duration_s` (None: until
the end of the run). Reading faults are applied by `sim.sensors`, plant faults
(piston_stall, leak) by `sim.plant`.
"""
from __future__ import annotations

from bisect import bisect_right
from collections.abc import Sequence
from typing import Annotated, Any, Literal, Union

from pydantic import Field

from common.params import Params

#: Tolerance, s, when comparing a fault time with a sample time: sample times are k / rate,
#: which is not exact in binary, and a fault at 100 s must start at the tick of 100 s.
TIME_TOLERANCE_S = 1e-9


def _at() -> Any:
    return Field(ge=0, description="start time, s on the HAL clock (log t_s)")


def _duration() -> Any:
    return Field(None, gt=0, description="how long it lasts, s; None: until the end (docs/faults.md)")


class InjectedFault(Params):
    """Common part of every fault the plant file injects (what the brain detects is
    profiler.brain.supervisor's Fault)."""

    at_s: float

    def active(self, t_s: float) -> bool:
        """True while the fault acts at time t_s (s); a fault starts at the tick of at_s."""
        if t_s + TIME_TOLERANCE_S < self.at_s:
            return False
        end_s = self.end_s
        return end_s is None or t_s + TIME_TOLERANCE_S < end_s

    @property
    def end_s(self) -> float | None:
        """End time, s, or None when the fault never ends."""
        duration_s = getattr(self, "duration_s", None)
        return None if duration_s is None else self.at_s + duration_s


class DepthDropout(InjectedFault):
    """No depth readings (None) while active."""

    kind: Literal["depth_dropout"]
    at_s: float = _at()
    duration_s: float | None = _duration()


class DepthFrozen(InjectedFault):
    """The depth reading stops changing: the last reading before at_s is repeated."""

    kind: Literal["depth_frozen"]
    at_s: float = _at()
    duration_s: float | None = _duration()


class DepthSpike(InjectedFault):
    """One wild sample: the first depth reading at or after at_s is offset by magnitude_m."""

    kind: Literal["depth_spike"]
    at_s: float = _at()
    magnitude_m: float = Field(description="offset of the one bad reading, m (positive deeper)")


class DepthDrift(InjectedFault):
    """A slowly growing bias on the depth reading: rate_m_per_s * (t - at_s)."""

    kind: Literal["depth_drift"]
    at_s: float = _at()
    rate_m_per_s: float = Field(description="bias growth, m/s (positive reads deeper)")


class PistonFrozen(InjectedFault):
    """The piston position reading is stuck at its last value before at_s."""

    kind: Literal["piston_frozen"]
    at_s: float = _at()
    duration_s: float | None = _duration()


class PistonStall(InjectedFault):
    """The piston stops moving (v = 0, x held) whatever the voltage."""

    kind: Literal["piston_stall"]
    at_s: float = _at()
    duration_s: float | None = _duration()


class Leak(InjectedFault):
    """Water leaks in: the neutral piston position x_n creeps outward (positive x)."""

    kind: Literal["leak"]
    at_s: float = _at()
    rate_mm_per_min: float = Field(gt=0, description="growth of x_n, mm/min (docs/faults.md)")


class LinkSilence(InjectedFault):
    """No samples at all: every sample is marked missing while active."""

    kind: Literal["link_silence"]
    at_s: float = _at()
    duration_s: float | None = _duration()


class PistonNoiseBurst(InjectedFault):
    """The piston transmitter gets much noisier: extra Gaussian noise of std_mm."""

    kind: Literal["piston_noise_burst"]
    at_s: float = _at()
    duration_s: float | None = _duration()
    std_mm: float = Field(3.0, gt=0, description="extra noise standard deviation, mm")


class SampleCorrupt(InjectedFault):
    """Corrupted samples through the HAL: both readings are NaN while active."""

    kind: Literal["sample_corrupt"]
    at_s: float = _at()
    duration_s: float | None = _duration()


class DensityLayer(InjectedFault):
    """A sudden density layer: x_n jumps by neutral_step_mm at at_s (negative: denser water,
    the float is lighter and neutral with less piston out)."""

    kind: Literal["density_layer"]
    at_s: float = _at()
    neutral_step_mm: float = Field(description="jump of the neutral piston position, mm")


AnyFault = Annotated[
    Union[DepthDropout, DepthFrozen, DepthSpike, DepthDrift, PistonFrozen, PistonStall, Leak,
          LinkSilence, PistonNoiseBurst, SampleCorrupt, DensityLayer],
    Field(discriminator="kind"),
]

#: Kinds that change the plant (the others change only the readings).
PLANT_FAULT_KINDS = frozenset({"piston_stall", "leak"})


class PlantFaultSchedule:
    """The plant faults of a plant file as a piecewise-constant schedule, shared by the plant
    models: whether the piston is stalled and how fast the leak moves x_n, between boundaries."""

    def __init__(self, faults: Sequence[InjectedFault]):
        plant_faults = [f for f in faults if getattr(f, "kind", None) in PLANT_FAULT_KINDS]
        times = sorted({t for f in plant_faults for t in (f.at_s, f.end_s) if t is not None})
        #: InjectedFault boundaries, s; empty when no plant fault is injected.
        self.times: tuple[float, ...] = tuple(times)
        # flags[i] hold on [times[i-1], times[i]).
        probes = [(times[0] - 1.0) if times else 0.0] + times
        self._flags: tuple[tuple[bool, float], ...] = tuple(
            (any(isinstance(f, PistonStall) and f.active(t) for f in plant_faults),
             sum(f.rate_mm_per_min / 60.0 for f in plant_faults if isinstance(f, Leak) and f.active(t)))
            for t in probes)

    def at(self, t_s: float) -> tuple[bool, float, float | None]:
        """(stalled, leak rate mm/s, next fault boundary s or None) at time t_s."""
        if not self.times:
            return False, 0.0, None
        i = bisect_right(self.times, t_s + TIME_TOLERANCE_S)
        stalled, rate_mm_s = self._flags[i]
        return stalled, rate_mm_s, self.times[i] if i < len(self.times) else None
