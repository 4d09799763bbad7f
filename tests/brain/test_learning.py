"""In-flight learning of the float's model (profiler.brain.learning), on the simulator's truth."""
from __future__ import annotations

import math

import numpy as np
import pytest

from common.model_params import ActuatorParams, BodyParams, SensorParams
from profiler.brain.config import FloatConfig
from profiler.brain.learning import DriftFit, LearningParams, ModelLearner
from tests.helpers import fly_mission

DOWN_UP_DOWN = """name: down-up-down
segments:
  - dive: {depth_m: 1.5}
  - hold: {duration_s: 30}
  - dive: {depth_m: 0.5}
  - hold: {duration_s: 30}
  - dive: {depth_m: 3}
  - hold: {duration_s: 30}
"""


@pytest.mark.parametrize("plant, learnt", [
    ({"body": {"gain_m_per_s_per_mm": 0.0312}}, {"body_gain_m_per_s_per_mm": 0.0312}),
    ({"body": {"time_constant_s": 5.05}}, {"body_time_constant_s": 5.05}),
    ({"actuator": {"gain_mm_per_s_per_v": 0.222}}, {"actuator_gain_mm_per_s_per_v": 0.222}),
])
def test_the_brain_learns_what_the_configuration_got_wrong_and_flies_with_it(plant, learnt):
    outcome, brain, depths = fly_mission(DOWN_UP_DOWN, plant)
    assert outcome.completed
    model = brain.learner.model
    for key, truth in learnt.items():
        assert getattr(model, key) == pytest.approx(truth, rel=0.1), (key, model)
    assert brain.model_updates >= 1
    planned = brain._tracking.body  # planned on what was learnt
    assert planned.gain_m_per_s_per_mm == pytest.approx(brain.body.gain_m_per_s_per_mm, rel=1e-9)
    assert planned.time_constant_s == pytest.approx(brain.body.time_constant_s, rel=1e-9)
    # the last dive, flown with what was learnt: no overshoot to speak of
    dive = outcome.segments[4]
    assert dive.step.overshoot_pct < 2.0


def test_without_learning_the_same_float_overshoots():
    config = FloatConfig.model_validate({"learning": {"enabled": False}})
    outcome, brain, _ = fly_mission(DOWN_UP_DOWN, {"actuator": {"gain_mm_per_s_per_v": 0.222}}, config=config)
    assert brain.learner is None
    assert outcome.segments[0].step.overshoot_pct > 10.0


def test_nothing_is_learnt_at_the_surface_at_full_buoyancy_or_against_a_stop():
    act, body = ActuatorParams(), BodyParams()
    learner = ModelLearner(LearningParams(), act, body, SensorParams())
    rng = np.random.default_rng(0)
    x = 0.0
    for k in range(5000):
        u = 14.0 * math.sin(0.01 * k)
        x += act.gain_mm_per_s_per_v * u * 0.02
        # at the surface (body), at full buoyancy (both), the piston against its high stop
        learner.update(0.01 + rng.normal(0, 0.002), x + rng.normal(0, 0.3), x, u, controlling=k < 2500)
    assert learner.model.body_gain_m_per_s_per_mm is None
    stop = ModelLearner(LearningParams(), act, body, SensorParams())
    for k in range(5000):
        stop.update(2.0, 25.0 + rng.normal(0, 0.3), 25.0, 14.0, controlling=True)
    assert stop.model.actuator_gain_mm_per_s_per_v is None


DEPTHS = """name: depths
segments:
  - dive: {depth_m: 1.0}
  - hold: {duration_s: 90}
  - dive: {depth_m: 3.0}
  - hold: {duration_s: 90}
  - dive: {depth_m: 2.0}
  - hold: {duration_s: 90}
  - dive: {depth_m: 4.0}
  - hold: {duration_s: 90}
"""


def test_the_neutral_positions_drift_with_depth_is_learnt_from_hovers_at_several_depths():
    # a hull 1 mm/m more compressible than configured: at every new depth the neutral position
    # the brain starts from is off by the drift times the depth change
    outcome, brain, depths = fly_mission(DEPTHS, {"neutral_drift_mm_per_m": 1.0})
    assert outcome.completed and brain.drift_updates >= 1
    assert brain._drift_mm_per_m == pytest.approx(1.0, abs=0.2)
    assert brain._tracking.drift_mm_per_m == brain._drift_mm_per_m
    # the last dive arrives near where the learnt drift puts its neutral, and the hold after
    # it strays less than without the drift learnt (3.7 mm and 0.86 mm RMS, against 5.5 mm
    # and 1.14 mm: without it the hold's loop must take up the drift)
    learnt_max = np.max(np.abs(depths[7] - 4.0))
    assert abs(outcome.segments[6].final_depth_m - 4.0) < 0.0045
    assert learnt_max < 0.0045 and np.sqrt(np.mean((depths[7] - 4.0) ** 2)) < 0.001
    config = FloatConfig.model_validate({"learning": {"learn_drift": False}})
    outcome, brain, depths = fly_mission(DEPTHS, {"neutral_drift_mm_per_m": 1.0}, config=config)
    assert np.max(np.abs(depths[7] - 4.0)) > 1.3 * learnt_max


