"""The physical plant (eq. 3, 4): integration accuracy, analytic responses, its closeness to the
identified model over the paper's experiments, contacts, faults and the plant file's keys."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from sim.physical import G_M_S2, PhysicalPlant
from sim.plant import IdentifiedPlant, make_plant
from sim.plant_file import PlantConfig
from sim.simhal import SimHal
from sim.state import PlantState

from tests.helpers import DT, run_plant

K_X, TAU_X = 0.444, 0.09      # eq. 9
K_B, TAU_B = 0.0156, 10.1     # eq. 10


def config(**keys) -> PlantConfig:
    return PlantConfig.model_validate({"model": "physical", **keys})


def plant(**keys) -> PhysicalPlant:
    return PhysicalPlant(config(**keys))


def free(t_s: float, v_mm_s: float, x_mm: float, w_m_s: float, z_m: float) -> PlantState:
    return PlantState(t_s, v_mm_s, x_mm, w_m_s, z_m, 0.0, ("free", "free"))


def sine_tracking(p, n: int, amplitude_mm: float = 15.0, period_s: float = 20.0) -> list[float]:
    """Voltages of the paper's inner loop (15.44 V/mm) tracking a piston sine on plant p."""
    s, out = p.initial_state(), []
    for k in range(n):
        x_ref = amplitude_mm * math.sin(2 * math.pi * k * DT / period_s)
        u = min(max(15.44 * (x_ref - s.piston_mm), -14.0), 14.0)
        out.append(u)
        s = p.step(s, u, DT, (k + 1) * DT)
    return out


DEEP = {"water": {"bottom_m": 1000.0}, "initial": {"depth_m": 20.0}}


# --------------------------------------------------------------------------- parameters


# --------------------------------------------------------------------------- integration

def test_halving_the_internal_step_changes_nothing_visible():
    c = config(**DEEP)
    coarse, fine = PhysicalPlant(c), PhysicalPlant(c, max_substep_s=DT / 2)
    voltages = sine_tracking(coarse, 3000)          # 60 s
    a = b = coarse.initial_state()
    worst_m = 0.0
    for k, u in enumerate(voltages, start=1):
        a, b = coarse.step(a, u, DT, k * DT), fine.step(b, u, DT, k * DT)
        worst_m = max(worst_m, abs(a.depth_m - b.depth_m), 1e-3 * abs(a.piston_mm - b.piston_mm))
    assert a.modes == b.modes == ("free", "free")
    assert worst_m < 1e-8                            # about 3e-10 m


def test_matches_an_independent_integration_of_eq3_and_eq4():
    c = config(**DEEP)
    p = PhysicalPlant(c)
    q = c.physical
    damping, k_vol = q.damping_n_s_per_m, 1e3 * q.volume_gain_n_per_mm

    def rhs(t, y, u):
        v, x, w, z = y
        return [(q.motor_force_gain_n_per_v * u - damping * v - q.pressure_load_n_per_m * z) / q.actuator_mass_kg,
                v, (-k_vol * x - q.drag_coefficient_kg_per_m * w * abs(w)) / q.float_mass_kg, w]

    voltages = sine_tracking(p, 500, period_s=4.0)  # 10 s, the float turning around
    s, y = p.initial_state(), np.array([0.0, 0.0, 0.0, 20.0])
    for u in voltages:
        y = solve_ivp(rhs, (0.0, DT), y, args=(u,), method="DOP853", rtol=1e-13, atol=1e-16).y[:, -1]
        s = p.step(s, u, DT)
        assert abs(s.depth_m - y[3]) < 1e-10 and abs(s.velocity_m_s - y[2]) < 1e-10
        assert abs(s.piston_mm - 1e3 * y[1]) < 1e-9 and abs(s.piston_velocity_mm_s - 1e3 * y[0]) < 1e-8


