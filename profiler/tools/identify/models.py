"""The first-order models' exact responses, the fit's results, and the fit measure.

Fit: 100 (1 - |y - y_hat| / |y - mean(y)|), MATLAB's normalised RMS (NRMSE) fit, per trial, on
the fitted output (position or depth) and on the velocity (centred differences of the
measured position, as the paper's Figures 7 and 8 show it); in simulation also on the true
velocity (/sim/truth), which noise does not blur.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import lfilter

__all__ = ["Estimate", "ModelFit", "TrialFit", "centred_velocity", "fill", "fit_pct",
           "free_response", "held_response", "ramp_response"]


def fill(values: np.ndarray) -> np.ndarray:
    """Missing inputs interpolated linearly (held at the ends)."""
    ok = np.isfinite(values)
    if ok.all():
        return values
    k = np.arange(len(values))
    return np.interp(k, k[ok], values[ok])


def held_response(u: np.ndarray, h_s: float, tau_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(y, dy/dt) of dy/dt = v, tau dv/dt + v = u, from rest at 0, u held over each period
    (zero-order hold), exactly: eq. 9 per unit gain (u in V, y in mm for K_x in mm/s per V)."""
    e = math.exp(-h_s / tau_s)
    a = tau_s * (1.0 - e)
    v = lfilter([0.0, 1.0 - e], [1.0, -e], u)
    dy = a * v[:-1] + (h_s - a) * u[:-1]
    return np.concatenate(([0.0], np.cumsum(dy))), v


def ramp_response(r: np.ndarray, h_s: float, tau_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(y, dy/dt) of dy/dt = w, tau dw/dt + w = r, from rest at 0, r linear between samples
    (first-order hold), exactly: eq. 10 per unit gain (r = x in mm, y in m for K_b in m/s
    per mm)."""
    e = math.exp(-h_s / tau_s)
    a = tau_s * (1.0 - e)
    m = np.diff(r) / h_s
    s = r[1:] - e * r[:-1] - a * m
    w = lfilter([1.0], [1.0, -e], np.concatenate(([0.0], s)))
    dy = r[:-1] * h_s + m * (0.5 * h_s * h_s - tau_s * h_s) + (w[:-1] - r[:-1] + tau_s * m) * a
    return np.concatenate(([0.0], np.cumsum(dy))), w


def free_response(n: int, h_s: float, tau_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(y, dy/dt) with no input from y = 0, dy/dt = 1: the unit initial velocity."""
    powers = math.exp(-h_s / tau_s) ** np.arange(n)
    return tau_s * (1.0 - powers), powers


@dataclass(frozen=True)
class Estimate:
    """A fitted parameter and its 95 % intervals (half-widths): `ci95` assuming white
    residuals (the Jacobian and the residual variance), `ci95_robust` clustered by trial (any
    correlation within a trial); `ci95_max` is the larger, the one to quote."""

    value: float
    ci95: float
    ci95_robust: float

    @property
    def ci95_max(self) -> float:
        vals = [v for v in (self.ci95, self.ci95_robust) if math.isfinite(v)]
        return max(vals) if vals else math.nan

    @property
    def relative_ci95(self) -> float:
        return self.ci95_max / abs(self.value) if self.value else math.inf


@dataclass(frozen=True)
class TrialFit:
    """One trial under the fitted model."""

    name: str
    log: str
    samples: int
    t_s: np.ndarray
    output: np.ndarray           # measured position (piston mm) or depth (m), NaN where missing
    predicted: np.ndarray        # simulated
    velocity: np.ndarray         # centred differences of the measured output (NaN at the ends)
    predicted_velocity: np.ndarray
    true_velocity: np.ndarray | None   # simulation: centred differences of the true piston, or w
    fit_pct: float               # on the position or depth
    fit_velocity_pct: float      # on the centred-difference velocity (Figures 7, 8)
    fit_true_velocity_pct: float | None


@dataclass(frozen=True)
class ModelFit:
    """A first-order model fitted to the trials of one experiment."""

    experiment: str
    output: str                  # what was fitted: "position" (piston, depth) or "velocity"
    gain: Estimate               # K_x mm/s per V, or K_b m/s per mm (a magnitude)
    time_constant: Estimate      # s
    neutral: Estimate | None     # body: x_n, mm
    pressure: Estimate | None    # actuator: piston speed lost per metre of depth, mm/s per m
    residual_rms: float          # in the output's unit (mm, m, mm/s, m/s)
    residual_lag1: float         # lag-1 autocorrelation of the residuals
    samples: int
    parameters: int              # with every trial's initial conditions
    trials: list[TrialFit] = field(default_factory=list)

    @property
    def time_constant_s(self) -> float:
        return self.time_constant.value

    @property
    def fit_pct(self) -> float:
        return float(np.mean([t.fit_pct for t in self.trials]))

    @property
    def fit_velocity_pct(self) -> float:
        return float(np.mean([t.fit_velocity_pct for t in self.trials]))

    @property
    def fit_true_velocity_pct(self) -> float | None:
        vals = [t.fit_true_velocity_pct for t in self.trials]
        return float(np.mean(vals)) if vals and all(v is not None for v in vals) else None


def fit_pct(y: np.ndarray, y_hat: np.ndarray) -> float:
    """Normalised RMS fit, %, as MATLAB's `compare`: 100 (1 - |y - y_hat| / |y - mean(y)|),
    over the samples where both are finite."""
    ok = np.isfinite(y) & np.isfinite(y_hat)
    y, y_hat = y[ok], y_hat[ok]
    den = np.linalg.norm(y - np.mean(y)) if len(y) else 0.0
    if not den > 0:
        return math.nan
    return float(100.0 * (1.0 - np.linalg.norm(y - y_hat) / den))


def centred_velocity(t_s: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Centred differences (y_{k+1} - y_{k-1}) / (t_{k+1} - t_{k-1}); NaN at the ends (§3.2)."""
    v = np.full(len(y), math.nan)
    if len(y) > 2:
        v[1:-1] = (y[2:] - y[:-2]) / (t_s[2:] - t_s[:-2])
    return v