#: K_b x0.5 with tau_b x2: a quarter of the acceleration per mm believed
QUARTER_ACCELERATION = {"body": {"gain_m_per_s_per_mm": 0.0078, "time_constant_s": 20.2}}

DIVE_AND_HOLD = """name: dive-and-hold
segments:
  - dive: {depth_m: 3.0}
  - hold: {duration_s: 90}
"""


@pytest.mark.parametrize("seed", [0, 1])
def test_a_fast_move_on_a_body_far_from_the_configuration_is_not_read_as_a_neutral_offset(seed):
    # K_b x0.5 with tau_b x2: a quarter of the acceleration per mm. The first estimate of the
    # body keeps the configured tau_b, and its K_b, a third of the true one, misses the speed of
    # the fast dive: read as the neutral position, it ran the estimate 4.7 mm off, and the hold
    # after the dive was 6.0-6.8 mm RMS while it came back. Until tau_b is learnt, a body gain
    # that far from the configuration's does not learn the neutral position at speed.
    outcome, brain, depths = fly_mission(DIVE_AND_HOLD, QUARTER_ACCELERATION, seed=seed)
    assert outcome.completed
    hold = depths[1] - 3.0
    assert np.sqrt(np.mean(hold ** 2)) < 0.003


DIVE_1M = """name: dive-1m
segments:
  - dive: {depth_m: 1.0}
  - hold: {duration_s: 30}
"""


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_first_dive_takes_the_weight_it_was_not_told_of_as_weight(seed):
    # A float 5 mm heavier than configured, its first dive from the surface: until the piston
    # crosses neutral to brake, the extra acceleration may be weight or body gain. Learnt as
    # neither at speed, the body fit read it as a body 36 % stronger and the dive braked for
    # neutral at 0 mm: 6.7, 5.8, 7.1 % past 1 m (seeds 0-2). Read one way, as the weight that
    # brakes sooner (estimation.first_move_one_way): 3.1, 2.6, 3.3 %; learnt twice as fast as
    # the filter's design (estimation.first_move_gain): 1.9, 0.8, 1.1 %.
    outcome, brain, depths = fly_mission(DIVE_1M, {"neutral_offset_mm": 5.0}, seed=seed)
    assert outcome.completed
    overshoot = depths[0].max() - 1.0
    assert overshoot < 0.025, f"{100 * overshoot:.1f} %"


@pytest.mark.parametrize("plant", [{"neutral_offset_mm": -5.0}, {"neutral_drift_mm_per_m": -1.0}],
                         ids=["5 mm light", "drift -1 mm per m"])
@pytest.mark.parametrize("seed", [0, 2])
def test_the_hold_after_a_first_deep_dive_starts_at_its_target(plant, seed):
    # A float 5 mm lighter than configured, or whose neutral falls 1 mm per m of depth, dives
    # 3 m from the surface and holds. At the steady state's gain the neutral estimate was still
    # 1.7 mm (3 mm at 3 m) off at the end of the dive, the dive stopped 3 cm short and the hold
    # took it up: 3.3, 4.9 mm RMS (light), 4.6, 4.0 mm (drift), seeds 0 and 2. A neutral known to
    # 1 mm before the float moves (estimation.neutral_prior_mm), and less after each move by the
    # drift's uncertainty (neutral_drift_prior_mm_per_m), is learnt as fast as a Kalman filter
    # learns what it knows that little of: 0.4, 0.9 mm (light), 0.9, 0.7 mm (drift).
    outcome, brain, depths = fly_mission(DIVE_AND_HOLD, plant, seed=seed)
    assert outcome.completed
    rms_mm = 1000 * np.sqrt(np.mean((depths[1] - 3.0) ** 2))
    assert rms_mm < 2.5, f"{rms_mm:.2f} mm RMS"


def _hover_fit(slope_mm_per_m: float, hovering: bool = True, seed: int = 0):
    """A DriftFit fed ten minutes of hovers at 0.5, 1.5 and 2.5 m, its neutral read with the
    filter's noise; the slopes it offered, in order."""
    rng = np.random.default_rng(seed)
    fit, offered = DriftFit(0.1), []
    for depth_m in (0.5, 1.5, 2.5) * 2:
        for _ in range(1000):
            if fit.due():
                b_mm = 10.0 + slope_mm_per_m * depth_m + rng.normal(0.0, 0.02)
                slope = fit.update(depth_m, b_mm, hovering)
                if slope is not None:
                    offered.append(slope)
    return offered


