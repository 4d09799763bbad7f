"""Planned moves: never beyond the limits, at rest on the target at the end, and as short as
the physical limit of docs/design.md#measuring-a-step."""
import numpy as np
import pytest

from common.model_params import ActuatorParams, BodyParams
from profiler.brain.model import LinearModel
from profiler.brain.trajectory import PlanLimits, fastest

MODEL = LinearModel(ActuatorParams(), BodyParams())


@pytest.mark.parametrize("start, target, limits", [
    ((0, 0, 0, 0.5), 1.5, PlanLimits(9.1, (-23.5, 23.5))),
    ((0, 0, 0, 3.7), 1.5, PlanLimits(9.1, (-23.5, 23.5))),
    ((2.0, 5.0, 0.05, 1.0), 3.0, PlanLimits(14.0, (-20.0, 20.0))),       # moving at the start
    ((0, 0, 0, 1.5), 3.5, PlanLimits(9.1, (-23.5, 23.5), speed_m_s=0.05)),
])
def test_plans_respect_the_limits_and_end_at_rest(start, target, limits):
    plan = fastest(MODEL, start, target, limits, dt_s=0.2)
    assert plan is not None
    rows = plan.sample(0.02)
    v, x, w, z, u = rows.T
    assert np.all(np.abs(u) <= limits.voltage_v + 1e-9)
    assert np.all(x >= limits.travel_mm[0] - 1e-6) and np.all(x <= limits.travel_mm[1] + 1e-6)
    if limits.speed_m_s is not None:
        assert np.all(np.abs(w) <= limits.speed_m_s * 1.002)  # checked at the plan's steps
    down = target > start[3]
    assert np.all(z <= target + 1e-6) if down else np.all(z >= target - 1e-6)  # no overshoot
    assert rows[-1, :4] == pytest.approx([0.0, 0.0, 0.0, target], abs=1e-6)
    assert rows[0, :4] == pytest.approx(list(start), abs=1e-9)


@pytest.mark.parametrize("step_m, minimum_s", [(0.5, 12.5), (1.0, 16.0), (2.0, 20.5)])
def test_the_physical_limit_matches_design(step_m, minimum_s):
    """docs/design.md#measuring-a-step (LP with bisection): 0.5 m in 12.5 s, 1 m in 16 s, 2 m in 20.5 s; a finer
    time grid finds slightly shorter moves."""
    plan = fastest(MODEL, (0, 0, 0, 1.0), 1.0 + step_m, PlanLimits(14.0, (-25, 25), no_overshoot=False),
                   dt_s=0.1)
    assert plan.duration_s == pytest.approx(minimum_s, rel=0.06)
    shorter = fastest(MODEL, (0, 0, 0, 1.0), 1.0 + step_m, PlanLimits(14.0, (-25, 25), no_overshoot=False),
                      dt_s=0.1, max_duration_s=plan.duration_s - 0.2)
    assert shorter is None  # and nothing faster exists


def test_a_neutral_offset_is_planned_around():
    model = LinearModel(ActuatorParams(), BodyParams(), neutral_mm=4.0, drift_mm_per_m=0.5)
    plan = fastest(model, (0, 4.25, 0, 0.5), 2.0, PlanLimits(9.1, (-23.5, 23.5)), dt_s=0.2)
    assert plan.sample(0.02)[-1, 1] == pytest.approx(4.0 + 0.5 * 2.0, abs=1e-6)


def test_impossible_moves_are_none():
    # A neutral position outside the travel: no rest anywhere.
    model = LinearModel(ActuatorParams(), BodyParams(), neutral_mm=30.0)
    assert fastest(model, (0, 0, 0, 1.0), 2.0, PlanLimits(14.0, (-25, 25)), dt_s=0.2,
                   max_duration_s=60) is None


def test_sampling_needs_a_tick_that_divides_the_step():
    plan = fastest(MODEL, (0, 0, 0, 0.5), 1.0, PlanLimits(9.1, (-23.5, 23.5)), dt_s=0.2)
    with pytest.raises(ValueError):
        plan.sample(0.03)
