"""The project's controller (profiler.tracking) over chained moves, on the simulator's truth."""
from __future__ import annotations

import numpy as np

from profiler.brain import Brain
from profiler.config import FloatConfig
from profiler.mission import parse_mission
from profiler.runner import fly
from profiler.sweep import NoLog
from profiler.yamlfile import parse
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
        outcome = fly(hal, brain, NoLog(), on_tick=record)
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
