"""The safety supervisor: the float must come back (docs/faults.md).

It watches what the float actually has (the readings, the estimates, the commands) once per
tick and reports faults. Each fault either rides through (a single wild reading: the filter
rejected it) or aborts to the surface. Each detector is a class of its own, tested alone
(tests/brain/supervisor/) for what it must catch and for what it must not:

- `OutOfRange`, `Outliers` (reports.py): readings the brain did not use; ride through;
- `DepthFrozen`, `PistonFrozen` (frozen.py, on `FrozenReading`): a reading that stops changing;
- `PistonInvalid` (piston_invalid.py): the piston reading alone missing;
- `PistonStall` (stall.py): a piston that does not follow its command;
- `NeutralReach`, `NeutralDrift` (neutral.py): the neutral position beyond the travel, or moving;
- `Ascent` (ascent.py): at full buoyancy, the float not rising, or its surfacing not confirmed.

`Supervisor` (core.py) runs them on one `SupervisorInput` and decides two more things the
executive cannot (decisions.py):

- `open_loop` (`OpenLoop`): the piston sensor is the fault, so full buoyancy is reached open
  loop (the full voltage toward the high stop for the full-travel time);
- `drop_weight` (`DropWeight`): the float cannot come up by itself: the piston is stuck heavy
  or the neutral position is beyond the travel (once the float is below the surface), or, at
  full buoyancy (surfacing, or after an abort), the depth readings do not show it rising, or
  no surfacing can be confirmed within `safety.ascent_timeout_s`. Never at the surface.

No depth reading at all for `link_timeout_s` is the executive's abort (silence, dropout).
"""
from profiler.brain.supervisor.ascent import Ascent
from profiler.brain.supervisor.core import Supervisor, SupervisorInput
from profiler.brain.supervisor.decisions import PISTON_SENSOR_FAULTS, DropWeight, OpenLoop
from profiler.brain.supervisor.fault import FAULT_KINDS, Fault
from profiler.brain.supervisor.frozen import (
    FROZEN_FALSE_ALARM,
    DepthFrozen,
    FrozenReading,
    PistonFrozen,
    change_probability,
)
from profiler.brain.supervisor.neutral import NeutralDrift, NeutralReach
from profiler.brain.supervisor.piston_invalid import PistonInvalid
from profiler.brain.supervisor.reports import REPORT_EVERY_S, OutOfRange, Outliers
from profiler.brain.supervisor.stall import PistonStall

__all__ = ["FAULT_KINDS", "FROZEN_FALSE_ALARM", "PISTON_SENSOR_FAULTS", "REPORT_EVERY_S", "Ascent",
           "DepthFrozen", "DropWeight", "Fault", "FrozenReading", "NeutralDrift", "NeutralReach",
           "OpenLoop", "OutOfRange", "Outliers", "PistonFrozen", "PistonInvalid", "PistonStall",
           "Supervisor", "SupervisorInput", "change_probability"]
