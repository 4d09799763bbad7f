"""The brain's tick (profiler.brain.tick.Brain): estimators, executive and controller on one
sample at a time, fed by the simulator directly (no runner): a dive sinks the float, a stop
request aborts at the next tick to full buoyancy, a missing sample keeps the estimates."""
from __future__ import annotations

from common.yamlfile import parse
from hal.types import Sample
from profiler.brain.config import FloatConfig
from profiler.brain.mission import parse_mission
from profiler.brain.tick import DEFAULT_CONTROLLER, Brain
from sim.plant_file import PlantConfig
from sim.simhal import SimHal

DIVE = "name: t\nsegments:\n  - dive: {depth_m: 1.0, timeout_s: 300}\n  - surface: {}\n"


def _brain(config: FloatConfig | None = None, **kw) -> Brain:
    config = config or FloatConfig()
    return Brain(parse_mission(parse(DIVE), config), config, **kw)


def test_a_new_brain_flies_the_projects_controller_and_starts_the_mission_at_its_first_tick():
    brain = _brain()
    assert brain.controller == DEFAULT_CONTROLLER == "tracking" and not brain.finished
    tick = brain.tick(Sample(0.0, 0.0, 0.0))
    assert (tick.t_s, tick.state, tick.segment, tick.target_depth_m) == (0.0, "dive", 0, 1.0)
    assert [e.kind for e in tick.events] == ["start"]
    assert tick.voltage_v < 0  # the piston in: heavier, to sink


def test_a_dive_sinks_the_float_and_a_stop_request_aborts_to_full_buoyancy():
    brain = _brain()
    with SimHal(PlantConfig(), seed=1) as hal:
        for _ in range(int(20 / hal.sample_period_s)):
            tick = brain.tick(hal.read())
            hal.command(tick.voltage_v)
        assert tick.state == "dive" and 0.05 < hal.truth().depth_m < 1.5
        assert abs(tick.depth_est_m - hal.truth().depth_m) < 0.02
        brain.request_abort("stopped by SIGINT")
        tick = brain.tick(hal.read())
    assert tick.state == "abort" and tick.voltage_v == FloatConfig().actuator.max_voltage_v
    assert [e.kind for e in tick.events] == ["abort"] and "stopped by SIGINT" in tick.events[0].reason


def test_a_missing_sample_keeps_the_estimates_and_logs_no_reading():
    brain = _brain()
    with SimHal(PlantConfig(initial={"depth_m": 1.0}), seed=2) as hal:
        for _ in range(50):
            tick = brain.tick(hal.read())
            hal.command(tick.voltage_v)
    missing = brain.tick(Sample(tick.t_s + 0.02, None, None, True))
    assert missing.depth_m is None and missing.piston_mm is None
    assert abs(missing.depth_est_m - tick.depth_est_m) < 0.01 and missing.state == tick.state


def test_the_neutral_believed_at_the_start_can_be_given():
    assert _brain(neutral_mm=3.0).tick(Sample(0.0, 0.0, 3.0)).integrator_mm == 3.0
    assert _brain().tick(Sample(0.0, 0.0, 3.0)).integrator_mm == 0.0
