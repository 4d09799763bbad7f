"""The neutral position from a hold (docs/calibrate.md, the paper's §4.2).

The paper's finding: with zero steady depth error the integrator of the depth PI equals the
piston position of neutral buoyancy x_n. Waiting for an integrator is slow (minutes) and, with
the pressure load on the piston, not exact (docs/design.md#two-caveats-of-the-model). This
module estimates x_n directly from what the float measures while it holds a depth, with an
uncertainty that says when the estimate is good enough.

The estimator: eq. 10, tau_b dw/dt + w = -K_b (x - x_n(z)), multiplied by a smooth window
phi(t) that vanishes with its slope at both ends of the hold [t0, t1] and integrated by parts
twice, involves the depth readings only, never a derivative of them:

    x_n(z_bar) = [ int phi x dt + (M int phi'' z dt - D int phi' z dt) ] / int phi dt

with M = tau_b / K_b (mm s²/m) and D = 1 / K_b (mm s/m), phi = sin²(pi (t - t0) / T) and z_bar
the phi-weighted mean depth. It is exact for any motion of the float in the window (no steady
state needed): the mean piston position carries x_n, the two integrals correct for the
float's acceleration (inertia term) and speed (damping term) over the window. The piston term
uses the measured (or estimated) piston position, never the reference or an integrator: under
the pressure load the piston stops short of its reference
(docs/design.md#two-caveats-of-the-model).

Uncertainty (standard, mm), recomputed from the data at every evaluation, so it shrinks as
the window grows and as the float holds more quietly:
- sensor noise, propagated exactly through the linear estimate (white noise; the noise level
  is the configured one or the one measured from the readings' tick-to-tick differences,
  whichever is larger);
- the body model: the inertia term is counted with a relative uncertainty
  `body_model_uncertainty` (the targets of docs/design.md#targets allow ±30 % model error);
  eq. 10's linear damping is a linearisation at the sinking speed of the identification
  (eq. 8), and a hovering float with quadratic drag has almost none
  (docs/design.md#two-caveats-of-the-model), so the damping term is counted at
  `hover_damping_fraction` of its eq.-10 value with the rest of the range [0, 1] of it as its
  uncertainty.
Several windows ending now are tried (starting every `window_step_s` from the hold's start,
at least `min_window_s` long); the one with the smallest uncertainty is the estimate, so the
transient after the dive is left out once it costs more than it brings.

Convergence, the stated criterion: the uncertainty is at most `target_uncertainty_mm` while
the float holds the depth (within `hold_tolerance_m` of the target). With several depths the
neutral position's drift with depth is the weighted least-squares line through the points.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from common.model_params import BodyParams, SensorParams
from profiler.tools.calibration.file import CalibrationPoint

if TYPE_CHECKING:
    from profiler.brain.config import CalibrateParams

__all__ = ["HoldEstimator", "NeutralEstimate", "fit_line", "neutral_from_hold", "window_mean"]


@dataclass(frozen=True, slots=True)
class NeutralEstimate:
    """x_n over one window of a hold, with its standard uncertainty and its parts (mm)."""

    neutral_mm: float        # x_n at depth_m
    uncertainty_mm: float    # combined standard uncertainty
    depth_m: float           # phi-weighted mean depth of the window
    start_s: float           # the window [start_s, end_s]
    end_s: float
    mean_piston_mm: float    # phi-weighted mean piston position
    inertia_mm: float        # M int phi'' z / int phi
    damping_mm: float        # the damping term as counted (hover_damping_fraction of eq. 10's)
    noise_mm: float          # uncertainty from sensor noise
    model_mm: float          # uncertainty from the body model

    @property
    def window_s(self) -> float:
        return self.end_s - self.start_s


def _window(t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(trapezoid weights, phi, phi', phi'') of the sin² window over t_s."""
    t0, t1 = t_s[0], t_s[-1]
    span = t1 - t0
    s = (t_s - t0) / span
    w = np.empty_like(t_s)
    d = np.diff(t_s)
    w[0], w[-1] = 0.5 * d[0], 0.5 * d[-1]
    w[1:-1] = 0.5 * (d[:-1] + d[1:])
    phi = np.sin(np.pi * s) ** 2
    d1 = (np.pi / span) * np.sin(2.0 * np.pi * s)
    d2 = (2.0 * np.pi ** 2 / span ** 2) * np.cos(2.0 * np.pi * s)
    return w, phi, d1, d2


def window_mean(t_s: np.ndarray, values: np.ndarray, start_s: float, end_s: float) -> float:
    """The phi-weighted mean of `values` over [start_s, end_s]: what the estimator's neutral
    position is the mean of (in simulation: the truth to compare it with)."""
    t_s, values = np.asarray(t_s, float), np.asarray(values, float)
    m = (t_s >= start_s - 1e-9) & (t_s <= end_s + 1e-9)
    w, phi, _, _ = _window(t_s[m])
    return float(np.sum(w * phi * values[m]) / np.sum(w * phi))


