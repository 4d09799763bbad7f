"""The records a tick produces, each the record of one log topic (docs/design.md#the-tick):

- `Tick`         what `Brain.tick` returns: /float/state, what the brain measured, believed
                 and commanded, and what else the tick decided (its events, whether to
                 release the drop weight)
- `MissionEvent` /mission/event: a transition, a fault, a trial's mark
- `LoopTiming`   /float/timing: the real-time loop's timing of one tick (profiler.flight.timing)
- `Truth`        /sim/truth: the simulator's truth (hal.types, the HAL gives it)
- `LinkStatus`   /float/link: the serial link's counters (hal.types), logged with a t_s

A record made every tick (the tick, the truth) is a named tuple read by name only
(common.records: a frozen dataclass costs several times as much to make), the others are frozen
dataclasses. Each field is named, described and given its unit once, in its topic's field table
(profiler.log.topics); the log's JSON schemas and the writer's templates are built from the
same tables, and a test holds every record to its table, so a field is added by adding it to
the table, to the record and to the code that produces its value. Nothing reads a record
by position.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

from common.records import by_name
from hal.types import LinkStatus, Truth

__all__ = ["NOT_LOGGED", "LinkStatus", "LoopTiming", "MissionEvent", "Tick", "Truth"]


@by_name
class Tick(NamedTuple):
    """What one `Brain.tick` decided: the record of /float/state (topics.STATE_FIELDS, in
    the same order), then what the log does not show as state: the tick's events (logged
    after it on /mission/event) and whether to release the drop weight now
    (profiler.brain.supervisor). Made every tick, so a named tuple read by name only
    (common.records)."""

    t_s: float
    depth_m: float | None              # the reading, None when missing or out of range
    piston_mm: float | None
    depth_est_m: float | None          # the estimates, None until a first reading
    velocity_est_m_s: float | None
    piston_est_mm: float | None
    piston_ref_mm: float
    voltage_v: float
    target_depth_m: float | None
    reference_depth_m: float | None
    integrator_mm: float
    p_mm: float
    d_mm: float
    state: str                         # the executive's state (profiler.brain.executive.State)
    segment: int | None
    saturated: bool
    events: tuple[MissionEvent, ...] = ()
    drop_weight: bool = False


#: the fields of a Tick that are not /float/state's
NOT_LOGGED = ("events", "drop_weight")


@dataclass(frozen=True, slots=True)
class MissionEvent:
    """A transition, a fault or a trial's mark, as /mission/event logs it."""

    t_s: float
    kind: str
    from_state: str
    to_state: str
    reason: str
    segment: int | None
    # an identification trial's mark (profiler.brain.experiment): its parameters by name
    trial: dict[str, Any] | None = field(default=None, hash=False)


@dataclass(frozen=True, slots=True)
class LoopTiming:
    """The real-time timing of one tick, as /float/timing logs it (profiler.flight.timing)."""

    t_s: float
    period_s: float | None   # None on the first tick
    jitter_s: float | None
    compute_s: float
    latency_s: float
    missed: bool
    missing: bool

