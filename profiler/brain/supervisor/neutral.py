"""The neutral position, as the depth filter estimates it: a leak, a drifting depth reading or
a density change moves it (`neutral_drift`), and a float too heavy for its piston has it beyond
the travel (`neutral_out_of_reach`). Both abort."""
from __future__ import annotations

from collections import deque

from profiler.brain.config import FloatConfig
from profiler.brain.executive import State
from profiler.brain.supervisor.fault import Fault

#: The segments that hold the float at a depth with the piston: the neutral position must be
#: within its reach there.
DEPTH_STATES = (State.DIVE, State.HOLD, State.PROFILE)


class NeutralReach:
    """`neutral_out_of_reach`: in a depth segment, the neutral position beyond the high stop
    less `safety.neutral_margin_mm`: the piston cannot make the float neutral, let alone light.
    Aborts; the float cannot come up by itself. Said every such tick (the abort follows at once)."""

    def __init__(self, config: FloatConfig):
        self._high_mm = config.actuator.travel_mm[1]
        self._limit_mm = self._high_mm - config.safety.neutral_margin_mm

    def check(self, neutral_mm: float | None, state: State) -> Fault | None:
        """The fault when the neutral position (mm; None: no estimate) is out of reach in `state`."""
        if neutral_mm is not None and neutral_mm > self._limit_mm and state in DEPTH_STATES:
            return Fault("neutral_out_of_reach", f"neutral piston position {neutral_mm:.2f} mm is beyond "
                         f"what the piston can reach ({self._high_mm:g} mm)", True)
        return None


class NeutralDrift:
    """`neutral_drift`: while holding (settled), the neutral position moving faster than
    `safety.max_neutral_rate_mm_per_min` over `safety.neutral_window_s`. Not judged while
    aborting (the float is coming up anyway). Aborts."""

    def __init__(self, config: FloatConfig):
        s = config.safety
        self._window = max(2, round(s.neutral_window_s / config.sensors.dt_s))
        self._window_s = s.neutral_window_s
        self._max_rate = s.max_neutral_rate_mm_per_min
        self._neutrals: deque[float] = deque(maxlen=self._window)

    def check(self, neutral_mm: float | None, holding: bool, aborting: bool) -> Fault | None:
        """The fault on the tick the drift is found. `neutral_mm`: the estimate (None: none,
        this tick does not count); `holding`: a hold is settled (else the window starts again)."""
        if neutral_mm is None:
            return None
        neutrals = self._neutrals
        if not holding:
            neutrals.clear()
            return None
        neutrals.append(neutral_mm)
        if len(neutrals) < self._window:
            return None
        rate = 60.0 * (neutrals[-1] - neutrals[0]) / self._window_s
        if abs(rate) > self._max_rate and not aborting:
            neutrals.clear()
            return Fault("neutral_drift", f"neutral position moving at {rate:+.2f} mm/min while holding: "
                         "a leak, or a drifting depth reading", True)
        return None
