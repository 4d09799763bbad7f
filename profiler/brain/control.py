"""Depth control: the paper's cascade (Figure 9, Table 1).

Outer loop C_z: PI or PID on the depth error e = z_ref - z (m) gives the piston reference
x_ref (mm); inner loop C_x: P on the piston error gives the motor voltage u (V). Integral by
the trapezoidal rule, derivative by backward difference (§4.1). The integral term is a piston
position: at zero steady error it is the neutral piston position (§4.2), so it is clamped to
the piston travel, and it does not integrate while x_ref is saturated in the direction the
error pushes (conditional integration, the anti-windup).
"""
from __future__ import annotations

from typing import NamedTuple

from common.model_params import ActuatorParams
from profiler.brain.config import PaperGains


class OuterTerms(NamedTuple):
    """One step of C_z: its terms (mm), the saturated output, and whether it saturated."""

    p_mm: float
    i_mm: float
    d_mm: float
    piston_ref_mm: float
    saturated: bool


class PidState(NamedTuple):
    integral_mm: float       # the I term itself, mm (k_i already applied)
    last_error_m: float | None


def clamp(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


def pid_step(state: PidState, error_m: float, gains: PaperGains, derivative: bool,
             travel_mm: tuple[float, float], dt_s: float) -> tuple[PidState, OuterTerms]:
    """C_z of Table 1. With `derivative` False it is the paper's PI."""
    lo, hi = travel_mm
    last = state.last_error_m
    p = gains.kp_mm_per_m * error_m
    d = gains.kd_mm_s_per_m * (error_m - last) / dt_s if derivative and last is not None else 0.0
    i = state.integral_mm
    if last is not None:
        step = gains.ki_mm_per_m_s * dt_s * 0.5 * (error_m + last)  # trapezoidal rule
        unsat = p + i + d
        # Integrate unless the output is pinned at a limit and this step pushes further.
        if not ((unsat >= hi and step > 0) or (unsat <= lo and step < 0)):
            i = clamp(i + step, lo, hi)
    raw = p + i + d
    out = clamp(raw, lo, hi)
    return PidState(i, error_m), OuterTerms(p, i, d, out, out != raw)


def inner_voltage(piston_ref_mm: float, piston_mm: float, gains: PaperGains,
                  actuator: ActuatorParams) -> float:
    """C_x: u = k_x (x_ref - x), saturated at the supply voltage."""
    u_max = actuator.max_voltage_v
    return clamp(gains.inner_kp_v_per_mm * (piston_ref_mm - piston_mm), -u_max, u_max)
