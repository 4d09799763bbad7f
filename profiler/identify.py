"""Model identification from the experiment trials in run logs (`profiler identify`, §3.2).

The logs' /mission/event `trial_start` and `trial_end` marks (profiler.experiment) delimit
each trial; /float/state gives its input and output at every tick:

- actuator_step trials (experiment 1) identify eq. 9, X(s)s = K_x / (tau_x s + 1) U(s): input
  the commanded voltage u (held over each sample period, as the HAL applies it), output the
  measured piston position x.
- piston_step trials (experiment 2) identify eq. 10, Z(s)s = -K_b / (tau_b s + 1) (X(s) - x_n):
  input the measured piston position (linear between samples), output the measured depth z;
  the neutral position x_n is fitted too (the paper assumed 0).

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

Fit: 100 (1 - |y - y_hat| / |y - mean(y)|), MATLAB's normalised RMS (NRMSE) fit, per trial, on
the fitted output (position or depth) and on the velocity (centred differences of the
measured position, as the paper's Figures 7 and 8 show it); in simulation also on the true
velocity (/sim/truth), which noise does not blur.

Pure functions and frozen results: no printing, no files (the CLI reads and writes).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np
from pydantic import Field
from scipy.optimize import minimize_scalar
from scipy.signal import lfilter
from scipy.stats import t as student_t

from hal.errors import Problem
from hal.params import Params
from profiler.config import FloatConfig
from profiler.log import FLOAT_STATE, MISSION_EVENT, SIM_TRUTH, LogContents

ACTUATOR = "actuator"   # experiment 1, eq. 9
BODY = "body"           # experiment 2, eq. 10
_KIND_OF_STATE = {"actuator_step": ACTUATOR, "piston_step": BODY}


class IdentifyLimits(Params):
    """When a trial is too poor to fit: it is left out, with a message naming log and trial."""

    max_missing_fraction: float = Field(
        0.1, ge=0, lt=1, description="readings missing (null) in a trial, fraction")
    min_step_s: float = Field(
        1.0, gt=0, description="actuator: the voltage must be on this long, s (a few tau_x at least)")
    min_travel_mm: float = Field(
        5.0, gt=0, description="actuator: the piston must travel this far, mm (17 times the 0.3 mm noise)")
    stall_fraction: float = Field(
        0.5, gt=0, lt=1, description="actuator: a piston slower than this share of its mean speed over "
                                     "its last stall_travel_mm with the voltage on had stopped (an end "
                                     "stop, a stall)")
    stall_travel_mm: float = Field(
        3.0, gt=0, description="actuator: see stall_fraction, mm (10 times the 0.3 mm noise: the "
                               "speed over it is known to about 5 %)")
    surface_contact_m: float = Field(
        0.1, ge=0, description="body: a depth under this is the float at the surface, not free "
                               "motion; the trial is cut there, m")
    min_free_s: float = Field(
        8.0, gt=0, description="body: free motion needed after the step, s (about tau_b: shorter "
                               "trials tell only K_b / tau_b)")
    min_depth_change_m: float = Field(
        0.2, gt=0, description="body: the float must move this far after the step, m (100 times "
                               "the 2 mm depth noise)")
    bottom_window_s: float = Field(
        1.0, gt=0, description="body: the float stopped (the bottom) when it moves less than "
                               "bottom_speed_m_s over this long, s")
    bottom_speed_m_s: float = Field(0.005, gt=0, description="body: see bottom_window_s, m/s")
    uneven_time_fraction: float = Field(
        0.05, gt=0, description="sample intervals must agree to this fraction of the period")


@dataclass(frozen=True)
class Trial:
    """One trial as logged: its samples from trial_start to trial_end (inclusive)."""

    log: str
    number: int                  # the executive's trial number in its log
    segment: int | None
    experiment: str              # ACTUATOR or BODY
    label: str                   # e.g. "u = +2.5 V from -20 mm"
    params: dict[str, float]     # key=value pairs of the trial_start reason
    t_s: np.ndarray
    voltage_v: np.ndarray
    piston_mm: np.ndarray        # measured (NaN where null)
    depth_m: np.ndarray          # measured (NaN where null)
    true_piston_mm: np.ndarray | None = None   # /sim/truth, simulation only
    true_depth_m: np.ndarray | None = None
    true_velocity_m_s: np.ndarray | None = None

    @property
    def name(self) -> str:
        seg = f", segment {self.segment}" if self.segment is not None else ""
        return f"trial {self.number} ({self.label}{seg})"

    @property
    def period_s(self) -> float:
        return float(np.median(np.diff(self.t_s)))

    def cut(self, end: int) -> "Trial":
        """The trial up to sample `end` (exclusive)."""
        def c(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a[:end]
        return Trial(self.log, self.number, self.segment, self.experiment, self.label, self.params,
                     self.t_s[:end], self.voltage_v[:end], self.piston_mm[:end], self.depth_m[:end],
                     c(self.true_piston_mm), c(self.true_depth_m), c(self.true_velocity_m_s))


@dataclass(frozen=True)
class Found:
    """What a log holds for identification: the usable trials, and the others' reasons."""

    trials: list[Trial]
    left_out: list[Problem]
    notes: list[Problem]


