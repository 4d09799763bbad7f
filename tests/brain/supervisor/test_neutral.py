"""The neutral-position detectors (profiler.brain.supervisor.neutral): beyond the travel in a depth
segment, or moving while holding, is a fault; near the stop, at the surface or slow is not."""
from __future__ import annotations

import numpy as np

from profiler.brain.config import FloatConfig
from profiler.brain.executive import State
from profiler.brain.supervisor.neutral import NeutralDrift, NeutralReach
from tests.helpers import DT


def test_a_neutral_position_beyond_the_travel_in_a_depth_segment_is_out_of_reach():
    config = FloatConfig()
    detector = NeutralReach(config)
    fault = detector.check(24.5, State.HOLD)
    assert fault is not None and fault.kind == "neutral_out_of_reach" and fault.abort
    assert "24.50 mm" in fault.reason and "(25 mm)" in fault.reason


def test_a_neutral_position_near_the_stop_or_at_the_surface_is_not_out_of_reach():
    detector = NeutralReach(FloatConfig())
    assert detector.check(23.9, State.DIVE) is None       # within the margin of the stop: reachable
    assert detector.check(None, State.HOLD) is None       # no estimate yet
    for state in (State.SURFACE, State.ABORT, State.ABORTED, State.IDLE):
        assert detector.check(24.5, state) is None         # the piston is at full buoyancy anyway


def _drift(detector: NeutralDrift, neutral_mm, holding=True, aborting=False):
    return [(k, f) for k, x in enumerate(neutral_mm) if (f := detector.check(float(x), holding, aborting))]


def test_a_neutral_position_moving_3_mm_a_minute_while_holding_is_a_drift():
    config = FloatConfig()
    t = np.arange(0, 120, DT)
    faults = _drift(NeutralDrift(config), 3.0 * t / 60.0)
    window = round(config.safety.neutral_window_s / DT)
    assert faults and faults[0][0] == window - 1
    assert faults[0][1].kind == "neutral_drift" and "+3.00 mm/min" in faults[0][1].reason


def test_a_steady_neutral_a_slow_drift_and_a_drift_not_while_holding_are_not_a_fault():
    config = FloatConfig()
    rng = np.random.default_rng(11)
    t = np.arange(0, 600, DT)
    assert _drift(NeutralDrift(config), 1.0 + rng.normal(0, 0.05, t.size)) == []
    assert _drift(NeutralDrift(config), 1.5 * t / 60.0) == []            # under 2 mm/min
    assert _drift(NeutralDrift(config), 3.0 * t / 60.0, holding=False) == []
    assert _drift(NeutralDrift(config), 3.0 * t / 60.0, aborting=True) == []   # coming up anyway
