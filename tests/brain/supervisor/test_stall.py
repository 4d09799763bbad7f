"""The piston stall detector (profiler.brain.supervisor.stall): a piston that does not follow its
command is found within its window; one held by its end stop, or slow as learnt in flight, is not."""
from __future__ import annotations

import numpy as np

from profiler.brain.config import FloatConfig
from profiler.brain.supervisor.stall import PistonStall
from tests.helpers import DT


def _stall(config: FloatConfig, readings, estimates, voltages):
    det = PistonStall(config)
    return [k for k, (r, x, u) in enumerate(zip(readings, estimates, voltages)) if det.check(r, x, u, 0)]


def test_a_piston_held_by_its_end_stop_is_not_stalled():
    # pushed against the low stop for 5 s; noise puts single readings more than 1 mm off it
    config = FloatConfig()
    rng = np.random.default_rng(3)
    n = 250
    readings = -25.0 + np.abs(rng.normal(0, 0.6, n))
    estimates = np.full(n, -24.9)
    assert _stall(config, readings, estimates, np.full(n, -14.0)) == []


def test_a_stalled_piston_is_found_within_its_window():
    config = FloatConfig()
    rng = np.random.default_rng(4)
    n = 250
    readings = rng.normal(0, 0.3, n)
    found = _stall(config, readings, readings, np.full(n, -14.0))
    assert found and found[0] <= round(1.2 / DT)


def test_a_slow_piston_is_judged_on_the_actuator_learnt_in_flight():
    # a piston moving at 15 % of the configured speed: a stall for the configured actuator, not
    # for the one learnt in flight at half the configured gain (the piston at 30 % of it)
    config = FloatConfig()
    n = 250
    speed = 0.15 * config.actuator.gain_mm_per_s_per_v * 14.0
    path = 10.0 - speed * DT * np.arange(n)
    assert _stall(config, path, path, np.full(n, -14.0))
    det = PistonStall(config)
    det.set_actuator(config.actuator.model_copy(
        update={"gain_mm_per_s_per_v": 0.5 * config.actuator.gain_mm_per_s_per_v}))
    assert not any(det.check(r, r, -14.0, 0) for r in path)


def test_a_piston_that_follows_its_command_is_not_stalled():
    # back and forth at up to 14 V, the piston as eq. 9 moves it, read with noise
    config = FloatConfig()
    act = config.actuator
    lag = np.exp(-DT / act.time_constant_s)
    rng = np.random.default_rng(10)
    det = PistonStall(config)
    speed_mm_s, x_mm = 0.0, 0.0
    for k in range(int(20 / DT)):
        u = 14.0 * np.sin(2 * np.pi * k * DT / 4.0)
        speed_mm_s = lag * speed_mm_s + (1.0 - lag) * act.gain_mm_per_s_per_v * u
        x_mm += speed_mm_s * DT
        assert det.check(float(x_mm + rng.normal(0, 0.3)), x_mm, u, 0) is None