def test_one_long_step_equals_many_short_ones():
    p = plant(**DEEP)
    s = p.initial_state()
    many = run_plant(p, s, 3.0, 250)[-1]
    one = p.step(s, 3.0, 5.0)
    assert one.piston_mm == pytest.approx(many.piston_mm, abs=1e-9)
    assert one.depth_m == pytest.approx(many.depth_m, abs=1e-9)


# --------------------------------------------------------------------------- actuator

def test_steady_piston_speed_is_k_x_u_at_the_surface_less_the_pressure_load_at_depth():
    # Held at the surface (buoyant whatever x) and on a 5 m bottom (heavy whatever x).
    top = plant(neutral_offset_mm=-30.0, initial={"piston_mm": -20.0})
    s = run_plant(top, top.initial_state(), 5.0, 200)[-1]     # 4 s: 44 time constants
    assert s.modes == ("free", "surface")
    assert s.piston_velocity_mm_s == pytest.approx(K_X * 5.0, rel=1e-9)
    deep = plant(neutral_offset_mm=30.0, initial={"depth_m": 5.0, "piston_mm": -20.0})
    s = run_plant(deep, deep.initial_state(), 5.0, 200)[-1]
    assert s.modes == ("free", "bottom")
    lost_mm_s = 1e3 * deep.config.physical.pressure_speed_m_s_per_m * 5.0   # k_z z / c
    assert lost_mm_s == pytest.approx(0.155, abs=1e-3)
    assert s.piston_velocity_mm_s == pytest.approx(K_X * 5.0 - lost_mm_s, rel=1e-9)
    # Eq. 9's time constant: from rest, v = v_ss (1 - exp(-t / tau)).
    s = deep.step(deep.initial_state(), 5.0, TAU_X)
    assert s.piston_velocity_mm_s == pytest.approx((K_X * 5.0 - lost_mm_s) * (1 - math.exp(-1)), rel=1e-9)


def test_back_drivable_piston_is_pushed_in_at_depth_with_no_voltage():
    p = plant(neutral_offset_mm=30.0, initial={"depth_m": 5.0, "piston_mm": 25.0})
    s = p.initial_state()
    assert s.modes == ("free", "bottom")     # not held at the high stop: the net force points in
    s = run_plant(p, s, 0.0, 250)[-1]
    assert s.piston_velocity_mm_s == pytest.approx(-1e3 * p.config.physical.pressure_speed_m_s_per_m * 5.0)
    # The voltage that holds it: k_z z / k_F.
    q = p.config.physical
    hold_v = q.pressure_load_n_per_m * 5.0 / q.motor_force_gain_n_per_v
    s = run_plant(p, s, hold_v, 250)[-1]
    assert abs(s.piston_velocity_mm_s) < 1e-9


def test_self_locking_spindle_holds_against_the_pressure():
    keys = {"neutral_offset_mm": 30.0, "initial": {"depth_m": 5.0, "piston_mm": 10.0},
            "physical": {"self_locking": True}}
    p = plant(**keys)
    q = p.config.physical
    hold_v = q.pressure_load_n_per_m * 5.0 / q.motor_force_gain_n_per_v   # 0.35 V
    s = p.initial_state()
    assert s.modes[0] == "held"
    assert run_plant(p, s, 0.0, 100)[-1].piston_mm == 10.0
    weak = run_plant(p, s, 0.5 * hold_v, 100)[-1]               # too weak to push out: held
    assert weak.piston_mm == 10.0 and weak.modes[0] == "held"
    out = run_plant(p, s, 2.0, 100)[-1]
    assert out.modes[0] == "free"
    assert out.piston_velocity_mm_s == pytest.approx(K_X * (2.0 - hold_v), rel=1e-6)
    # Voltage cut while moving out: it slows down and stops, not back-driven.
    states = run_plant(p, out, 0.0, 100)
    assert states[-1].modes[0] == "held" and states[-1].piston_velocity_mm_s == 0.0
    assert all(b.piston_mm >= a.piston_mm for a, b in zip(states, states[1:]))
    # Pulling in is driven by the motor (the load helps).
    back = run_plant(p, states[-1], -2.0, 100)[-1]
    assert back.modes[0] == "free" and back.piston_velocity_mm_s == pytest.approx(-K_X * (2.0 + hold_v), rel=1e-6)
    # And the back-drivable default creeps in at 0 V.
    creep = plant(**{**keys, "physical": {}})
    assert run_plant(creep, creep.initial_state(), 0.0, 100)[-1].piston_mm < 10.0


