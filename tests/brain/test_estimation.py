"""The Kalman filters: consistent innovations on simulated data, outliers rejected and counted,
the unrolled update equal to filterpy's."""
import numpy as np
import pytest

from common.model_params import ActuatorParams, BodyParams, SensorParams
from tests.helpers import fly_simulated
from profiler.brain.config import FloatConfig
from profiler.brain.estimation import LinearFilter, depth_design, piston_design


def _hold_mission(seconds: float) -> str:
    return f"name: h\nsegments:\n  - hold: {{depth_m: 2.0, duration_s: {seconds}}}\n"


def fly_hold(plant: dict, seconds: float = 300.0, seed: int = 1):
    flight = fly_simulated(_hold_mission(seconds), {"initial": {"depth_m": 2.0}, **plant}, seed=seed)
    return flight.brain, flight.ticks, flight.truths


def test_unrolled_update_equals_filterpy():
    design = depth_design(BodyParams(), SensorParams(), 0.1, 1e-6, 1e-2)
    ours = LinearFilter(design, gate_sigma=1e9)
    kf = design.kalman_filter()
    x0 = [2.0, 0.01, 1.5]
    ours.initialise(x0)
    kf.x = np.array(x0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        u, z = rng.normal(0, 5), 2.0 + rng.normal(0, 0.01)
        ours.step(z, u)
        kf.predict(u=np.array([u]))
        kf.update_steadystate(np.array([z]))
    assert np.allclose(ours.x, kf.x, rtol=0, atol=1e-12)


def test_depth_innovations_are_consistent_with_the_design():
    """On the identified plant with the configured noise, innovations are zero-mean, have
    the designed variance and are nearly white (the filter's model is right)."""
    brain, ticks, _ = fly_hold({})
    design = brain.depth_filter.design
    z = np.array([t.depth_m for t in ticks[:-1]])
    z_est = np.array([t.depth_est_m for t in ticks[:-1]])
    # Innovation = reading minus prediction; recover it from the posterior: r = (z - x+) / (1 - K0).
    r = (z[1000:] - z_est[1000:]) / (1.0 - design.K[0, 0])
    nis = np.mean((r / design.innovation_std) ** 2)
    assert nis == pytest.approx(1.0, abs=0.1)
    assert abs(np.mean(r)) < 3 * design.innovation_std / np.sqrt(len(r)) * 5
    lag1 = np.corrcoef(r[:-1], r[1:])[0, 1]
    assert abs(lag1) < 0.1
    assert brain.depth_filter.rejected < 5          # Gaussian noise: hardly anything gated


def test_estimates_beat_the_readings():
    _, ticks, truths = fly_hold({})
    z_true = np.array([t.depth_m for t in truths[1000:-1]])
    z_meas = np.array([t.depth_m for t in ticks[1000:-1]])
    z_est = np.array([t.depth_est_m for t in ticks[1000:-1]])
    x_true = np.array([t.piston_mm for t in truths[1000:-1]])
    x_meas = np.array([t.piston_mm for t in ticks[1000:-1]])
    x_est = np.array([t.piston_est_mm for t in ticks[1000:-1]])
    assert np.std(z_est - z_true) < 0.4 * np.std(z_meas - z_true)
    # the hold loop keeps the piston moving a little (tracking.hold_bandwidth_rad_s): a
    # driven piston is followed with the driven process noise, a still one is smoothed more
    assert np.std(x_est - x_true) < 0.4 * np.std(x_meas - x_true)
    # The neutral piston position is found (the plant's is 0).
    assert abs(ticks[-2].integrator_mm) < 0.1


def test_a_spike_is_rejected_and_counted_a_step_is_followed():
    design = piston_design(ActuatorParams(), SensorParams(), 100.0)
    f = LinearFilter(design, gate_sigma=6.0, reacquire_after=25)
    f.initialise([0.0, 0.0])
    rng = np.random.default_rng(2)
    for _ in range(100):
        f.step(rng.normal(0, 0.3), 0.0)
    before = f.x[0]
    est = f.step(20.0, 0.0)  # one wild sample
    assert est.rejected and f.rejected == 1 and abs(f.x[0] - before) < 0.05
    for k in range(40):      # the reading has really moved
        f.step(10.0 + rng.normal(0, 0.3), 0.0)
    assert f.reacquired == 1 and abs(f.x[0] - 10.0) < 1.0


def test_depth_spike_fault_does_not_move_the_estimate():
    brain, ticks, truths = fly_hold({"faults": ({"kind": "depth_spike", "at_s": 100.0, "magnitude_m": 1.0},)},
                                    seconds=150)
    assert brain.depth_filter.rejected >= 1
    k = int(100.0 / 0.02)
    assert abs(ticks[k].depth_m - truths[k].depth_m) > 0.9          # the reading spiked
    assert abs(ticks[k].depth_est_m - truths[k].depth_m) < 0.01     # the estimate did not


def test_the_float_cannot_rise_above_the_surface_in_the_estimate():
    ticks = fly_simulated("name: s\nsegments:\n  - surface: {}\n").ticks
    for tick in ticks:
        assert tick.depth_est_m >= 0.0 and (tick.depth_est_m > 0 or tick.velocity_est_m_s >= 0)
    assert abs(ticks[-1].integrator_mm) < 1e-9  # nothing learnt about x_n at the surface


def _hold(plant_keys: dict, config: FloatConfig, seconds: float = 420.0) -> tuple[np.ndarray, float]:
    """Our controller holding 2 m from rest there: the true depths after 120 s, and the brain's
    load estimate at the end."""
    flight = fly_simulated(_hold_mission(seconds), {**plant_keys, "initial": {"depth_m": 2.0}}, config=config)
    depths = [truth.depth_m for tick, truth in zip(flight.ticks, flight.truths) if tick.t_s >= 120.0]
    return np.array(depths), flight.brain.load_v


def test_the_piston_filter_learns_the_load_the_water_pressure_puts_on_the_piston():
    """Eq. 7: at 2 m the physical plant's pressure slows the piston by K_z z = 0.0311 mm/s per m
    x 2 m, what -0.14 V of K_x = 0.444 mm/s/V would do; the identified plant has no load."""
    # A soft hold loop (the energy-saving tuning) keeps the piston still for long stretches,
    # where the load shows; the default stiff loop keeps it moving both ways, and the load
    # that helps one way and resists the other reads smaller (and matters less: 0.61 mm RMS
    # with the load state, 0.63 mm without).
    soft = {"tracking": {"hold_bandwidth_rad_s": 0.1, "hold_smoothing_s": 2.0, "hold_smoothing_poles": 1}}
    physical, load_physical = _hold({"model": "physical"}, FloatConfig.model_validate(soft))
    _, load_identified = _hold({}, FloatConfig.model_validate(soft))
    assert -0.2 < load_physical < -0.09
    assert abs(load_identified) < 0.02
    # ... and paying it back holds the physical float about twice as well as eq. 9 alone
    without, _ = _hold({"model": "physical"}, FloatConfig.model_validate(
        {**soft, "estimation": {"piston_load_psd_v2_s": 0.0}}))
    rms = lambda z: float(np.sqrt(np.mean((z - 2.0) ** 2)))  # noqa: E731
    assert rms(physical) < 0.6 * rms(without)


def test_the_first_moves_neutral_is_summed_and_taken_one_way_only():
    from profiler.brain.estimation import FirstMoveNeutral
    first, b, seen = FirstMoveNeutral(True, 1.0), 0.0, []
    for step in (1.0, -0.5, 0.2, -2.0, 1.5):  # the filter's updates, a dive (w > 0)
        b = first.fast(b, b + step, 0.05)
        seen.append(round(b, 6))
    # the sum (1, 0.5, 0.7, -1.3, 0.2), never below where it started: noise is not rectified
    assert seen == [1.0, 0.5, 0.7, 0.0, 0.2]
    first.end()  # the first move is over: nothing more at speed
    assert first.fast(0.2, 3.0, 0.05) == 0.2
    # ascending, the sum is taken only as a lighter float; twice the filter's rate
    first = FirstMoveNeutral(True, 2.0)
    assert first.fast(0.0, 0.5, -0.05) == 0.0
    assert first.fast(0.0, -1.0, -0.05) == -1.0  # (0.5 - 1.0) * 2
    # not begun, a slow tick does not end it; off, nothing is learnt at speed
    first = FirstMoveNeutral(True, 1.0)
    first.end()
    assert first.sign is None and first.fast(0.0, 1.0, 0.05) == 1.0
    assert FirstMoveNeutral(False, 1.0).fast(0.0, 1.0, 0.05) == 0.0


def test_the_neutral_is_learnt_as_fast_as_it_is_unknown_and_at_the_designs_rate_once_known():
    from profiler.brain.estimation import NeutralVariance
    design = depth_design(BodyParams(), SensorParams(), 0.0, 1e-6, 1e-2)
    steady = NeutralVariance(design)
    assert [steady.step(True) for _ in range(3)] == pytest.approx([1.0] * 3)  # the design's filter
    # not learning, its variance grows by the random walk's; the next tick that learns weighs more
    for _ in range(500):
        assert steady.step(False) == 0.0
    assert steady.variance_mm2 == pytest.approx(design.P[2, 2] + 500 * design.Q[2, 2])
    assert steady.step(True) > 1.5
    # a float 2 mm off the believed neutral, still at first, its neutral known to 1 mm: its first
    # 2 s teach most of it, the design's gain a small part; the scale falls back towards 1
    fresh = NeutralVariance(design)
    fresh.loosen(1.0)
    ours, theirs = LinearFilter(design, gate_sigma=1e9), LinearFilter(design, gate_sigma=1e9)
    truth = np.array([1.0, 0.0, 2.0])
    for f in (ours, theirs):
        f.initialise([1.0, 0.0, 0.0])
    scales = []
    for _ in range(250):
        truth = design.F @ truth
        b_before = ours.x[2]
        ours.update(float(truth[0]), 0.0)
        scales.append(fresh.step(True))
        ours.x[2] = b_before + scales[-1] * (ours.x[2] - b_before)
        theirs.update(float(truth[0]), 0.0)
    assert ours.x[2] > 1.7 and theirs.x[2] < 1.0, (ours.x[2], theirs.x[2])
    assert scales[0] > 10 and all(a >= b for a, b in zip(scales, scales[1:])) and scales[-1] < 2
    # rebuilt on another body, the variance stays and the steady state is the new design's
    other = depth_design(BodyParams(gain_m_per_s_per_mm=0.03), SensorParams(), 0.0, 1e-6, 1e-2)
    before = fresh.variance_mm2
    fresh.redesign(other)
    assert fresh.variance_mm2 == before
    for _ in range(50 * 600):
        fresh.step(True)
    assert fresh.variance_mm2 == pytest.approx(other.P[2, 2])


def test_a_move_spreads_the_neutral_by_the_drifts_uncertainty_times_its_depth():
    from profiler.brain.estimation import DepthSpread
    spread = DepthSpread(0.5, 0.01)
    assert spread.step(0.0, 0.0) == 0.0  # at rest at the surface
    added = sum(spread.step(0.01 * k, 0.2) for k in range(1, 301))  # down 3 m
    assert added == pytest.approx((0.5 * 3.0) ** 2)  # one error for the move, not one a tick
    assert sum(spread.step(3.0 - 0.01 * k, -0.2) for k in range(1, 101)) == 0.0  # back up 1 m
    assert spread.step(2.0, 0.0) == 0.0  # at rest: x_n at 2 m is learnt there
    assert sum(spread.step(2.0 + 0.01 * k, 0.2) for k in range(1, 101)) == pytest.approx(0.25)


def test_each_tick_teaches_the_neutral_what_it_can():
    from profiler.brain.estimation import NeutralLearning
    design = depth_design(BodyParams(), SensorParams(), 0.0, 1e-6, 1e-2)

    def learning():
        return NeutralLearning(design, 1.0, 0.5, 0.02, 0.01, True, 2.0)
    # a tick that does not tell x_n (the surface, full buoyancy, a stop): nothing
    n = learning()
    assert n.take(0.0, 0.1, 0.0, 0.0, False, False, False) == 0.0
    # slow on a confirmed body: the filter's update, scaled by how little is known yet
    n = learning()
    steady_mm2 = float(design.P[2, 2])  # a neutral known to 1 mm, not to the steady state's 0.27
    assert n.take(0.0, 0.1, 1.0, 0.005, True, True, False) / 0.1 > 0.9 * (1.0 + steady_mm2) / steady_mm2
    # fast, or before the body is confirmed: the design's rate, the variance held where it is
    for w_m_s, drag_known in ((0.1, True), (0.005, False)):
        n = learning()
        n.first_move.end()
        before = n.variance.variance_mm2
        assert n.take(0.0, 0.1, 1.0, w_m_s, True, drag_known, False) == 0.1
        assert n.variance.variance_mm2 == before
    # fast in the first move, the body not known: one way (a dive: only heavier, times 2)
    n = learning()
    assert n.take(0.0, -0.1, 1.0, 0.1, True, False, False) == 0.0
    assert n.take(0.0, 0.3, 1.0, 0.1, True, False, False) == pytest.approx(0.4)  # (-0.1 + 0.3) * 2
