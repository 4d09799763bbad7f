"""Neutral-buoyancy calibration (`profiler calibrate`, docs/calibrate.md, the paper's §4.2).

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
from pathlib import Path
from typing import TYPE_CHECKING, Protocol, Sequence

import numpy as np
from pydantic import Field

from common.errors import InputError
from common.model_params import BodyParams, SensorParams
from common.params import Params
from profiler import outfile, yamlfile

if TYPE_CHECKING:
    from profiler.brain import Tick
    from profiler.config import CalibrateParams, FloatConfig

__all__ = ["CalibrationFile", "CalibrationPoint", "Calibrator", "HoldEstimator", "LearntParams", "NeutralEstimate",
           "apply_calibration", "calibration_mission_text", "calibration_text", "fit_line",
           "load_calibration", "neutral_from_hold", "parse_calibration", "window_mean",
           "write_atomically"]


# -- the calibration file (docs/calibrate.md) ------------------------------------------------

class CalibrationPoint(Params):
    """One depth of a calibration run: what the hold there gave."""

    depth_m: float = Field(ge=0, le=11000, description="the window's mean measured depth, m")
    neutral_piston_mm: float = Field(ge=-500, le=500, description="x_n at depth_m, mm")
    uncertainty_mm: float = Field(ge=0, le=100, description="standard uncertainty of neutral_piston_mm, mm")
    hold_s: float = Field(ge=0, le=1e7, description="time held before the estimate converged, s")
    window_s: float = Field(ge=0, le=1e7, description="length of the window the estimate used, s")


class LearntParams(Params):
    """What the brain learnt of its float in flight during the calibration (profiler.learning):
    eq. 9's actuator gain and eq. 10's body gain and time constant, each with its standard
    uncertainty; a missing key was not learnt. `--calibration` starts the next mission from it."""

    actuator_gain_mm_per_s_per_v: float | None = Field(None, gt=0, le=100, description="K_x, mm/s per V (eq. 9)")
    actuator_gain_uncertainty: float | None = Field(None, ge=0, le=100,
                                                    description="its standard uncertainty, mm/s per V")
    body_gain_m_per_s_per_mm: float | None = Field(None, gt=0, le=1, description="K_b, m/s per mm (eq. 10)")
    body_gain_uncertainty: float | None = Field(None, ge=0, le=1, description="its standard uncertainty, m/s per mm")
    body_time_constant_s: float | None = Field(None, gt=0, le=1000, description="tau_b, s (eq. 10)")
    body_time_constant_uncertainty: float | None = Field(None, ge=0, le=1000, description="its standard uncertainty, s")


class CalibrationFile(Params):
    """The calibration file: x_n(z) = neutral_piston_mm + neutral_drift_mm_per_m (z - depth_m)."""

    depth_m: float = Field(ge=0, le=11000, description="where it was measured (the first depth, if several), m")
    neutral_piston_mm: float = Field(ge=-500, le=500, description="neutral piston position at depth_m, mm")
    neutral_drift_mm_per_m: float = Field(
        0.0, ge=-100, le=100, description="d x_n / dz, mm/m: measured when calibrated at several depths, else the "
                         "float configuration's (0 by default)")
    uncertainty_mm: float = Field(ge=0, le=100, description="standard uncertainty of neutral_piston_mm, mm")
    points: tuple[CalibrationPoint, ...] = Field(
        (), description="optional: the per-depth results the line was fitted to")
    learnt: LearntParams | None = Field(
        None, description="optional: the float's model as the brain learnt it in flight (profiler.learning)")

    def neutral_at(self, depth_m: float) -> float:
        """x_n at depth_m, mm."""
        return self.neutral_piston_mm + self.neutral_drift_mm_per_m * (depth_m - self.depth_m)

    @property
    def surface_neutral_mm(self) -> float:
        """x_n extrapolated to the surface, the brain's reference (FloatConfig.neutral_offset_mm)."""
        return self.neutral_at(0.0)