def test_piston_stops_at_the_high_stop_and_leaves_it_with_a_reverse_voltage():
    p = plant(neutral_offset_mm=-30.0, initial={"piston_mm": 20.0})
    states = run_plant(p, p.initial_state(), 14.0, 200)
    assert max(st.piston_mm for st in states) == 25.0
    hit = next(k for k, st in enumerate(states) if st.piston_mm == 25.0)
    assert all(st.modes[0] == "high" and st.piston_velocity_mm_s == 0.0 for st in states[hit:])
    # The analytic contact time: x = 20 + K u (t - tau (1 - exp(-t / tau))) = 25.
    t_hit = brentq(lambda t: 20 + K_X * 14 * (t - TAU_X * (1 - math.exp(-t / TAU_X))) - 25, 0.1, 5.0, xtol=1e-14)
    assert p.step(p.initial_state(), 14.0, t_hit - 1e-7).modes[0] == "free"
    assert p.step(p.initial_state(), 14.0, t_hit + 1e-7).modes[0] == "high"
    assert run_plant(p, states[-1], 0.0, 10)[-1].piston_mm == 25.0      # at the surface: no load
    left = run_plant(p, states[-1], -5.0, 10)[-1]
    assert left.modes[0] == "free" and left.piston_mm < 25.0


def test_piston_low_stop_holds_against_the_pressure():
    p = plant(neutral_offset_mm=30.0, initial={"depth_m": 5.0, "piston_mm": -24.0})
    states = run_plant(p, p.initial_state(), -10.0, 100)
    assert min(st.piston_mm for st in states) == -25.0 and states[-1].modes[0] == "low"
    assert run_plant(p, states[-1], 0.0, 50)[-1].piston_mm == -25.0       # pressed into the stop
    assert run_plant(p, states[-1], 0.2, 50)[-1].piston_mm == -25.0       # below the 0.35 V load
    assert run_plant(p, states[-1], 1.0, 50)[-1].piston_mm > -25.0


# --------------------------------------------------------------------------- body

def test_terminal_velocity_and_the_quadratic_drag_response():
    # No pressure load, so that x stays where it starts with 0 V.
    p = plant(water={"bottom_m": 1000.0}, initial={"depth_m": 10.0, "piston_mm": -9.0},
              physical={"pressure_load_n_per_m": 0.0})
    q = p.config.physical
    w_t = q.terminal_speed_m_s(9.0)      # sqrt(k_vol |x - x_n| / k_d)
    assert w_t == pytest.approx(math.sqrt(0.137 * 9.0 / 54.3), rel=1e-3)
    rate = q.drag_coefficient_kg_per_m * w_t / q.float_mass_kg
    s = p.initial_state()
    for k, s in enumerate(run_plant(p, s, 0.0, 3000), start=1):  # m dw/dt = F - k_d w²: w_t tanh
        assert s.velocity_m_s == pytest.approx(w_t * math.tanh(rate * k * DT), abs=1e-10)
        assert s.depth_m == pytest.approx(10.0 + math.log(math.cosh(rate * k * DT)) * w_t / rate, abs=1e-9)
    s = p.step(s, 0.0, 200.0)     # long after: at the terminal speed
    assert s.velocity_m_s == pytest.approx(w_t, rel=1e-9) and s.piston_mm == -9.0


