"""Parameters of the float's hardware, shared by the float configuration (what the brain
believes) and the plant file (the simulated truth). Defaults are the paper's identified float
(Carneiro et al. 2023): eq. 9 for the actuator, eq. 10 for the body, §2 for the sensors.
"""
from __future__ import annotations

from pydantic import Field, model_validator

from common.params import Params

__all__ = ["ActuatorParams", "BodyParams", "SensorParams"]


class ActuatorParams(Params):
    """Piston drive, eq. 9: tau_x dv/dt + v = K_x u, v = dx/dt."""

    gain_mm_per_s_per_v: float = Field(0.444, ge=1e-3, le=100, description="K_x, mm/s per V (eq. 9)")
    time_constant_s: float = Field(0.09, ge=0.005, le=10, description="tau_x, s (eq. 9)")
    max_voltage_v: float = Field(14.0, gt=0, le=60, description="|u| limit, V (§2: 14 V supply)")
    travel_mm: tuple[float, float] = Field(
        (-25.0, 25.0), description="piston end stops, mm (§2: about ±350 cm³ over ±25 mm)")

    @model_validator(mode="after")
    def _travel_ordered(self) -> "ActuatorParams":
        lo, hi = self.travel_mm
        if not lo < hi:
            raise ValueError(f"travel_mm must be [low, high] with low < high, got {list(self.travel_mm)}")
        if not (-500 <= lo and hi <= 500 and hi - lo >= 1):
            raise ValueError(f"travel_mm must lie within ±500 mm and span at least 1 mm, got {list(self.travel_mm)}")
        return self

    @property
    def max_speed_mm_s(self) -> float:
        """Steady piston speed at full voltage, mm/s."""
        return self.gain_mm_per_s_per_v * self.max_voltage_v


class BodyParams(Params):
    """Vertical motion of the float, eq. 10: tau_b dw/dt + w = -K_b (x - x_n)."""

    gain_m_per_s_per_mm: float = Field(
        0.0156, ge=1e-4, le=1, description="K_b, m/s per mm, a magnitude: piston out makes the float rise (eq. 10)")
    time_constant_s: float = Field(10.1, ge=0.5, le=1000, description="tau_b, s (eq. 10)")


class SensorParams(Params):
    """Depth (Bar30, I2C) and piston (FESTO SDAT-MHS, analog) sensors, §2 and §3.2."""

    rate_hz: float = Field(50.0, ge=5, le=1000, description="sample rate, Hz (§3.2: 50 Hz)")
    depth_noise_m: float = Field(0.002, ge=0, le=1, description="depth noise standard deviation, m")
    depth_resolution_m: float = Field(
        0.002, ge=0, le=1, description="depth quantisation, m (§2: 0.2 mbar, about 2 mm)")
    piston_noise_mm: float = Field(0.3, ge=0, le=10, description="piston noise standard deviation, mm (§4.2: noisy)")

    @property
    def dt_s(self) -> float:
        return 1.0 / self.rate_hz
