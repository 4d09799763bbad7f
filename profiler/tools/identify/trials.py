"""The identification trials in a run log: where each begins and ends, and its samples.

The logs' /mission/event `trial_start` and `trial_end` marks (profiler.brain.experiment) delimit
each trial; the trial's number, parameters and outcome are the marks' `trial` field, by name
(in a log written before that field, the key=value numbers of their reasons); /float/state
gives its input and output at every tick, /sim/truth (in simulation) what really happened.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from pydantic import Field

from common.errors import Problem
from common.params import Params
from profiler.log import FLOAT_STATE, MISSION_EVENT, SIM_TRUTH, LogContents

__all__ = ["ACTUATOR", "BODY", "Found", "IdentifyLimits", "Trial", "find_trials", "parse_reason"]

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
    params: dict[str, float]     # the trial_start mark's parameters (its `trial` field)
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
    """The key=value numbers of a trial event's reason (what a log written before the
    event's `trial` field has of the trial's parameters)."""
    return {k: float(v) for k, v in _PAIRS.findall(reason)}


def _marks(event: dict) -> dict | None:
    """The event's `trial` field, None in a log written before it."""
    marks = event.get("trial")
    return marks if isinstance(marks, dict) else None


def _params(event: dict) -> dict[str, float]:
    """A trial_start mark's parameters by name: its `trial` field's numbers (but the trial's
    number), else its reason's key=value numbers."""
    marks = _marks(event)
    if marks is None:
        return parse_reason(event.get("reason", ""))
    return {k: float(v) for k, v in marks.items()
            if k != "number" and isinstance(v, (int, float)) and not isinstance(v, bool)}


def _outcome(event: dict) -> str:
    """How a trial_end mark says the trial ended ("" when it does not say)."""
    marks = _marks(event)
    if marks is not None and isinstance(marks.get("outcome"), str):
        return marks["outcome"]
    m = re.search(r"outcome=(\w+)", event.get("reason", ""))
    return m.group(1) if m else ""


def _label(experiment: str, p: dict[str, float]) -> str:
    if experiment == ACTUATOR:
        return f"u = {p.get('voltage_v', math.nan):+g} V from {p.get('start_mm', math.nan):+g} mm"
    return (f"x: {p.get('from_mm', math.nan):+.3g} -> {p.get('to_mm', math.nan):+.3g} mm "
            f"(step {p.get('step_mm', math.nan):+g} mm)")


def _column(rows: list[dict], key: str) -> np.ndarray:
    return np.array([math.nan if r.get(key) is None else float(r[key]) for r in rows])


class _Rows(NamedTuple):
    """One log's per-tick records, as find_trials cuts trials out of them."""

    path: str
    states: list[dict]
    t_states: np.ndarray
    truth_by_t: dict | None  # /sim/truth by t_s, in simulation


def find_trials(contents: LogContents) -> Found:
    """The trials in one log, each from its trial_start to its trial_end mark. A trial with
    no end (aborted, or the log ends first) is left out with its reason."""
    states = contents.topic(FLOAT_STATE)
    truth = contents.topic(SIM_TRUTH)
    rows = _Rows(contents.path, states, np.array([s["t_s"] for s in states], dtype=float),
                 {m["t_s"]: m for m in truth} if truth else None)
    found = Found([], [], [])
    open_start: dict | None = None
    for ev in contents.topic(MISSION_EVENT):
        kind = ev.get("kind")
        if kind == "trial_start":
            if open_start is not None:
                found.left_out.append(_named(rows.path, open_start,
                                             "no trial_end before the next trial started"))
            open_start = ev
        elif kind == "trial_end" and open_start is not None:
            _close(found, rows, open_start, ev)
            open_start = None
    if open_start is not None:
        t_states = rows.t_states
        end = f" (the log ends at t = {t_states[-1]:.2f} s)" if len(t_states) else ""
        found.left_out.append(_named(rows.path, open_start,
                                     f"no trial_end: the trial did not finish{end}"))
    return found


def _close(found: Found, rows: _Rows, start: dict, end: dict) -> None:
    """The trial from the `start` mark to the `end` mark into `found`: a Trial, or why not."""
    path = rows.path
    reason = end.get("reason", "")
    outcome = _outcome(end)
    if outcome == "aborted":
        found.left_out.append(_named(path, start, f"aborted: {reason}"))
        return
    if outcome == "stalled":
        found.left_out.append(_named(path, start, f"saturated: the piston stopped with the "
                                                  f"voltage on ({reason})"))
        return
    experiment = _KIND_OF_STATE.get(start.get("from_state", ""))
    if experiment is None:
        found.notes.append(_named(path, start,
                                  f"unknown experiment state {start.get('from_state')!r}"))
        return
    lo = int(np.searchsorted(rows.t_states, start["t_s"], side="left"))
    hi = int(np.searchsorted(rows.t_states, end["t_s"], side="right"))
    samples = rows.states[lo:hi]
    if len(samples) < 3:
        found.left_out.append(_named(path, start, f"only {len(samples)} samples"))
        return
    found.trials.append(_trial(path, start, experiment, samples, rows.truth_by_t))


def _trial(path: str, start: dict, experiment: str, samples: list[dict],
           truth_by_t: dict | None) -> Trial:
    """The Trial of these samples (with their truth, when every one has it)."""
    params = _params(start)
    true = [truth_by_t.get(r["t_s"]) for r in samples] if truth_by_t is not None else None
    have_truth = true is not None and all(m is not None for m in true)

    def truth_column(key: str) -> np.ndarray | None:
        return _column(true, key) if have_truth else None

    return Trial(path, _trial_number(start), start.get("segment"), experiment,
                 _label(experiment, params), params, _column(samples, "t_s"),
                 _column(samples, "voltage_v"), _column(samples, "piston_mm"),
                 _column(samples, "depth_m"), truth_column("piston_mm"), truth_column("depth_m"),
                 truth_column("velocity_m_s"))


def _trial_number(event: dict) -> int:
    """The mark's trial number (-1 when it does not say)."""
    marks = _marks(event)
    if marks is not None and isinstance(marks.get("number"), int) and not isinstance(marks["number"], bool):
        return marks["number"]
    m = re.search(r"trial (\d+)", event.get("reason", ""))
    return int(m.group(1)) if m else -1


def _named(path: str, start: dict, message: str) -> Problem:
    experiment = _KIND_OF_STATE.get(start.get("from_state", ""), "?")
    label = _label(experiment, _params(start)) if experiment != "?" else ""
    seg = start.get("segment")
    where = f"trial {_trial_number(start)} ({label}{', segment ' + str(seg) if seg is not None else ''})"
    return Problem(f"{where} at t = {start.get('t_s', math.nan):.2f} s: left out: {message}", path)
