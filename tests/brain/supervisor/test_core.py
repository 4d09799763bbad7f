"""The safety supervisor's detectors, each alone: what it must catch, and what it must not
(a false alarm aborts a healthy float); then the supervisor that runs them all."""
from __future__ import annotations

import numpy as np

from profiler.brain.config import FloatConfig
from profiler.brain.executive import State
from profiler.brain.supervisor import (
    REPORT_EVERY_S,
    Ascent,
    DepthFrozen,
    DropWeight,
    Fault,
    FrozenReading,
    NeutralDrift,
    NeutralReach,
    OpenLoop,
    OutOfRange,
    Outliers,
    PistonFrozen,
    PistonInvalid,
    PistonStall,
    Supervisor,
    SupervisorInput,
    change_probability,
)

DT = 0.02


def tick(t_s: float, **fields) -> SupervisorInput:
    """One tick's input: a healthy float holding at 2 m unless `fields` say otherwise."""
    held = dict(depth_m=2.0, piston_mm=0.0, voltage_v=0.0, state=State.HOLD, holding=False,
                depth_rejected=0, piston_rejected=0, neutral_mm=0.0, piston_est_mm=0.0, out_of_range="")
    return SupervisorInput(t_s=t_s, **{**held, **fields})


def quantised(z_m: np.ndarray, rng, noise_m: float, resolution_m: float = 0.002) -> np.ndarray:
    return np.round((z_m + rng.normal(0.0, noise_m, z_m.shape)) / resolution_m) * resolution_m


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
        sup.check(tick(t, depth_m=depth, piston_mm=25.0, state=State.ABORT, piston_est_mm=25.0,
                       out_of_range="depth reading -2.000 m is out of range" if k == 100 else ""))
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


# -- readings the brain did not use: ride through, said at most every REPORT_EVERY_S


def test_an_impossible_reading_is_said_and_rides_through_at_most_every_10_s():
    detector = OutOfRange()
    said = [k * DT for k in range(int(25 / DT))
            if detector.check(k * DT, "depth reading -2.000 m is out of range") is not None]
    assert said == [0.0, REPORT_EVERY_S, 2 * REPORT_EVERY_S]
    fault = OutOfRange().check(0.0, "piston reading 29.00 mm is outside the travel")
    assert fault == Fault("reading_out_of_range",
                          "piston reading 29.00 mm is outside the travel (taken as missing)", False)


def test_possible_readings_say_nothing():
    detector = OutOfRange()
    assert not any(detector.check(k * DT, "") for k in range(1000))


def test_a_rejected_reading_is_said_with_its_sensor_and_rides_through():
    detector = Outliers()
    assert detector.check(0.0, 0, 0) is None
    depth = detector.check(1.0, 1, 0)
    assert depth is not None and depth.kind == "depth_outlier" and not depth.abort
    assert "rejected so far: depth 1, piston 0" in depth.reason
    assert detector.check(5.0, 1, 1) is None              # within 10 s of the last: counted, not said
    piston = detector.check(11.0, 1, 2)
    assert piston is not None and piston.kind == "piston_outlier"


def test_outlier_counts_that_do_not_change_say_nothing():
    detector = Outliers()
    detector.check(0.0, 3, 1)
    assert not any(detector.check(k * DT, 3, 1) for k in range(1, int(60 / DT)))


# -- frozen readings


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


def test_the_piston_invalid_timer_fires_once_at_the_link_time_out():
    config = FloatConfig()
    detector = PistonInvalid(config)
    found = [k for k in range(100) if detector.check(None, 2.0) is not None]
    assert found == [round(config.link_timeout_s / DT) - 1]


def test_a_piston_reading_missing_now_and_then_or_with_the_depth_is_not_invalid():
    detector = PistonInvalid(FloatConfig())
    # every other reading missing: each valid one starts the count again
    assert not any(detector.check(None if k % 2 else 0.0, 2.0) for k in range(1000))
    # both missing: the link, the executive's to judge
    assert not any(detector.check(None, None) for _ in range(1000))


# -- the stall, the neutral position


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


# -- the ascent, and the two decisions


def test_a_float_rising_slowly_but_rising_is_not_not_rising():
    # 1.5 cm/s upward, just over the 1 cm/s the detector asks for, from 10 m
    config = FloatConfig()
    t = np.arange(0, 300, DT)
    assert _ascent(config, list(np.maximum(10.0 - 0.015 * t, 0.0))) == []


def test_a_fault_of_the_piston_sensor_turns_open_loop_on_for_good():
    decision = OpenLoop()
    assert not decision.update(None)
    assert decision.update(Fault("piston_frozen", "", True))
    assert decision.update(None)
    assert OpenLoop().update(Fault("piston_invalid", "", True))


def test_other_faults_keep_the_piston_in_closed_loop():
    decision = OpenLoop()
    for kind in ("piston_stall", "depth_frozen", "neutral_drift", "piston_outlier"):
        assert not decision.update(Fault(kind, "", True))


