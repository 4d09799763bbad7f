"""The brain's linear model (profiler.brain.model): eq. 9 and 10 in continuous time, its exact
discretisation, its rest states, and the filters' views of it in their own state orders."""
import numpy as np
import pytest
from scipy.linalg import expm
from scipy.signal import cont2discrete

from common.model_params import ActuatorParams, BodyParams, SensorParams
from profiler.brain.estimation import DEPTH_STATES, PISTON_STATES, depth_design, piston_design
from profiler.brain.model import STATES, V, W, X, Z, LinearModel, actuator_rates, body_rates, discretise

ACTUATOR = ActuatorParams(gain_mm_per_s_per_v=0.5, time_constant_s=0.12)
BODY = BodyParams(gain_m_per_s_per_mm=0.02, time_constant_s=8.0)
MODEL = LinearModel(ACTUATOR, BODY, neutral_mm=3.0, drift_mm_per_m=0.4)


def test_the_states_are_named_in_their_order():
    assert (V, X, W, Z) == (0, 1, 2, 3)
    assert STATES[X] == "piston_mm" and STATES[Z] == "depth_m"


def test_the_continuous_model_is_eq_9_and_10():
    a, b, c = MODEL.continuous()
    s = np.array([1.5, 4.0, 0.03, 2.0])  # v mm/s, x mm, w m/s, z m
    u = 6.0
    ds = a @ s + b * u + c
    kx, tx = ACTUATOR.gain_mm_per_s_per_v, ACTUATOR.time_constant_s
    kb, tb = BODY.gain_m_per_s_per_mm, BODY.time_constant_s
    x_n = 3.0 + 0.4 * 2.0
    assert ds[V] == pytest.approx((kx * u - 1.5) / tx)        # tau_x v' + v = K_x u
    assert ds[X] == pytest.approx(1.5)
    assert ds[W] == pytest.approx((-kb * (4.0 - x_n) - 0.03) / tb)  # tau_b w' + w = -K_b (x - x_n)
    assert ds[Z] == pytest.approx(0.03)


def test_each_part_has_only_its_own_rows():
    a_act, b = actuator_rates(ACTUATOR)
    a_body, c = body_rates(BODY, 3.0, 0.4)
    assert not a_act[[W, Z]].any() and not b[[W, Z]].any()
    assert not a_body[[V, X]].any() and not c[[V, X]].any()
    assert not a_act[:, [W, Z]].any()  # the actuator does not feel the body
    # c is linear in the neutral position: body_rates(body, 1.0) is 1 mm's push
    assert body_rates(BODY, 3.0)[1] == pytest.approx(3.0 * body_rates(BODY, 1.0)[1], rel=1e-15)


