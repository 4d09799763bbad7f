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
model is simulated from the measured input with its own initial conditions per trial
(x_0, v_0; or z_0, w_0), exactly discretised (zero-order hold for u, first-order hold for x),
and the sum of squared differences between the simulated and the measured output is
minimised over all trials at once. The output is the measured position (piston x, depth z),
not a velocity by finite differences: the sensors' noise is white on the position, while a
centred difference makes it coloured and, at 50 Hz, some 35 times larger (0.3 mm of piston
noise becomes 10.6 mm/s). Every parameter but the time constant enters the simulated output
linearly, so the fit is separable (variable projection, Golub and Pereyra): for a time
constant tau the others follow from one linear least-squares problem, and the residual norm
is minimised over log(tau) by a grid and then scipy.optimize.minimize_scalar.

Confidence intervals: the covariance of all the parameters (gain, time constant, neutral
position and every initial condition) is s² (JᵀJ)⁻¹, with J the Jacobian of the simulated
outputs at the solution (exact columns for the linear parameters, a central difference for
the time constant) and s² the residual variance RSS / (N - p). This assumes white residuals;
the interval is widened by sqrt((1 + rho) / (1 - rho)), rho the residuals' lag-1
autocorrelation (the variance inflation of an AR(1) error), and given at 95 %
(Student's t). With a good model the residuals are the sensor noise and nearly white; a
structurally wrong model (the physical plant's quadratic drag) shows as rho near 1 and wide
intervals, which is what they should say.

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
        0.5, gt=0, lt=1, description="actuator: a piston slower than this share of its mean speed in the "
                                     "last stall_window_s of the step stopped (an end stop or a stall)")
    stall_window_s: float = Field(0.5, gt=0, description="actuator: see stall_fraction, s")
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
    window = max(3, round(limits.stall_window_s / h))
    if len(on) >= 3 * window:
        k = np.arange(len(trial.t_s))
        mean_speed = travel / duration
        seg = on[-window:]
        sel = seg[ok[seg]]
        end_speed = abs(np.polyfit(k[sel] * h, x[sel], 1)[0]) if len(sel) > 2 else 0.0
        if end_speed < limits.stall_fraction * mean_speed:
            return None, (f"saturated: the piston stopped with the voltage on (at {x[sel].mean():+.1f} mm: "
                          f"{end_speed:.2f} mm/s in the last {limits.stall_window_s:g} s against "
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


def actuator_basis(u_v: np.ndarray, h_s: float, tau_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Unit responses of eq. 9 discretised exactly for u held over each period:
    (x per unit gain, v per unit gain, x per unit v_0, v per unit v_0), x in mm for K_x in
    mm/s per V and v_0 in mm/s. x_hat = x_0 + K_x x_u + v_0 x_v."""
    e = math.exp(-h_s / tau_s)
    a = tau_s * (1.0 - e)
    v_u = lfilter([0.0, 1.0 - e], [1.0, -e], u_v)
    dx = a * v_u[:-1] + (h_s - a) * u_v[:-1]
    x_u = np.concatenate(([0.0], np.cumsum(dx)))
    powers = e ** np.arange(len(u_v))
    return x_u, v_u, tau_s * (1.0 - powers), powers


def body_basis(x_mm: np.ndarray, h_s: float, tau_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Unit responses of tau w' + w = r, z' = w, discretised exactly for r linear between
    samples (first-order hold): (z, w) for r = x, for r = 1, and for a unit w_0."""
    e = math.exp(-h_s / tau_s)
    a = tau_s * (1.0 - e)
    n = len(x_mm)

    def response(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = np.diff(r) / h_s
        s = r[1:] - e * r[:-1] - a * m
        w = lfilter([1.0], [1.0, -e], np.concatenate(([0.0], s)))
        dz = r[:-1] * h_s + m * (0.5 * h_s * h_s - tau_s * h_s) + (w[:-1] - r[:-1] + tau_s * m) * a
        return np.concatenate(([0.0], np.cumsum(dz))), w

    z_x, w_x = response(x_mm)
    k = np.arange(n)
    powers = e ** k
    w_1 = 1.0 - powers
    z_1 = k * h_s - tau_s * (1.0 - powers)
    return z_x, w_x, z_1, w_1, tau_s * (1.0 - powers), powers


@dataclass(frozen=True)
class TrialFit:
    """One trial under the fitted model."""

    name: str
    log: str
    samples: int
    t_s: np.ndarray
    output: np.ndarray           # measured position or depth (NaN where missing)
    predicted: np.ndarray        # simulated
    velocity: np.ndarray         # centred differences of the measured output (NaN at the ends)
    predicted_velocity: np.ndarray
    true_velocity: np.ndarray | None
    fit_pct: float               # on the output
    fit_velocity_pct: float      # on the centred-difference velocity (Figures 7, 8)
    fit_true_velocity_pct: float | None
    initial: tuple[float, float]  # (x_0 mm, v_0 mm/s) or (z_0 m, w_0 m/s)


@dataclass(frozen=True)
class ModelFit:
    """A first-order model fitted to the trials of one experiment."""

    experiment: str
    gain: float                  # K_x mm/s per V, or K_b m/s per mm (a magnitude)
    gain_ci95: float             # half-width of the 95 % interval
    time_constant_s: float
    time_constant_ci95_s: float
    neutral_mm: float | None     # body: the fitted x_n, mm
    neutral_ci95_mm: float | None
    residual_rms: float          # mm or m
    residual_lag1: float         # rho: lag-1 autocorrelation of the residuals
    ci_widening: float           # sqrt((1 + rho) / (1 - rho)), at least 1
    samples: int
    parameters: int
    trials: list[TrialFit] = field(default_factory=list)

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


def _lag1(residuals: list[np.ndarray]) -> float:
    num = den = 0.0
    for r in residuals:
        r = r[np.isfinite(r)]
        if len(r) > 1:
            num += float(np.dot(r[1:], r[:-1]))
            den += float(np.dot(r, r))
    return num / den if den > 0 else 0.0


class _Problem:
    """The separable least-squares problem of one experiment (see the module docstring)."""

    def __init__(self, experiment: str, trials: list[Trial]):
        self.experiment = experiment
        self.trials = trials
        self.h = [t.period_s for t in trials]
        if experiment == ACTUATOR:
            self.inputs = [t.voltage_v for t in trials]
            self.outputs = [t.piston_mm for t in trials]
        else:
            self.inputs = [_fill(t.piston_mm) for t in trials]
            self.outputs = [t.depth_m for t in trials]
        self.masks = [np.isfinite(y) for y in self.outputs]
        self.y = np.concatenate([y[m] for y, m in zip(self.outputs, self.masks)])
        self.n_global = 1 if experiment == ACTUATOR else 2   # K (and K x_n)
        self.p = self.n_global + 2 * len(trials)             # + two initial conditions each

    def design(self, tau_s: float) -> tuple[np.ndarray, list[tuple]]:
        """The linear model's matrix at tau (rows: the finite outputs) and the bases."""
        rows = []
        bases = []
        n_tr = len(self.trials)
        for i, (u, h, m) in enumerate(zip(self.inputs, self.h, self.masks)):
            cols = np.zeros((len(u), self.p))
            if self.experiment == ACTUATOR:
                b = actuator_basis(u, h, tau_s)
                cols[:, 0] = b[0]                      # K_x
                cols[:, 1 + i] = 1.0                   # x_0
                cols[:, 1 + n_tr + i] = b[2]           # v_0
            else:
                b = body_basis(u, h, tau_s)
                cols[:, 0] = -b[0]                     # K_b (z from x)
                cols[:, 1] = b[2]                      # c = K_b x_n
                cols[:, 2 + i] = 1.0                   # z_0
                cols[:, 2 + n_tr + i] = b[4]           # w_0
            bases.append(b)
            rows.append(cols[m])
        return np.vstack(rows), bases

    def solve(self, tau_s: float) -> tuple[float, np.ndarray]:
        a, _ = self.design(tau_s)
        scale = np.linalg.norm(a, axis=0)
        scale[scale == 0] = 1.0
        theta, *_ = np.linalg.lstsq(a / scale, self.y, rcond=None)
        theta = theta / scale
        r = a @ theta - self.y
        return float(r @ r), theta

    def tau_s(self, bounds: tuple[float, float]) -> float:
        lo, hi = math.log(bounds[0]), math.log(bounds[1])
        grid = np.linspace(lo, hi, 41)
        costs = [self.solve(math.exp(g))[0] for g in grid]
        i = int(np.argmin(costs))
        a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        res = minimize_scalar(lambda g: self.solve(math.exp(g))[0], bounds=(a, b), method="bounded",
                              options={"xatol": 1e-7})
        return float(math.exp(res.x))


# Where the time constants are searched, s: from a fraction of the 50 Hz period to far
# beyond anything the trials could show.
ACTUATOR_TAU_BOUNDS_S = (0.002, 5.0)
BODY_TAU_BOUNDS_S = (0.2, 500.0)


def fit_model(experiment: str, trials: list[Trial]) -> ModelFit:
    """Fit eq. 9 (ACTUATOR) or eq. 10 (BODY) to trials by output error (module docstring)."""
    if not trials:
        raise ValueError("no trials to fit")
    prob = _Problem(experiment, trials)
    bounds = ACTUATOR_TAU_BOUNDS_S if experiment == ACTUATOR else BODY_TAU_BOUNDS_S
    tau = prob.tau_s(bounds)
    rss, theta = prob.solve(tau)
    n_tr = len(trials)
    # Jacobian in the reported parameters: the linear ones' columns, and d/dtau.
    a, bases = prob.design(tau)
    d = 1e-4 * tau
    a_plus, _ = prob.design(tau + d)
    a_minus, _ = prob.design(tau - d)
    j_tau = (a_plus @ theta - a_minus @ theta) / (2 * d)
    if experiment == ACTUATOR:
        gain = float(theta[0])
        jac = np.column_stack([a[:, 0], j_tau, a[:, 1:]])
        neutral = None
    else:
        gain, c = float(theta[0]), float(theta[1])
        neutral = c / gain
        # z = -K z_x + K x_n z_1 + ...: d/dK = -z_x + x_n z_1 = a0 + x_n a1, d/dx_n = K a1
        jac = np.column_stack([a[:, 0] + neutral * a[:, 1], j_tau, gain * a[:, 1], a[:, 2:]])
    n, p = len(prob.y), jac.shape[1]
    dof = max(n - p, 1)
    s2 = rss / dof
    scale = np.linalg.norm(jac, axis=0)
    scale[scale == 0] = 1.0
    js = jac / scale
    cov = np.linalg.pinv(js.T @ js) / np.outer(scale, scale) * s2
    sigma = np.sqrt(np.maximum(np.diag(cov), 0.0))
    # Per-trial predictions and fits.
    fits: list[TrialFit] = []
    residuals = []
    for i, (tr, b, h) in enumerate(zip(trials, bases, prob.h)):
        y = prob.outputs[i]
        if experiment == ACTUATOR:
            x0, v0 = float(theta[1 + i]), float(theta[1 + n_tr + i])
            pred = x0 + gain * b[0] + v0 * b[2]
            pred_v = gain * b[1] + v0 * b[3]
            true_v = None
            if tr.true_piston_mm is not None:
                true_v = centred_velocity(tr.t_s, tr.true_piston_mm)   # noise-free
            initial = (x0, v0)
        else:
            z0, w0 = float(theta[2 + i]), float(theta[2 + n_tr + i])
            pred = z0 - gain * b[0] + gain * neutral * b[2] + w0 * b[4]
            pred_v = -gain * b[1] + gain * neutral * b[3] + w0 * b[5]
            true_v = tr.true_velocity_m_s
            initial = (z0, w0)
        vel = centred_velocity(tr.t_s, y)
        residuals.append(np.where(np.isfinite(y), pred - y, np.nan))
        fits.append(TrialFit(
            tr.name, tr.log, int(np.sum(np.isfinite(y))), tr.t_s, y, pred, vel, pred_v, true_v,
            fit_pct(y, pred), fit_pct(vel, pred_v),
            fit_pct(true_v, pred_v) if true_v is not None else None, initial))
    rho = _lag1(residuals)
    widen = math.sqrt((1 + rho) / (1 - rho)) if 0 < rho < 1 else (1.0 if rho <= 0 else math.inf)
    q = float(student_t.ppf(0.975, dof)) * widen
    return ModelFit(
        experiment, abs(gain), q * float(sigma[0]), tau, q * float(sigma[1]),
        neutral, q * float(sigma[2]) if neutral is not None else None,
        math.sqrt(rss / n), rho, widen, n, p, fits)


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


def identify(logs: list[tuple[LogContents, FloatConfig]],
             limits: IdentifyLimits = IdentifyLimits()) -> Identification:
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
    actuator = fit_model(ACTUATOR, usable[ACTUATOR]) if usable[ACTUATOR] else None
    body = fit_model(BODY, usable[BODY]) if usable[BODY] else None
    all_trials = usable[ACTUATOR] + usable[BODY]
    rate = 1.0 / float(np.median([t.period_s for t in all_trials])) if all_trials else None
    return Identification(
        [c.path for c, _ in logs], actuator, body,
        piston_noise_mm(usable[ACTUATOR] + usable[BODY]),
        depth_noise_m(usable[BODY], base.sensors.depth_resolution_m) if usable[BODY] else None,
        rate, left_out, notes, base, counts)


# --------------------------------------------------------------------------- the model file

def _g(value: float, digits: int = 4) -> str:
    return f"{value:.{digits}g}"


def model_yaml(ident: Identification, command: str = "profiler identify") -> str:
    """MODEL.yaml: a plant file (`profiler simulate --plant`) that is also a float
    configuration (`--config`): only the keys both accept. What was not identified comes from
    the configuration the experiments ran with, and says so."""
    base = ident.base
    act, body = ident.actuator, ident.body
    lines = ["# Identified by profiler identify (§3.2: first-order models, output-error fit) from:"]
    lines += [f"#   {p}" for p in ident.logs]
    lines += [f"# {command}", "# 95 % confidence intervals from the Jacobian and the residual variance,",
              "# widened for the residuals' autocorrelation (profiler/identify.py).",
              "model: identified", "actuator:"]
    lo, hi = base.actuator.travel_mm
    if act is not None:
        lines += [f"  gain_mm_per_s_per_v: {_g(act.gain, 5)}      # K_x, +-{_g(act.gain_ci95, 2)}; "
                  f"{len(act.trials)} trials, fit {act.fit_pct:.2f} % (position)",
                  f"  time_constant_s: {_g(act.time_constant_s, 4)}          # tau_x, +-{_g(act.time_constant_ci95_s, 2)}"]
    else:
        lines += ["  # K_x, tau_x not identified (no usable actuator_step trials): the experiments' configuration",
                  f"  gain_mm_per_s_per_v: {base.actuator.gain_mm_per_s_per_v!r}",
                  f"  time_constant_s: {base.actuator.time_constant_s!r}"]
    lines += [f"  max_voltage_v: {float(base.actuator.max_voltage_v)!r}              # not identified: the experiments' configuration",
              f"  travel_mm: [{float(lo)!r}, {float(hi)!r}]           # idem",
              "body:"]
    if body is not None:
        lines += [f"  gain_m_per_s_per_mm: {_g(body.gain, 5)}     # K_b, +-{_g(body.gain_ci95, 2)}; "
                  f"{len(body.trials)} trials, fit {body.fit_pct:.2f} % (depth)",
                  f"  time_constant_s: {_g(body.time_constant_s, 4)}          # tau_b, +-{_g(body.time_constant_ci95_s, 2)}",
                  f"neutral_offset_mm: {_g(body.neutral_mm or 0.0, 4)}           # x_n, +-{_g(body.neutral_ci95_mm or 0.0, 2)}, "
                  "constant over the trials' depths"]
    else:
        lines += ["  # K_b, tau_b not identified (no usable piston_step trials): the experiments' configuration",
                  f"  gain_m_per_s_per_mm: {base.body.gain_m_per_s_per_mm!r}",
                  f"  time_constant_s: {base.body.time_constant_s!r}",
                  f"neutral_offset_mm: {float(base.neutral_offset_mm)!r}"]
    lines += [f"neutral_drift_mm_per_m: {float(base.neutral_drift_mm_per_m)!r}       # not identified: "
              "the experiments' configuration (profiler calibrate at several depths measures it)"]
    s = base.sensors
    rate = ident.sample_rate_hz or s.rate_hz
    pn = ident.piston_noise_mm if ident.piston_noise_mm is not None else s.piston_noise_mm
    dn = ident.depth_noise_m if ident.depth_noise_m is not None else s.depth_noise_m
    lines += ["sensors:",
              f"  rate_hz: {float(round(rate, 6))!r}",
              f"  depth_noise_m: {_g(dn, 3)}" + ("            # from the depth's second differences"
                                                 if ident.depth_noise_m is not None else "   # not measured"),
              f"  depth_resolution_m: {float(s.depth_resolution_m)!r}     # not identified: the experiments' configuration",
              f"  piston_noise_mm: {_g(pn, 3)}" + ("            # from the piston's second differences"
                                                  if ident.piston_noise_mm is not None else "   # not measured")]
    return "\n".join(lines) + "\n"


def as_dict(ident: Identification) -> dict:
    """JSON-ready numbers (benchmarks, `profiler identify --json`)."""
    def model(m: ModelFit | None) -> dict | None:
        if m is None:
            return None
        out = {"gain": m.gain, "gain_ci95": m.gain_ci95, "time_constant_s": m.time_constant_s,
               "time_constant_ci95_s": m.time_constant_ci95_s, "fit_pct": m.fit_pct,
               "fit_velocity_pct": m.fit_velocity_pct, "fit_true_velocity_pct": m.fit_true_velocity_pct,
               "residual_rms": m.residual_rms, "residual_lag1": m.residual_lag1,
               "ci_widening": m.ci_widening, "samples": m.samples, "parameters": m.parameters,
               "trials": [{"trial": t.name, "log": t.log, "samples": t.samples, "fit_pct": t.fit_pct,
                           "fit_velocity_pct": t.fit_velocity_pct,
                           "fit_true_velocity_pct": t.fit_true_velocity_pct,
                           "initial": list(t.initial)} for t in m.trials]}
        if m.neutral_mm is not None:
            out |= {"neutral_mm": m.neutral_mm, "neutral_ci95_mm": m.neutral_ci95_mm}
        return out
    return {"logs": ident.logs, "actuator": model(ident.actuator), "body": model(ident.body),
            "piston_noise_mm": ident.piston_noise_mm, "depth_noise_m": ident.depth_noise_m,
            "sample_rate_hz": ident.sample_rate_hz, "trials_found": ident.trial_counts,
            "left_out": [str(p) for p in ident.left_out], "notes": [str(p) for p in ident.notes]}


def summary(ident: Identification) -> str:
    """The report `profiler identify` prints."""
    out: list[str] = []
    for m, title, unit_k, unit_y in (
            (ident.actuator, "actuator, eq. 9: X(s)s = K_x / (tau_x s + 1) U(s)", "mm/s per V", "mm"),
            (ident.body, "body, eq. 10: Z(s)s = -K_b / (tau_b s + 1) (X(s) - x_n)", "m/s per mm", "m")):
        if m is None:
            continue
        paper = (0.444, 0.09) if m.experiment == ACTUATOR else (0.0156, 10.1)
        k_name, t_name = ("K_x", "tau_x") if m.experiment == ACTUATOR else ("K_b", "tau_b")
        out.append(f"{title}: {len(m.trials)} trials, {m.samples} samples")
        out.append(f"  {k_name:<6} = {m.gain:.5g} {unit_k}  +- {m.gain_ci95:.2g} (95 %)   paper {paper[0]:g}")
        out.append(f"  {t_name:<6} = {m.time_constant_s:.4g} s  +- {m.time_constant_ci95_s:.2g} (95 %)   paper {paper[1]:g}")
        if m.neutral_mm is not None:
            out.append(f"  x_n    = {m.neutral_mm:+.3f} mm  +- {m.neutral_ci95_mm:.2g} (95 %)   paper 0")
        true = m.fit_true_velocity_pct
        out.append(f"  fit {m.fit_pct:.2f} % on the {'position' if m.experiment == ACTUATOR else 'depth'}, "
                   f"{m.fit_velocity_pct:.1f} % on the velocity by centred differences"
                   + (f", {true:.2f} % on the true velocity" if true is not None else "")
                   + f"; residual RMS {m.residual_rms:.3g} {unit_y}, lag-1 autocorrelation "
                     f"{m.residual_lag1:.2f} (intervals widened x{m.ci_widening:.2f})")
        out.append(f"  {'trial':<58} {'fit':>8} {'fit v':>7}" + (f" {'fit v true':>10}" if true is not None else ""))
        for t in m.trials:
            tv = f" {t.fit_true_velocity_pct:9.2f} %" if t.fit_true_velocity_pct is not None else ""
            out.append(f"  {t.name:<58} {t.fit_pct:6.2f} % {t.fit_velocity_pct:5.1f} %{tv}")
    if ident.piston_noise_mm is not None or ident.depth_noise_m is not None:
        parts = []
        if ident.piston_noise_mm is not None:
            parts.append(f"piston {ident.piston_noise_mm:.3f} mm")
        if ident.depth_noise_m is not None:
            parts.append(f"depth {1e3 * ident.depth_noise_m:.2f} mm (beside the "
                         f"{1e3 * ident.base.sensors.depth_resolution_m:g} mm resolution)")
        out.append("sensor noise (standard deviation, from second differences): " + ", ".join(parts))
    return "\n".join(out)


__all__ = ["ACTUATOR", "BODY", "Found", "Identification", "IdentifyLimits", "ModelFit", "Trial",
           "TrialFit", "actuator_basis", "as_dict", "body_basis", "centred_velocity", "depth_noise_m",
           "find_trials", "fit_model", "fit_pct", "identify", "model_yaml", "parse_reason",
           "piston_noise_mm", "screen", "summary"]
