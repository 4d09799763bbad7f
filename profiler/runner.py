"""The tick loop: HAL -> brain -> HAL -> log, until the mission ends (DESIGN.md §3).

`fly` owns no resources: the caller opens the HAL and the log as context managers, so both
are released on every path. On any exception inside the loop the HAL's failsafe is
commanded before the exception goes on.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, Protocol

from hal.types import Hal
from profiler.brain import Brain, Tick
from profiler.executive import State
from profiler.metrics import MissionMetrics, SegmentReport


class StateLog(Protocol):
    def state(self, *fields: object) -> None: ...
    def truth(self, t_s: float, depth_m: float, velocity_m_s: float, piston_mm: float,
              neutral_piston_mm: float) -> None: ...
    def event(self, t_s: float, kind: str, from_state: str, to_state: str, reason: str,
              segment: int | None) -> None: ...


@dataclass(frozen=True)
class Outcome:
    state: State                 # DONE or ABORTED
    reason: str                  # why it ended
    duration_s: float
    ticks: int
    segments: list[SegmentReport]

    @property
    def completed(self) -> bool:
        return self.state == State.DONE


def fly(hal: Hal, brain: Brain, log: StateLog, *,
        stop_requested: Callable[[], str | None] = lambda: None,
        on_tick: Callable[[Tick], None] | None = None) -> Outcome:
    """Run `brain` on `hal` until its mission is done or aborted and surfaced.

    `stop_requested` is polled every tick; a reason it returns aborts the mission (SIGINT).
    """
    metrics = MissionMetrics(brain.config.settle.band_fraction)
    segments = brain.mission.segments
    t0: float | None = None
    ticks = 0
    last_event_reason = ""
    tick: Tick | None = None
    try:
        while not brain.finished:
            sample = hal.read()
            if t0 is None:
                t0 = sample.t_s
            if t0:
                sample = dataclasses.replace(sample, t_s=sample.t_s - t0)
            reason = stop_requested()
            if reason:
                brain.request_abort(reason)
            tick = brain.tick(sample)
            hal.command(tick.voltage_v)
            ticks += 1
            log.state(tick.t_s, tick.depth_m, tick.depth_est_m, tick.velocity_est_m_s,
                      tick.piston_mm, tick.piston_est_mm, tick.piston_ref_mm, tick.voltage_v,
                      tick.target_depth_m, tick.reference_depth_m, tick.integrator_mm,
                      tick.state, tick.segment, tick.p_mm, tick.i_mm, tick.d_mm, tick.saturated)
            truth = hal.truth()
            if truth is not None:
                log.truth(tick.t_s, truth.depth_m, truth.velocity_m_s, truth.piston_mm,
                          truth.neutral_piston_mm)
                depth, piston = truth.depth_m, truth.piston_mm
            else:
                depth = tick.depth_est_m if tick.depth_est_m is not None else 0.0
                piston = tick.piston_est_mm if tick.piston_est_mm is not None else 0.0
            for ev in tick.events:
                log.event(ev.t_s, ev.kind, ev.from_state, ev.to_state, ev.reason, ev.segment)
                last_event_reason = ev.reason
                if ev.segment is not None and ev.kind in ("segment_done", "abort"):
                    metrics.end_segment(ev.segment, "done" if ev.kind == "segment_done" else "aborted",
                                        ev.reason)
            if tick.segment is not None and tick.state != State.ABORT.value:
                seg = segments[tick.segment]
                metrics.update(tick.t_s, tick.segment, seg.kind, seg.describe(), tick.target_depth_m,
                               tick.reference_depth_m, depth, piston, tick.integrator_mm)
            if on_tick is not None:
                on_tick(tick)
    except BaseException:
        hal.failsafe()
        raise
    return Outcome(brain.state, last_event_reason, tick.t_s if tick else 0.0, ticks, metrics.segments)
