"""The plant file's fault models (sim.faults): when a fault acts, the kinds told apart by their
`kind`, and the plant faults as a piecewise-constant schedule. What each fault does to the
readings is in tests/sim/test_simhal.py, to the plant in tests/sim/test_plant.py."""
from __future__ import annotations

import pytest
from pydantic import TypeAdapter, ValidationError

from sim.faults import TIME_TOLERANCE_S, AnyFault, DepthDropout, DepthSpike, Leak, PistonStall, PlantFaultSchedule

FAULTS = TypeAdapter(list[AnyFault])


def test_a_fault_acts_from_the_tick_of_its_start_for_its_duration():
    f = DepthDropout(kind="depth_dropout", at_s=100.0, duration_s=2.0)
    assert f.end_s == 102.0
    assert not f.active(99.98) and f.active(100.0 - TIME_TOLERANCE_S / 2) and f.active(101.99)
    assert not f.active(102.0)
    forever = DepthDropout(kind="depth_dropout", at_s=1.0)
    assert forever.end_s is None and forever.active(1e6)


def test_the_kind_picks_the_model_and_unknown_kinds_or_keys_are_refused():
    faults = FAULTS.validate_python([{"kind": "depth_spike", "at_s": 3.0, "magnitude_m": 0.5},
                                     {"kind": "leak", "at_s": 0.0, "rate_mm_per_min": 1.0}])
    assert [type(f) for f in faults] == [DepthSpike, Leak]
    for bad in ({"kind": "gremlin", "at_s": 0.0}, {"kind": "leak", "at_s": -1.0, "rate_mm_per_min": 1.0},
                {"kind": "depth_dropout", "at_s": 0.0, "colour": "red"}):
        with pytest.raises(ValidationError):
            FAULTS.validate_python([bad])


def test_the_plant_faults_are_a_schedule_of_stall_and_leak_rate():
    faults = FAULTS.validate_python([
        {"kind": "piston_stall", "at_s": 10.0, "duration_s": 5.0},
        {"kind": "leak", "at_s": 12.0, "rate_mm_per_min": 6.0},
        {"kind": "depth_dropout", "at_s": 1.0, "duration_s": 100.0},  # a reading fault: not in it
    ])
    schedule = PlantFaultSchedule(faults)
    assert schedule.times == (10.0, 12.0, 15.0)
    assert schedule.at(0.0) == (False, 0.0, 10.0)
    assert schedule.at(11.0) == (True, 0.0, 12.0)
    assert schedule.at(13.0) == (True, pytest.approx(0.1), 15.0)
    assert schedule.at(20.0) == (False, pytest.approx(0.1), None)
    assert PlantFaultSchedule([]).at(5.0) == (False, 0.0, None)
    assert isinstance(faults[0], PistonStall)
