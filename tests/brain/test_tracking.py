"""The project's controller (profiler.brain.tracking) over chained moves, on the simulator's truth."""
from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import fly_mission, fly_simulated
from profiler.cli import compose
from profiler.brain.config import FloatConfig
from profiler.brain.mission import parse_mission
from profiler.flight.runner import fly
from profiler.log.sink import NullSink
from profiler.brain.tracking import TrackingController, retreat_m
from common.yamlfile import parse


UP_AND_DOWN = """name: up-and-down
segments:
  - dive: {depth_m: 1.5}
  - hold: {duration_s: 60}
  - dive: {depth_m: 0.5}
  - hold: {duration_s: 120}
"""


def test_a_cached_plan_is_followed_for_the_neutral_it_was_solved_for():
    # The second move's plan comes from the cache of planned moves (solved before the dive,
    # for the believed neutral 0 mm) while the estimate has learnt 0.45 mm: the plan must be
    # shifted by the difference, or it stays in the hold's command as a steady depth error.
    outcome, brain, depths = fly_mission(UP_AND_DOWN, {"neutral_offset_mm": 0.45})
    assert outcome.completed
    assert brain._tracking.cache_hits >= 1
    last_hold = depths[3] - 0.5
    assert np.sqrt(np.mean(last_hold ** 2)) < 0.003
    assert abs(np.mean(last_hold[len(last_hold) // 2:])) < 0.002


def test_a_float_rising_into_the_surface_still_gets_a_plan_down():
    # The surface holds a rising float: a start moving up at the surface is a start at rest
    # there, not a move the depth bound (never above the surface) makes impossible.
    tc = TrackingController(FloatConfig())
    plan = tc._solve(2.0, None, 0.0, -0.01, 3.0, 3.0, 0.0)
    assert plan is not None
    assert min(row[3] for row in plan[0]) >= 0.0


def test_a_replan_uses_the_whole_authority_before_giving_up_the_plan():
    # With the plan's share of the voltage too small for the move, the whole voltage and
    # travel still make one; without overshoot, or within the bounded overshoot.
    config = FloatConfig.model_validate({"tracking": {"plan_voltage_fraction": 0.02}})
    tc = TrackingController(config)
    rows, duration_s, _ = tc._solve(1.5, None, 1.0, 0.05, 0.0, -5.0, 0.0)
    allowance = config.tracking.replan_overshoot_fraction * 0.5
    assert max(row[3] for row in rows) <= 1.5 + allowance + 1e-9
    assert max(abs(row[4]) for row in rows) > 0.5 * config.actuator.max_voltage_v
    assert duration_s < 60


def test_a_replan_of_a_fast_float_does_not_stop_short_and_come_back():
    # A float diving at 0.17 m/s, 0.55 m above its target, replanned for a model learnt under
    # way (K_b x1.3, tau_b x0.7, the campaign's cycle mission), its piston coming up at
    # 4.6 mm/s: within the plan's share of the voltage it can only brake to rest 17 cm short,
    # the piston far past neutral, and come back, an 18 s plan; the whole voltage makes the
    # move in under 7 s, without overshoot.
    config = FloatConfig()
    tc = TrackingController(config)
    tc.set_model(config.actuator.model_copy(update={"gain_mm_per_s_per_v": 0.4442}),
                 config.body.model_copy(update={"gain_m_per_s_per_mm": 0.02005, "time_constant_s": 7.165}))
    rows, duration_s, _ = tc._solve(1.5, None, 0.95, 0.1745, 0.42, -3.84, 4.56)
    assert retreat_m(rows, 1.5) <= TrackingController.ARRIVED_M
    assert max(row[3] for row in rows) <= 1.5 + 1e-9
    assert duration_s < 8.0


def test_a_small_correction_past_the_target_does_not_swing_far_back_either():
    # 2.5 cm past the target (the control benchmark's 1 m step on a float 3 mm heavy), still
    # sinking, the piston at +20.8 mm: within the plan's share it swung 17 cm back up (a 16 s
    # plan, the step settled in 1.59 times the minimum); the whole voltage: 9.6 s, 4 cm.
    tc = TrackingController(FloatConfig())
    rows, duration_s, _ = tc._solve(1.5, None, 1.525, 0.0194, 2.09, 20.77, 0.0)
    assert duration_s < 12.0
    assert min(row[3] for row in rows) > 1.45


def test_a_plan_retreats_only_after_coming_closer():
    rows = [(0, 0, 0, z, 0) for z in (1.0, 1.2, 1.4, 1.3, 1.5)]
    assert retreat_m(rows, 1.5) == pytest.approx(0.1)
    assert retreat_m(rows[::-1], 1.0) == pytest.approx(0.1)  # moving up: coming back down
    assert retreat_m([(0, 0, 0, z, 0) for z in (2.0, 1.5, 1.0)], 1.0) == 0.0


SURFACE_THEN_DIVE = """name: surface-then-dive
segments:
  - dive: {depth_m: 3}
  - hold: {duration_s: 60}
  - surface: {}
  - dive: {depth_m: 2}
  - hold: {duration_s: 60}
"""


def test_surfacing_at_full_buoyancy_teaches_the_neutral_estimate_nothing():
    # The climb at full buoyancy is far outside eq. 10's linear range on the physical plant
    # (quadratic drag): learning from it moved the estimate by 5 mm and the next dive ended
    # 8 cm short after 73 s.
    config = FloatConfig()
    brain = compose.build_brain(parse_mission(parse(SURFACE_THEN_DIVE), config), config)
    neutral_by_segment: dict[int, float] = {}
    with compose.sim_hal(compose.plant_from_data({"model": "physical"}), 0) as hal:
        def record(tick):
            if tick.segment is not None and tick.segment not in neutral_by_segment:
                neutral_by_segment[tick.segment] = brain.depth_filter.x[2]
        outcome = fly(hal, brain, NullSink(), on_tick=record)
    assert outcome.completed
    # from the start of the surface segment to the start of the next dive
    assert abs(neutral_by_segment[3] - neutral_by_segment[2]) < 0.5
    dive = outcome.segments[3]
    assert dive.duration_s < 50
    assert abs(dive.final_depth_m - 2.0) < 0.06  # (8 cm short before)


def test_until_the_body_is_confirmed_a_move_aims_short_and_then_to_the_target():
    config = FloatConfig()
    share = config.tracking.unconfirmed_aim_short
    tc = TrackingController(config)
    tc.confirm(False)
    tc.step(0.0, 2.0, None, 0.5, 0.0, 0.0, 0.0, 0.0)
    assert abs(tc._rows[-1][3] - (2.0 - share * 1.5)) < 1e-6
    tc.confirm(True)   # the body is confirmed mid-move: the rest is planned to the target
    tc.step(0.02, 2.0, None, 0.6, 0.05, 0.0, 0.0, 0.0)
    assert abs(tc._rows[-1][3] - 2.0) < 1e-6
    # a confirmed controller, a profile (its speed paces it) and a small move aim at the target
    for confirmed, target, speed in ((True, 2.0, None), (False, 2.0, 0.05), (False, 0.55, None)):
        tc = TrackingController(config)
        tc.confirm(confirmed)
        tc.step(0.0, target, speed, 0.5, 0.0, 0.0, 0.0, 0.0)
        assert abs(tc._rows[-1][3] - target) < 1e-6


def test_a_plan_that_aimed_short_ends_in_a_plan_to_the_target():
    tc = TrackingController(FloatConfig())
    tc.confirm(False)
    tc.step(0.0, 2.0, None, 0.5, 0.0, 0.0, 0.0, 0.0)
    end_s = tc._plan_end_s
    aim = tc._rows[-1]
    tc.step(end_s + 0.02, 2.0, None, aim[3], 0.0, 0.0, aim[1], 0.0)
    assert abs(tc._rows[-1][3] - 2.0) < 1e-6


def test_a_first_dive_on_a_float_with_half_the_drag_believed_stays_within_5_percent():
    # tau_b x2 (K_b as believed): half the acceleration per mm of piston, half the drag. The
    # float's moves confirm the body only when the dive should already be braking; planned to
    # the target on the believed body, the first dive passed it by 11.6 %.
    plant = {"actuator": {"gain_mm_per_s_per_v": 0.444, "time_constant_s": 0.09},
             "body": {"gain_m_per_s_per_mm": 0.0156, "time_constant_s": 20.2}}
    outcome, _, depths = fly_mission(UP_AND_DOWN, plant)
    assert outcome.completed
    overshoot = (depths[0].max() - 1.5) / 1.5
    assert overshoot < 0.05, f"{100 * overshoot:.1f} %"


def test_once_the_body_is_confirmed_later_moves_aim_at_their_target():
    # after the first dive confirms the body, a later learnt correction (the learner's body
    # more than 5 % from the one flown for a while) must not make later moves aim short
    outcome, brain, _ = fly_mission(UP_AND_DOWN, {})
    assert outcome.completed and brain._tracking.confirmed
    brain._body_confirmed = lambda: False   # the learner now disagrees with the body flown
    brain._known_from = None                # ... and the brain looks again on the next tick
    brain._learn(1.0, 0.0, 0.0)
    assert not brain._body_known
    assert brain._tracking.confirmed


DEEP_DIVE = """name: deep-dive
segments:
  - dive: {depth_m: 2.5}
  - hold: {duration_s: 10}
"""


def test_a_move_on_its_plan_is_not_replanned_for_a_model_learnt_late_in_it():
    # The default float, seed 1: the learner's estimate moves by a few per cent 3 s before
    # the dive's end, with the float on its plan. Planned again from there, braking hard at
    # 8 cm/s, the new plan passed rest and came back up 17 cm, and the dive took 32.6 s to
    # settle within 5 %; the plan still holds on the new model, so the float follows it.
    flight = fly_simulated(DEEP_DIVE, {}, seed=1)
    assert flight.outcome.completed
    ref = np.array([t.reference_depth_m for t in flight.ticks if t.segment == 0])
    back_m = ref.max() - ref[int(np.argmax(ref)):].min()
    assert back_m < 0.01, f"the reference turned back {100 * back_m:.1f} cm"
    z = np.array([tr.depth_m for t, tr in zip(flight.ticks, flight.truths) if t.segment == 0])
    t = np.array([t.t_s for t in flight.ticks if t.segment == 0])
    outside = np.nonzero(np.abs(z - 2.5) > 0.05 * 2.5)[0]
    assert t[outside[-1] + 1] - t[0] < 24.0  # 5 % settling; the fastest move takes 21.7 s


def test_a_plan_holds_on_the_model_it_was_made_for_and_not_on_another():
    from common.model_params import ActuatorParams, BodyParams
    from profiler.brain.model import LinearModel
    from profiler.brain.tracking import plan_holds

    config = FloatConfig()
    tc = TrackingController(config)
    rows, _, _ = tc._solve(1.5, None, 0.5, 0.0, 0.0, 0.0, 0.0)
    start = (0.0, 0.5)  # at rest at 0.5 m (w m/s, z m)
    dt, tol, u_max = config.sensors.dt_s, config.tracking.replan_error_m, config.actuator.max_voltage_v
    same = LinearModel(config.actuator, config.body)
    assert plan_holds(same, rows, *start, 0.0, dt, tol, u_max)
    slow_body = LinearModel(config.actuator, BodyParams(gain_m_per_s_per_mm=0.0078, time_constant_s=10.1))
    assert not plan_holds(slow_body, rows, *start, 0.0, dt, tol, u_max)
    weak_motor = LinearModel(ActuatorParams(gain_mm_per_s_per_v=0.15, time_constant_s=0.09), config.body)
    assert not plan_holds(weak_motor, rows, *start, 0.0, dt, tol, u_max)
    # nor with the piston 4 mm off the neutral the plan was made for
    assert not plan_holds(same, rows, *start, 4.0, dt, tol, u_max)
