"""The physical model's parameters (eq. 3, 4 in SI: `physical:` in the plant file, `model:
physical`) and the derivation of their defaults, which reproduce the identified model (eq. 9,
10) over the paper's experiments; sim.physical integrates the model.
"""
from __future__ import annotations

import math

from pydantic import Field, model_validator

from common.params import Params

__all__ = ["DISPLACED_VOLUME_M3", "DRAG_COEFFICIENT_KG_PER_M", "FLOAT_MASS_KG", "G_M_S2",
           "POOL_DENSITY_KG_M3", "DensityPoint", "PhysicalParams"]

# --------------------------------------------------------------------------- defaults
# Derivation of the default parameters: the paper's float (§2, eq. 9, 10) in a fresh-water pool.
G_M_S2 = 9.80665                        # standard gravity
POOL_DENSITY_KG_M3 = 998.0              # fresh water at 20 °C: the 5 m test pool
PISTON_AREA_M2 = 350e-6 / 25e-3         # §2: ±350 cm³ over ±25 mm of travel -> 0.014 m²
_K_X_M_S_PER_V = 0.444e-3               # eq. 9 gain
_TAU_X_S = 0.09                         # eq. 9 time constant
# Assumption (the paper gives no motor data): at the rated 100 m (§2) the pressure load
# equals the motor force at 7 V, half the 14 V supply: full voltage still moves the piston
# out at half speed there.
_RATED_DEPTH_M = 100.0
_HOLD_AT_RATED_DEPTH_V = 7.0
# Assumption: 80 % of the actuator's damping is back-EMF, 20 % viscous friction. Only their
# sum c enters eq. 3, so the split does not change the response.
_BACK_EMF_SHARE = 0.8

PRESSURE_LOAD_N_PER_M = POOL_DENSITY_KG_M3 * G_M_S2 * PISTON_AREA_M2       # k_z = rho g A
MOTOR_FORCE_GAIN_N_PER_V = PRESSURE_LOAD_N_PER_M * _RATED_DEPTH_M / _HOLD_AT_RATED_DEPTH_V
_DAMPING_N_S_PER_M = MOTOR_FORCE_GAIN_N_PER_V / _K_X_M_S_PER_V              # c from eq. 7's gain
BACK_EMF_V_S_PER_M = _BACK_EMF_SHARE * _DAMPING_N_S_PER_M / MOTOR_FORCE_GAIN_N_PER_V
FRICTION_N_S_PER_M = (1.0 - _BACK_EMF_SHARE) * _DAMPING_N_S_PER_M
ACTUATOR_MASS_KG = _TAU_X_S * _DAMPING_N_S_PER_M                           # eq. 7's tau
VOLUME_GAIN_N_PER_MM = POOL_DENSITY_KG_M3 * G_M_S2 * PISTON_AREA_M2 * 1e-3  # k_vol = rho g A / mm
# The body parameters for which the paper's identification (§3.2: one first-order model
# fitted by least squares to all eight trials of experiment 2) run on this plant returns eq. 10
# exactly (benchmarks/physical_vs_identified.py --fit; rounded). Only k_vol / m_p and k_d / m_p
# enter eq. 4, so with k_vol from the piston area the mass is the one free scale: 98.9 kg is
# about twice 33 kg dry plus the axial added mass (13-19 kg for a 1285 mm body of 200 mm
# radius as §2 says; 1-3 kg if that was a diameter), i.e. eq. 10 is slower than the §2 figures
# suggest; water entrained in free-flooding sections would explain it, the paper does not say.
# k_d = 54.3 kg/m is C_d 0.87 on the 400 mm diameter (3.5 on 200 mm).
FLOAT_MASS_KG = 98.9
DRAG_COEFFICIENT_KG_PER_M = 54.3
DISPLACED_VOLUME_M3 = 33.0 / POOL_DENSITY_KG_M3   # §2: 33 kg dry, neutral at x = 0


class DensityPoint(Params):
    """One point of the water density profile."""

    depth_m: float = Field(ge=0, le=11000, description="depth of the point, m")
    density_kg_per_m3: float = Field(ge=900, le=1100, description="water density there, kg/m³")