def test_coasting_at_neutral_has_almost_no_damping():
    # docs/design.md#two-caveats-of-the-model: hovering near w = 0 the quadratic drag is
    # nearly zero: at neutral, with the piston held, w = w0 / (1 + k_d w0 t / m_p), against
    # exp(-t / 10.1 s) on eq. 10.
    p = plant(**DEEP, physical={"self_locking": True})
    q = p.config.physical
    s0 = PlantState(0.0, 0.0, 0.0, 0.01, 20.0, 0.0, ("held", "free"))
    s = run_plant(p, s0, 0.0, 3000)[-1]                 # 60 s
    assert s.piston_mm == 0.0
    assert s.velocity_m_s == pytest.approx(0.01 / (1 + q.drag_coefficient_kg_per_m / q.float_mass_kg * 0.01 * 60.0),
                                           rel=1e-9)
    assert s.velocity_m_s > 0.7 * 0.01            # 75 % of the speed left after 60 s
    ident = IdentifiedPlant(PlantConfig.model_validate(DEEP))
    assert run_plant(ident, free(0.0, 0.0, 0.0, 0.01, 20.0), 0.0, 3000)[-1].velocity_m_s < 0.01 * math.exp(-5.0)


def test_linear_drag_adds_damping_at_hover():
    # m dw/dt = -(k_l w + k_d w²): w = l w0 e^{-lt} / (l + d w0 (1 - e^{-lt})), l = k_l/m, d = k_d/m.
    p = plant(**DEEP, physical={"self_locking": True, "linear_drag_n_s_per_m": 4.0})
    q = p.config.physical
    lin, d, w0 = 4.0 / q.float_mass_kg, q.drag_coefficient_kg_per_m / q.float_mass_kg, 0.01
    s = run_plant(p, PlantState(0.0, 0.0, 0.0, w0, 20.0, 0.0, ("held", "free")), 0.0, 3000)[-1]
    decay = math.exp(-lin * 60.0)
    assert s.velocity_m_s == pytest.approx(lin * w0 * decay / (lin + d * w0 * (1 - decay)), rel=1e-9)
    assert s.velocity_m_s < 0.1 * w0


def test_float_rises_to_the_surface_rests_and_leaves_when_heavy():
    p = plant(initial={"depth_m": 1.0, "piston_mm": 10.0})
    states = run_plant(p, p.initial_state(), 0.0, 1500)
    assert min(st.depth_m for st in states) == 0.0
    top = next(k for k, st in enumerate(states) if st.modes[1] == "surface")
    assert all(st.depth_m == 0.0 and st.velocity_m_s == 0.0 for st in states[top:])
    rest = states[-1]
    x0 = rest.piston_mm       # a little under 10 mm: pushed in by the pressure on the way up
    assert 9.0 < x0 < 10.0 and run_plant(p, rest, 0.0, 100)[-1].piston_mm == x0
    # Pulling in: stays up while x >= x_n(0) = 0 (no pressure at the surface: eq. 9 exactly).
    t_cross = brentq(lambda t: x0 - K_X * 14 * (t - TAU_X * (1 - math.exp(-t / TAU_X))), 0.1, 10.0, xtol=1e-14)
    assert p.step(rest, -14.0, t_cross - 1e-6).modes[1] == "surface"
    left = p.step(rest, -14.0, t_cross + 1e-6)
    assert left.modes[1] == "free" and left.depth_m >= 0.0
    sinking = run_plant(p, rest, -14.0, 500)
    assert all(st.depth_m >= 0.0 for st in sinking) and sinking[-1].velocity_m_s > 0.0


def test_float_sinks_to_the_bottom_rests_and_leaves_when_buoyant():
    p = plant(initial={"depth_m": 4.0, "piston_mm": -10.0}, physical={"self_locking": True})
    states = run_plant(p, p.initial_state(), 0.0, 1500)
    assert max(st.depth_m for st in states) == 5.0 and states[-1].modes == ("held", "bottom")
    rising = run_plant(p, states[-1], 14.0, 500)
    assert rising[-1].modes[1] == "free" and rising[-1].velocity_m_s < 0.0
    # Leaves as x crosses x_n(5 m) = 0: the first state with x > 0 has left.
    k = next(k for k, st in enumerate(rising) if st.modes[1] == "free")
    assert rising[k - 1].piston_mm <= 1e-9 < rising[k].piston_mm + 0.2


