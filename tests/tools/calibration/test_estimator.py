"""The neutral-position estimator (profiler.tools.calibration.estimator): exact on eq. 10 however the
float moves, the drift found at the mean depth, the uncertainty the noise propagated, the line
through several depths."""
import numpy as np
import pytest

from common.model_params import BodyParams, SensorParams
from profiler.brain.config import CalibrateParams
from profiler.tools.calibration.estimator import fit_line, neutral_from_hold
from profiler.tools.calibration.file import CalibrationPoint
from sim.plant import IdentifiedPlant, PlantConfig

QUIET = SensorParams(depth_noise_m=0.0, depth_resolution_m=0.0, piston_noise_mm=0.0)


def eq10_flight(neutral_mm: float, drift_mm_per_m: float = 0.0, seconds: float = 60.0):
    """The identified plant (exact) at 2 m, the piston driven along a slow sine around
    neutral: the float moves by several centimetres, far from a steady state."""
    plant = IdentifiedPlant(PlantConfig.model_validate({
        "neutral_offset_mm": neutral_mm, "neutral_drift_mm_per_m": drift_mm_per_m, "water": {"bottom_m": 50.0},
        "initial": {"depth_m": 2.0, "piston_mm": neutral_mm + 2.0 * drift_mm_per_m}}))
    s = plant.initial_state()
    t, z, x, xn = [0.0], [s.depth_m], [s.piston_mm], [plant.neutral_piston_mm(s)]
    for k in range(1, int(seconds * 50) + 1):
        ref = neutral_mm + 2.0 * drift_mm_per_m + 0.8 * np.sin(0.25 * k * 0.02)
        s = plant.step(s, float(np.clip(15.44 * (ref - s.piston_mm), -14, 14)), 0.02, k * 0.02)
        t.append(s.t_s), z.append(s.depth_m), x.append(s.piston_mm), xn.append(plant.neutral_piston_mm(s))
    return np.array(t), np.array(z), np.array(x), np.array(xn)


def test_the_estimator_is_exact_on_eq10_however_the_float_moves():
    t, z, x, _ = eq10_flight(3.3)
    assert np.ptp(z) > 0.05 and np.ptp(x) > 1.5          # nowhere near a steady state
    exact = CalibrateParams(hover_damping_fraction=1.0)   # the plant is eq. 10, damping and all
    e = neutral_from_hold(t, z, x, BodyParams(), QUIET, exact)
    assert e.neutral_mm == pytest.approx(3.3, abs=2e-3)
    # the mean piston position alone is far off: the inertia and damping terms carry it
    assert abs(e.mean_piston_mm - 3.3) > 10 * abs(e.neutral_mm - 3.3)
    # the default counts half the damping and says how unsure that leaves it
    d = neutral_from_hold(t, z, x, BodyParams(), QUIET, CalibrateParams())
    assert abs(d.neutral_mm - 3.3) <= d.uncertainty_mm
    assert d.model_mm > 0 and d.noise_mm < 1e-3


def test_with_a_drift_it_finds_the_neutral_position_at_the_mean_depth():
    t, z, x, xn = eq10_flight(-2.0, drift_mm_per_m=0.5)
    e = neutral_from_hold(t, z, x, BodyParams(), QUIET, CalibrateParams(hover_damping_fraction=1.0))
    assert e.neutral_mm == pytest.approx(-2.0 + 0.5 * e.depth_m, abs=2e-3)


def test_the_uncertainty_is_the_noise_propagated_and_shrinks_with_the_window():
    rng = np.random.default_rng(7)
    n = 50 * 120
    t = np.arange(n) * 0.02
    z = 2.0 + 0.002 * rng.standard_normal(n)
    x = 1.25 + 0.3 * rng.standard_normal(n)
    sensors = SensorParams()
    us, errs = [], []
    for seconds in (20, 60, 120):
        m = t <= seconds
        e = neutral_from_hold(t[m], z[m], x[m], BodyParams(), sensors, CalibrateParams())
        us.append(e.uncertainty_mm)
        errs.append(e.neutral_mm - 1.25)
        # the sin² window's noise gain: sigma sqrt(3 / (2 N)) for N samples
        assert e.noise_mm == pytest.approx(0.3 * np.sqrt(3.0 / (2 * m.sum())), rel=0.15)
    assert us[0] > us[1] > us[2]
    assert all(abs(err) < 3 * u for err, u in zip(errs, us))


def test_the_line_through_several_depths_and_one_depth_keeps_the_prior_slope():
    pts = [CalibrationPoint(depth_m=z, neutral_piston_mm=1.0 + 0.4 * z, uncertainty_mm=0.02, hold_s=30,
                            window_s=25) for z in (1.0, 2.5, 4.0)]
    n, slope, u, u_slope = fit_line(pts, 1.0, 0.0)
    assert (n, slope) == (pytest.approx(1.4), pytest.approx(0.4))
    assert 0 < u < 0.02 and 0 < u_slope < 0.02
    n1, slope1, u1, _ = fit_line(pts[1:2], 2.0, 0.3)
    assert (n1, slope1, u1) == (pytest.approx(2.0 - 0.15), 0.3, pytest.approx(0.02))