_PAIRS = re.compile(r"([A-Za-z_]+)=([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)")


def parse_reason(reason: str) -> dict[str, float]:
    """The key=value numbers of a trial event's reason."""
    return {k: float(v) for k, v in _PAIRS.findall(reason)}


def _outcome(reason: str) -> str:
    m = re.search(r"outcome=(\w+)", reason)
    return m.group(1) if m else ""


def _label(experiment: str, p: dict[str, float]) -> str:
    if experiment == ACTUATOR:
        return f"u = {p.get('voltage_v', math.nan):+g} V from {p.get('start_mm', math.nan):+g} mm"
    return (f"x: {p.get('from_mm', math.nan):+.3g} -> {p.get('to_mm', math.nan):+.3g} mm "
            f"(step {p.get('step_mm', math.nan):+g} mm)")


def _column(rows: list[dict], key: str) -> np.ndarray:
    return np.array([math.nan if r.get(key) is None else float(r[key]) for r in rows])


def find_trials(contents: LogContents) -> Found:
    """The trials in one log, each from its trial_start to its trial_end mark. A trial with
    no end (aborted, or the log ends first) is left out with its reason."""
    path = contents.path
    states = contents.topic(FLOAT_STATE)
    events = contents.topic(MISSION_EVENT)
    t_states = np.array([s["t_s"] for s in states], dtype=float)
    truth = contents.topic(SIM_TRUTH)
    truth_by_t = {m["t_s"]: m for m in truth} if truth else None
    trials: list[Trial] = []
    left_out: list[Problem] = []
    notes: list[Problem] = []
    open_start: dict | None = None
    for ev in events:
        kind = ev.get("kind")
        if kind == "trial_start":
            if open_start is not None:
                left_out.append(_named(path, open_start, "no trial_end before the next trial started"))
            open_start = ev
        elif kind == "trial_end" and open_start is not None:
            start, open_start = open_start, None
            outcome = _outcome(ev.get("reason", ""))
            if outcome == "aborted":
                left_out.append(_named(path, start, f"aborted: {ev.get('reason', '')}"))
                continue
            if outcome == "stalled":
                left_out.append(_named(path, start, f"saturated: the piston stopped with the voltage "
                                                    f"on ({ev.get('reason', '')})"))
                continue
            experiment = _KIND_OF_STATE.get(start.get("from_state", ""))
            if experiment is None:
                notes.append(_named(path, start, f"unknown experiment state {start.get('from_state')!r}"))
                continue
            lo = int(np.searchsorted(t_states, start["t_s"], side="left"))
            hi = int(np.searchsorted(t_states, ev["t_s"], side="right"))
            rows = states[lo:hi]
            if len(rows) < 3:
                left_out.append(_named(path, start, f"only {len(rows)} samples"))
                continue
            params = parse_reason(start.get("reason", ""))
            t = _column(rows, "t_s")
            true = [truth_by_t.get(r["t_s"]) for r in rows] if truth_by_t is not None else None
            have_truth = true is not None and all(m is not None for m in true)
            trials.append(Trial(
                path, _trial_number(start), start.get("segment"), experiment, _label(experiment, params), params, t,
                _column(rows, "voltage_v"), _column(rows, "piston_mm"), _column(rows, "depth_m"),
                _column(true, "piston_mm") if have_truth else None,
                _column(true, "depth_m") if have_truth else None,
                _column(true, "velocity_m_s") if have_truth else None))
    if open_start is not None:
        end = f" (the log ends at t = {t_states[-1]:.2f} s)" if len(t_states) else ""
        left_out.append(_named(path, open_start, f"no trial_end: the trial did not finish{end}"))
    return Found(trials, left_out, notes)