@pytest.mark.parametrize("dt_s", [0.02, 0.1, 0.5])
def test_the_discretisation_is_scipys_zero_order_hold(dt_s):
    a, b, c = MODEL.continuous()
    f, g, h = MODEL.discrete(dt_s)
    # c as a second input held at 1
    fd, gd, *_ = cont2discrete((a, np.column_stack([b, c]), np.eye(4), np.zeros((4, 2))), dt_s, method="zoh")
    np.testing.assert_allclose(f, fd, rtol=0, atol=1e-12)
    np.testing.assert_allclose(g, gd[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(h, gd[:, 1], rtol=0, atol=1e-12)


def test_the_discrete_step_agrees_with_the_matrix_exponential_over_many_steps():
    a, b, c = MODEL.continuous()
    f, g, h = MODEL.discrete(0.02)
    aug = np.zeros((6, 6))
    aug[:4, :4], aug[:4, 4], aug[:4, 5] = a, b, c
    s = np.array([0.0, 1.0, 0.0, 1.0])
    for _ in range(500):
        s = f @ s + g * 2.0 + h
    expected = expm(aug * 10.0) @ np.array([0.0, 1.0, 0.0, 1.0, 2.0, 1.0])
    np.testing.assert_allclose(s, expected[:4], rtol=1e-9, atol=1e-9)


def test_the_discretisation_is_cached_per_step():
    assert MODEL.discrete(0.02) is MODEL.discrete(0.02 + 1e-15)


@pytest.mark.parametrize("depth_m", [0.0, 1.7, 30.0])
def test_rest_is_a_steady_state(depth_m):
    rest = MODEL.rest(depth_m)
    assert rest[X] == pytest.approx(3.0 + 0.4 * depth_m) and rest[Z] == depth_m
    a, b, c = MODEL.continuous()
    np.testing.assert_allclose(a @ rest + c, 0.0, atol=1e-15)
    f, g, h = MODEL.discrete(0.1)
    np.testing.assert_allclose(f @ rest + h, rest, rtol=0, atol=1e-12)


def test_van_loans_noise_covariance_matches_the_integral():
    """Q = integral over the step of e^(A t) G q G' e^(A' t) dt, by the trapezoid rule."""
    a, b, _ = LinearModel(ACTUATOR, BODY).continuous()
    g = np.zeros((4, 1))
    g[V] = 1.0
    q = np.array([[2.0]])
    dt_s = 0.05
    d = discretise(a, b[:, None], np.zeros(4), dt_s, g, q)
    ts = np.linspace(0.0, dt_s, 2001)
    terms = [expm(a * t) @ g @ q @ g.T @ expm(a * t).T for t in ts]
    integral = np.trapezoid(terms, ts, axis=0)
    np.testing.assert_allclose(d.Q, integral, rtol=1e-6, atol=1e-15)
    assert np.array_equal(d.Q, d.Q.T)
    assert discretise(a, b[:, None], np.zeros(4), dt_s).Q is None


def test_the_piston_filter_is_the_actuator_in_its_own_order():
    """The piston filter's states (x, v) are the model's (X, V), permuted."""
    assert PISTON_STATES == (X, V)
    design = piston_design(ACTUATOR, SensorParams(), 10.0)
    f, g, _ = LinearModel(ACTUATOR, BODY).discrete(SensorParams().dt_s)
    idx = list(PISTON_STATES)
    np.testing.assert_allclose(design.F, f[np.ix_(idx, idx)], rtol=0, atol=1e-14)
    np.testing.assert_allclose(design.B[:, 0], g[idx], rtol=0, atol=1e-14)


def test_the_load_state_is_a_voltage_added_to_the_command():
    design = piston_design(ACTUATOR, SensorParams(), 10.0, load_psd_v2_s=1e-6)
    assert design.F.shape == (3, 3)
    np.testing.assert_allclose(design.F[:2, 2], design.B[:2, 0], rtol=1e-12)
    assert design.F[2, 2] == 1.0


def test_the_depth_filter_is_the_body_in_its_own_order_with_the_neutral_as_a_state():
    """The depth filter's states (z, w, b) are the model's (Z, W) and x_n at the surface; its
    input is the piston position. With the piston held at x from rest, it predicts what the
    whole model does with the piston coasting at that position."""
    assert DEPTH_STATES == (Z, W)
    sensors = SensorParams()
    design = depth_design(BODY, sensors, 0.4, 1e-6, 1e-2)
    # The whole model with the actuator's rows zeroed: the piston stays at x, a held input.
    a, _, c = LinearModel(ACTUATOR, BODY, neutral_mm=3.0, drift_mm_per_m=0.4).continuous()
    a[[V, X]] = 0.0
    aug = np.zeros((5, 5))
    aug[:4, :4], aug[:4, 4] = a, c
    s0 = np.array([0.0, 5.0, 0.01, 2.0, 1.0])
    after = expm(aug * sensors.dt_s) @ s0
    pred = design.F @ np.array([2.0, 0.01, 3.0]) + design.B[:, 0] * 5.0
    np.testing.assert_allclose(pred[:2], after[[Z, W]], rtol=0, atol=1e-14)
    assert pred[2] == 3.0
