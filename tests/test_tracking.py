"""The project's controller (profiler.tracking) over chained moves, on the simulator's truth."""
from __future__ import annotations

import numpy as np

from profiler.brain import Brain
from profiler.config import FloatConfig
from profiler.mission import parse_mission
from profiler.runner import fly
from profiler.sink import NullSink
from profiler.tracking import TrackingController
from common.yamlfile import parse
from sim import PlantConfig, SimHal


def fly_mission(mission_text: str, plant: dict, seed: int = 0, config: FloatConfig | None = None):
    """(outcome, brain, truth depths by segment) of one simulated mission."""
    config = config or FloatConfig()
    brain = Brain(parse_mission(parse(mission_text), config), config)
    depths: dict[int, list[float]] = {}

    with SimHal(PlantConfig.model_validate(plant), seed=seed) as hal:
        def record(tick):
            if tick.segment is not None:
                depths.setdefault(tick.segment, []).append(hal.truth().depth_m)
        outcome = fly(hal, brain, NullSink(), on_tick=record)
    return outcome, brain, {k: np.array(v) for k, v in depths.items()}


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
    brain = Brain(parse_mission(parse(SURFACE_THEN_DIVE), config), config)
    neutral_by_segment: dict[int, float] = {}
    with SimHal(PlantConfig.model_validate({"model": "physical"}), seed=0) as hal:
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
