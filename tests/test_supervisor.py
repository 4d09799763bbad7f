"""The safety supervisor's detectors, each alone: what it must catch, and what it must not."""
from __future__ import annotations

import numpy as np

from profiler.config import FloatConfig
from profiler.supervisor import Ascent, FrozenReading, PistonStall, Supervisor, change_probability

DT = 0.02


def quantised(z_m: np.ndarray, rng, noise_m: float, resolution_m: float = 0.002) -> np.ndarray:
    return np.round((z_m + rng.normal(0.0, noise_m, z_m.shape)) / resolution_m) * resolution_m


def test_a_quiet_quantised_depth_sensor_holding_still_for_an_hour_is_not_frozen():
    # 0.5 mm of noise on 2 mm steps, configured as 2 mm: the same reading for seconds on end.
    rng = np.random.default_rng(1)
    n = int(3600 / DT)
    wander = 2.0 + 0.002 * np.sin(np.arange(n) * DT / 60.0) + np.cumsum(rng.normal(0, 2e-6, n))
    readings = quantised(wander, rng, 0.0005)
    detector = FrozenReading(25, DT, prior_rate=change_probability(0.002, 0.002))
    alarms = [k for k, r in enumerate(readings) if detector.update(float(r))]
    assert alarms == []
    assert detector.limit_ticks() > 25  # it has learnt that this sensor repeats itself


def test_a_frozen_depth_reading_on_the_configured_sensor_is_found_within_2_5_s():
    rng = np.random.default_rng(2)
    readings = list(quantised(np.full(3000, 2.0), rng, 0.002)) + [2.0] * 100
    detector = FrozenReading(25, DT, prior_rate=change_probability(0.002, 0.002))
    alarms = [k for k, r in enumerate(readings) if detector.update(float(r))]
    assert len(alarms) == 1 and 3000 <= alarms[0] <= 3000 + round(2.5 / DT)


def test_a_sensor_never_seen_to_change_is_not_judged():
    detector = FrozenReading(25, DT, prior_rate=0.0)
    assert not any(detector.update(1.0) for _ in range(10000))


def _stall(config: FloatConfig, readings, estimates, voltages):
    det = PistonStall(config)
    return [k for k, (r, x, u) in enumerate(zip(readings, estimates, voltages)) if det.update(r, x, u, 0)]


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
    assert not any(det.update(r, r, -14.0, 0) for r in path)


def _ascent(config: FloatConfig, depths, full=True):
    a = Ascent(config)
    faults = []
    for k, z in enumerate(depths):
        a.reading(k * DT, z, True)
        f = a.check(k * DT, full)
        if f is not None:
            faults.append((k * DT, f))
    return faults


def test_a_float_sinking_at_full_buoyancy_is_let_go_from_its_readings():
    config = FloatConfig()
    t = np.arange(0, 60, DT)
    faults = _ascent(config, list(10.0 + 0.05 * t))
    assert faults and faults[0][1].kind == "not_rising" and faults[0][0] < 31.0


def test_a_rising_float_and_a_float_at_the_surface_keep_the_weight():
    config = FloatConfig()
    t = np.arange(0, 400, DT)
    assert _ascent(config, list(np.maximum(10.0 - 0.1 * t, 0.0))) == []


def test_one_wild_reading_does_not_switch_the_rescue_off():
    # a single impossible reading is missing, not a reason to stop judging the ascent
    config = FloatConfig()
    sup = Supervisor(config)
    drop_at = None
    for k in range(int(120 / DT)):
        t = k * DT
        depth = None if k == 100 else 3.0 + 0.02 * t   # sinking, at full buoyancy
        sup.check(t, depth, 25.0, 0.0, "abort", False, (0, 0), 3.0, 0.0, 0.0, 25.0,
                  "depth reading -2.000 m is out of range" if k == 100 else "")
        if sup.drop_weight and drop_at is None:
            drop_at = t
    assert drop_at is not None and drop_at < 35.0


def test_readings_that_cannot_tell_let_the_weight_go_at_the_ascent_time_out():
    config = FloatConfig()
    a = Ascent(config)
    a.reading(0.0, 20.0, True)
    kinds = []
    for k in range(int(400 / DT)):
        f = a.check(k * DT, True)   # no readings at all
        if f is not None:
            kinds.append((round(k * DT), f.kind))
            break
    assert kinds and kinds[0][1] == "ascent_timeout"
    assert abs(kinds[0][0] - config.safety.ascent_timeout_s) <= 1


def test_a_stall_at_the_surface_drops_the_weight_only_once_the_float_is_below_it():
    config = FloatConfig()
    sup = Supervisor(config)
    sup._heavy = "the piston is stuck heavier than neutral"
    for k in range(100):
        sup.check(k * DT, 0.0, -5.0, 14.0, "abort", False, (0, 0), 0.0, 0.0, 0.0, -5.0)
    assert not sup.drop_weight
    sup.check(2.0, 0.5, -5.0, 14.0, "abort", False, (0, 0), 0.5, 0.0, 0.0, -5.0)
    assert sup.drop_weight


def test_a_float_whose_surfacing_is_never_confirmed_exits_5_and_says_where_it_was(tmp_path, capsys):
    # the depth sensor goes silent for good at 20 s: abort, the weight at the ascent time-out,
    # and no surfacing ever seen: exit 5, not 3 (a script must tell a lost float from a
    # recovered one)
    from profiler.cli import main

    mission = tmp_path / "m.yaml"
    mission.write_text("name: lost\nsegments:\n  - dive: {depth_m: 3}\n  - hold: {duration_s: 60}\n  - surface: {}\n")
    plant = tmp_path / "p.yaml"
    plant.write_text("faults: [{kind: depth_dropout, at_s: 20, duration_s: 100000}]\n")
    config = tmp_path / "f.yaml"
    config.write_text("surface_timeout_s: 120\n")
    code = main(["simulate", str(mission), "--plant", str(plant), "--config", str(config),
                 "--log", str(tmp_path / "m.mcap")])
    out = capsys.readouterr().out
    assert code == 5, out
    assert "SURFACING NOT CONFIRMED" in out and "last believable depth reading" in out
    assert "drop weight: RELEASED" in out