def neutral_from_hold(t_s: np.ndarray, depth_m: np.ndarray, piston_mm: np.ndarray,
                      body: BodyParams, sensors: SensorParams, params: CalibrateParams) -> NeutralEstimate:
    """x_n from one window of a hold: times (s), depth (m) and piston position (mm) readings,
    increasing times, no gaps (a missing reading replaced by its estimate). Pure."""
    t_s = np.asarray(t_s, float)
    z = np.asarray(depth_m, float)
    x = np.asarray(piston_mm, float)
    if t_s.size < 5 or not t_s[-1] > t_s[0]:
        raise ValueError("a window needs at least 5 samples over a positive time")
    w, phi, d1, d2 = _window(t_s)
    wphi = w * phi
    area_s = float(np.sum(wphi))                                  # int phi dt = T/2
    z_bar_m = float(np.sum(wphi * z) / area_s)
    dz_m = z - z_bar_m                             # numerically kinder; int phi', phi'' = 0
    inertia_mm_s2_per_m = body.time_constant_s / body.gain_m_per_s_per_mm     # M = tau_b / K_b
    damping_mm_s_per_m = 1.0 / body.gain_m_per_s_per_mm                       # D = 1 / K_b
    f = params.hover_damping_fraction
    mean_x_mm = float(np.sum(wphi * x) / area_s)
    inertia_mm = inertia_mm_s2_per_m * float(np.sum(w * d2 * dz_m)) / area_s
    damping_eq10_mm = -damping_mm_s_per_m * float(np.sum(w * d1 * dz_m)) / area_s
    neutral_mm = mean_x_mm + inertia_mm + f * damping_eq10_mm
    # Sensor noise through the linear estimate (white, at the larger of configured / measured).
    piston_var_mm2 = max(sensors.piston_noise_mm ** 2, 0.5 * float(np.var(np.diff(x))))
    depth_var_m2 = max(sensors.depth_noise_m ** 2 + sensors.depth_resolution_m ** 2 / 12.0,
                       0.5 * float(np.var(np.diff(z))))
    noise_mm = math.sqrt(piston_var_mm2 * float(np.sum(wphi ** 2))
                         + depth_var_m2 * float(np.sum((w * (inertia_mm_s2_per_m * d2
                                                             - f * damping_mm_s_per_m * d1)) ** 2))) / area_s
    model_mm = math.hypot(params.body_model_uncertainty * inertia_mm, max(f, 1.0 - f) * damping_eq10_mm)
    return NeutralEstimate(neutral_mm, math.hypot(noise_mm, model_mm), z_bar_m, float(t_s[0]), float(t_s[-1]),
                           mean_x_mm, inertia_mm, f * damping_eq10_mm, noise_mm, model_mm)


class HoldEstimator:
    """Collects one hold's readings; `best()` is the estimate over the best window ending now."""

    def __init__(self, body: BodyParams, sensors: SensorParams, params: CalibrateParams):
        self.body, self.sensors, self.params = body, sensors, params
        self._t: list[float] = []
        self._z: list[float] = []
        self._x: list[float] = []

    def add(self, t_s: float, depth_m: float, piston_mm: float) -> None:
        self._t.append(t_s)
        self._z.append(depth_m)
        self._x.append(piston_mm)

    @property
    def duration_s(self) -> float:
        return self._t[-1] - self._t[0] if self._t else 0.0

    def best(self) -> NeutralEstimate | None:
        """The smallest-uncertainty estimate among the windows ending at the last sample that
        start every window_step_s from the first and are at least min_window_s long."""
        p = self.params
        if self.duration_s < p.min_window_s:
            return None
        t = np.asarray(self._t)
        z = np.asarray(self._z)
        x = np.asarray(self._x)
        best: NeutralEstimate | None = None
        start = t[0]
        while t[-1] - start >= p.min_window_s - 1e-9:
            k = int(np.searchsorted(t, start - 1e-9))
            e = neutral_from_hold(t[k:], z[k:], x[k:], self.body, self.sensors, p)
            if best is None or e.uncertainty_mm < best.uncertainty_mm:
                best = e
            start += p.window_step_s
        return best


def fit_line(points: Sequence[CalibrationPoint], depth_m: float,
             prior_drift_mm_per_m: float) -> tuple[float, float, float, float]:
    """(x_n at depth_m, drift mm/m, uncertainty of x_n at depth_m, uncertainty of the drift):
    the weighted least-squares line through the points (weights 1/u²); with one depth, or all
    at one depth, the drift is `prior_drift_mm_per_m` (not measured, uncertainty nan)."""
    z = np.array([p.depth_m for p in points])
    n = np.array([p.neutral_piston_mm for p in points])
    u = np.array([max(p.uncertainty_mm, 1e-6) for p in points])
    wts = 1.0 / u ** 2
    if len(points) < 2 or np.ptp(z) < 1e-6:
        # x_n(depth_m) from each point through the prior slope, weighted mean
        at = n + prior_drift_mm_per_m * (depth_m - z)
        return (float(np.sum(wts * at) / np.sum(wts)), prior_drift_mm_per_m,
                float(1.0 / math.sqrt(np.sum(wts))), math.nan)
    a = np.column_stack([np.ones_like(z), z - depth_m])
    cov = np.linalg.inv(a.T @ (wts[:, None] * a))
    coef = cov @ (a.T @ (wts * n))
    return float(coef[0]), float(coef[1]), math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1])
