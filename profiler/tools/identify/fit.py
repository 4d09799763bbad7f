"""The output-error fit of eq. 9 or eq. 10 to a set of trials, and its confidence intervals.

The fit is an output-error fit, as MATLAB's System Identification Toolbox makes one: the
model is simulated from the measured input, exactly discretised (zero-order hold for u,
first-order hold for x), with its own initial conditions per trial (x_0, the piston starting
at rest, which the trial's second at 0 V before its mark ensures; or z_0 and w_0), and the
sum of squared differences between the simulated and the measured output is minimised over
all trials at once. The output is the measured position (piston x, depth z), not a velocity
by finite differences: the sensors' noise is white on the position, while a centred
difference makes it coloured and, at 50 Hz, some 35 times larger (0.3 mm of piston noise
becomes 10.6 mm/s). Every parameter but the time constant enters the simulated output
linearly, so the fit is separable (variable projection, Golub and Pereyra): for a time
constant tau the others follow from one linear least-squares problem, and the residual norm
is minimised over log(tau) by a grid and then scipy.optimize.minimize_scalar (bounded).

Confidence intervals, 95 %, two of them, and the larger is the one quoted:
- white residuals (what the toolbox reports): the covariance s² (JᵀJ)⁻¹, J the Jacobian of
  the simulated outputs at the solution in the reported parameters (exact columns for the
  linear ones, a central difference for the time constant), with every trial's initial
  conditions eliminated (the Schur complement: exactly their block of the full covariance),
  s² = RSS / (N - p), Student's t with N - p degrees of freedom;
- clustered by trial, the leave-one-trial-out jackknife (the sandwich B⁻¹ M B⁻¹, B = JᵀJ, M
  the sum over trials of the outer products of each trial's score Jᵀr with its own leverage
  removed, (I - A_g B⁻¹)⁻¹ J_gᵀ r_g with A_g = J_gᵀ J_g, times (G - 1) / G: "CR3", the
  jackknife in closed form; Student's t with G - 1 degrees of freedom for G trials): it
  allows any correlation of the residuals within a trial and is slightly conservative with
  few trials. That matters for the body: the measured piston, its input, carries the
  sensor's noise, whose slow part the body integrates twice (0.3 mm of noise moves the
  simulated depth by a few mm over 30 s, a random walk the white interval knows nothing of:
  over 12 seeds of missions/experiment-body.yaml the white interval is 8 to 11 times too
  narrow, the jackknife 1.2 to 1.3 times too wide), and for a structurally wrong model (the
  physical plant's quadratic drag).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.stats import t as student_t

from profiler.tools.identify.models import (
    Estimate,
    ModelFit,
    TrialFit,
    centred_velocity,
    fill,
    fit_pct,
    free_response,
    held_response,
    ramp_response,
)
from profiler.tools.identify.trials import ACTUATOR, BODY, Trial

#: a simulated (position, velocity)
_Response = tuple[np.ndarray, np.ndarray]

__all__ = ["ACTUATOR_TAU_BOUNDS_S", "BODY_TAU_BOUNDS_S", "PRESSURE_MIN_DEPTH_SPAN_M",
           "depth_span_m", "fit_model"]


def _project(ell: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """(a minus its projection on the columns of ell, Q, R) by Gram-Schmidt: ell has 0 to 2
    columns (np.linalg.qr costs more than the rest of an evaluation)."""
    if ell.shape[1] == 0:
        return a, None, None
    n1 = float(np.linalg.norm(ell[:, 0]))
    q1 = ell[:, 0] / n1
    if ell.shape[1] == 1:
        q, r = q1[:, None], np.array([[n1]])
    else:
        r12 = float(q1 @ ell[:, 1])
        v = ell[:, 1] - r12 * q1
        n2 = float(np.linalg.norm(v))
        q, r = np.column_stack([q1, v / n2]), np.array([[n1, r12], [0.0, n2]])
    return a - q @ (q.T @ a), q, r


class _Separable:
    """The separable least-squares problem of one experiment (see the module docstring).

    For a time constant tau the simulated output of trial i is G_i theta + L_i l_i: theta
    the global linear parameters, l_i the trial's initial conditions:

    - actuator: theta = (K_x[, K_z]), G = (response to u[, minus the response to the depth]),
      l = (x_0) on the position; on the velocity no initial condition (from rest);
    - body: theta = (K_b, c = K_b x_n), G = (minus the response to x, response to 1),
      l = (z_0, w_0) on the depth, (w_0) on the velocity.

    The initial conditions are eliminated trial by trial (Frisch-Waugh-Lovell: project each
    trial's data and G_i on the complement of its L_i), so an evaluation costs one pass over
    the samples, however many trials there are.
    """

    def __init__(self, experiment: str, trials: list[Trial], output: str, pressure: bool):
        self.experiment = experiment
        self.output = output
        self.pressure = pressure
        self.trials = trials
        self.h = [t.period_s for t in trials]
        if experiment == ACTUATOR:
            self.inputs = [t.voltage_v for t in trials]
            self.depths = [fill(t.depth_m) for t in trials] if pressure else None
            measured = [t.piston_mm for t in trials]
        else:
            self.inputs = [fill(t.piston_mm) for t in trials]
            self.depths = None
            measured = [t.depth_m for t in trials]
        self.positions = measured
        self.outputs = measured if output == "position" else [
            centred_velocity(t.t_s, y) for t, y in zip(trials, measured)]
        self.masks = [np.isfinite(y) for y in self.outputs]
        self.ys = [y[m] for y, m in zip(self.outputs, self.masks)]
        self.n = int(sum(len(y) for y in self.ys))

    def responses(self, i: int, tau_s: float) -> tuple[list[_Response], _Response]:
        """([(position, velocity) per unit global parameter], (position, velocity) per unit
        initial velocity) of trial i at tau."""
        u, h = self.inputs[i], self.h[i]
        if self.experiment == ACTUATOR:
            per = [held_response(u, h, tau_s)]
            if self.pressure:
                y, v = held_response(self.depths[i], h, tau_s)
                per.append((-y, -v))
        else:
            y, v = ramp_response(u, h, tau_s)
            y1, v1 = ramp_response(np.ones(len(u)), h, tau_s)
            per = [(-y, -v), (y1, v1)]
        return per, free_response(len(u), h, tau_s)

    def columns(self, i: int, tau_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(G_i, L_i) of trial i at tau, all samples."""
        per, free = self.responses(i, tau_s)
        k = 0 if self.output == "position" else 1
        g = np.column_stack([r[k] for r in per])
        n = len(self.inputs[i])
        if self.experiment == ACTUATOR:
            ell = np.ones((n, 1)) if self.output == "position" else np.zeros((n, 0))
        else:
            ell = np.column_stack([np.ones(n), free[0]]) if self.output == "position" else free[1][:, None]
        return g, ell

    def solve(self, tau_s: float) -> tuple[float, np.ndarray, list[np.ndarray]]:
        """(RSS, theta, the initial conditions of each trial) at tau."""
        g_t, y_t, parts = [], [], []
        for i, (m, y) in enumerate(zip(self.masks, self.ys)):
            g, ell = self.columns(i, tau_s)
            g, ell = g[m], ell[m]
            gp, q, r = _project(ell, g)
            yp = y if q is None else y - q @ (q.T @ y)
            g_t.append(gp)
            y_t.append(yp)
            parts.append((g, q, r, y))
        gg, yy = np.vstack(g_t), np.concatenate(y_t)
        scale = np.linalg.norm(gg, axis=0)
        scale[scale == 0] = 1.0
        theta = np.linalg.lstsq(gg / scale, yy, rcond=None)[0] / scale
        res = gg @ theta - yy
        initials = [np.zeros(0) if q is None else np.linalg.solve(r, q.T @ (y - g @ theta))
                    for g, q, r, y in parts]
        return float(res @ res), theta, initials

    def tau_s(self, bounds: tuple[float, float]) -> float:
        lo, hi = math.log(bounds[0]), math.log(bounds[1])
        grid = np.linspace(lo, hi, 25)
        costs = [self.solve(math.exp(g))[0] for g in grid]
        i = int(np.argmin(costs))
        a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        res = minimize_scalar(lambda g: self.solve(math.exp(g))[0], bounds=(a, b), method="bounded",
                              options={"xatol": 1e-6})
        return float(math.exp(res.x))


# Where the time constants are searched, s: from a fraction of the 50 Hz period to far
# beyond anything the trials could show.
ACTUATOR_TAU_BOUNDS_S = (0.002, 5.0)
BODY_TAU_BOUNDS_S = (0.2, 500.0)
# The pressure term of the actuator (eq. 7) is fitted only when the trials' depths span this
# much, m: otherwise it cannot be told from a gain error.
PRESSURE_MIN_DEPTH_SPAN_M = 1.0


def depth_span_m(trials: list[Trial]) -> float:
    """How far apart the trials' depth readings are, m (0 when there are none)."""
    z = np.concatenate([t.depth_m for t in trials]) if trials else np.array([])
    z = z[np.isfinite(z)]
    return float(z.max() - z.min()) if len(z) else 0.0


def fit_model(experiment: str, trials: list[Trial], output: str = "position",
              pressure: bool | None = None) -> ModelFit:
    """Fit eq. 9 (ACTUATOR; with eq. 7's pressure term when `pressure`, by default when the
    trials' depths span PRESSURE_MIN_DEPTH_SPAN_M) or eq. 10 (BODY) to the trials by output
    error on the measured position (output "position") or on its centred differences
    ("velocity", as the paper's toolbox fit). See the module docstring."""
    if not trials:
        raise ValueError("no trials to fit")
    if output not in ("position", "velocity"):
        raise ValueError(f"output must be 'position' or 'velocity', got {output!r}")
    if experiment != ACTUATOR:
        pressure = False
    elif pressure is None:
        pressure = depth_span_m(trials) >= PRESSURE_MIN_DEPTH_SPAN_M
    prob = _Separable(experiment, trials, output, pressure)
    tau = prob.tau_s(ACTUATOR_TAU_BOUNDS_S if experiment == ACTUATOR else BODY_TAU_BOUNDS_S)
    rss, theta, initials = prob.solve(tau)
    gain = float(theta[0])
    neutral = float(theta[1]) / gain if experiment == BODY else None
    k_out = 0 if output == "position" else 1
    j_rows, scores, residuals = _jacobian(prob, tau, theta, initials, neutral)
    fits = [_trial_fit(prob, i, tau, theta, initials[i], k_out) for i in range(len(trials))]
    jj = np.vstack(j_rows)
    p = jj.shape[1] + sum(len(v) for v in initials)
    ci, ci_r = _intervals(jj, scores, rss, max(prob.n - p, 1))
    est = [Estimate(v, float(a), float(b)) for v, a, b in zip(
        [abs(gain), tau] + ([neutral] if experiment == BODY else [float(theta[1])] if pressure else []),
        ci, ci_r)]
    return ModelFit(experiment, output, est[0], est[1],
                    est[2] if experiment == BODY else None,
                    est[2] if experiment == ACTUATOR and pressure else None,
                    math.sqrt(rss / prob.n), _lag1(residuals), prob.n, p, fits)


def _jacobian(prob: _Separable, tau: float, theta: np.ndarray, initials: list[np.ndarray],
              neutral: float | None) -> tuple[list[np.ndarray], list[tuple], list[np.ndarray]]:
    """Per trial: the Jacobian in the reported parameters (K, tau, then x_n or K_z), its rows
    projected on the complement of the trial's initial conditions' columns (the Schur
    complement, whose inverse is the reported parameters' block of the whole covariance);
    the trial's score and information (J'r, J'J); its residuals."""
    gain = float(theta[0])
    d = 1e-4 * tau
    j_rows, scores, residuals = [], [], []
    for i in range(len(prob.trials)):
        m = prob.masks[i]
        g, ell = prob.columns(i, tau)
        g_p, ell_p = prob.columns(i, tau + d)
        g_m, ell_m = prob.columns(i, tau - d)
        l0 = initials[i]
        pred_out = g @ theta + ell @ l0
        dtau = ((g_p @ theta + ell_p @ l0) - (g_m @ theta + ell_m @ l0)) / (2 * d)
        if prob.experiment == ACTUATOR:
            cols = [g[:, 0], dtau] + ([g[:, 1]] if prob.pressure else [])
        else:
            cols = [g[:, 0] + neutral * g[:, 1], dtau, gain * g[:, 1]]
        jac = np.column_stack(cols)[m]
        jm, _, _ = _project(ell[m], jac)
        r = pred_out[m] - prob.ys[i]
        j_rows.append(jm)
        scores.append((jm.T @ r, jm.T @ jm))
        residuals.append(r)
    return j_rows, scores, residuals


def _intervals(jj: np.ndarray, scores: list[tuple], rss: float,
               dof: int) -> tuple[np.ndarray, np.ndarray]:
    """The 95 % half-widths of the reported parameters: (white residuals, clustered by
    trial); the clustered ones are NaN for a single trial."""
    k = jj.shape[1]
    bread = np.linalg.pinv(jj.T @ jj)
    ci = float(student_t.ppf(0.975, dof)) * np.sqrt(np.maximum(np.diag(bread * (rss / dof)), 0.0))
    n_tr = len(scores)
    if n_tr < 2:
        return ci, np.full(k, math.nan)
    # CR3, the leave-one-trial-out jackknife in closed form: each trial's score with its
    # own leverage removed, (I - A_g B)^-1 J_g'r_g with A_g = J_g'J_g.
    eye = np.eye(k)
    adjusted = [np.linalg.solve(eye - a_g @ bread, s_g) for s_g, a_g in scores]
    meat = sum(np.outer(s_g, s_g) for s_g in adjusted)
    robust = (n_tr - 1) / n_tr * bread @ meat @ bread
    return ci, float(student_t.ppf(0.975, n_tr - 1)) * np.sqrt(np.maximum(np.diag(robust), 0.0))


def _trial_fit(prob: _Separable, i: int, tau: float, theta: np.ndarray, initial: np.ndarray,
               k_out: int) -> TrialFit:
    """Position and velocity of trial i under the model; the initial position of a velocity
    fit (which does not have one) is the least-squares one."""
    tr = prob.trials[i]
    per, free = prob.responses(i, tau)
    pos = sum(c * r[0] for c, r in zip(theta, per))
    vel = sum(c * r[1] for c, r in zip(theta, per))
    y = prob.positions[i]
    if prob.experiment == BODY:
        w0 = float(initial[1] if k_out == 0 else initial[0])
        pos, vel = pos + w0 * free[0], vel + w0 * free[1]
    ok = np.isfinite(y)
    pos = pos + (float(initial[0]) if k_out == 0 else float(np.mean(y[ok] - pos[ok])))
    measured_v = centred_velocity(tr.t_s, y)
    if prob.experiment == ACTUATOR:
        # the true velocity by the same centred differences, of the true and the simulated
        # position: what the measured velocity would be without noise
        true_v = centred_velocity(tr.t_s, tr.true_piston_mm) if tr.true_piston_mm is not None else None
        model_v = centred_velocity(tr.t_s, pos)
    else:
        true_v, model_v = tr.true_velocity_m_s, vel
    return TrialFit(
        tr.name, tr.log, int(np.sum(ok)), tr.t_s, y, pos, measured_v, vel, true_v,
        fit_pct(y, pos), fit_pct(measured_v, vel),
        fit_pct(true_v, model_v) if true_v is not None else None)


def _lag1(residuals: list[np.ndarray]) -> float:
    num = den = 0.0
    for r in residuals:
        if len(r) > 1:
            num += float(np.dot(r[1:], r[:-1]))
            den += float(np.dot(r, r))
    return num / den if den > 0 else 0.0