def parse_calibration(doc: yamlfile.Document) -> CalibrationFile:
    """A calibration file from parsed YAML; InputError with the place of every problem."""
    if not isinstance(doc.data, dict):
        raise InputError(doc.problem((), "a calibration file must be a mapping with depth_m, "
                                         "neutral_piston_mm, neutral_drift_mm_per_m, uncertainty_mm"))
    return yamlfile.validate(CalibrationFile, doc)


def load_calibration(path: str | Path) -> tuple[CalibrationFile, str]:
    """Read and validate a calibration file; returns it and its text (to embed in logs)."""
    doc = yamlfile.load(path)
    return parse_calibration(doc), doc.text


def apply_calibration(config: FloatConfig, calibration: CalibrationFile) -> FloatConfig:
    """The float configuration with the calibrated neutral position: the brain's neutral at
    the surface and its drift (x_n(z) = offset + drift z)."""
    update: dict = {"neutral_offset_mm": calibration.surface_neutral_mm,
                    "neutral_drift_mm_per_m": calibration.neutral_drift_mm_per_m}
    learnt = calibration.learnt
    if learnt is not None:
        # what was learnt in flight replaces what the configuration believed
        if learnt.actuator_gain_mm_per_s_per_v is not None:
            update["actuator"] = config.actuator.model_copy(
                update={"gain_mm_per_s_per_v": learnt.actuator_gain_mm_per_s_per_v})
        if learnt.body_gain_m_per_s_per_mm is not None and learnt.body_time_constant_s is not None:
            update["body"] = config.body.model_copy(
                update={"gain_m_per_s_per_mm": learnt.body_gain_m_per_s_per_mm,
                        "time_constant_s": learnt.body_time_constant_s})
    return config.model_copy(update=update)


def _num(value: float, digits: int = 4) -> str:
    text = f"{value:.{digits}f}"
    return "0.0" if float(text) == 0.0 else text


def calibration_text(calibration: CalibrationFile, header: Sequence[str] = ()) -> str:
    """The file's YAML, `header` lines as comments first."""
    lines = [f"# {h}" for h in header]
    c = calibration
    lines += [f"depth_m: {_num(c.depth_m, 3)}",
              f"neutral_piston_mm: {_num(c.neutral_piston_mm)}",
              f"neutral_drift_mm_per_m: {_num(c.neutral_drift_mm_per_m)}",
              f"uncertainty_mm: {_num(c.uncertainty_mm)}"]
    if c.learnt is not None:
        lines.append("learnt:  # in flight (profiler.learning): eq. 9 and 10 as this run found them")
        for key, value in c.learnt.model_dump().items():
            if value is not None:
                lines.append(f"  {key}: {value:.6g}")
    if c.points:
        lines.append("points:")
        for p in c.points:
            lines.append(f"  - {{depth_m: {_num(p.depth_m, 3)}, neutral_piston_mm: {_num(p.neutral_piston_mm)}, "
                         f"uncertainty_mm: {_num(p.uncertainty_mm)}, hold_s: {_num(p.hold_s, 2)}, "
                         f"window_s: {_num(p.window_s, 2)}}}")
    return "\n".join(lines) + "\n"


def write_atomically(path: str | Path, text: str) -> Path:
    """Write the calibration file atomically, only as a regular file (profiler.outfile):
    returns the file written, a symlink's target."""
    return outfile.write_atomically(path, text, "calibration file")


# -- the estimator ---------------------------------------------------------------------------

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


# -- the routine: a mission and a supervisor ------------------------------------------------

def calibration_mission_text(depths_m: Sequence[float], params: CalibrateParams,
                             controller: str | None = None) -> str:
    """The mission a calibration flies: per depth a dive and a hold (which the Calibrator ends
    once the estimate has converged), then the surface. Limits: the float configuration's."""
    lines = ["# written by profiler calibrate: per depth a dive and a hold that the calibration",
             "# ends once its neutral-position estimate has converged, then the surface",
             "name: calibrate"]
    if controller:
        lines.append(f"controller: {controller}")
    lines.append("segments:")
    for d in depths_m:
        # the executive's own timeouts, a little after the calibration gives up
        lines.append(f"  - dive: {{depth_m: {d:g}, timeout_s: {params.dive_timeout_s + 5.0:g}}}")
        lines.append(f"  - hold: {{depth_m: {d:g}, duration_s: {params.hold_timeout_s + 5.0:g}}}")
    lines.append(f"  - surface: {{timeout_s: {params.surface_timeout_s:g}}}")
    return "\n".join(lines) + "\n"


