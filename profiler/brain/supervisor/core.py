"""The supervisor: every detector, run once per tick on one SupervisorInput, in a fixed order
(a detector may depend on what an earlier one found this tick)."""
from __future__ import annotations

from typing import NamedTuple

from common.model_params import ActuatorParams
from profiler.brain.config import FloatConfig
from profiler.brain.executive import ABORTING, State
from profiler.brain.supervisor.ascent import Ascent
from profiler.brain.supervisor.decisions import DropWeight, OpenLoop
from profiler.brain.supervisor.fault import Fault
from profiler.brain.supervisor.frozen import DepthFrozen, PistonFrozen
from profiler.brain.supervisor.neutral import NeutralDrift, NeutralReach
from profiler.brain.supervisor.piston_invalid import PistonInvalid
from profiler.brain.supervisor.reports import OutOfRange, Outliers
from profiler.brain.supervisor.stall import PistonStall


class SupervisorInput(NamedTuple):
    """What the supervisor watches in one tick: what the float actually has."""

    t_s: float                  # the sample's HAL time, s
    depth_m: float | None       # the depth reading, m (None: missing, or impossible and taken as missing)
    piston_mm: float | None     # the piston reading, mm (None: likewise)
    voltage_v: float            # the voltage applied over the last period, V
    state: State                # the executive's state before this tick's decision
    holding: bool               # a hold is settled (long enough in it to judge the neutral's drift)
    depth_rejected: int         # readings the depth filter has rejected as outliers so far
    piston_rejected: int        # readings the piston filter has rejected so far
    neutral_mm: float | None    # the neutral piston position's estimate, mm (None: none yet)
    piston_est_mm: float | None  # the piston position's estimate, mm (None: none yet)
    out_of_range: str = ""      # what was impossible in this tick's readings ("": nothing)
    speed_m_s: float | None = None  # the estimated depth rate, m/s (None: none yet)


class Supervisor:
    """Fault detection over the tick's signals. `check` once per tick; read the flags
    (`open_loop`, `drop_weight`, `drop_reason`, `depth_trusted`) and `faults`, every fault so far."""

    def __init__(self, config: FloatConfig):
        self.config = config
        self._out_of_range = OutOfRange()
        self._outliers = Outliers()
        self._depth_frozen = DepthFrozen(config)
        self._piston_frozen = PistonFrozen(config)
        self._piston_invalid = PistonInvalid(config)
        self._stall = PistonStall(config)
        self._reach = NeutralReach(config)
        self._drift = NeutralDrift(config)
        self.ascent = Ascent(config)
        self._open_loop = OpenLoop()
        self._drop = DropWeight(config, self.ascent)
        self.faults: list[Fault] = []
        # The decisions' flags, as plain attributes: the brain reads them every tick, and only
        # check changes them (set at its end).
        self.open_loop = False     # the piston's sensor is at fault: full buoyancy open loop
        self.drop_weight = False   # the float cannot come up by itself: let the weight go
        self.depth_trusted = True  # the depth reading can be believed (not flagged frozen)

    def set_actuator(self, actuator: ActuatorParams) -> None:
        """The actuator the brain has learnt and flies with, for the detectors that model it."""
        self._stall.set_actuator(actuator)

    @property
    def drop_reason(self) -> str:
        """Why the weight goes (or went), for the event."""
        return self._drop.reason

    def check(self, tick: SupervisorInput) -> list[Fault]:
        """This tick's new faults, in the order the detectors run."""
        t_s, depth_m, piston_mm, state = tick.t_s, tick.depth_m, tick.piston_mm, tick.state
        aborting = state in ABORTING
        out: list[Fault] = []
        if tick.out_of_range and (f := self._out_of_range.check(t_s, tick.out_of_range)) is not None:
            out.append(f)
        if (f := self._outliers.check(t_s, tick.depth_rejected, tick.piston_rejected)) is not None:
            out.append(f)
        if (f := self._depth_frozen.check(depth_m, tick.speed_m_s)) is not None:
            out.append(f)
        self.ascent.reading(t_s, depth_m, not self._depth_frozen.frozen)
        # the piston's sensor: the timer first (a valid reading resets it), then the reading
        # itself; only one of the two can find a fault in a tick
        f = self._piston_invalid.check(piston_mm, depth_m) or self._piston_frozen.check(piston_mm)
        if f is not None:
            self._open_loop.update(f)
            out.append(f)
        estimate_mm, neutral_mm = tick.piston_est_mm, tick.neutral_mm
        # a piston whose sensor is at fault cannot be judged on its readings
        if not self._open_loop.on and (f := self._stall.check(
                piston_mm, estimate_mm, tick.voltage_v, tick.piston_rejected)) is not None:
            self._drop.stuck(neutral_mm, estimate_mm)
            out.append(f)
        if (f := self._reach.check(neutral_mm, state)) is not None:
            self._drop.out_of_reach()
            out.append(f)
        if (f := self._drift.check(neutral_mm, tick.holding, aborting)) is not None:
            out.append(f)
        if (f := self._drop.check(t_s, state, aborting, estimate_mm)) is not None:
            out.append(f)
        self.open_loop, self.drop_weight = self._open_loop.on, self._drop.released
        self.depth_trusted = not self._depth_frozen.frozen
        if out:
            self.faults.extend(out)
        return out