def _trial_number(event: dict) -> int:
    m = re.search(r"trial (\d+)", event.get("reason", ""))
    return int(m.group(1)) if m else -1


def _named(path: str, start: dict, message: str) -> Problem:
    experiment = _KIND_OF_STATE.get(start.get("from_state", ""), "?")
    label = _label(experiment, parse_reason(start.get("reason", ""))) if experiment != "?" else ""
    seg = start.get("segment")
    where = f"trial {_trial_number(start)} ({label}{', segment ' + str(seg) if seg is not None else ''})"
    return Problem(f"{where} at t = {start.get('t_s', math.nan):.2f} s: left out: {message}", path)


# --------------------------------------------------------------------------- screening

def screen(trial: Trial, limits: IdentifyLimits) -> tuple[Trial | None, str | None]:
    """(the trial, possibly cut, or None; why it was cut or left out, or None)."""
    dt = np.diff(trial.t_s)
    h = float(np.median(dt))
    if not h > 0 or np.max(np.abs(dt - h)) > limits.uneven_time_fraction * h:
        return None, f"the samples are not evenly spaced (period {h:g} s, intervals {dt.min():g} to {dt.max():g} s)"
    if trial.experiment == ACTUATOR:
        return _screen_actuator(trial, limits, h)
    return _screen_body(trial, limits, h)


def _missing(values: np.ndarray) -> float:
    return float(np.mean(~np.isfinite(values)))


def _screen_actuator(trial: Trial, limits: IdentifyLimits, h: float) -> tuple[Trial | None, str | None]:
    missing = _missing(trial.piston_mm)
    if missing > limits.max_missing_fraction:
        return None, f"{100 * missing:.0f} % of the piston readings are missing"
    # The last tick's command belongs to what follows the trial (it acts after the last sample).
    on = np.nonzero(trial.voltage_v[:-1] != 0.0)[0]
    if not len(on):
        return None, "the voltage was never on"
    duration = (on[-1] - on[0] + 1) * h
    if duration < limits.min_step_s:
        return None, f"too short: the voltage was on for {duration:.2f} s (at least {limits.min_step_s:g} s)"
    x = trial.piston_mm
    ok = np.isfinite(x)
    first = _mean_around(x, ok, on[0], -1, round(0.5 / h))
    last = _mean_around(x, ok, on[-1] + 1, +1, round(0.5 / h))
    travel = abs(last - first)
    if not travel >= limits.min_travel_mm:
        return None, (f"too short: the piston travelled {travel:.2f} mm (at least "
                      f"{limits.min_travel_mm:g} mm)")
    mean_speed = travel / duration
    window_s = limits.stall_travel_mm / mean_speed
    window = max(3, round(window_s / h))
    if len(on) >= 2 * window:
        k = np.arange(len(trial.t_s))
        seg = on[-window:]
        sel = seg[ok[seg]]
        end_speed = abs(np.polyfit(k[sel] * h, x[sel], 1)[0]) if len(sel) > 2 else 0.0
        if end_speed < limits.stall_fraction * mean_speed:
            return None, (f"saturated: the piston stopped with the voltage on (at {x[sel].mean():+.1f} mm: "
                          f"{end_speed:.2f} mm/s over the last {window_s:.2g} s against "
                          f"{mean_speed:.2f} mm/s on average): an end stop or a stall")
    return trial, None


def _mean_around(x: np.ndarray, ok: np.ndarray, at: int, direction: int, n: int) -> float:
    idx = np.arange(at - n, at) if direction < 0 else np.arange(at, at + n)
    idx = idx[(idx >= 0) & (idx < len(x))]
    idx = idx[ok[idx]]
    return float(np.mean(x[idx])) if len(idx) else math.nan