def _drop(config, depths, state=State.ABORT, aborting=True, piston_est_mm=-5.0):
    decision = DropWeight(config, Ascent(config))
    decision.stuck(neutral_mm=0.0, piston_est_mm=piston_est_mm)
    released = []
    for k, z in enumerate(depths):
        decision.ascent.reading(k * DT, z, True)
        decision.check(k * DT, state, aborting, piston_est_mm)
        released.append(decision.released)
    return decision, released


def test_a_piston_stuck_heavy_lets_the_weight_go_once_the_float_is_below_the_surface():
    config = FloatConfig()
    decision, released = _drop(config, [0.0] * 100 + [0.5])
    assert not any(released[:100]) and released[100]
    assert decision.reason == "drop weight released: the piston is stuck heavier than neutral"


def test_a_piston_stuck_light_or_a_float_not_aborting_keeps_the_weight():
    config = FloatConfig()
    _, released = _drop(config, [2.0] * 100, piston_est_mm=5.0)   # stuck lighter than neutral
    assert not any(released)
    _, released = _drop(config, [2.0] * 100, state=State.HOLD, aborting=False)
    assert not any(released)


def test_a_float_pinned_at_the_high_stop_that_sinks_aborts_and_lets_the_weight_go():
    # the controller itself at full buoyancy in a hold: a float too heavy for its piston
    config = FloatConfig()
    decision = DropWeight(config, Ascent(config))
    faults = []
    for k in range(int(60 / DT)):
        decision.ascent.reading(k * DT, 2.0 + 0.02 * k * DT, True)
        if (f := decision.check(k * DT, State.HOLD, False, 24.5)) is not None:
            faults.append(f)
    assert [f.kind for f in faults] == ["not_rising"] and faults[0].abort and decision.released
    assert decision.reason == f"drop weight released: {faults[0].reason}"


def test_a_float_holding_below_the_high_stop_keeps_the_weight():
    config = FloatConfig()
    decision = DropWeight(config, Ascent(config))
    for k in range(int(60 / DT)):
        decision.ascent.reading(k * DT, 2.0, True)
        assert decision.check(k * DT, State.HOLD, False, 20.0) is None
    assert not decision.released


# -- the supervisor: every detector on one record a tick


def test_the_supervisor_reports_in_order_and_decides_open_loop_on_a_frozen_piston():
    config = FloatConfig()
    sup = Supervisor(config)
    rng = np.random.default_rng(12)
    depths = quantised(np.full(2000, 2.0), rng, 0.002)
    found = []
    for k, z in enumerate(depths):
        piston = float(rng.normal(0, 0.3)) if k < 1000 else 0.25
        found += sup.check(tick(k * DT, depth_m=float(z), piston_mm=piston,
                                out_of_range="piston reading 29.00 mm is outside the travel" if k == 1010 else ""))
    assert [f.kind for f in found] == ["reading_out_of_range", "piston_frozen"]
    assert sup.open_loop and not sup.drop_weight and sup.faults == found


def test_a_healthy_float_holding_for_ten_minutes_has_no_fault():
    config = FloatConfig()
    sup = Supervisor(config)
    rng = np.random.default_rng(13)
    n = int(600 / DT)
    depths = quantised(np.full(n, 2.0), rng, 0.002)
    pistons = rng.normal(1.0, 0.3, n)
    for k in range(n):
        assert sup.check(tick(k * DT, depth_m=float(depths[k]), piston_mm=float(pistons[k]), neutral_mm=1.0,
                              piston_est_mm=1.0, holding=k * DT > 60.0)) == []
    assert not sup.open_loop and not sup.drop_weight


def test_the_brain_gives_the_supervisor_its_readings_by_name():
    from common.yamlfile import parse
    from hal.types import Sample
    from profiler.brain import Brain
    from profiler.brain.mission import parse_mission

    config = FloatConfig()
    brain = Brain(parse_mission(parse("name: m\nsegments:\n  - dive: {depth_m: 2.0}\n"), config), config)
    seen: list[SupervisorInput] = []
    check = brain.supervisor.check
    brain.supervisor.check = lambda t: seen.append(t) or check(t)   # type: ignore[method-assign]
    voltage_after_first = brain.tick(Sample(0.0, 0.25, -3.5)).voltage_v
    brain.tick(Sample(0.02, 0.26, 30.0))   # the piston reading is impossible
    first, second = seen
    assert (first.t_s, first.depth_m, first.piston_mm, first.out_of_range) == (0.0, 0.25, -3.5, "")
    assert isinstance(first.state, State) and isinstance(first.holding, bool)
    assert first.depth_rejected == brain.depth_filter.rejected and first.piston_rejected == brain.piston_filter.rejected
    assert first.piston_est_mm is not None and abs(first.piston_est_mm + 3.5) < 1.0
    assert second.piston_mm is None and "piston reading 30.00 mm" in second.out_of_range
    assert second.voltage_v == voltage_after_first
