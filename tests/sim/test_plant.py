"""The identified plant (eq. 9, 10) against analytic responses, its contacts, faults and the
plant file's validation."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from sim.plant import IdentifiedPlant, make_plant
from sim.plant_file import PlantConfig
from sim.state import PlantState

from tests.helpers import DT, run_plant

K_X, TAU_X = 0.444, 0.09      # eq. 9
K_B, TAU_B = 0.0156, 10.1     # eq. 10


def plant(**keys) -> IdentifiedPlant:
    return IdentifiedPlant(PlantConfig.model_validate(keys))


def piston_x(t, x0, u):
    """Piston position from rest under a held voltage (eq. 9), mm."""
    return x0 + K_X * u * (t - TAU_X * (1.0 - math.exp(-t / TAU_X)))


def piston_v(t, u):
    return K_X * u * (1.0 - math.exp(-t / TAU_X))


def body_z(t, z0, dx):
    """Depth from rest under a held piston offset dx = x - x_n (eq. 10), m."""
    return z0 - K_B * dx * (t - TAU_B * (1.0 - math.exp(-t / TAU_B)))


def body_w(t, dx):
    return -K_B * dx * (1.0 - math.exp(-t / TAU_B))


def close(a, b, rel=1e-9, scale=1.0):
    return abs(a - b) <= rel * max(abs(b), scale)


# --------------------------------------------------------------------------- free responses

def test_defaults_are_the_papers_float():
    c = PlantConfig()
    assert c.model == "identified"
    assert (c.actuator.gain_mm_per_s_per_v, c.actuator.time_constant_s) == (K_X, TAU_X)
    assert (c.body.gain_m_per_s_per_mm, c.body.time_constant_s) == (K_B, TAU_B)
    assert c.actuator.travel_mm == (-25.0, 25.0) and c.actuator.max_voltage_v == 14.0
    assert c.water.bottom_m == 5.0 and c.initial.depth_m == 0.0 and c.initial.piston_mm == 0.0
    assert c.faults == ()
    s = IdentifiedPlant(c).initial_state()
    assert s.modes == ("free", "surface") and s.t_s == 0.0 and s.depth_m == 0.0


def test_piston_voltage_step_matches_eq9():
    p = plant(initial={"depth_m": 2.5, "piston_mm": -10.0})
    s = p.initial_state()
    for k, s in enumerate(run_plant(p, s, 5.0, 100), start=1):
        t = k * DT
        assert close(s.piston_mm, piston_x(t, -10.0, 5.0), scale=1.0)
        assert close(s.piston_velocity_mm_s, piston_v(t, 5.0), scale=1.0)
    assert s.modes[0] == "free"


def test_body_response_to_held_piston_offset_matches_eq10():
    # x held at 3 mm (at rest with 0 V the piston does not move), x_n = 1 mm: dx = 2 mm.
    p = plant(neutral_offset_mm=1.0, initial={"depth_m": 2.5, "piston_mm": 3.0})
    s = p.initial_state()
    for k, s in enumerate(run_plant(p, s, 0.0, 500), start=1):
        t = k * DT
        assert s.piston_mm == 3.0
        assert close(s.depth_m, body_z(t, 2.5, 2.0))
        assert close(s.velocity_m_s, body_w(t, 2.0), scale=0.01)
    assert s.depth_m < 2.5  # piston out of neutral: rises


def test_exact_integration_independent_of_step():
    p = plant(initial={"depth_m": 1.0, "piston_mm": 20.0})
    rng = np.random.default_rng(1)
    voltages = rng.uniform(-14.0, 14.0, 600)
    voltages[100:200] = 14.0     # into the high stop
    a = b = p.initial_state()
    for u in voltages:
        a = p.step(a, u, DT)
        b = p.step(p.step(b, u, DT / 2), u, DT / 2)
    assert a.modes == b.modes
    for name in ("piston_velocity_mm_s", "piston_mm", "velocity_m_s", "depth_m"):
        assert abs(getattr(a, name) - getattr(b, name)) < 1e-8, name
    assert abs(a.t_s - b.t_s) < 1e-9


def test_one_long_step_equals_many_short_ones():
    p = plant(initial={"depth_m": 2.0, "piston_mm": 0.0})
    s = p.initial_state()
    many = run_plant(p, s, 3.0, 250)[-1]
    one = p.step(s, 3.0, 5.0)
    assert close(one.piston_mm, many.piston_mm) and close(one.depth_m, many.depth_m)
    assert close(one.velocity_m_s, many.velocity_m_s, scale=0.01)


def test_several_events_in_one_step():
    # Leaves the surface as x crosses x_n = 0, then hits the low stop, all inside one step.
    p = plant(initial={"depth_m": 0.0, "piston_mm": 20.0})
    s0 = p.initial_state()
    assert s0.modes == ("free", "surface")
    many = run_plant(p, s0, -14.0, 1000)[-1]
    one = p.step(s0, -14.0, 20.0)
    assert one.modes == many.modes == ("low", "free")
    assert one.piston_mm == many.piston_mm == -25.0
    assert abs(one.depth_m - many.depth_m) < 1e-9 and one.depth_m > 0.3
    assert abs(one.velocity_m_s - many.velocity_m_s) < 1e-10


def test_fast_path_matches_matrix_exponential():
    from scipy.linalg import expm
    p = plant(neutral_offset_mm=0.7, neutral_drift_mm_per_m=0.2)
    s = PlantState(0.0, 1.3, 4.0, -0.02, 2.0, 0.0, ("free", "free"))
    a = p._a_matrix("free", "free", 0.0)
    expected = expm(a * DT) @ np.array([1.3, 4.0, -0.02, 2.0, 0.0, 7.0, 1.0])
    got = p.step(s, 7.0, DT)
    assert np.allclose([got.piston_velocity_mm_s, got.piston_mm, got.velocity_m_s, got.depth_m],
                       expected[:4], rtol=1e-13, atol=1e-15)


# --------------------------------------------------------------------------- end stops

def test_piston_stops_exactly_at_high_stop_at_the_analytic_time():
    p = plant(initial={"depth_m": 2.5, "piston_mm": 0.0})
    s0 = p.initial_state()
    t_hit = brentq(lambda t: piston_x(t, 0.0, 14.0) - 25.0, 1.0, 10.0, xtol=1e-14)
    before = p.step(s0, 14.0, t_hit - 1e-7)
    after = p.step(s0, 14.0, t_hit + 1e-7)
    assert before.modes[0] == "free" and before.piston_mm < 25.0
    assert after.modes[0] == "high" and after.piston_mm == 25.0 and after.piston_velocity_mm_s == 0.0
    # Stepping at 50 Hz: at the stop from the step containing t_hit on, and it stays.
    states = run_plant(p, s0, 14.0, 400)
    k_hit = math.ceil(t_hit / DT)
    assert states[k_hit - 2].modes[0] == "free" and states[k_hit - 2].piston_mm < 25.0
    assert all(st.piston_mm == 25.0 and st.piston_velocity_mm_s == 0.0 and st.modes[0] == "high"
               for st in states[k_hit - 1:])
    assert max(st.piston_mm for st in states) == 25.0
    # Zero volts holds it; a reverse voltage leaves the stop from rest (eq. 9 again).
    held = run_plant(p, states[-1], 0.0, 10)[-1]
    assert held.piston_mm == 25.0 and held.modes[0] == "high"
    t0 = held.t_s
    for st in run_plant(p, held, -5.0, 50):
        assert st.modes[0] == "free"
        assert close(st.piston_mm, piston_x(st.t_s - t0, 25.0, -5.0))


def test_piston_low_stop():
    p = plant(initial={"depth_m": 2.5, "piston_mm": -24.0})
    s0 = p.initial_state()
    t_hit = brentq(lambda t: piston_x(t, -24.0, -10.0) + 25.0, 0.01, 10.0, xtol=1e-14)
    assert p.step(s0, -10.0, t_hit - 1e-7).modes[0] == "free"
    after = p.step(s0, -10.0, t_hit + 1e-7)
    assert after.modes[0] == "low" and after.piston_mm == -25.0
    states = run_plant(p, s0, -10.0, 100)
    assert min(st.piston_mm for st in states) == -25.0
    assert p.step(states[-1], 1.0, DT).piston_mm > -25.0


def test_piston_hitting_a_stop_with_the_voltage_already_reversed_bounces_off_from_rest():
    p = plant(initial={"depth_m": 2.5, "piston_mm": 24.9})
    s = PlantState(0.0, 6.0, 24.9, 0.0, 2.5, 0.0, ("free", "free"))
    s = p.step(s, -14.0, 0.1)   # the momentum still carries it to the stop first
    assert s.modes[0] == "free" and s.piston_mm < 25.0 and s.piston_velocity_mm_s < 0.0


def test_starting_at_a_stop():
    p = plant(initial={"depth_m": 2.5, "piston_mm": 25.0})
    s = p.initial_state()
    assert s.modes[0] == "high"
    assert p.step(s, 14.0, DT).piston_mm == 25.0
    assert p.step(s, -14.0, DT).piston_mm < 25.0


# --------------------------------------------------------------------------- surface, bottom

def test_float_rises_to_the_surface_and_stays_then_leaves_when_heavy():
    p = plant(initial={"depth_m": 1.0, "piston_mm": 10.0})
    s0 = p.initial_state()
    assert s0.modes == ("free", "free")
    t_hit = brentq(lambda t: body_z(t, 1.0, 10.0), 1.0, 100.0, xtol=1e-13)
    assert p.step(s0, 0.0, t_hit - 1e-6).modes[1] == "free"
    top = p.step(s0, 0.0, t_hit + 1e-6)
    assert top.modes[1] == "surface" and top.depth_m == 0.0 and top.velocity_m_s == 0.0
    states = run_plant(p, s0, 0.0, 3000)   # 60 s
    assert min(st.depth_m for st in states) == 0.0
    assert all(st.depth_m == 0.0 and st.velocity_m_s == 0.0 for st in states if st.t_s > t_hit + DT)
    rest = states[-1]
    assert rest.modes == ("free", "surface")
    # Pull the piston in: it stays up while x >= x_n(0) = 0 and leaves as x crosses 0.
    t_cross = brentq(lambda t: piston_x(t, 10.0, -14.0), 0.01, 10.0, xtol=1e-14)
    assert p.step(rest, -14.0, t_cross - 1e-7).modes[1] == "surface"
    left = p.step(rest, -14.0, t_cross + 1e-6)
    assert left.modes[1] == "free" and left.depth_m >= 0.0
    sinking = run_plant(p, rest, -14.0, 1000)
    assert all(st.depth_m >= 0.0 for st in sinking)
    assert sinking[-1].depth_m > 0.1 and sinking[-1].velocity_m_s > 0.0


def test_float_sinks_to_the_bottom_and_rests_then_leaves_when_buoyant():
    p = plant(water={"bottom_m": 5.0}, initial={"depth_m": 4.0, "piston_mm": -10.0})
    s0 = p.initial_state()
    t_hit = brentq(lambda t: body_z(t, 4.0, -10.0) - 5.0, 1.0, 100.0, xtol=1e-13)
    assert p.step(s0, 0.0, t_hit - 1e-6).modes[1] == "free"
    down = p.step(s0, 0.0, t_hit + 1e-6)
    assert down.modes[1] == "bottom" and down.depth_m == 5.0 and down.velocity_m_s == 0.0
    states = run_plant(p, s0, 0.0, 2000)
    assert max(st.depth_m for st in states) == 5.0 and states[-1].modes[1] == "bottom"
    t_cross = brentq(lambda t: piston_x(t, -10.0, 14.0), 0.01, 10.0, xtol=1e-14)
    assert p.step(states[-1], 14.0, t_cross - 1e-7).modes[1] == "bottom"
    assert p.step(states[-1], 14.0, t_cross + 1e-6).modes[1] == "free"
    rising = run_plant(p, states[-1], 14.0, 500)
    assert rising[-1].depth_m < 5.0 and rising[-1].velocity_m_s < 0.0


def test_heavy_at_the_surface_starts_free_and_sinks():
    p = plant(neutral_offset_mm=2.0, initial={"depth_m": 0.0, "piston_mm": 1.0})
    s = p.initial_state()
    assert s.modes[1] == "free"
    s = run_plant(p, s, 0.0, 500)[-1]
    assert close(s.depth_m, body_z(10.0, 0.0, -1.0))


@pytest.mark.parametrize("model", ["identified", "physical"])
def test_rising_float_with_momentum_but_heavy_at_the_surface_does_not_stick(model):
    p = make_plant(PlantConfig.model_validate({"model": model}))
    s = PlantState(0.0, 0.0, -1.0, -0.05, 0.001, 0.0, ("free", "free"))
    states = run_plant(p, s, 0.0, 500)
    assert all(st.depth_m >= 0.0 for st in states)
    assert states[-1].depth_m > 0.01 and states[-1].modes[1] == "free"


# --------------------------------------------------------------------------- neutral position

def test_neutral_offset_and_drift():
    p = plant(neutral_offset_mm=1.5, neutral_drift_mm_per_m=0.4)
    s = PlantState(0.0, 0.0, 0.0, 0.0, 2.0, 0.25, ("free", "free"))
    assert p.neutral_piston_mm(s) == pytest.approx(1.5 + 0.8 + 0.25)
    # Exactly neutral at 2 m: stays put.
    eq = PlantState(0.0, 0.0, 2.3, 0.0, 2.0, 0.0, ("free", "free"))
    s = run_plant(p, eq, 0.0, 500)[-1]
    assert abs(s.depth_m - 2.0) < 1e-12 and abs(s.velocity_m_s) < 1e-14
    # Positive feedback (a sinking float loses buoyancy): 1 cm deeper, it keeps sinking.
    s = run_plant(p, PlantState(0.0, 0.0, 2.3, 0.0, 2.01, 0.0, ("free", "free")), 0.0, 1500)[-1]
    assert s.depth_m > 2.011 and s.velocity_m_s > 5e-5


def test_drift_matches_an_independent_integration():
    d, off, x = 0.5, 0.3, 1.0
    p = plant(neutral_offset_mm=off, neutral_drift_mm_per_m=d,
              initial={"depth_m": 2.0, "piston_mm": x})
    s = run_plant(p, p.initial_state(), 0.0, 1000)[-1]
    sol = solve_ivp(lambda t, y: [(-y[0] - K_B * (x - off - d * y[1])) / TAU_B, y[0]],
                    (0.0, 20.0), [0.0, 2.0], rtol=1e-12, atol=1e-14, method="DOP853")
    assert close(s.depth_m, sol.y[1, -1], rel=1e-8)
    assert close(s.velocity_m_s, sol.y[0, -1], rel=1e-8, scale=0.01)


# --------------------------------------------------------------------------- voltage

def test_voltage_is_clamped():
    p = plant(initial={"depth_m": 2.5})
    s = p.initial_state()
    assert p.step(s, 100.0, DT) == p.step(s, 14.0, DT)
    assert p.step(s, -1e9, DT) == p.step(s, -14.0, DT)
    assert p.step(s, math.inf, DT) == p.step(s, 14.0, DT)


def test_nan_voltage_and_bad_dt_are_errors():
    p = plant()
    s = p.initial_state()
    with pytest.raises(ValueError, match="nan"):
        p.step(s, math.nan, DT)
    with pytest.raises(ValueError, match="dt_s"):
        p.step(s, 1.0, -0.01)


def test_step_stamps_the_given_end_time():
    p = plant()
    s = p.step(p.initial_state(), 0.0, DT, t_s=1234 * DT)
    assert s.t_s == 1234 * DT


# --------------------------------------------------------------------------- plant faults

def test_piston_stall_holds_the_piston_then_releases_it():
    p = plant(initial={"depth_m": 2.5}, faults=({"kind": "piston_stall", "at_s": 1.01, "duration_s": 1.0},))
    s = p.initial_state()
    states = [s]
    for k in range(1, 201):
        s = p.step(s, 5.0, DT, t_s=k * DT)
        states.append(s)
    x_stall = piston_x(1.01, 0.0, 5.0)   # the stall starts inside the step [1.00, 1.02]
    for k, st in enumerate(states):
        t = k * DT
        if t < 1.0 + 1e-9:
            assert close(st.piston_mm, piston_x(t, 0.0, 5.0))
        elif t < 2.01 - 1e-9:
            assert st.modes[0] == "stalled" and st.piston_velocity_mm_s == 0.0
            assert close(st.piston_mm, x_stall)
        else:
            assert st.modes[0] == "free"
            assert close(st.piston_mm, piston_x(t - 2.01, x_stall, 5.0))


def test_permanent_stall_from_the_start():
    p = plant(faults=({"kind": "piston_stall", "at_s": 0.0},))
    s = p.initial_state()
    assert s.modes[0] == "stalled"
    assert run_plant(p, s, 14.0, 100)[-1].piston_mm == 0.0


def test_leak_makes_the_neutral_position_creep_out_and_the_float_sink():
    rate = 0.6   # mm/min = 0.01 mm/s
    p = plant(initial={"depth_m": 2.0}, faults=({"kind": "leak", "at_s": 10.0, "rate_mm_per_min": rate},))
    s = p.initial_state()
    for k in range(1, 1501):
        s = p.step(s, 0.0, DT, t_s=k * DT)
        t = k * DT
        r = rate / 60.0
        tl = max(0.0, t - 10.0)
        assert close(s.leak_offset_mm, r * tl, scale=1e-3)
        assert close(p.neutral_piston_mm(s), r * tl, scale=1e-3)
        # x = 0 held, x_n = r tl: tau_b dw/dt + w = K_b r tl, a ramp input (eq. 10).
        assert close(s.velocity_m_s, K_B * r * (tl - TAU_B * (1 - math.exp(-tl / TAU_B))), scale=1e-3)
    assert s.depth_m > 2.0


def test_leak_pulls_a_floating_float_off_the_surface():
    p = plant(initial={"piston_mm": 0.05}, faults=({"kind": "leak", "at_s": 0.0, "rate_mm_per_min": 0.6},))
    s0 = p.initial_state()
    assert s0.modes[1] == "surface"
    assert p.step(s0, 0.0, 5.0 - 1e-6).modes[1] == "surface"   # x_n reaches 0.05 mm at 5 s
    assert p.step(s0, 0.0, 5.0 + 1e-6).modes[1] == "free"


# --------------------------------------------------------------------------- validation
