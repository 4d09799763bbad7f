"""The supervisor's two decisions (profiler.brain.supervisor.decisions): open loop for good on a fault
of the piston sensor, and the drop weight let go only when the float cannot come up by itself."""
from __future__ import annotations

from profiler.brain.config import FloatConfig
from profiler.brain.executive import State
from profiler.brain.supervisor.ascent import Ascent
from profiler.brain.supervisor.decisions import DropWeight, OpenLoop
from profiler.brain.supervisor.fault import Fault
from tests.helpers import DT


def test_a_fault_of_the_piston_sensor_turns_open_loop_on_for_good():
    decision = OpenLoop()
    assert not decision.update(None)
    assert decision.update(Fault("piston_frozen", "", True))
    assert decision.update(None)
    assert OpenLoop().update(Fault("piston_invalid", "", True))


def test_other_faults_keep_the_piston_in_closed_loop():
    decision = OpenLoop()
    for kind in ("piston_stall", "depth_frozen", "neutral_drift", "piston_outlier"):
        assert not decision.update(Fault(kind, "", True))


def _drop(config, depths, state=State.ABORT, aborting=True, piston_est_mm=-5.0):
    decision = DropWeight(config, Ascent(config))
    decision.stuck(neutral_mm=0.0, piston_est_mm=piston_est_mm)
    released = []
    for k, z in enumerate(depths):
        decision.ascent.reading(k * DT, z, True)
        decision.check(k * DT, state, aborting, piston_est_mm)
        released.append(decision.released)
    return decision, released


def test_a_piston_stuck_heavy_lets_the_weight_go_once_the_float_is_below_the_surface():
    config = FloatConfig()
    decision, released = _drop(config, [0.0] * 100 + [0.5])
    assert not any(released[:100]) and released[100]
    assert decision.reason == "drop weight released: the piston is stuck heavier than neutral"


def test_a_piston_stuck_light_or_a_float_not_aborting_keeps_the_weight():
    config = FloatConfig()
    _, released = _drop(config, [2.0] * 100, piston_est_mm=5.0)   # stuck lighter than neutral
    assert not any(released)
    _, released = _drop(config, [2.0] * 100, state=State.HOLD, aborting=False)
    assert not any(released)


def test_a_float_pinned_at_the_high_stop_that_sinks_aborts_and_lets_the_weight_go():
    # the controller itself at full buoyancy in a hold: a float too heavy for its piston
    config = FloatConfig()
    decision = DropWeight(config, Ascent(config))
    faults = []
    for k in range(int(60 / DT)):
        decision.ascent.reading(k * DT, 2.0 + 0.02 * k * DT, True)
        if (f := decision.check(k * DT, State.HOLD, False, 24.5)) is not None:
            faults.append(f)
    assert [f.kind for f in faults] == ["not_rising"] and faults[0].abort and decision.released
    assert decision.reason == f"drop weight released: {faults[0].reason}"


def test_a_float_holding_below_the_high_stop_keeps_the_weight():
    config = FloatConfig()
    decision = DropWeight(config, Ascent(config))
    for k in range(int(60 / DT)):
        decision.ascent.reading(k * DT, 2.0, True)
        assert decision.check(k * DT, State.HOLD, False, 20.0) is None
    assert not decision.released
