"""The tick's records (profiler.brain.records): each holds to its topic's field table, is frozen,
and is read by name only."""
from __future__ import annotations

import dataclasses
import pickle

import pytest

from hal.types import LinkStatus, Truth
from profiler.brain.executive import ExecutiveInput
from profiler.log import topics
from profiler.brain.records import NOT_LOGGED as TICK_NOT_LOGGED
from profiler.brain.records import LoopTiming, MissionEvent, Tick

# Each topic's record, whose fields (and properties) are its table's names (the brain's records
# do not import the log, so the pairing is the test's).
RECORDS: dict[str, type] = {topics.FLOAT_STATE: Tick, topics.SIM_TRUTH: Truth,
                            topics.MISSION_EVENT: MissionEvent, topics.FLOAT_TIMING: LoopTiming,
                            topics.FLOAT_LINK: LinkStatus}
# The records' fields that no topic logs, and the topics whose records do not carry t_s
# (the log gives them the t_s of their tick).
NOT_LOGGED = {Tick: set(TICK_NOT_LOGGED)}
LOGGED_WITH_A_T_S = {topics.FLOAT_LINK}


@pytest.mark.parametrize("spec", topics.TOPICS, ids=lambda spec: spec.topic)
def test_every_record_has_the_fields_of_its_table(spec):
    record = RECORDS[spec.topic]
    # the record's fields are the table's (but those written from another field, i_mm)
    table = [f.name for f in spec.fields if not f.source]
    if spec.topic in LOGGED_WITH_A_T_S:
        table.remove("t_s")
    fields = _fields(record)
    logged = [name for name in fields if name not in NOT_LOGGED.get(record, set())]
    if spec.topic in LOGGED_WITH_A_T_S:  # the link status keeps hal's order
        assert set(logged) == set(table)
    else:
        assert logged == table
    for f in spec.fields:
        assert not f.source or f.source in fields, f


@pytest.mark.parametrize("spec", topics.TOPICS, ids=lambda spec: spec.topic)
def test_every_field_of_a_table_is_described(spec):
    names = [f.name for f in spec.fields]
    assert len(names) == len(set(names))
    for f in spec.fields:
        assert f.kind in topics.JSON_TYPES and isinstance(f.nullable, bool) and f.description, f
        assert f.unit or f.kind != "number" or f.name in _COUNTS, f"{spec.topic} {f.name}: no unit"
    assert topics.REQUIRED[spec.topic] <= set(names)


def _fields(record: type) -> list[str]:
    return list(record._fields) if issubclass(record, tuple) else [f.name for f in dataclasses.fields(record)]


# the numbers that are counts (no unit)
_COUNTS = {f.name for f in topics.LINK_FIELDS if f.name not in ("t_s", "loop_latency_s", "temperature_c")}


@pytest.mark.parametrize("record", [MissionEvent, LoopTiming, LinkStatus])
def test_the_rare_records_are_frozen_dataclasses_with_slots(record):
    assert dataclasses.is_dataclass(record) and record.__dataclass_params__.frozen
    assert vars(record).get("__slots__") and "__dict__" not in vars(record)


def _tick(**changes) -> dict:
    values = dict(t_s=1.0, depth_m=None, piston_mm=2.0, depth_est_m=1.5, velocity_est_m_s=0.01,
                  piston_est_mm=2.1, piston_ref_mm=2.2, voltage_v=-3.0, target_depth_m=2.0,
                  reference_depth_m=1.9, integrator_mm=0.4, p_mm=0.1, d_mm=-0.2, state="dive",
                  segment=0, saturated=True)
    return {**values, **changes}


@pytest.mark.parametrize("record, values", [
    (Tick, _tick()),
    (Tick, _tick(events=(MissionEvent(1.0, "fault", "dive", "dive", "x", 0),), drop_weight=True)),
    (Truth, dict(t_s=1.0, depth_m=1.5, velocity_m_s=0.0, piston_mm=2.0, neutral_piston_mm=1.8)),
    (ExecutiveInput, dict(t_s=1.0, depth_m=None, velocity_m_s=None, depth_valid=False)),
])
def test_the_records_made_every_tick_are_read_by_name_only(record, values):
    """Named tuples (made in one C call every tick), frozen, that refuse reading by position."""
    built = record(**values)
    assert all(getattr(built, name) == value for name, value in values.items())
    made = tuple.__new__(record, tuple(getattr(built, name) for name in record._fields))  # hal.types.make_record
    assert type(made) is record and made == built and hash(made) == hash(built) and repr(made) == repr(built)
    assert pickle.loads(pickle.dumps(made)) == built
    with pytest.raises(AttributeError):
        made.t_s = 2.0
    for by_position in (lambda r: r[0], lambda r: r[:3], lambda r: tuple(r), lambda r: [*r]):
        with pytest.raises(TypeError, match="read by name"):
            by_position(made)
    with pytest.raises(TypeError, match="read by name"):
        t_s, *rest = made
