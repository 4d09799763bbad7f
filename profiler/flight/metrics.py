"""How each segment went, with the definitions of docs/design.md#measuring-a-step.

Settling band: ±5 % of the target depth. Settling time: the last time the depth is outside
the band, counted from the start of the step. Overshoot: the largest excursion past the
target, as a percentage of the step. In simulation these are measured on the truth, on the
float on the estimate. A hold that follows a dive at the same target continues that dive's
step, so the dive's overshoot and settling include what happened while holding.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from hal.types import LinkStatus, Truth
    from profiler.brain.records import LoopTiming, MissionEvent, Tick


@dataclass
class StepMetrics:
    """A depth step from `start_depth_m` to `target_m`, measured from `start_t_s`."""

    start_t_s: float
    start_depth_m: float
    target_m: float
    band_fraction: float = 0.05
    overshoot_m: float = 0.0
    last_outside_t_s: float | None = None
    final_error_m: float = math.nan

    def update(self, t_s: float, depth_m: float) -> None:
        err = depth_m - self.target_m
        direction = 1.0 if self.target_m >= self.start_depth_m else -1.0
        past = direction * err
        if past > self.overshoot_m:
            self.overshoot_m = past
        if abs(err) > self.band_fraction * self.target_m:
            self.last_outside_t_s = t_s
        self.final_error_m = err

    @property
    def step_m(self) -> float:
        return abs(self.target_m - self.start_depth_m)

    @property
    def overshoot_pct(self) -> float:
        return 100.0 * self.overshoot_m / self.step_m if self.step_m > 0 else 0.0

    @property
    def settling_s(self) -> float:
        """0 if never outside the band; measured to the last sample seen."""
        if self.last_outside_t_s is None:
            return 0.0
        return self.last_outside_t_s - self.start_t_s


def step_metrics(t_s: np.ndarray, depth_m: np.ndarray, start_depth_m: float, target_m: float,
                 band_fraction: float = 0.05) -> StepMetrics:
    """The same numbers from whole arrays (t_s from the step's start)."""
    m = StepMetrics(float(t_s[0]), start_depth_m, target_m, band_fraction)
    err = depth_m - target_m
    direction = 1.0 if target_m >= start_depth_m else -1.0
    m.overshoot_m = max(0.0, float(np.max(direction * err)))
    outside = np.nonzero(np.abs(err) > band_fraction * target_m)[0]
    m.last_outside_t_s = float(t_s[outside[-1]]) if outside.size else None
    m.final_error_m = float(err[-1])
    return m


@dataclass
class SegmentReport:
    index: int
    kind: str
    description: str
    start_t_s: float
    start_depth_m: float
    target_m: float | None
    end_t_s: float = math.nan
    outcome: str = "running"   # done | aborted | running (the run ended inside it)
    reason: str = ""
    step: StepMetrics | None = None
    sq_error_sum: float = 0.0
    max_abs_error_m: float = 0.0
    samples: int = 0
    piston_travel_mm: float = 0.0
    final_depth_m: float = math.nan
    final_integrator_mm: float = math.nan
    _last_piston_mm: float | None = field(default=None, repr=False)

    @property
    def duration_s(self) -> float:
        return self.end_t_s - self.start_t_s

    @property
    def rms_error_m(self) -> float:
        return math.sqrt(self.sq_error_sum / self.samples) if self.samples else math.nan

    @property
    def result(self) -> str:
        """In words: reached (a dive or profile that settled), done, surfaced, aborted, running."""
        if self.outcome != "done":
            return self.outcome
        return {"dive": "reached", "profile": "reached", "surface": "surfaced"}.get(self.kind, "done")

    @property
    def travel_mm_per_min(self) -> float:
        return 60.0 * self.piston_travel_mm / self.duration_s if self.duration_s > 0 else math.nan

    def as_dict(self) -> dict:
        d = {"segment": self.index, "kind": self.kind, "description": self.description,
             "outcome": self.outcome, "reason": self.reason, "start_t_s": self.start_t_s,
             "duration_s": self.duration_s, "target_depth_m": self.target_m,
             "final_depth_m": self.final_depth_m, "piston_travel_mm_per_min": self.travel_mm_per_min,
             "final_integrator_mm": self.final_integrator_mm}
        if self.target_m is not None:
            d.update(rms_error_m=self.rms_error_m, max_abs_error_m=self.max_abs_error_m,
                     final_error_m=self.final_depth_m - self.target_m)
        if self.step is not None:
            d.update(overshoot_pct=self.step.overshoot_pct, settling_s=self.step.settling_s)
        return d


class MissionMetrics:
    """Streams ticks into one SegmentReport per segment.

    `record_event` and `record_tick` take the per-tick values as /float/state, /sim/truth and
    /mission/event log them: the live run (runner.fly) and a report read from a log
    (profiler.tools.report) feed them the same way, so both give the same numbers. `segments` gives
    each segment's (kind, description) by index; a segment beyond it is named by its state.
    """

    def __init__(self, band_fraction: float = 0.05,
                 segments: Sequence[tuple[str, str]] = ()):
        self.band_fraction = band_fraction
        self.segments: list[SegmentReport] = []
        self.names = tuple(segments)
        self._step: StepMetrics | None = None

    def record_event(self, kind: str, segment: int | None, reason: str) -> None:
        """A /mission/event; a tick's events come before the tick itself."""
        if segment is not None and kind in ("segment_done", "abort"):
            self.end_segment(segment, "done" if kind == "segment_done" else "aborted", reason)

    def record_tick(self, t_s: float, state: str, segment: int | None,
                    target_depth_m: float | None, reference_depth_m: float | None,
                    integrator_mm: float, depth_est_m: float | None, piston_est_mm: float | None,
                    true_depth_m: float | None = None, true_piston_mm: float | None = None) -> None:
        """One /float/state tick and, in simulation, its /sim/truth depth and piston.

        Measured on the truth when there is one, else on the estimates (docs/design.md#measuring-a-step:
        never on the noisy readings). Ticks outside a segment, or after an abort (rising, then
        "aborted"), are not the segment's.
        """
        if segment is None or state == "abort" or state == "aborted":
            return
        if true_depth_m is not None and true_piston_mm is not None:
            depth, piston = true_depth_m, true_piston_mm
        else:
            depth = depth_est_m if depth_est_m is not None else 0.0
            piston = piston_est_mm if piston_est_mm is not None else 0.0
        kind, description = (self.names[segment] if 0 <= segment < len(self.names)
                             else (state, f"{state} (segment {segment})"))
        self.update(t_s, segment, kind, description, target_depth_m, reference_depth_m, depth,
                    piston, integrator_mm)

    def update(self, t_s: float, segment: int | None, kind: str, description: str,
               target_m: float | None, reference_m: float | None, depth_m: float, piston_mm: float,
               integrator_mm: float) -> None:
        """One tick. RMS and largest errors are against the reference the controller tracks
        (a profile's moving depth); the step's overshoot and settling against the target."""
        cur = self.segments[-1] if self.segments else None
        if segment is None:
            return
        if cur is None or cur.index != segment:
            if cur is not None and cur.outcome == "running":
                cur.outcome = "done"
            cur = SegmentReport(segment, kind, description, t_s, depth_m, target_m)
            if kind in ("dive", "profile") and target_m is not None:
                self._step = StepMetrics(t_s, depth_m, target_m, self.band_fraction)
                cur.step = self._step
            elif not (kind == "hold" and self._step is not None and self._step.target_m == target_m):
                self._step = None
            self.segments.append(cur)
        if self._step is not None:
            self._step.update(t_s, depth_m)
        if reference_m is not None:
            err = depth_m - reference_m
            cur.sq_error_sum += err * err
            cur.max_abs_error_m = max(cur.max_abs_error_m, abs(err))
            cur.samples += 1
        if cur._last_piston_mm is not None:
            cur.piston_travel_mm += abs(piston_mm - cur._last_piston_mm)
        cur._last_piston_mm = piston_mm
        cur.end_t_s = t_s
        cur.final_depth_m = depth_m
        cur.final_integrator_mm = integrator_mm

    def end_segment(self, segment: int, outcome: str, reason: str) -> None:
        for s in reversed(self.segments):
            if s.index == segment:
                s.outcome, s.reason = outcome, reason
                return


class MetricsRecorder:
    """A sink (profiler.log.sink.Sink) that feeds MissionMetrics from a flight's records, in the
    order runner.fly hands them over, the way profiler.tools.report feeds them from the log's
    messages. A tick gives its state and truth, then its events; the events are recorded at
    once and the tick once the next one starts (or at `segments()`), so the events come
    before their tick, as MissionMetrics wants.
    """

    def __init__(self, metrics: MissionMetrics):
        self.metrics = metrics
        self._tick: Tick | None = None   # the last tick, until the next
        self._truth: Truth | None = None

    def tick(self, tick: Tick, truth: Truth | None = None) -> None:
        if self._tick is not None:
            self._record()
        self._tick, self._truth = tick, truth

    def event(self, event: MissionEvent) -> None:
        self.metrics.record_event(event.kind, event.segment, event.reason)

    def timing(self, timing: LoopTiming) -> None:
        """Not a metric."""

    def link(self, t_s: float, status: LinkStatus) -> None:
        """Not a metric."""

    def close(self) -> None:
        """The last tick is recorded."""
        if self._tick is not None:
            self._record()

    def segments(self) -> list[SegmentReport]:
        """Every segment so far, the last tick included."""
        self.close()
        return self.metrics.segments

    def _record(self) -> None:
        st, truth = self._tick, self._truth
        assert st is not None
        if truth is None:
            true_depth_m = true_piston_mm = None
        else:
            true_depth_m, true_piston_mm = truth.depth_m, truth.piston_mm
        self.metrics.record_tick(st.t_s, st.state, st.segment, st.target_depth_m,
                                 st.reference_depth_m, st.integrator_mm, st.depth_est_m,
                                 st.piston_est_mm, true_depth_m, true_piston_mm)
        self._tick = self._truth = None