class PhysicalParams(Params):
    """Parameters of eq. 3 and 4 in SI, for `model: physical` (`physical:` in the plant file).
    Defaults reproduce the identified model (eq. 9, 10) over the paper's experiments."""

    actuator_mass_kg: float = Field(
        ACTUATOR_MASS_KG, gt=0,
        description="m_a, kg: piston, spindle and motor inertia reflected to the piston (eq. 3); "
                    "default tau_x c with tau_x = 0.09 s (eq. 7, 9) and c = k_F k_v + k_fr")
    motor_force_gain_n_per_v: float = Field(
        MOTOR_FORCE_GAIN_N_PER_V, gt=0,
        description="k_F = k_el k_f, N per V of motor voltage at standstill (eq. 3); default: the "
                    "pressure load at the rated 100 m (§2) equals the force at 7 V (an assumption)")
    back_emf_v_s_per_m: float = Field(
        BACK_EMF_V_S_PER_M, ge=0,
        description="k_v, V per m/s of piston speed (eq. 3); default 80 % of c = k_F / K_x "
                    "(eq. 7 with K_x = 0.444 mm/s/V, eq. 9), an assumed split")
    friction_n_s_per_m: float = Field(
        FRICTION_N_S_PER_M, ge=0,
        description="k_fr, viscous friction on the piston, N per m/s (eq. 3); default the other "
                    "20 % of c (the split does not change the response)")
    pressure_load_n_per_m: float = Field(
        PRESSURE_LOAD_N_PER_M, ge=0,
        description="k_z = rho g A, N per m of depth, water pressure pushing the piston in "
                    "(eq. 3); default rho = 998 kg/m³ (pool), A = 350 cm³ / 25 mm (§2)")
    self_locking: bool = Field(
        False,
        description="the spindle cannot be back-driven: the pressure load never moves the piston "
                    "against the voltage, it holds it (v = 0); default False, eq. 3 as the paper has it")
    float_mass_kg: float = Field(
        FLOAT_MASS_KG, gt=0,
        description="m_p, kg, the moving mass including added and entrained water (eq. 4); "
                    "default: the paper's identification (§3.2) run on this plant's experiment 2 "
                    "returns eq. 10 (33 kg dry, §2, plus added mass would be about 50 kg)")
    drag_coefficient_kg_per_m: float = Field(
        DRAG_COEFFICIENT_KG_PER_M, gt=0,
        description="k_d, N per (m/s)² of vertical speed (eq. 4); default fitted with "
                    "float_mass_kg (C_d about 0.87 on a 400 mm diameter)")
    linear_drag_n_s_per_m: float = Field(
        0.0, ge=0,
        description="k_l, a linear drag -k_l w added to eq. 4, N per m/s (this project's "
                    "extension: damping that does not vanish at hover); default 0, eq. 4 as is")
    volume_gain_n_per_mm: float = Field(
        VOLUME_GAIN_N_PER_MM, gt=0,
        description="k_vol = rho g A, buoyancy per mm of piston travel, N/mm (eq. 4); default "
                    "rho = 998 kg/m³, A = 350 cm³ / 25 mm (§2)")
    hull_deformation_n_per_m: float = Field(
        0.0,
        description="k_def, buoyancy lost per m of depth by hull compression, N/m (eq. 4; "
                    "positive: positive feedback); default 0, the paper's incompressible hull (eq. 8)")
    displaced_volume_m3: float = Field(
        DISPLACED_VOLUME_M3, ge=0,
        description="V, the float's displaced volume, m³, for the density layers; default "
                    "33 kg / 998 kg/m³ (§2: dry weight, neutral at x = 0)")
    density_layers: tuple[DensityPoint, ...] = Field(
        (), description="water density profile, linear between points and constant beyond; "
                        "empty (default): uniform water, no buoyancy change with depth")

    @model_validator(mode="after")
    def _consistent(self) -> "PhysicalParams":
        if not self.motor_force_gain_n_per_v * self.back_emf_v_s_per_m + self.friction_n_s_per_m > 0.0:
            raise ValueError("back_emf_v_s_per_m and friction_n_s_per_m are both 0: the piston "
                             "would have no damping (eq. 3 needs k_F k_v + k_fr > 0)")
        depths = [p.depth_m for p in self.density_layers]
        if any(b <= a for a, b in zip(depths, depths[1:])):
            raise ValueError(f"density_layers depths must increase strictly, got {depths}")
        return self

    @property
    def damping_n_s_per_m(self) -> float:
        """c = k_F k_v + k_fr, N per m/s (eq. 7)."""
        return self.motor_force_gain_n_per_v * self.back_emf_v_s_per_m + self.friction_n_s_per_m

    @property
    def piston_gain_m_s_per_v(self) -> float:
        """K_x = k_F / c, steady piston speed per volt at the surface, m/s per V (eq. 7)."""
        return self.motor_force_gain_n_per_v / self.damping_n_s_per_m

    @property
    def piston_time_constant_s(self) -> float:
        """tau_x = m_a / c, s (eq. 7)."""
        return self.actuator_mass_kg / self.damping_n_s_per_m

    @property
    def pressure_speed_m_s_per_m(self) -> float:
        """k_z / c: the steady piston speed lost per m of depth, m/s per m (eq. 7)."""
        return self.pressure_load_n_per_m / self.damping_n_s_per_m

    def terminal_speed_m_s(self, offset_mm: float) -> float:
        """|w| at which drag balances the buoyancy of a piston offset_mm from neutral (eq. 4)."""
        return math.sqrt(self.volume_gain_n_per_mm * abs(offset_mm) / self.drag_coefficient_kg_per_m)

    def linearised_body(self, speed_m_s: float) -> tuple[float, float]:
        """(K_b m/s per mm, tau_b s) of eq. 8 at the sinking speed |w_0| = speed_m_s."""
        damping = 2.0 * self.drag_coefficient_kg_per_m * abs(speed_m_s)
        return self.volume_gain_n_per_mm / damping, self.float_mass_kg / damping

