"""`piston_invalid`: no valid piston reading for `link_timeout_s` while the depth readings
arrive. Both missing is the link, and the executive's abort (silence, dropout); the piston
alone is its own sensor at fault. Aborts, and full buoyancy is reached open loop."""
from __future__ import annotations

from profiler.brain.config import FloatConfig
from profiler.brain.supervisor.fault import Fault


class PistonInvalid:
    """How long the piston reading alone has been missing (or impossible)."""

    def __init__(self, config: FloatConfig):
        self._dt_s = config.sensors.dt_s
        self._timeout_s = config.link_timeout_s
        self.missing_s = 0.0

    def check(self, piston_mm: float | None, depth_m: float | None) -> Fault | None:
        """The fault on the tick the piston reading (mm) has been missing for the time-out;
        a tick with neither reading (m, mm) neither counts nor resets."""
        if piston_mm is not None:
            self.missing_s = 0.0
            return None
        if depth_m is None:
            return None
        self.missing_s += self._dt_s
        # the sum of dt_s does not land on the time-out exactly: the tick nearest it
        if abs(self.missing_s - self._timeout_s) < 0.5 * self._dt_s:
            return Fault("piston_invalid", f"no valid piston reading for {self._timeout_s:g} s", True)
        return None