def _screen_body(trial: Trial, limits: IdentifyLimits, h: float) -> tuple[Trial | None, str | None]:
    for name, values in (("depth", trial.depth_m), ("piston", trial.piston_mm)):
        missing = _missing(values)
        if missing > limits.max_missing_fraction:
            return None, f"{100 * missing:.0f} % of the {name} readings are missing"
    z = trial.depth_m
    step_k = _step_index(trial)
    note = None
    end = len(z)
    shallow = np.nonzero(np.isfinite(z) & (z < limits.surface_contact_m))[0]
    if len(shallow):
        end = int(shallow[0])
        note = f"cut at t = {trial.t_s[end]:.2f} s: at the surface (depth under {limits.surface_contact_m:g} m)"
    # The bottom (or anything that holds the float): it stops moving while it should not.
    window = max(3, round(limits.bottom_window_s / h))
    zz = np.where(np.isfinite(z), z, np.nan)
    for k in range(step_k + window, end - window, max(1, window // 2)):
        seg = zz[k:k + window]
        seg = seg[np.isfinite(seg)]
        if len(seg) > 2 and abs(seg[-1] - seg[0]) < limits.bottom_speed_m_s * window * h:
            moved = abs(np.nanmean(zz[k:k + window]) - np.nanmean(zz[step_k:step_k + window]))
            if moved > limits.min_depth_change_m:
                end = k
                note = f"cut at t = {trial.t_s[k]:.2f} s: the float stopped moving (the bottom?)"
                break
    free_s = (end - step_k) * h
    if free_s < limits.min_free_s:
        why = note + ", leaving" if note else "too short:"
        return None, (f"{why} {free_s:.1f} s of free motion after the step (at least "
                      f"{limits.min_free_s:g} s)")
    seg = z[step_k:end]
    seg = seg[np.isfinite(seg)]
    if len(seg) < 2 or abs(seg[-1] - seg[0]) < limits.min_depth_change_m:
        moved = abs(seg[-1] - seg[0]) if len(seg) >= 2 else 0.0
        return None, (f"the float moved {moved:.3f} m after the step (at least "
                      f"{limits.min_depth_change_m:g} m)")
    return (trial.cut(end) if end < len(z) else trial), note


def _step_index(trial: Trial) -> int:
    """The first sample after the piston step of a body trial: where the piston has moved
    half way to its new position (the whole trial when that is not seen)."""
    x = trial.piston_mm
    p = trial.params
    if "from_mm" in p and "to_mm" in p and p["to_mm"] != p["from_mm"]:
        half = 0.5 * (p["from_mm"] + p["to_mm"])
        past = (x - half) * math.copysign(1.0, p["to_mm"] - p["from_mm"]) > 0
        idx = np.nonzero(past & np.isfinite(x))[0]
        if len(idx):
            return int(idx[0])
    return 0


# --------------------------------------------------------------------------- models

def _fill(values: np.ndarray) -> np.ndarray:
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
            self.depths = [_fill(t.depth_m) for t in trials] if pressure else None
            measured = [t.piston_mm for t in trials]
        else:
            self.inputs = [_fill(t.piston_mm) for t in trials]
            self.depths = None
            measured = [t.depth_m for t in trials]
        self.positions = measured
        self.outputs = measured if output == "position" else [
            centred_velocity(t.t_s, y) for t, y in zip(trials, measured)]
        self.masks = [np.isfinite(y) for y in self.outputs]
        self.ys = [y[m] for y, m in zip(self.outputs, self.masks)]
        self.n = int(sum(len(y) for y in self.ys))

    def responses(self, i: int, tau_s: float) -> tuple[list[tuple[np.ndarray, np.ndarray]], tuple[np.ndarray, np.ndarray]]:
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
    # The Jacobian in the reported parameters (K, tau, then x_n or K_z), each trial's rows
    # projected on the complement of its initial conditions' columns: the Schur complement,
    # whose inverse is the reported parameters' block of the whole covariance.
    d = 1e-4 * tau
    j_rows, scores, residuals, fits = [], [], [], []
    for i, tr in enumerate(trials):
        m = prob.masks[i]
        g, ell = prob.columns(i, tau)
        g_p, ell_p = prob.columns(i, tau + d)
        g_m, ell_m = prob.columns(i, tau - d)
        l0 = initials[i]
        pred_out = g @ theta + ell @ l0
        dtau = ((g_p @ theta + ell_p @ l0) - (g_m @ theta + ell_m @ l0)) / (2 * d)
        if experiment == ACTUATOR:
            cols = [g[:, 0], dtau] + ([g[:, 1]] if pressure else [])
        else:
            cols = [g[:, 0] + neutral * g[:, 1], dtau, gain * g[:, 1]]
        jac = np.column_stack(cols)[m]
        jm, _, _ = _project(ell[m], jac)
        r = pred_out[m] - prob.ys[i]
        j_rows.append(jm)
        scores.append((jm.T @ r, jm.T @ jm))
        residuals.append(r)
        fits.append(_trial_fit(prob, i, tau, theta, l0, k_out))
    jj = np.vstack(j_rows)
    k = jj.shape[1]
    p = k + sum(len(v) for v in initials)
    dof = max(prob.n - p, 1)
    bread = np.linalg.pinv(jj.T @ jj)
    ci = float(student_t.ppf(0.975, dof)) * np.sqrt(np.maximum(np.diag(bread * (rss / dof)), 0.0))
    n_tr = len(trials)
    if n_tr >= 2:
        # CR3, the leave-one-trial-out jackknife in closed form: each trial's score with its
        # own leverage removed, (I - A_g B)^-1 J_g'r_g with A_g = J_g'J_g.
        eye = np.eye(k)
        adjusted = [np.linalg.solve(eye - a_g @ bread, s_g) for s_g, a_g in scores]
        meat = sum(np.outer(s_g, s_g) for s_g in adjusted)
        robust = (n_tr - 1) / n_tr * bread @ meat @ bread
        ci_r = float(student_t.ppf(0.975, n_tr - 1)) * np.sqrt(np.maximum(np.diag(robust), 0.0))
    else:
        ci_r = np.full(k, math.nan)
    est = [Estimate(v, float(a), float(b)) for v, a, b in zip(
        [abs(gain), tau] + ([neutral] if experiment == BODY else [float(theta[1])] if pressure else []),
        ci, ci_r)]
    return ModelFit(experiment, output, est[0], est[1],
                    est[2] if experiment == BODY else None,
                    est[2] if experiment == ACTUATOR and pressure else None,
                    math.sqrt(rss / prob.n), _lag1(residuals), prob.n, p, fits)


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


# --------------------------------------------------------------------------- noise

def piston_noise_mm(trials: list[Trial]) -> float | None:
    """Standard deviation of the piston reading's noise, mm, from second differences
    (white noise of variance s² gives second differences of variance 6 s²; the piston's own
    acceleration is far below that at 50 Hz)."""
    return _noise([t.piston_mm for t in trials], 0.0)


def depth_noise_m(trials: list[Trial], resolution_m: float) -> float | None:
    """Standard deviation of the depth reading's noise, m, as piston_noise_mm, less the
    quantisation's share (resolution² / 12)."""
    return _noise([t.depth_m for t in trials], resolution_m ** 2 / 12.0)


def _noise(series: list[np.ndarray], quantisation_var: float) -> float | None:
    d2 = [np.diff(y, 2) for y in series if len(y) > 3]
    d2 = [d[np.isfinite(d)] for d in d2]
    allv = np.concatenate(d2) if d2 else np.array([])
    if len(allv) < 10:
        return None
    var = float(np.mean(allv ** 2)) / 6.0 - quantisation_var
    return math.sqrt(max(var, 0.0))


# --------------------------------------------------------------------------- all of it

@dataclass(frozen=True)
class Identification:
    """Everything `profiler identify` found and fitted."""

    logs: list[str]
    actuator: ModelFit | None
    body: ModelFit | None
    piston_noise_mm: float | None
    depth_noise_m: float | None
    sample_rate_hz: float | None
    left_out: list[Problem]       # trials not used, with the reason
    notes: list[Problem]          # trials cut, and other remarks
    base: FloatConfig             # the configuration the experiments ran with (first log's)
    trial_counts: dict[str, int] = field(default_factory=dict)   # found, per experiment
    actuator_depth_span_m: float = 0.0


def identify(logs: list[tuple[LogContents, FloatConfig]], limits: IdentifyLimits = IdentifyLimits(),
             output: str = "position") -> Identification:
    """Find, screen and fit the trials of all the logs (each with its embedded float
    configuration). Fits the experiments that have usable trials; the others are None."""
    usable: dict[str, list[Trial]] = {ACTUATOR: [], BODY: []}
    counts = {ACTUATOR: 0, BODY: 0}
    left_out: list[Problem] = []
    notes: list[Problem] = []
    for contents, _config in logs:
        found = find_trials(contents)
        left_out.extend(found.left_out)
        notes.extend(found.notes)
        for tr in found.trials:
            counts[tr.experiment] += 1
            kept, why = screen(tr, limits)
            if kept is None:
                left_out.append(Problem(f"{tr.name} at t = {tr.t_s[0]:.2f} s: left out: {why}", tr.log))
                continue
            if why:
                notes.append(Problem(f"{tr.name}: {why}", tr.log))
            usable[tr.experiment].append(kept)
    base = logs[0][1] if logs else FloatConfig()
    actuator = fit_model(ACTUATOR, usable[ACTUATOR], output) if usable[ACTUATOR] else None
    body = fit_model(BODY, usable[BODY], output) if usable[BODY] else None
    all_trials = usable[ACTUATOR] + usable[BODY]
    rate = 1.0 / float(np.median([t.period_s for t in all_trials])) if all_trials else None
    return Identification(
        [c.path for c, _ in logs], actuator, body,
        piston_noise_mm(all_trials),
        depth_noise_m(usable[BODY], base.sensors.depth_resolution_m) if usable[BODY] else None,
        rate, left_out, notes, base, counts, depth_span_m(usable[ACTUATOR]))


# --------------------------------------------------------------------------- the model file

def _g(value: float, digits: int = 4) -> str:
    return f"{value:.{digits}g}"


def _pm(e: Estimate) -> str:
    return f"+-{e.ci95_max:.2g} ({100 * e.relative_ci95:.2g} %)"


def model_yaml(ident: Identification, command: str = "profiler identify") -> str:
    """MODEL.yaml: a plant file (`profiler simulate --plant`) that is also a float
    configuration (`--config`): only the keys both accept. What was not identified comes from
    the configuration the experiments ran with, and says so."""
    base = ident.base
    act, body = ident.actuator, ident.body
    lines = ["# The float's model, identified by profiler identify (§3.2: first-order models fitted",
             "# by output error) from:"]
    lines += [f"#   {p}" for p in ident.logs]
    lines += [f"# with: {command}",
              "# +-: 95 % intervals, the larger of the white-residual and the trial-clustered one",
              "# (profiler/identify.py).",
              "model: identified", "actuator:"]
    lo, hi = base.actuator.travel_mm
    if act is not None:
        lines += [f"  gain_mm_per_s_per_v: {_g(act.gain.value, 5)}   # K_x {_pm(act.gain)}; "
                  f"{len(act.trials)} trials, fit {act.fit_pct:.2f} % on the {act.output}",
                  f"  time_constant_s: {_g(act.time_constant.value, 4)}   # tau_x {_pm(act.time_constant)}"]
        if act.pressure is not None:
            lines += [f"  # pressure load (eq. 7): {act.pressure.value:+.4g} mm/s per m of depth "
                      f"+-{act.pressure.ci95_max:.2g}, fitted but not part of this model;",
                      "  # the gain is the speed per volt at the surface"]
    else:
        lines += ["  # K_x, tau_x not identified (no usable actuator_step trials): the experiments' configuration",
                  f"  gain_mm_per_s_per_v: {base.actuator.gain_mm_per_s_per_v!r}",
                  f"  time_constant_s: {base.actuator.time_constant_s!r}"]
    lines += [f"  max_voltage_v: {float(base.actuator.max_voltage_v)!r}   # not identified: the experiments' configuration",
              f"  travel_mm: [{float(lo)!r}, {float(hi)!r}]   # idem",
              "body:"]
    if body is not None:
        assert body.neutral is not None
        lines += [f"  gain_m_per_s_per_mm: {_g(body.gain.value, 5)}   # K_b {_pm(body.gain)}; "
                  f"{len(body.trials)} trials, fit {body.fit_pct:.2f} % on the {'depth' if body.output == 'position' else 'velocity'}",
                  f"  time_constant_s: {_g(body.time_constant.value, 4)}   # tau_b {_pm(body.time_constant)}",
                  f"neutral_offset_mm: {body.neutral.value:.4f}   # x_n +-{body.neutral.ci95_max:.2g}, taken "
                  "constant over the trials' depths"]
    else:
        lines += ["  # K_b, tau_b not identified (no usable piston_step trials): the experiments' configuration",
                  f"  gain_m_per_s_per_mm: {base.body.gain_m_per_s_per_mm!r}",
                  f"  time_constant_s: {base.body.time_constant_s!r}",
                  f"neutral_offset_mm: {float(base.neutral_offset_mm)!r}   # not identified"]
    lines += [f"neutral_drift_mm_per_m: {float(base.neutral_drift_mm_per_m)!r}   # not identified: "
              "the experiments' configuration (profiler calibrate at several depths measures it)"]
    s = base.sensors
    rate = ident.sample_rate_hz or s.rate_hz
    pn, dn = ident.piston_noise_mm, ident.depth_noise_m
    lines += ["sensors:",
              f"  rate_hz: {float(round(rate, 6))!r}   # the logs' sample rate",
              f"  depth_noise_m: {_g(dn, 3)}   # from the depth's second differences" if dn is not None
              else f"  depth_noise_m: {float(s.depth_noise_m)!r}   # not measured: the experiments' configuration",
              f"  depth_resolution_m: {float(s.depth_resolution_m)!r}   # not identified: the experiments' configuration",
              f"  piston_noise_mm: {_g(pn, 3)}   # from the piston's second differences" if pn is not None
              else f"  piston_noise_mm: {float(s.piston_noise_mm)!r}   # not measured: the experiments' configuration"]
    return "\n".join(lines) + "\n"


def _estimate_dict(e: Estimate | None) -> dict | None:
    return None if e is None else {"value": e.value, "ci95": e.ci95, "ci95_robust": e.ci95_robust,
                                   "ci95_max": e.ci95_max}


def as_dict(ident: Identification) -> dict:
    """JSON-ready numbers (benchmarks, `profiler identify --json`)."""
    def model(m: ModelFit | None) -> dict | None:
        if m is None:
            return None
        return {"output": m.output, "gain": _estimate_dict(m.gain),
                "time_constant_s": _estimate_dict(m.time_constant),
                "neutral_mm": _estimate_dict(m.neutral),
                "pressure_mm_s_per_m": _estimate_dict(m.pressure),
                "fit_pct": m.fit_pct, "fit_velocity_pct": m.fit_velocity_pct,
                "fit_true_velocity_pct": m.fit_true_velocity_pct,
                "residual_rms": m.residual_rms, "residual_lag1": m.residual_lag1,
                "samples": m.samples, "parameters": m.parameters,
                "trials": [{"trial": t.name, "log": t.log, "samples": t.samples, "fit_pct": t.fit_pct,
                            "fit_velocity_pct": t.fit_velocity_pct,
                            "fit_true_velocity_pct": t.fit_true_velocity_pct} for t in m.trials]}
    return {"logs": ident.logs, "actuator": model(ident.actuator), "body": model(ident.body),
            "piston_noise_mm": ident.piston_noise_mm, "depth_noise_m": ident.depth_noise_m,
            "sample_rate_hz": ident.sample_rate_hz, "trials_found": ident.trial_counts,
            "left_out": [str(p) for p in ident.left_out], "notes": [str(p) for p in ident.notes]}


def cautions(ident: Identification) -> list[str]:
    """What a user should know before trusting the model, in words (none: nothing to say)."""
    out = []
    for name, fit, kind in (("actuator", ident.actuator, "actuator_step"), ("body", ident.body, "piston_step")):
        experiment = ACTUATOR if name == "actuator" else BODY
        if fit is None:
            found = ident.trial_counts.get(experiment, 0)
            what = f"all {found} {kind} trials were left out" if found else f"no {kind} trials"
            out.append(f"the {name} is not identified ({what}): a model file keeps the "
                       f"experiments' configuration for it")
            continue
        for label, e in (("gain", fit.gain), ("time constant", fit.time_constant)):
            if e.relative_ci95 > 0.2:
                out.append(f"the {name}'s {label} is poorly determined (+-{100 * e.relative_ci95:.0f} % "
                           f"at 95 %): more, longer or larger trials, or the model does not fit")
        if fit.fit_pct < 90.0:
            out.append(f"the {name}'s first-order model fits poorly ({fit.fit_pct:.1f} %): the "
                       f"float may not be first order, or the trials are disturbed")
        bound = ACTUATOR_TAU_BOUNDS_S if experiment == ACTUATOR else BODY_TAU_BOUNDS_S
        if not 1.01 * bound[0] < fit.time_constant.value < 0.99 * bound[1]:
            out.append(f"the {name}'s time constant {fit.time_constant.value:.3g} s is at the end of the "
                       f"range searched {bound}: not identifiable from these trials")
    act = ident.actuator
    if act is not None and act.pressure is None:
        out.append(f"the actuator trials' depths span {ident.actuator_depth_span_m:.2f} m (under "
                   f"{PRESSURE_MIN_DEPTH_SPAN_M:g} m): the pressure load (eq. 7) is not fitted")
    return out


def summary(ident: Identification) -> str:
    """The report `profiler identify` prints."""
    out: list[str] = []

    def row(name: str, e: Estimate, unit: str, paper: str, digits: int = 4) -> str:
        rel = f" ({100 * e.relative_ci95:.2g} %)" if name in ("K_x", "tau_x", "K_b", "tau_b") else ""
        return (f"  {name:<6} = {e.value:.{digits}g} {unit:<11} +-{e.ci95_max:.2g}{rel}   [white residuals "
                f"+-{e.ci95:.2g}, clustered by trial +-{e.ci95_robust:.2g}]   paper {paper}")

    for m in (ident.actuator, ident.body):
        if m is None:
            continue
        actuator = m.experiment == ACTUATOR
        title = ("actuator, eq. 9: X(s)s = K_x / (tau_x s + 1) U(s)" if actuator and m.pressure is None else
                 "actuator, eq. 7: X(s)s = (K_x U(s) - K_z Z(s)) / (tau_x s + 1)" if actuator else
                 "body, eq. 10: Z(s)s = -K_b / (tau_b s + 1) (X(s) - x_n)")
        out.append(f"{title}, fitted on the {m.output}: {len(m.trials)} trials, {m.samples} samples; "
                   "+-: 95 %")
        if actuator:
            out.append(row("K_x", m.gain, "mm/s per V", "0.444", 5))
            out.append(row("tau_x", m.time_constant, "s", "0.09"))
            if m.pressure is not None:
                out.append(row("K_z", m.pressure, "mm/s per m", "(neglected)", 3))
        else:
            out.append(row("K_b", m.gain, "m/s per mm", "0.0156"))
            out.append(row("tau_b", m.time_constant, "s", "10.1"))
            assert m.neutral is not None
            out.append(row("x_n", m.neutral, "mm", "0 (assumed)", 3))
        true = m.fit_true_velocity_pct
        where = "piston position" if actuator else "depth"
        unit = ("mm" if actuator else "m") + ("/s" if m.output == "velocity" else "")
        out.append(f"  fit {m.fit_pct:.2f} % on the {where}, {m.fit_velocity_pct:.1f} % on the velocity "
                   "by centred differences"
                   + (f", {true:.2f} % on the true velocity" if true is not None else "")
                   + f"; residual RMS {m.residual_rms:.3g} {unit}, lag-1 autocorrelation {m.residual_lag1:.2f}")
        width = max(len(t.name) for t in m.trials)
        out.append(f"  {'trial':<{width}} {'fit':>8} {'fit v':>7}" + (f" {'fit v true':>10}" if true is not None else ""))
        for t in m.trials:
            tv = f" {t.fit_true_velocity_pct:8.2f} %" if t.fit_true_velocity_pct is not None else ""
            out.append(f"  {t.name:<{width}} {t.fit_pct:6.2f} % {t.fit_velocity_pct:5.1f} %{tv}")
    if ident.piston_noise_mm is not None or ident.depth_noise_m is not None:
        parts = []
        if ident.piston_noise_mm is not None:
            parts.append(f"piston {ident.piston_noise_mm:.3f} mm")
        if ident.depth_noise_m is not None:
            parts.append(f"depth {1e3 * ident.depth_noise_m:.2f} mm (beside the "
                         f"{1e3 * ident.base.sensors.depth_resolution_m:g} mm resolution)")
        out.append("sensor noise (standard deviation, from second differences): " + ", ".join(parts))
    return "\n".join(out)


__all__ = ["ACTUATOR", "BODY", "Estimate", "Found", "Identification", "IdentifyLimits", "ModelFit",
           "Trial", "TrialFit", "as_dict", "cautions", "centred_velocity", "depth_noise_m",
           "depth_span_m", "find_trials", "fit_model", "fit_pct", "free_response", "held_response",
           "identify", "model_yaml", "parse_reason", "piston_noise_mm", "ramp_response", "screen",
           "summary"]
