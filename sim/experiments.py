"""The paper's identification experiments (§3.2) on a simulated plant, the identified model's
prediction of them (eq. 9, 10) and the fit measure of MATLAB's `compare`.

Experiment 1 (eq. 9): from rest at x = -20 mm (or +20 mm), a voltage step until the piston has
travelled 40 mm, then 0 V. Experiment 2 (eq. 10): from rest at neutral (x = 0), the paper's
inner loop (P, 15.44 V/mm, Table 1) steps the piston to a new position and the float is
recorded until it reaches the surface or the bottom. Both at 50 Hz, noise-free, on the truth.
The identified model is then simulated from the recorded input (u, or x), as the paper's
identification did, and compared with the recorded output.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from sim.plant import InitialParams, PlantConfig, WaterParams, make_plant
from sim.state import BODY_FREE

EXPERIMENT_1_VOLTAGES_V = (-2.5, 2.5, -5.0, 5.0, -7.5, 7.5, -10.0, 10.0)   # §3.2, Figure 7
EXPERIMENT_2_STEPS_MM = (9.0, -9.0, 13.0, -13.0, 17.0, -17.0, 21.0, -21.0)  # §3.2, Figure 8
EXPERIMENT_1_START_MM = 20.0      # |x| at the start (§3.2)
EXPERIMENT_1_TRAVEL_MM = 40.0     # travel before the voltage is set back to 0 (§3.2)
EXPERIMENT_1_TAIL_S = 1.0         # recorded at 0 V after that: about 11 piston time constants
EXPERIMENT_2_START_M = 2.5        # mid-pool, so that rising and sinking trials are alike (assumed)
INNER_LOOP_V_PER_MM = 15.44       # the paper's C_x (Table 1)
RATE_HZ = 50.0                    # §3.2
MAX_TRIAL_S = 600.0               # a trial that never reaches a contact is cut here


@dataclass(frozen=True)
class SimulatedTrial:
    """One trial of the paper's experiments (§3.2) flown on the simulator, recorded at RATE_HZ
    (a log's trial for `profiler identify` is profiler.tools.identify.Trial): t_s[k], and the input
    held over [t_k, t_k+1) (u, V, in experiment 1; the sampled piston x, mm, in experiment 2),
    the velocity (piston mm/s, or float m/s) and the position (piston mm, or depth m) at t_k."""

    name: str
    t_s: np.ndarray
    input: np.ndarray
    velocity: np.ndarray
    position: np.ndarray


def fit_pct(y: np.ndarray, y_hat: np.ndarray) -> float:
    """Normalised RMS fit, %, as MATLAB's `compare`: 100 (1 - |y - y_hat| / |y - mean(y)|)."""
    return float(100.0 * (1.0 - np.linalg.norm(y - y_hat) / np.linalg.norm(y - np.mean(y))))


def experiment_1(config: PlantConfig, voltage_v: float, depth_m: float = 0.0) -> SimulatedTrial:
    """A voltage step from rest at x = -sign(u) 20 mm until 40 mm of travel, then 0 V for 1 s.

    The float is held at depth_m, so that only the actuator moves: resting at the surface
    (depth_m = 0), or on a bottom placed at depth_m, by a neutral offset beyond the travel.
    """
    lo_mm, hi_mm = config.actuator.travel_mm
    start_mm = -math.copysign(EXPERIMENT_1_START_MM, voltage_v)
    if depth_m > 0.0:
        held = {"water": WaterParams(bottom_m=depth_m), "neutral_offset_mm": hi_mm + 1.0}
    else:
        held = {"neutral_offset_mm": lo_mm - 1.0}
    cfg = config.model_copy(update={**held, "initial": InitialParams(depth_m=depth_m, piston_mm=start_mm),
                                    "faults": ()})
    plant = make_plant(cfg)
    dt_s = 1.0 / RATE_HZ
    s = plant.initial_state()
    t, u_in, v, x = [0.0], [], [s.piston_velocity_mm_s], [s.piston_mm]
    u, tail_left = voltage_v, round(EXPERIMENT_1_TAIL_S * RATE_HZ)
    k = 0
    while tail_left and k < MAX_TRIAL_S * RATE_HZ:
        if u and abs(s.piston_mm - start_mm) >= EXPERIMENT_1_TRAVEL_MM:
            u = 0.0
        if not u:
            tail_left -= 1
        k += 1
        s = plant.step(s, u, dt_s, k * dt_s)
        u_in.append(u)
        t.append(s.t_s), v.append(s.piston_velocity_mm_s), x.append(s.piston_mm)
    u_in.append(0.0)
    return SimulatedTrial(f"u = {voltage_v:+g} V at {depth_m:g} m", np.array(t), np.array(u_in),
                 np.array(v), np.array(x))


def experiment_2(config: PlantConfig, step_mm: float, start_depth_m: float = EXPERIMENT_2_START_M) -> SimulatedTrial:
    """The inner loop steps the piston from 0 to step_mm at t = 0, from rest at start_depth_m;
    recorded until the float reaches the surface or the bottom (the last sample before)."""
    cfg = config.model_copy(update={"initial": InitialParams(depth_m=start_depth_m, piston_mm=0.0),
                                    "faults": ()})
    plant = make_plant(cfg)
    dt_s = 1.0 / RATE_HZ
    u_max = cfg.actuator.max_voltage_v
    s = plant.initial_state()
    t, x, w, z = [0.0], [s.piston_mm], [s.velocity_m_s], [s.depth_m]
    k = 0
    while k < MAX_TRIAL_S * RATE_HZ:
        u = min(max(INNER_LOOP_V_PER_MM * (step_mm - s.piston_mm), -u_max), u_max)
        k += 1
        s = plant.step(s, u, dt_s, k * dt_s)
        if s.modes[1] != BODY_FREE or s.depth_m <= 0.0 or s.depth_m >= cfg.water.bottom_m:
            break   # the sample at the contact (w = 0) ends the trial, unrecorded
        t.append(s.t_s), x.append(s.piston_mm), w.append(s.velocity_m_s), z.append(s.depth_m)
    return SimulatedTrial(f"x: 0 -> {step_mm:+g} mm from {start_depth_m:g} m", np.array(t), np.array(x),
                 np.array(w), np.array(z))


def first_order_response(t_s: np.ndarray, inp: np.ndarray, gain: float, time_constant_s: float,
                         hold: str, y0: float = 0.0) -> np.ndarray:
    """y of tau dy/dt + y = K r(t), y(0) = y0, sampled at t_s, exactly for r held ("zoh") or
    linear ("foh") between samples (eq. 9, 10 without the integrator)."""
    y = np.empty(len(t_s))
    y[0] = yk = y0
    for k in range(len(t_s) - 1):
        h = t_s[k + 1] - t_s[k]
        e = math.exp(-h / time_constant_s)
        if hold == "zoh":
            target = gain * inp[k]
            yk = target + (yk - target) * e
        else:
            # r = r_k + m t: particular solution K (r - tau m).
            m = (inp[k + 1] - inp[k]) / h
            p0 = gain * (inp[k] - time_constant_s * m)
            yk = gain * (inp[k + 1] - time_constant_s * m) + (yk - p0) * e
        y[k + 1] = yk
    return y


def integrate(t_s: np.ndarray, velocity: np.ndarray, y0: float) -> np.ndarray:
    """Position from a velocity by the trapezoidal rule (the velocity is smooth at 50 Hz)."""
    return y0 + np.concatenate(([0.0], np.cumsum(0.5 * (velocity[1:] + velocity[:-1]) * np.diff(t_s))))


def identified_piston(trial: SimulatedTrial, gain_mm_per_s_per_v: float = 0.444,
                      time_constant_s: float = 0.09) -> tuple[np.ndarray, np.ndarray]:
    """(v mm/s, x mm) of eq. 9 driven by the trial's voltage (held, as the plant had it)."""
    v = first_order_response(trial.t_s, trial.input, gain_mm_per_s_per_v, time_constant_s, "zoh")
    return v, _eq9_position(trial, v, gain_mm_per_s_per_v, time_constant_s)


def _eq9_position(trial: SimulatedTrial, v: np.ndarray, k: float, tau: float) -> np.ndarray:
    # Exact for held u: over a step, x advances by K u h + (v_k - K u) tau (1 - e^{-h/tau}).
    h = np.diff(trial.t_s)
    target = k * trial.input[:-1]
    dx = target * h + (v[:-1] - target) * tau * (-np.expm1(-h / tau))
    return trial.position[0] + np.concatenate(([0.0], np.cumsum(dx)))


def identified_body(trial: SimulatedTrial, gain_m_per_s_per_mm: float = 0.0156,
                    time_constant_s: float = 10.1) -> tuple[np.ndarray, np.ndarray]:
    """(w m/s, z m) of eq. 10 (x_n = 0) driven by the trial's piston (linear between samples)."""
    w = first_order_response(trial.t_s, trial.input, -gain_m_per_s_per_mm, time_constant_s, "foh")
    return w, integrate(trial.t_s, w, trial.position[0])


def identify_first_order(trials: list[SimulatedTrial], kind: str,
                         guess: tuple[float, float]) -> tuple[float, float]:
    """(gain, time constant) of a first-order model fitted by least squares to the velocities of
    all trials at once, as the paper's identification (§3.2): kind "piston" (eq. 9, input u held)
    or "body" (eq. 10, input x linear between samples; the gain is a magnitude)."""
    def residuals(p: np.ndarray) -> np.ndarray:
        gain, tau = p
        out = []
        for tr in trials:
            if kind == "piston":
                y_hat = first_order_response(tr.t_s, tr.input, gain, tau, "zoh")
            else:
                y_hat = first_order_response(tr.t_s, tr.input, -gain, tau, "foh")
            out.append(y_hat - tr.velocity)
        return np.concatenate(out)
    sol = least_squares(residuals, np.array(guess), x_scale=np.array(guess),
                        bounds=([0.0, 1e-6], [np.inf, np.inf]))
    return float(sol.x[0]), float(sol.x[1])
