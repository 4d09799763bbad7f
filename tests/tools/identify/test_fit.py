"""The output-error fit (profiler.tools.identify.fit): exact on noise-free data, honest on noisy, and
the velocity output fits the same model less precisely."""
from __future__ import annotations

import numpy as np
import pytest

from profiler.tools import identify as ident
from profiler.tools.identify.fit import PRESSURE_MIN_DEPTH_SPAN_M, depth_span_m, fit_model
from tests.tools.identify.test_identification import K_B, fit


def synthetic(experiment: str, noise: float, seed: int = 1) -> list[ident.Trial]:
    """Trials simulated by the model itself: a check of the fit, not of the missions."""
    rng = np.random.default_rng(seed)
    h = 0.02
    trials = []
    for i, amp in enumerate((5.0, -7.0, 10.0, -12.0)):
        n = 1500
        t = h * np.arange(n)
        if experiment == ident.ACTUATOR:
            u = np.where((t > 1.0) & (t < 20.0), amp, 0.0)
            y, _ = ident.held_response(u, h, 0.11)
            x, z = 3.0 + 0.5 * y, np.full(n, 1.0 + i)
            out_x, out_z = x + noise * rng.standard_normal(n), z
            volts = u
        else:
            x = np.where(t > 1.0, amp, 0.0) + 1.5
            y, _ = ident.ramp_response(x - 1.5, h, 8.0)
            z = 2.0 - 0.02 * y
            out_x, out_z, volts = x, z + noise * rng.standard_normal(n), np.zeros(n)
        trials.append(ident.Trial("syn", i, i, experiment, f"syn {i}", {}, t, volts, out_x, out_z))
    return trials


@pytest.mark.parametrize("experiment, truth", [
    (ident.ACTUATOR, (0.5, 0.11, None)), (ident.BODY, (0.02, 8.0, 1.5))])
def test_the_output_error_fit_is_exact_on_noise_free_data_and_honest_on_noisy(experiment, truth):
    m = ident.fit_model(experiment, synthetic(experiment, 0.0))
    assert m.gain.value == pytest.approx(truth[0], rel=1e-6)
    assert m.time_constant.value == pytest.approx(truth[1], rel=1e-5)
    if truth[2] is not None:
        assert m.neutral.value == pytest.approx(truth[2], abs=1e-6)
    noisy = ident.fit_model(experiment, synthetic(experiment, 0.3 if experiment == ident.ACTUATOR else 0.002))
    for e, true in ((noisy.gain, truth[0]), (noisy.time_constant, truth[1])):
        assert abs(e.value - true) < e.ci95_max and e.ci95 > 0


def test_velocity_output_fits_the_same_model_less_precisely(default_fit, default_logs):
    v = fit(*default_logs, output="velocity")
    assert v.body.gain.value == pytest.approx(K_B, rel=0.03)
    assert v.body.time_constant.ci95_max > 3 * default_fit.body.time_constant.ci95_max
    assert v.actuator.time_constant.ci95_max > 3 * default_fit.actuator.time_constant.ci95_max


def test_the_depth_span_decides_the_pressure_term_and_bad_requests_are_refused():
    trials = synthetic(ident.ACTUATOR, 0.0)  # at 1, 2, 3 and 4 m
    assert depth_span_m(trials) == pytest.approx(3.0) and depth_span_m([]) == 0.0
    assert depth_span_m(trials) >= PRESSURE_MIN_DEPTH_SPAN_M
    assert fit_model(ident.ACTUATOR, trials).pressure is not None
    assert fit_model(ident.ACTUATOR, trials[:1]).pressure is None  # one depth: no pressure term
    with pytest.raises(ValueError, match="no trials to fit"):
        fit_model(ident.BODY, [])
    with pytest.raises(ValueError, match="output must be"):
        fit_model(ident.BODY, trials, output="acceleration")
