"""The calibration routine (`profiler calibrate`): the mission it flies, per depth a dive and
a hold, and the Calibrator that watches its ticks, ends each hold once the estimate has
converged (profiler.tools.calibration.estimator) and fails explicitly when it cannot."""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, Sequence

from profiler.tools.calibration.estimator import HoldEstimator, NeutralEstimate, fit_line
from profiler.tools.calibration.file import CalibrationFile, CalibrationPoint, LearntParams

from profiler.brain.records import MissionEvent

if TYPE_CHECKING:
    from profiler.brain.config import CalibrateParams, FloatConfig
    from profiler.brain.records import Tick
    from profiler.log.sink import Sink

__all__ = ["Calibrator", "PointResult", "Supervised", "calibration_mission_text"]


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
                 log: Sink | None = None, hold_segments: Sequence[int] | None = None):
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
            self.log.event(MissionEvent(tick.t_s, self.FAILED, tick.state, tick.state, reason, tick.segment))
        self.brain.request_abort(f"calibration failed: {reason}")

    def on_tick(self, tick: Tick) -> None:
        """Watch one tick: a dive's time, a hold's start and end, its readings, convergence."""
        if self.failure is not None or self._dive_too_long(tick):
            return
        seg = tick.segment
        in_hold = tick.state == "hold" and seg in self._depth_of
        if self._hold is not None and (not in_hold or self._depth_of[seg] != self._hold):
            self._hold_ended(tick)
        if not in_hold or self._depth_of[seg] in self._done:
            return
        i = self._depth_of[seg]
        if self._hold is None:
            self._start_hold(tick, i)
        z = self._add_reading(tick)
        if z is None:
            return
        if self._hold_lost(tick, self.depths_m[i], z):
            return
        if tick.t_s >= self._next_eval_s and self._evaluate(tick, i):
            return
        if tick.t_s - self._t0 >= self.params.hold_timeout_s:
            self._done.add(i)  # reported here, not again when the hold ends
            self._fail(tick, f"no convergence at {self.depths_m[i]:g} m within {self.params.hold_timeout_s:g} s"
                             f"{self._last_text()}")

    def _dive_too_long(self, tick: Tick) -> bool:
        """Fails the calibration (True) when a dive to a calibration depth outlasts dive_timeout_s."""
        seg = tick.segment
        if not (tick.state == "dive" and seg is not None and seg + 1 in self._depth_of):
            return False
        if seg != self._dive:
            self._dive, self._dive_t0 = seg, tick.t_s
            return False
        if tick.t_s - self._dive_t0 < self.params.dive_timeout_s:
            return False
        depth = tick.depth_est_m
        self._fail(tick, f"could not reach {self.depths_m[self._depth_of[seg + 1]]:g} m within "
                         f"{self.params.dive_timeout_s:g} s" + (f" (at {depth:.2f} m)" if depth is not None else "")
                         + ": a neutral position outside the piston's travel, or a fault?")
        return True

    def _hold_ended(self, tick: Tick) -> None:
        """The current hold ended without converging: the executive's own end, or an abort."""
        assert self._hold is not None
        if self._hold not in self._done and tick.state not in ("abort", "aborted"):
            self._fail(tick, f"no convergence at {self.depths_m[self._hold]:g} m within "
                             f"{self.params.hold_timeout_s:g} s{self._last_text()}")
        self._hold, self._estimator = None, None

    def _start_hold(self, tick: Tick, i: int) -> None:
        self._hold = i
        self._estimator = HoldEstimator(self.config.body, self.config.sensors, self.params)
        self._t0 = tick.t_s
        self._next_eval_s = tick.t_s + self.params.min_window_s
        self._off_since = None
        self.last = None

    def _add_reading(self, tick: Tick) -> float | None:
        """The tick's readings (a missing one: its estimate) to the hold's estimator; the depth
        used, or None when there is none."""
        z = tick.depth_m if tick.depth_m is not None else tick.depth_est_m
        x = tick.piston_mm if tick.piston_mm is not None else tick.piston_est_mm
        if z is None or x is None:
            return None
        assert self._estimator is not None
        self._estimator.add(tick.t_s, z, x)
        return z

    def _hold_lost(self, tick: Tick, target: float, z: float) -> bool:
        """Fails the calibration (True) once the float has been off the depth for hold_lost_s."""
        p = self.params
        depth = tick.depth_est_m if tick.depth_est_m is not None else z
        if abs(depth - target) <= p.hold_tolerance_m:
            self._off_since = None
            return False
        self._off_since = tick.t_s if self._off_since is None else self._off_since
        if tick.t_s - self._off_since < p.hold_lost_s:
            return False
        self._fail(tick, f"could not hold {target:g} m: {depth:.3f} m, more than {p.hold_tolerance_m:g} m off for "
                         f"{p.hold_lost_s:g} s (a neutral position outside the piston's travel, or a fault)")
        return True

    def _evaluate(self, tick: Tick, i: int) -> bool:
        """The estimate now; True when it has converged (the hold is then ended)."""
        p = self.params
        assert self._estimator is not None
        self._next_eval_s = tick.t_s + p.evaluate_every_s
        self.last = e = self._estimator.best()
        if e is None or not e.uncertainty_mm <= p.target_uncertainty_mm or self._off_since is not None:
            return False
        held_s = tick.t_s - self._t0
        self.results.append(PointResult(self.depths_m[i], e, held_s, tick.integrator_mm))
        self._done.add(i)
        reason = (f"neutral piston {e.neutral_mm:+.3f} mm ± {e.uncertainty_mm:.3f} mm at "
                  f"{e.depth_m:.3f} m after {held_s:.1f} s of hold (window {e.window_s:.1f} s)")
        if self.log is not None:
            self.log.event(MissionEvent(tick.t_s, self.KIND, tick.state, tick.state, reason, tick.segment))
        self.brain.request_segment_done(f"calibrated: {reason}")
        return True

    def _last_text(self) -> str:
        e = self.last
        if e is None:
            return (f" (no estimate yet: it needs calibrate.min_window_s {self.params.min_window_s:g} s "
                    f"of hold)")
        return (f": uncertainty {e.uncertainty_mm:.3f} mm > {self.params.target_uncertainty_mm:g} mm "
                f"(noise {e.noise_mm:.3f}, body model {e.model_mm:.3f}; estimate {e.neutral_mm:+.3f} mm)")

    def result(self, header: Sequence[str] = (), learnt: object | None = None) -> CalibrationFile:
        """The calibration file of a converged run (depth_m: the first depth); with `learnt`
        (a profiler.brain.learning.LearntModel), what the brain learnt of its float too."""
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
