"""The first-order models (profiler.tools.identify.models): the responses are the exact solutions."""
from __future__ import annotations

import math

import numpy as np
import pytest

from profiler.tools import identify as ident
from profiler.tools.identify import models
from profiler.tools.identify.models import centred_velocity, fill, free_response


def test_responses_are_the_exact_first_order_solutions():
    h, tau, n = 0.02, 0.09, 200
    t = h * np.arange(n)
    u = np.where(t >= 0.5, 2.0, 0.0)   # u held: steps at a sample
    y, v = ident.held_response(u, h, tau)
    s = np.maximum(t - 0.5, 0.0)
    assert np.allclose(v, 2.0 * (1 - np.exp(-s / tau)), atol=1e-12)
    assert np.allclose(y, 2.0 * (s - tau * (1 - np.exp(-s / tau))), atol=1e-12)
    # a ramp input (first-order hold), tau w' + w = r with r = t: w = t - tau (1 - e^(-t/tau))
    tau_b = 10.0
    y, w = ident.ramp_response(t, h, tau_b)
    assert np.allclose(w, t - tau_b * (1 - np.exp(-t / tau_b)), atol=1e-12)
    assert np.allclose(y, t ** 2 / 2 - tau_b * t + tau_b ** 2 * (1 - np.exp(-t / tau_b)), atol=1e-12)
    assert ident.fit_pct(y, y) == 100.0 and ident.fit_pct(y, np.full(n, y.mean())) == pytest.approx(0.0)


def test_missing_inputs_are_interpolated_and_held_at_the_ends():
    assert np.array_equal(fill(np.array([1.0, 2.0])), [1.0, 2.0])
    assert np.allclose(fill(np.array([np.nan, 1.0, np.nan, 3.0, np.nan])), [1.0, 1.0, 2.0, 3.0, 3.0])


def test_the_free_response_and_the_centred_velocity():
    y, v = free_response(4, 0.1, 1.0)
    e = math.exp(-0.1)
    assert np.allclose(v, [1.0, e, e * e, e ** 3]) and np.allclose(y, 1.0 - v)
    t = np.arange(5) * 0.5
    assert np.allclose(centred_velocity(t, 3.0 * t)[1:-1], 3.0)
    assert np.isnan(centred_velocity(t, 3.0 * t)[[0, -1]]).all()


def test_the_fit_measure_is_100_for_a_perfect_model_and_0_for_the_mean():
    y = np.array([0.0, 1.0, 2.0, np.nan])
    assert models.fit_pct(y, y) == 100.0
    assert models.fit_pct(y, np.full(4, 1.0)) == 0.0
    assert math.isnan(models.fit_pct(np.ones(3), np.ones(3)))  # nothing to explain
