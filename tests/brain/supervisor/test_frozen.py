"""The frozen-reading detectors (profiler.brain.supervisor.frozen): a reading that stops changing is
found in time, and a quiet sensor holding still, or missing readings, are not a frozen one."""
from __future__ import annotations

import numpy as np

from profiler.brain.config import FloatConfig
from profiler.brain.supervisor.frozen import DepthFrozen, FrozenReading, PistonFrozen, change_probability
from tests.helpers import DT, quantised


def test_a_quiet_quantised_depth_sensor_holding_still_for_an_hour_is_not_frozen():
    # 0.5 mm of noise on 2 mm steps, configured as 2 mm: the same reading for seconds on end.
    rng = np.random.default_rng(1)
    n = int(3600 / DT)
    wander = 2.0 + 0.002 * np.sin(np.arange(n) * DT / 60.0) + np.cumsum(rng.normal(0, 2e-6, n))
    readings = quantised(wander, rng, 0.0005)
    detector = FrozenReading(25, DT, prior_rate=change_probability(0.002, 0.002))
    alarms = [k for k, r in enumerate(readings) if detector.check(float(r))]
    assert alarms == []
    assert detector.limit_ticks() > 25  # it has learnt that this sensor repeats itself


def test_a_frozen_depth_reading_on_the_configured_sensor_is_found_within_2_5_s():
    rng = np.random.default_rng(2)
    readings = list(quantised(np.full(3000, 2.0), rng, 0.002)) + [2.0] * 100
    detector = FrozenReading(25, DT, prior_rate=change_probability(0.002, 0.002))
    alarms = [k for k, r in enumerate(readings) if detector.check(float(r))]
    assert len(alarms) == 1 and 3000 <= alarms[0] <= 3000 + round(2.5 / DT)


def test_a_sensor_never_seen_to_change_is_not_judged():
    detector = FrozenReading(25, DT, prior_rate=0.0)
    assert not any(detector.check(1.0) for _ in range(10000))


def test_the_depth_detector_is_the_configured_sensors_frozen_reading():
    config = FloatConfig()
    rng = np.random.default_rng(5)
    detector = DepthFrozen(config)
    readings = list(quantised(np.full(3000, 2.0), rng, 0.002)) + [2.0] * 200
    faults = [(k, f) for k, r in enumerate(readings) if (f := detector.check(float(r))) is not None]
    assert len(faults) == 1 and 3000 <= faults[0][0] <= 3000 + round(2.5 / DT)
    assert faults[0][1].kind == "depth_frozen" and faults[0][1].abort and detector.frozen
    assert faults[0][1].reason.startswith("depth reading frozen at 2.000 m for ")


def test_a_quiet_depth_sensor_holding_still_is_not_frozen():
    # on the configured sensor (2 mm of noise on 2 mm steps) holding still for ten minutes
    rng = np.random.default_rng(6)
    detector = DepthFrozen(FloatConfig())
    readings = quantised(np.full(int(600 / DT), 2.0), rng, 0.002)
    assert not any(detector.check(float(r)) for r in readings)


def test_missing_depth_readings_are_not_a_frozen_one():
    detector = DepthFrozen(FloatConfig())
    rng = np.random.default_rng(7)
    for r in quantised(np.full(500, 2.0), rng, 0.002):
        detector.check(float(r))
    assert not any(detector.check(None) for _ in range(1000))
    assert not detector.frozen


def test_a_frozen_piston_reading_is_found_within_0_6_s():
    rng = np.random.default_rng(8)
    detector = PistonFrozen(FloatConfig())
    readings = list(rng.normal(0.0, 0.3, 1000)) + [0.1] * 100
    faults = [(k, f) for k, r in enumerate(readings) if (f := detector.check(float(r))) is not None]
    assert len(faults) == 1 and faults[0][0] <= 1000 + round(0.6 / DT)
    assert faults[0][1].kind == "piston_frozen" and faults[0][1].abort


def test_a_noisy_piston_reading_held_still_is_not_frozen():
    rng = np.random.default_rng(9)
    detector = PistonFrozen(FloatConfig())
    assert not any(detector.check(float(r)) for r in rng.normal(3.0, 0.3, int(600 / DT)))



def dive_then_hold(rng, noise_m: float, hold_s: float = 60.0, speed_m_s: float = 0.1, ramp_s: float = 2.0):
    """A dive at `speed_m_s` (speeding up and braking over `ramp_s`), then a hold with a slow
    wander inside one quantisation step: the readings and the true speeds."""
    t = np.arange(int((30.0 + hold_s) / DT)) * DT
    end_s = 2.5 / speed_m_s
    speed = speed_m_s * np.clip(np.minimum(t / ramp_s, (end_s - t) / ramp_s), 0.0, 1.0)
    depth = np.cumsum(speed) * DT
    depth = np.where(t > end_s, depth[int(end_s / DT)] + 0.0003 * np.sin((t - end_s) / 20.0), depth)
    return quantised(depth, rng, noise_m), np.gradient(depth, DT)


def test_a_quiet_depth_sensor_still_after_a_dive_is_not_frozen():
    # 0.5 mm of noise on 2 mm steps, configured as 2 mm: the dive crosses a step every ticks or
    # two, the hold then repeats one reading for seconds; what the dive taught is not what a
    # still float's readings do (the campaign's "depth noise 0.5 mm" float aborted so after
    # its first dive; learnt on every tick, 5 of these 40 seeds abort, 4.7-9.7 s after arriving)
    alarms = []
    for seed in range(40):
        readings, speed = dive_then_hold(np.random.default_rng(seed), 0.0005)
        detector = DepthFrozen(FloatConfig())
        alarms += [(seed, k) for k, (r, w) in enumerate(zip(readings, speed)) if detector.check(float(r), float(w))]
    assert alarms == []


def test_a_depth_reading_frozen_in_a_dive_is_found_within_3_s():
    # judged at the rate learnt still, before the dive (the dive's own changes are its motion):
    # 2.8 s here, where the rate learnt on every tick found it in 1.84 s
    readings, speed = dive_then_hold(np.random.default_rng(30), 0.002, hold_s=0.0)
    k0 = round(15.0 / DT)   # mid-dive, at 10 cm/s; the filter's speed falls as it believes the reading
    readings[k0:] = readings[k0]
    detector = DepthFrozen(FloatConfig())
    alarms = [k for k, (r, w) in enumerate(zip(readings, speed))
              if detector.check(float(r), float(w) if k < k0 else 0.0)]
    assert len(alarms) == 1 and k0 <= alarms[0] <= k0 + round(3.0 / DT)
