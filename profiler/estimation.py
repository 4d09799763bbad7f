"""Estimators: smooth the noisy depth and piston readings into position and speed.

A constant-velocity Kalman filter per signal, run at its steady-state gain: the model and
noise figures are constant, so the gain is solved once (discrete Riccati equation) and each
tick costs a few float operations. A missing reading is a prediction only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_discrete_are


@dataclass(frozen=True, slots=True)
class KinematicGains:
    """Steady-state gains of x' = x + dt v, v' = v (+ white acceleration) with a position
    measurement: the innovation is added as x += k_pos * r, v += k_vel * r."""

    dt_s: float
    k_pos: float
    k_vel: float
    position_std: float  # steady-state posterior standard deviation of the position
    velocity_std: float  # ... of the velocity


def kinematic_gains(dt_s: float, measurement_std: float, accel_psd: float) -> KinematicGains:
    """Gains for measurement noise `measurement_std` (unit u) and a white acceleration of
    power spectral density `accel_psd` (u²/s³), solved from the discrete Riccati equation."""
    if measurement_std <= 0:
        return KinematicGains(dt_s, 1.0, 1.0 / dt_s, 0.0, 0.0)  # noiseless: follow the reading
    f = np.array([[1.0, dt_s], [0.0, 1.0]])
    h = np.array([[1.0, 0.0]])
    q = accel_psd * np.array([[dt_s**3 / 3, dt_s**2 / 2], [dt_s**2 / 2, dt_s]])
    r = np.array([[measurement_std**2]])
    p_prior = solve_discrete_are(f.T, h.T, q, r)
    k = p_prior @ h.T / (h @ p_prior @ h.T + r)
    p_post = (np.eye(2) - k @ h) @ p_prior
    return KinematicGains(dt_s, float(k[0, 0]), float(k[1, 0]),
                          math.sqrt(p_post[0, 0]), math.sqrt(p_post[1, 1]))


@dataclass(frozen=True, slots=True)
class Kinematic:
    position: float
    velocity: float


def kinematic_step(state: Kinematic | None, reading: float | None, gains: KinematicGains) -> Kinematic | None:
    """One predict + update. The first reading initialises the position (velocity 0)."""
    if state is None:
        return None if reading is None else Kinematic(reading, 0.0)
    x = state.position + gains.dt_s * state.velocity
    v = state.velocity
    if reading is None:
        return Kinematic(x, v)
    r = reading - x
    return Kinematic(x + gains.k_pos * r, v + gains.k_vel * r)