class Supervised(Protocol):
    """What the Calibrator needs of the brain."""

    def request_abort(self, reason: str) -> None: ...

    def request_segment_done(self, reason: str) -> None: ...


class EventLog(Protocol):
    def event(self, t_s: float, kind: str, from_state: str, to_state: str, reason: str,
              segment: int | None) -> None: ...


@dataclass(frozen=True, slots=True)
class PointResult:
    """A converged depth: the estimate, and the controller's own neutral estimate then."""

    target_m: float
    estimate: NeutralEstimate
    hold_s: float
    controller_neutral_mm: float   # Tick.integrator_mm when it converged

    def point(self) -> CalibrationPoint:
        e = self.estimate
        return CalibrationPoint(depth_m=e.depth_m, neutral_piston_mm=e.neutral_mm,
                                uncertainty_mm=e.uncertainty_mm, hold_s=self.hold_s,
                                window_s=e.window_s)


class Calibrator:
    """Watches the ticks of a calibration mission (calibration_mission_text): feeds each hold's
    readings to a HoldEstimator, ends the hold once converged, fails (aborts to the surface,
    `failure` set) when the float cannot hold the depth or the estimate does not converge in
    hold_timeout_s. Call `on_tick` after every tick (runner.fly's on_tick)."""

    KIND = "calibrated"          # /mission/event kind of a converged depth
    FAILED = "calibration_failed"

    def __init__(self, config: FloatConfig, depths_m: Sequence[float], brain: Supervised,
                 log: EventLog | None = None, hold_segments: Sequence[int] | None = None):
        self.config = config
        self.params = config.calibrate
        self.depths_m = tuple(depths_m)
        # segment index of each depth's hold: 1, 3, 5, ... in calibration_mission_text's mission
        holds = tuple(hold_segments) if hold_segments is not None else tuple(2 * i + 1 for i in range(len(depths_m)))
        if len(holds) != len(self.depths_m):
            raise ValueError("one hold segment per depth")
        self._depth_of = {seg: i for i, seg in enumerate(holds)}
        self.brain = brain
        self.log = log
        self.results: list[PointResult] = []
        self.failure: str | None = None
        self.last: NeutralEstimate | None = None   # the latest estimate of the current hold
        self._hold: int | None = None              # depth index of the current hold
        self._estimator: HoldEstimator | None = None
        self._t0 = 0.0
        self._next_eval_s = 0.0
        self._off_since: float | None = None
        self._done: set[int] = set()
        self._dive: int | None = None              # segment index of the current dive
        self._dive_t0 = 0.0

    @property
    def converged(self) -> bool:
        return self.failure is None and len(self.results) == len(self.depths_m)

    def _fail(self, tick: Tick, reason: str) -> None:
        self.failure = reason
        if self.log is not None:
            self.log.event(tick.t_s, self.FAILED, tick.state, tick.state, reason, tick.segment)
        self.brain.request_abort(f"calibration failed: {reason}")

    def on_tick(self, tick: Tick) -> None:
        if self.failure is not None:
            return
        seg = tick.segment
        p = self.params
        if tick.state == "dive" and seg is not None and seg + 1 in self._depth_of:
            if seg != self._dive:
                self._dive, self._dive_t0 = seg, tick.t_s
            elif tick.t_s - self._dive_t0 >= p.dive_timeout_s:
                depth = tick.depth_est_m
                target_m = self.depths_m[self._depth_of[seg + 1]]
                self._fail(tick, f"could not reach {target_m:g} m within {p.dive_timeout_s:g} s"
                                 + (f" (at {depth:.2f} m)" if depth is not None else "")
                                 + ": a neutral position outside the piston's travel, or a fault?")
                return
        in_hold = tick.state == "hold" and seg in self._depth_of
        if self._hold is not None and (not in_hold or self._depth_of[seg] != self._hold):
            # the hold ended without converging: the executive's own end, or an abort
            if self._hold not in self._done and tick.state not in ("abort", "aborted"):
                self._fail(tick, f"no convergence at {self.depths_m[self._hold]:g} m within "
                                 f"{self.params.hold_timeout_s:g} s{self._last_text()}")
            self._hold, self._estimator = None, None
        if not in_hold:
            return
        i = self._depth_of[seg]
        if i in self._done:
            return
        if self._hold is None:
            self._hold = i
            self._estimator = HoldEstimator(self.config.body, self.config.sensors, p)
            self._t0 = tick.t_s
            self._next_eval_s = tick.t_s + p.min_window_s
            self._off_since = None
            self.last = None
        z = tick.depth_m if tick.depth_m is not None else tick.depth_est_m
        x = tick.piston_mm if tick.piston_mm is not None else tick.piston_est_mm
        if z is None or x is None:
            return
        assert self._estimator is not None
        self._estimator.add(tick.t_s, z, x)
        target = self.depths_m[i]
        held_s = tick.t_s - self._t0
        depth = tick.depth_est_m if tick.depth_est_m is not None else z
        if abs(depth - target) > p.hold_tolerance_m:
            self._off_since = tick.t_s if self._off_since is None else self._off_since
            if tick.t_s - self._off_since >= p.hold_lost_s:
                self._fail(tick, f"could not hold {target:g} m: {depth:.3f} m, more than "
                                 f"{p.hold_tolerance_m:g} m off for {p.hold_lost_s:g} s (a neutral "
                                 f"position outside the piston's travel, or a fault)")
                return
        else:
            self._off_since = None
        if tick.t_s >= self._next_eval_s:
            self._next_eval_s = tick.t_s + p.evaluate_every_s
            self.last = self._estimator.best()
            e = self.last
            if (e is not None and e.uncertainty_mm <= p.target_uncertainty_mm
                    and self._off_since is None):
                self.results.append(PointResult(target, e, held_s, tick.integrator_mm))
                self._done.add(i)
                reason = (f"neutral piston {e.neutral_mm:+.3f} mm ± {e.uncertainty_mm:.3f} mm at "
                          f"{e.depth_m:.3f} m after {held_s:.1f} s of hold (window {e.window_s:.1f} s)")
                if self.log is not None:
                    self.log.event(tick.t_s, self.KIND, tick.state, tick.state, reason, seg)
                self.brain.request_segment_done(f"calibrated: {reason}")
                return
        if held_s >= p.hold_timeout_s:
            self._done.add(i)  # reported here, not again when the hold ends
            self._fail(tick, f"no convergence at {target:g} m within {p.hold_timeout_s:g} s"
                             f"{self._last_text()}")

    def _last_text(self) -> str:
        e = self.last
        if e is None:
            return (f" (no estimate yet: it needs calibrate.min_window_s {self.params.min_window_s:g} s "
                    f"of hold)")
        return (f": uncertainty {e.uncertainty_mm:.3f} mm > {self.params.target_uncertainty_mm:g} mm "
                f"(noise {e.noise_mm:.3f}, body model {e.model_mm:.3f}; estimate {e.neutral_mm:+.3f} mm)")

    def result(self, header: Sequence[str] = (), learnt: object | None = None) -> CalibrationFile:
        """The calibration file of a converged run (depth_m: the first depth); with `learnt`
        (a profiler.learning.LearntModel), what the brain learnt of its float too."""
        if not self.converged:
            raise RuntimeError("no calibration: the run did not converge")  # a bug of ours
        points = [r.point() for r in self.results]
        depth0 = self.depths_m[0]
        neutral, drift, u, _ = fit_line(points, depth0, self.config.neutral_drift_mm_per_m)
        known = None
        if learnt is not None:
            values = {k: getattr(learnt, k) for k in LearntParams.model_fields}
            if any(v is not None for v in values.values()):
                known = LearntParams(**values)
        return CalibrationFile(depth_m=depth0, neutral_piston_mm=neutral, neutral_drift_mm_per_m=drift,
                               uncertainty_mm=u, points=tuple(points), learnt=known)
