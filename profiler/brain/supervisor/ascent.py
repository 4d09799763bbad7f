"""Does the float come up at full buoyancy? `not_rising` and `ascent_timeout`: the faults that
let the drop weight go (profiler.brain.supervisor.decisions.DropWeight)."""
from __future__ import annotations

from collections import deque

from profiler.brain.config import FloatConfig
from profiler.brain.supervisor.fault import Fault


class Ascent:
    """At full buoyancy (a surface segment, or after an abort): does the float come up?

    Judged from the depth readings themselves (an estimate that is still learning can show a
    climb the readings do not): the change of the median reading between the two halves of
    the last `window_s`. Not rising `not_rising_after_s` after full buoyancy was asked for,
    while below the surface: the weight goes. Readings that cannot tell (missing, or
    flagged frozen) for `ascent_timeout_s` without a confirmed surfacing: the weight goes too
    (an ascent that cannot be confirmed in bounded time, as on a profiling float's ascent
    time-out).
    """

    def __init__(self, config: FloatConfig):
        s = config.safety
        self._dt = config.sensors.dt_s
        self._n = max(4, round(s.rising_window_s / self._dt))
        self._readings: deque[tuple[float, float]] = deque(maxlen=self._n)
        self._since: float | None = None
        self._after_s = s.not_rising_after_s
        self._timeout_s = min(s.ascent_timeout_s, 0.8 * config.surface_timeout_s)
        self._speed = s.rising_speed_m_s
        self._surface_m = config.surface_threshold_m
        self._fresh_s = max(1.0, config.link_timeout_s)
        self.last_depth_m: float | None = None
        self.last_depth_t_s: float | None = None

    def reading(self, t_s: float, depth_m: float | None, trusted: bool) -> None:
        """Every tick: the depth reading (None: missing), and whether it can be believed."""
        if depth_m is None or not trusted:
            return
        self._readings.append((t_s, depth_m))
        self.last_depth_m, self.last_depth_t_s = depth_m, t_s

    def below_surface(self, t_s: float) -> bool:
        """The last believable reading says the float is below the surface layer (or there
        has been none for long: then it cannot be known to be up)."""
        if self.last_depth_m is None or self.last_depth_t_s is None:
            return True
        return self.last_depth_m >= self._surface_m

    def rise_m_s(self, t_s: float) -> float | None:
        """The upward speed the readings show (m/s, positive up), None if they cannot tell."""
        r = self._readings
        if self.last_depth_t_s is None or t_s - self.last_depth_t_s > self._fresh_s or len(r) < self._n // 2:
            return None
        span = r[-1][0] - r[0][0]
        if span < 0.5 * self._n * self._dt:
            return None
        half = len(r) // 2
        first = sorted(z for _, z in list(r)[:half])
        second = sorted(z for _, z in list(r)[half:])
        return -(second[len(second) // 2] - first[len(first) // 2]) / (0.5 * span)

    def check(self, t_s: float, full_buoyancy: bool) -> Fault | None:
        """The fault that lets the weight go, on the tick it is found."""
        if not full_buoyancy:
            self._since = None
            return None
        if self._since is None:
            self._since = t_s
        elapsed = t_s - self._since
        if elapsed <= self._after_s or not self.below_surface(t_s):
            return None
        rise = self.rise_m_s(t_s)
        if rise is not None:
            if rise < self._speed:
                return Fault("not_rising", f"not rising {elapsed:.0f} s after full buoyancy was asked "
                             f"for: the depth readings show {rise:+.3f} m/s upward at "
                             f"{self.last_depth_m:.2f} m", False)
            return None
        if elapsed > self._timeout_s:
            where = ("no depth reading" if self.last_depth_m is None else
                     f"last believable depth reading {self.last_depth_m:.2f} m at t = {self.last_depth_t_s:.1f} s")
            return Fault("ascent_timeout", f"surfacing not confirmed {elapsed:.0f} s after full buoyancy "
                         f"was asked for ({where})", False)
        return None

