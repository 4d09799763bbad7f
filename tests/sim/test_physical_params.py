"""The physical plant's parameters (sim.physical_params): the defaults are the identified float
linearised, and the plant file's physical keys validate, or are refused with their place and model."""
from __future__ import annotations

import math

import pytest
from pydantic import ValidationError

from sim.physical import G_M_S2
from sim.physical_params import DensityPoint, PhysicalParams
from sim.plant import make_plant
from sim.plant_file import PlantConfig
from tests.helpers import DT, plant_errors
from tests.sim.test_physical import K_B, K_X, TAU_X, config


def test_defaults_are_the_identified_float_linearised():
    p = PlantConfig.model_validate({"model": "physical"}).physical
    # Eq. 7 with the defaults is eq. 9 exactly.
    assert p.piston_gain_m_s_per_v * 1e3 == pytest.approx(K_X, rel=1e-12)
    assert p.piston_time_constant_s == pytest.approx(TAU_X, rel=1e-12)
    # k_z and k_vol are rho g A with A = 350 cm³ / 25 mm.
    assert p.pressure_load_n_per_m == pytest.approx(998.0 * G_M_S2 * 0.014)
    assert p.volume_gain_n_per_mm == pytest.approx(p.pressure_load_n_per_m * 1e-3)
    # The pressure load: 0.0311 mm/s of steady piston speed lost per metre of depth.
    assert p.pressure_speed_m_s_per_m * 1e3 == pytest.approx(0.03108, rel=1e-3)
    # Eq. 8: the gain is matched at w_0 = k_vol / (2 k_d K_b), about 8 cm/s.
    w0 = p.volume_gain_n_per_mm / (2 * p.drag_coefficient_kg_per_m * K_B)
    assert p.linearised_body(w0)[0] == pytest.approx(K_B)
    assert 0.07 < w0 < 0.09


def test_full_physical_plant_file_validates():
    c = config(actuator={"max_voltage_v": 12.0, "travel_mm": (-20.0, 20.0)},
               physical={"actuator_mass_kg": 4e5, "motor_force_gain_n_per_v": 2000.0,
                         "back_emf_v_s_per_m": 1800.0, "friction_n_s_per_m": 9e5,
                         "pressure_load_n_per_m": 137.0, "self_locking": True, "float_mass_kg": 50.0,
                         "drag_coefficient_kg_per_m": 30.0, "volume_gain_n_per_mm": 0.137,
                         "hull_deformation_n_per_m": 0.01, "displaced_volume_m3": 0.033,
                         "density_layers": ({"depth_m": 0.0, "density_kg_per_m3": 1020.0},
                                            {"depth_m": 50.0, "density_kg_per_m3": 1026.0})})
    assert c.physical.float_mass_kg == 50.0 and len(c.physical.density_layers) == 2
    assert make_plant(c).step(make_plant(c).initial_state(), 12.0, DT).piston_mm > 0.0


@pytest.mark.parametrize("data, loc", [
    ({"model": "physical", "physical": {"colour": "red"}}, ("physical", "colour")),
    ({"model": "physical", "physical": {"float_mass_kg": -33.0}}, ("physical", "float_mass_kg")),
    ({"model": "physical", "physical": {"actuator_mass_kg": 0.0}}, ("physical", "actuator_mass_kg")),
    ({"model": "physical", "physical": {"drag_coefficient_kg_per_m": -1.0}}, ("physical", "drag_coefficient_kg_per_m")),
    ({"model": "physical", "physical": {"pressure_load_n_per_m": -1.0}}, ("physical", "pressure_load_n_per_m")),
    ({"model": "physical", "physical": {"float_mass_kg": "heavy"}}, ("physical", "float_mass_kg")),
    ({"model": "physical", "physical": {"float_mass_kg": math.inf}}, ("physical", "float_mass_kg")),
    ({"model": "physical", "physical": {"back_emf_v_s_per_m": 0.0, "friction_n_s_per_m": 0.0}}, ("physical",)),
    ({"model": "physical", "physical": {"density_layers": ({"depth_m": 3.0, "density_kg_per_m3": 1000.0},
                                                           {"depth_m": 3.0, "density_kg_per_m3": 1001.0})}},
     ("physical",)),
    ({"model": "physical", "physical": {"density_layers": ({"depth_m": -1.0, "density_kg_per_m3": 1000.0},)}},
     ("physical", "density_layers", 0, "depth_m")),
    ({"physical": {"float_mass_kg": 50.0}}, ("physical",)),                   # model identified
    ({"model": "physical", "body": {"time_constant_s": 5.0}}, ("body",)),
    ({"model": "physical", "actuator": {"gain_mm_per_s_per_v": 0.5}}, ("actuator",)),
])
def test_bad_physical_plant_files_are_rejected_with_the_place(data, loc):
    assert loc in [e["loc"] for e in plant_errors(data)]


def test_messages_say_which_model_the_keys_belong_to():
    (e,) = plant_errors({"physical": {"float_mass_kg": 50.0}})
    assert "model 'physical'" in e["msg"]
    (e,) = plant_errors({"model": "physical", "body": {"time_constant_s": 5.0}})
    assert "not used by model 'physical'" in e["msg"]
    assert config(actuator={"max_voltage_v": 12.0}).actuator.max_voltage_v == 12.0   # limits apply to both


def test_the_derived_quantities_follow_eq_7_and_eq_4():
    p = PhysicalParams(motor_force_gain_n_per_v=2.0, back_emf_v_s_per_m=3.0, friction_n_s_per_m=4.0,
                       actuator_mass_kg=5.0, pressure_load_n_per_m=20.0, volume_gain_n_per_mm=8.0,
                       drag_coefficient_kg_per_m=2.0, float_mass_kg=50.0)
    assert p.damping_n_s_per_m == 10.0                    # c = k_F k_v + k_fr
    assert (p.piston_gain_m_s_per_v, p.piston_time_constant_s, p.pressure_speed_m_s_per_m) == (0.2, 0.5, 2.0)
    assert p.terminal_speed_m_s(-4.0) == 4.0               # sqrt(8 * 4 / 2)
    assert p.linearised_body(0.5) == (4.0, 25.0)           # k_vol / 2 k_d w_0, m / 2 k_d w_0


def test_a_piston_without_damping_and_unordered_density_layers_are_refused():
    with pytest.raises(ValidationError, match="no damping"):
        PhysicalParams(back_emf_v_s_per_m=0.0, friction_n_s_per_m=0.0)
    layers = [DensityPoint(depth_m=2.0, density_kg_per_m3=1000.0), DensityPoint(depth_m=1.0, density_kg_per_m3=1010.0)]
    with pytest.raises(ValidationError, match="must increase strictly"):
        PhysicalParams(density_layers=tuple(layers))
    assert PhysicalParams(density_layers=tuple(reversed(layers))).density_layers[0].depth_m == 1.0
