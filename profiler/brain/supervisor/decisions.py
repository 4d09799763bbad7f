"""The two things the supervisor decides that the executive cannot: full buoyancy open loop
(`OpenLoop`) and the drop weight (`DropWeight`)."""
from __future__ import annotations

from profiler.brain.config import FloatConfig
from profiler.brain.executive import State
from profiler.brain.supervisor.ascent import Ascent
from profiler.brain.supervisor.fault import Fault
from profiler.brain.supervisor.neutral import DEPTH_STATES

#: The faults of the piston's own sensor: its readings cannot close the inner loop.
PISTON_SENSOR_FAULTS = frozenset({"piston_frozen", "piston_invalid"})

STUCK_HEAVY = "the piston is stuck heavier than neutral"
OUT_OF_REACH = "the neutral position is beyond the piston's reach"
_SURFACE = State.SURFACE  # (an enum member's attribute look-up is slow: looked up once)


class OpenLoop:
    """Full buoyancy open loop (the full voltage toward the high stop for the full-travel
    time, profiler.brain): from the piston sensor's first fault to the end of the run."""

    def __init__(self) -> None:
        self.on = False

    def update(self, fault: Fault | None) -> bool:
        """Whether open loop, after this tick's fault of the piston's sensor (None: none)."""
        if fault is not None and fault.kind in PISTON_SENSOR_FAULTS:
            self.on = True
        return self.on


class DropWeight:
    """The float cannot come up by itself: the weight goes, but never at the surface.

    Either the float is known heavy (`stuck`, `out_of_reach`: the piston stuck heavier than
    neutral, the neutral position beyond the travel): the weight goes once aborting and the
    last believable reading is below the surface layer. Or at full buoyancy the readings do not
    show it rising, or cannot confirm the surfacing in time (`Ascent`). Full buoyancy is asked
    for (a surface segment, an abort), or is what the controller itself commands with the
    piston estimate at the high stop in a depth segment: a float that does not rise then is
    heavier than the piston can correct. Once released, nothing more is judged.
    """

    def __init__(self, config: FloatConfig, ascent: Ascent):
        self.ascent = ascent
        self._high_stop_mm = config.actuator.travel_mm[1] - 1.0
        self.heavy = ""            # why the float cannot come up by itself, once known
        self.released = False
        self.fault: Fault | None = None   # the ascent's fault that released it, if one did

    def stuck(self, neutral_mm: float | None, piston_est_mm: float | None) -> None:
        """A stall: heavy when the piston (mm) is stuck short of neutral (mm) and a mm."""
        if neutral_mm is not None and piston_est_mm is not None and piston_est_mm < neutral_mm + 1.0:
            self.heavy = STUCK_HEAVY

    def out_of_reach(self) -> None:
        """The neutral position is beyond the travel: heavy."""
        self.heavy = OUT_OF_REACH

    def check(self, t_s: float, state: State, aborting: bool, piston_est_mm: float | None) -> Fault | None:
        """The ascent's fault on the tick it releases the weight (an abort unless already
        aborting); `released` says whether the weight goes."""
        if self.released:
            return None
        if self.heavy and aborting and self.ascent.below_surface(t_s):
            self.released = True
        pinned = piston_est_mm is not None and piston_est_mm > self._high_stop_mm and state in DEPTH_STATES
        ascent = self.ascent.check(t_s, aborting or state == _SURFACE or pinned)
        if ascent is None:
            return None
        # a segment that cannot surface is an abort (already one after an abort)
        self.fault = Fault(ascent.kind, ascent.reason, not aborting)
        self.released = True
        return self.fault

    @property
    def reason(self) -> str:
        """Why the weight goes (or went), for the event."""
        if self.heavy:
            return f"drop weight released: {self.heavy}"
        return f"drop weight released: {self.fault.reason}" if self.fault else "drop weight released"