def test_several_events_in_one_step():
    # Leaves the surface as x crosses 0, then hits the low stop, all inside one long step.
    p = plant(initial={"piston_mm": 20.0})
    s0 = p.initial_state()
    assert s0.modes == ("free", "surface")
    many = run_plant(p, s0, -14.0, 1000)[-1]
    one = p.step(s0, -14.0, 20.0)
    assert one.modes == many.modes == ("low", "free")
    assert one.piston_mm == many.piston_mm == -25.0
    assert one.depth_m == pytest.approx(many.depth_m, abs=1e-7) and one.depth_m > 0.3


# --------------------------------------------------------------------------- neutral position

def test_neutral_position_offset_drift_hull_deformation_and_leak():
    p = plant(neutral_offset_mm=1.5, neutral_drift_mm_per_m=0.4,
              physical={"hull_deformation_n_per_m": 0.0137})   # k_def / k_vol = 0.1 mm/m
    s = PlantState(0.0, 0.0, 0.0, 0.0, 2.0, 0.25, ("free", "free"))
    assert p.neutral_piston_mm(s) == pytest.approx(1.5 + 0.8 + 0.25 + 0.2, rel=1e-3)


def test_hull_deformation_is_positive_feedback():
    p = plant(physical={"hull_deformation_n_per_m": 0.137, "self_locking": True})  # 1 mm/m
    x_n = p.neutral_piston_mm(free(0.0, 0.0, 0.0, 0.0, 2.0))
    assert x_n == pytest.approx(2.0, rel=1e-3)
    eq = PlantState(0.0, 0.0, x_n, 0.0, 2.0, 0.0, ("held", "free"))
    s = run_plant(p, eq, 0.0, 500)[-1]
    assert abs(s.depth_m - 2.0) < 1e-12
    s = run_plant(p, PlantState(0.0, 0.0, x_n, 0.0, 2.01, 0.0, ("held", "free")), 0.0, 3000)[-1]
    assert s.depth_m > 2.03 and s.velocity_m_s > 1e-3   # deeper, heavier: sinks ever faster


def test_density_layers_shift_the_neutral_position():
    layers = [{"depth_m": 2.0, "density_kg_per_m3": 998.0}, {"depth_m": 3.0, "density_kg_per_m3": 999.0}]
    p = plant(physical={"density_layers": tuple(layers)})
    q = p.config.physical
    shift_mm = -1e3 * G_M_S2 * q.displaced_volume_m3 * 1.0 / (1e3 * q.volume_gain_n_per_mm)
    assert shift_mm == pytest.approx(-2.37, abs=0.01)   # 1 kg/m³ denser: 2.4 mm less piston
    def at(z):
        return p.neutral_piston_mm(free(0.0, 0.0, 0.0, 0.0, z))

    assert at(0.0) == at(2.0) == 0.0
    assert at(2.5) == pytest.approx(shift_mm / 2) and at(3.0) == pytest.approx(shift_mm) == at(4.0)
    # A float slightly heavy at the surface sinks into the denser layer and stays in it.
    s = run_plant(PhysicalPlant(config(initial={"depth_m": 1.0, "piston_mm": -1.0},
                                 physical={"density_layers": tuple(layers), "self_locking": True})),
            PlantState(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, ("held", "free")), 0.0, 15000)[-1]
    assert 2.0 < s.depth_m < 3.0 and s.modes[1] == "free"
    # A uniform profile is no profile.
    flat = plant(**DEEP, physical={"density_layers": ({"depth_m": 0.0, "density_kg_per_m3": 1025.0},)})
    plain = plant(**DEEP)
    a, b = flat.initial_state(), plain.initial_state()
    for u in sine_tracking(plain, 500):
        a, b = flat.step(a, u, DT), plain.step(b, u, DT)
    assert a.depth_m == pytest.approx(b.depth_m, abs=1e-12) and a.piston_mm == pytest.approx(b.piston_mm, abs=1e-12)


