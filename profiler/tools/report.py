"""What a logged run asked and what happened, read back from its MCAP log.

The numbers come from the same accumulator as the live run's summary (MissionMetrics fed
with the per-tick values as logged), so `profiler report` prints what `profiler simulate`
printed at the end. The mission and float configuration embedded in the log (attachments
mission.yaml and float.yaml) name the segments and give the settling band.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from common import yamlfile
from common.errors import InputError, Problem
from profiler.brain.config import FloatConfig, parse_config
from profiler.log import FLOAT_STATE, MISSION_EVENT, SIM_TRUTH, LogContents
from profiler.flight.metrics import MissionMetrics, SegmentReport
from profiler.brain.mission import Mission, parse_mission

__all__ = ["LogReport", "embedded_config", "embedded_mission", "report", "require_topics",
           "truncation_note"]

# Events that only mark progress; the others (aborts, faults, ...) are worth listing.
_ROUTINE_EVENTS = ("start", "segment_done")


def require_topics(contents: LogContents, *topics: str) -> None:
    """InputError naming the log when a topic a command needs has no message."""
    for topic in topics:
        if not contents.topic(topic):
            cut = " (the file is truncated before any)" if contents.truncated else ""
            raise InputError(Problem(f"no {topic} messages{cut}: not a profiler run log?",
                                     contents.path))


def truncation_note(contents: LogContents) -> str | None:
    """Where a cut log ends, in words; None for a complete log."""
    if not contents.truncated:
        return None
    states = contents.topic(FLOAT_STATE)
    until = f", up to t = {states[-1]['t_s']:.2f} s" if states else ""
    return (f"the log is truncated: read {contents.message_count} complete messages{until}; "
            f"{contents.error or 'the footer is missing'}")


def embedded_config(contents: LogContents) -> tuple[FloatConfig, str]:
    """The float configuration embedded in the log (the default float when none is)."""
    text = contents.attachments.get("float.yaml")
    if text is None:
        return FloatConfig(), ""
    return parse_config(yamlfile.parse(text, f"{contents.path}:float.yaml"))


def embedded_mission(contents: LogContents, config: FloatConfig) -> Mission | None:
    """The mission embedded in the log; None when there is none."""
    text = contents.attachments.get("mission.yaml")
    if text is None:
        return None
    return parse_mission(yamlfile.parse(text, f"{contents.path}:mission.yaml"), config)


@dataclass
class LogReport:
    """A logged run: its outcome, one SegmentReport per segment, the notable events."""

    path: str
    mission: str | None
    controller: str | None
    simulated: bool
    seed: str | None
    final_state: str
    reason: str
    duration_s: float
    ticks: int
    segments: list[SegmentReport]
    events: list[dict] = field(default_factory=list)   # aborts, faults: not start/segment_done
    faults: list[dict] = field(default_factory=list)   # injected by the plant file (simulation)
    truncated: str | None = None

    @property
    def completed(self) -> bool:
        return self.final_state == "done"

    def as_dict(self) -> dict:
        """JSON-ready (NaN becomes None)."""
        return _json_ready({
            "log": self.path, "mission": self.mission, "controller": self.controller,
            "simulated": self.simulated, "seed": self.seed, "final_state": self.final_state,
            "completed": self.completed, "reason": self.reason, "duration_s": self.duration_s,
            "ticks": self.ticks, "truncated": self.truncated,
            "segments": [{**s.as_dict(), "result": s.result, "piston_travel_mm": s.piston_travel_mm}
                         for s in self.segments],
            "events": self.events, "faults": self.faults})


def report(contents: LogContents, config: FloatConfig | None = None,
           mission: Mission | None = None) -> LogReport:
    """Replay the logged per-tick values through MissionMetrics, as runner.fly did live."""
    require_topics(contents, FLOAT_STATE)
    config = config or FloatConfig()
    names = [(s.kind, s.describe()) for s in mission.segments] if mission else []
    metrics = MissionMetrics(config.settle.band_fraction, names)
    states = contents.topic(FLOAT_STATE)
    events = contents.topic(MISSION_EVENT)
    truth = {m["t_s"]: m for m in contents.topic(SIM_TRUTH)}
    e = 0
    reason = ""
    for s in states:
        t_s = s["t_s"]
        # A tick logs its state, then its events at the same t_s (runner.fly).
        while e < len(events) and events[e]["t_s"] <= t_s:
            ev = events[e]
            metrics.record_event(ev["kind"], ev.get("segment"), ev.get("reason", ""))
            reason = ev.get("reason", "")
            e += 1
        tr = truth.get(t_s)
        metrics.record_tick(t_s, s["state"], s["segment"], s["target_depth_m"],
                            s["reference_depth_m"], s["integrator_mm"], s["depth_est_m"],
                            s["piston_est_mm"], tr["depth_m"] if tr else None,
                            tr["piston_mm"] if tr else None)
    for ev in events[e:]:
        metrics.record_event(ev["kind"], ev.get("segment"), ev.get("reason", ""))
        reason = ev.get("reason", "")
    run = contents.metadata.get("run", {})
    final = states[-1]["state"]
    if contents.truncated and final not in ("done", "aborted"):
        reason = "the log ends here"
    return LogReport(
        path=contents.path, mission=mission.name if mission else run.get("mission"),
        controller=run.get("controller") or (mission.controller if mission else None),
        simulated=bool(contents.topic(SIM_TRUTH)), seed=run.get("seed"), final_state=final,
        reason=reason, duration_s=states[-1]["t_s"], ticks=len(states),
        segments=metrics.segments,
        events=[ev for ev in events if ev.get("kind") not in _ROUTINE_EVENTS],
        faults=_injected_faults(contents), truncated=truncation_note(contents))


def _injected_faults(contents: LogContents) -> list[dict]:
    """The faults of the embedded plant file, as written (profiler does not import sim)."""
    text = contents.attachments.get("plant.yaml")
    if not text:
        return []
    try:
        data = yamlfile.parse(text, f"{contents.path}:plant.yaml").data
    except InputError:
        return []  # the simulator accepted it; a report does not judge it again
    faults = data.get("faults") if isinstance(data, dict) else None
    return [dict(f) for f in faults if isinstance(f, dict)] if isinstance(faults, tuple) else []


def _json_ready(value: object) -> object:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    return value