def test_the_drift_fit_samples_once_a_second_and_finds_the_slope_of_the_neutral_with_depth():
    fit = DriftFit(0.1)
    assert [fit.due() for _ in range(20)].count(True) == 2
    offered = _hover_fit(0.8)
    assert offered and abs(offered[0] - 0.8) < 0.05
    assert _hover_fit(0.8, hovering=False) == []


def test_the_drift_fit_re_referred_to_a_slope_finds_what_is_left():
    fit = DriftFit(0.1)
    for depth_m in (0.5, 2.5):
        for _ in range(300):
            if fit.due():
                fit.update(depth_m, 10.0 + 0.8 * depth_m, True)
    fit.shift(0.8)
    slope = None
    for _ in range(10):
        if fit.due():
            slope = fit.update(2.5, 10.0, True)
    assert slope is not None and abs(slope) < 1e-6


def dive_and_hold(depth_m: float) -> str:
    """A mission: one dive from the surface to depth_m, then a 30 s hold."""
    return f"name: dive-and-hold\nsegments:\n  - dive: {{depth_m: {depth_m}}}\n  - hold: {{duration_s: 30}}\n"


ONE_METRE = dive_and_hold(1.0)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_body_gain_at_its_bound_keeps_the_acceleration_the_float_showed(seed):
    # K_b x0.5 with tau_b x2: a quarter of the acceleration per mm, a = K_b / tau_b. With the
    # believed tau_b, K_b = a tau_b is under a third of the configuration's (max_factor), and
    # bounded there it planned the first dive on a third more acceleration than the float
    # has: 6.1-6.3 % overshoot. tau_b, not yet learnt, gives way instead (2.1-3.2 %).
    outcome, brain, _ = fly_mission(ONE_METRE, QUARTER_ACCELERATION, seed=seed)
    assert outcome.completed
    assert outcome.segments[0].step.overshoot_pct < 4.0
    body = brain.body
    assert body.gain_m_per_s_per_mm / body.time_constant_s == pytest.approx(0.0078 / 20.2, rel=0.1)


THREE_METRES = dive_and_hold(3.0)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_float_whose_drag_grows_with_its_speed_is_learnt_with_its_own_acceleration(seed):
    # The physical plant: eq. 4's drag k_d w|w|, no linear part. Fitted with a linear drag
    # alone its first dive read tau_b 6 s and K_b / tau_b 25-35 % above the truth (the drag at
    # speed taken for the drag at any speed), and the move replanned on that braked too late:
    # 5.5-5.8 % overshoot. With the quadratic term the acceleration per mm is eq. 4's own.
    from sim.physical_params import PhysicalParams

    outcome, brain, _ = fly_mission(THREE_METRES, {"model": "physical"}, seed=seed)
    assert outcome.completed
    truth = PhysicalParams()
    accel = truth.volume_gain_n_per_mm / truth.float_mass_kg  # m/s² per mm
    model = brain.learner.model
    assert model.body_gain_m_per_s_per_mm / model.body_time_constant_s == pytest.approx(accel, rel=0.05)
    assert outcome.segments[0].step.overshoot_pct < 4.0


def test_a_slow_float_with_quadratic_drag_keeps_its_own_acceleration_at_the_bounds():
    # The paper's PI in the Figure 11 trial (physical plant 4 mm light, at rest at 3.7 m, hold
    # 1.5 m for 300 s) swings slowly about its target, and there the drag over the speed is
    # small: tau_b past its bound (3 times the configuration's). K_b = a tau_b with the
    # unbounded tau_b, bounded too, gave the configuration's acceleration exactly; the PI flies
    # the configuration, so its body was taken as confirmed, the neutral estimate took 2 mm
    # in one tick, and the supervisor aborted for neutral_drift at 278 s.
    from sim.physical_params import PhysicalParams
    from sim.plant import PlantState, make_plant
    from sim.plant_file import PlantConfig

    plant = {"model": "physical", "neutral_offset_mm": -4.0, "neutral_drift_mm_per_m": 0.3}
    at_rest = PlantState(0.0, 0.0, 0.0, 0.0, 3.7, 0.0, ("free", "free"))
    neutral_mm = make_plant(PlantConfig.model_validate(plant)).neutral_piston_mm(at_rest)
    mission = ("name: fig11\ncontroller: pi\nlimits: {max_depth_m: 4.9}\nsegments:\n"
               "  - hold: {depth_m: 1.5, duration_s: 300}\n")
    outcome, brain, _ = fly_mission(mission, {**plant, "initial": {"depth_m": 3.7, "piston_mm": neutral_mm}})
    assert outcome.completed, outcome.reason
    truth = PhysicalParams()
    model = brain.learner.model
    assert model.body_gain_m_per_s_per_mm / model.body_time_constant_s == pytest.approx(
        truth.volume_gain_n_per_mm / truth.float_mass_kg, rel=0.06)