# --------------------------------------------------------------------------- faults

def test_piston_stall_holds_the_piston_then_releases_it():
    p = plant(neutral_offset_mm=-30.0, faults=({"kind": "piston_stall", "at_s": 1.01, "duration_s": 1.0},))
    s, states = p.initial_state(), []
    for k in range(1, 201):
        s = p.step(s, 5.0, DT, t_s=k * DT)
        states.append(s)
    x_stall = K_X * 5.0 * (1.01 - TAU_X * (1 - math.exp(-1.01 / TAU_X)))
    for k, st in enumerate(states, start=1):
        t = k * DT
        if 1.01 < t < 2.01 - 1e-9:
            assert st.modes[0] == "stalled" and st.piston_velocity_mm_s == 0.0
            assert st.piston_mm == pytest.approx(x_stall, rel=1e-9)
        elif t > 2.01:
            assert st.modes[0] == "free" and st.piston_mm > x_stall
    assert run_plant(plant(faults=({"kind": "piston_stall", "at_s": 0.0},)),
               plant(faults=({"kind": "piston_stall", "at_s": 0.0},)).initial_state(), 14.0, 50)[-1].piston_mm == 0.0


def test_leak_moves_the_neutral_position_out_and_pulls_the_float_off_the_surface():
    p = plant(initial={"piston_mm": 0.05}, physical={"self_locking": True},
              faults=({"kind": "leak", "at_s": 0.0, "rate_mm_per_min": 0.6},))
    s0 = p.initial_state()
    assert s0.modes == ("held", "surface")
    assert p.step(s0, 0.0, 5.0 - 1e-6).modes[1] == "surface"     # x_n reaches 0.05 mm at 5 s
    after = p.step(s0, 0.0, 5.0 + 1e-6)
    assert after.modes[1] == "free" and p.neutral_piston_mm(after) == pytest.approx(0.05, abs=1e-6)
    s = run_plant(p, s0, 0.0, 1500)[-1]
    assert s.depth_m > 0.0 and s.leak_offset_mm == pytest.approx(0.3)


# --------------------------------------------------------------------------- interface

def test_step_is_pure_and_validates_its_input():
    p = plant(**DEEP)
    s = p.initial_state()
    a, b = p.step(s, 3.0, DT), p.step(s, 3.0, DT)
    assert a == b and s == p.initial_state()
    assert p.step(s, 100.0, DT) == p.step(s, 14.0, DT)
    assert p.step(s, -math.inf, DT) == p.step(s, -14.0, DT)
    assert p.step(s, 0.0, DT, t_s=1234 * DT).t_s == 1234 * DT
    with pytest.raises(ValueError, match="nan"):
        p.step(s, math.nan, DT)
    with pytest.raises(ValueError, match="dt_s"):
        p.step(s, 1.0, 0.0)
    with pytest.raises(ValueError, match="physical"):
        PhysicalPlant(PlantConfig())


def test_make_plant_and_simhal_pick_the_model():
    assert isinstance(make_plant(PlantConfig()), IdentifiedPlant)
    c = config(initial={"depth_m": 2.0})
    p = make_plant(c)
    assert isinstance(p, PhysicalPlant)
    h = SimHal(c)
    h.read()
    h.command(5.0)
    h.read()
    expected = p.step(p.initial_state(), 5.0, DT, DT)
    truth = h.truth()
    assert (truth.piston_mm, truth.depth_m, truth.velocity_m_s) == (expected.piston_mm, expected.depth_m,
                                                                      expected.velocity_m_s)
    assert truth.neutral_piston_mm == p.neutral_piston_mm(expected)


# --------------------------------------------------------------------------- plant file
