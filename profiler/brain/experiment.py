"""The identification experiments' trials (§3.2), one per `actuator_step` or `piston_step`
segment. The executive owns the trial of the segment it runs and steps it every tick; the
trial says what the brain does (an open-loop voltage, or the inner loop alone on a piston
position: no depth loop) and marks its start and end for `profiler identify`, which fits the
data between the two marks (/mission/event kinds `trial_start` and `trial_end`).

actuator_step (experiment 1, eq. 9): MOVE (the inner loop takes the piston to the start
position), REST (0 V: SETTLE_BEFORE_MARK_S, then rest_s), STEP (voltage_v until travel_mm
travelled, end_margin_mm from an end stop, or the piston stalls), TAIL (0 V, tail_s). The
trial is the rest_s of REST to the end of TAIL: at rest, the step, at rest again.

piston_step (experiment 2, eq. 10): REST (the inner loop holds from_mm, rest_s), STEP (it holds
from_mm + step_mm) until the estimated depth is beyond stop_depth_m, above surface_stop_m, or
duration_s has passed. The trial is all of it.

Each mark's parameters are the event's `trial` field (profiler.brain.records.MissionEvent), by name,
each with its unit in its name: on trial_start the trial's `number` and its settings, on
trial_end its `number` and `outcome`. The reason says the same in words followed by key=value
pairs, `actuator_step trial 3: voltage_v=+5 start_mm=-20 travel_mm=40 rest_s=2 tail_s=2`,
which is all that logs written before the field had (profiler.tools.identify reads either).
"""
from __future__ import annotations

from collections import deque
from typing import Any, NamedTuple

from profiler.brain.config import FloatConfig
from profiler.brain.control import clamp
from profiler.brain.mission import ActuatorStep, PistonStep

TRIAL_START = "trial_start"
TRIAL_END = "trial_end"

# Move to the start position: done when this close and this slow for this long.
MOVE_TOLERANCE_MM = 0.3
MOVE_SPEED_MM_S = 1.0
MOVE_SETTLE_S = 0.5
# The inner loop never aims closer than this to an end stop, mm.
TRAVEL_MARGIN_MM = 1.0
# At 0 V after the move, before the trial's mark: the piston stops (11 time constants of
# eq. 9), so that the trial starts at rest, s.
SETTLE_BEFORE_MARK_S = 1.0
# A piston that covers less than this share of the believed speed over the last stall window
# (the time for STALL_TRAVEL_MM at the believed speed, at least STALL_MIN_WINDOW_S) has
# stalled: the trial ends, usually before the safety supervisor's own check aborts.
STALL_SHARE = 0.35
STALL_TRAVEL_MM = 3.0
STALL_MIN_WINDOW_S = 0.5
# During the step the trial watches the readings themselves, averaged over this many (the
# piston filter may take a stopped piston's readings for outliers and coast on its model).
READINGS_AVERAGED = 5


#: a mark's parameters by name (the event's `trial` field): numbers, and a trial_end's outcome
Marks = dict[str, Any]


class TrialCommand(NamedTuple):
    """What the brain does this tick: an open-loop voltage, or the inner loop on a position."""

    voltage_v: float | None = None
    piston_ref_mm: float | None = None


def _num(value: float) -> str:
    return f"{value:+.4g}"


class ActuatorTrial:
    """One `actuator_step`: see the module docstring."""

    def __init__(self, spec: ActuatorStep, config: FloatConfig, number: int):
        self.spec = spec
        self.number = number
        self.phase = "move"
        self.done: str | None = None          # why the trial ended, once it has
        self.events: list[tuple[str, str, Marks]] = []  # (kind, reason, marks) since the last step
        self._start_mm = spec.start_position_mm
        self._lo, self._hi = config.actuator.travel_mm
        self._since: float | None = None
        self._phase_t0 = 0.0
        self._step_x0 = 0.0
        self._step_t0 = 0.0
        self._why = ""
        self._outcome = "travelled"
        self._marked = False
        self._recent: deque[tuple[float, float]] = deque()   # (t_s, x_mm) over the stall window
        self._readings: deque[float] = deque(maxlen=READINGS_AVERAGED)
        speed = config.actuator.gain_mm_per_s_per_v * abs(spec.voltage_v)   # believed, mm/s
        self._stall_window_s = max(STALL_MIN_WINDOW_S, STALL_TRAVEL_MM / speed)
        self._stall_mm = STALL_SHARE * speed * self._stall_window_s
        self._label = f"actuator_step trial {number}"

    def expected_duration_s(self, config: FloatConfig, x_mm: float | None) -> float:
        """A generous estimate on the believed actuator, s: moving at a quarter of full speed."""
        act = config.actuator
        move = abs(self._start_mm - (x_mm if x_mm is not None else 0.0)) / (0.25 * act.max_speed_mm_s)
        step = self.spec.travel_mm / (act.gain_mm_per_s_per_v * abs(self.spec.voltage_v))
        return move + MOVE_SETTLE_S + SETTLE_BEFORE_MARK_S + self.spec.rest_s + step + self.spec.tail_s

    def step(self, t_s: float, x_mm: float | None, v_mm_s: float | None,
             reading_mm: float | None = None) -> TrialCommand:
        """One tick: the piston estimate (mm, mm/s) and this tick's piston reading (mm). A phase
        that ends hands the same tick to the next one."""
        self.events = []
        if reading_mm is not None:
            self._readings.append(reading_mm)
        if self.phase == "move":
            command = self._move(t_s, x_mm, v_mm_s)
            if command is not None:
                return command
        if self.phase == "rest":
            command = self._rest(t_s, x_mm)
            if command is not None:
                return command
        if self.phase == "step":
            command = self._step(t_s, x_mm)
            if command is not None:
                return command
        if self.phase == "tail":
            self._tail(t_s)
        return TrialCommand(voltage_v=0.0)

    def _move(self, t_s: float, x_mm: float | None, v_mm_s: float | None) -> TrialCommand | None:
        """The inner loop takes the piston to the start; None once it has settled there."""
        if x_mm is None or v_mm_s is None:
            return TrialCommand(voltage_v=0.0)
        there = abs(x_mm - self._start_mm) <= MOVE_TOLERANCE_MM and abs(v_mm_s) <= MOVE_SPEED_MM_S
        if not there:
            self._since = None
            return TrialCommand(piston_ref_mm=self._start_mm)
        if self._since is None:
            self._since = t_s
        if t_s - self._since < MOVE_SETTLE_S:
            return TrialCommand(piston_ref_mm=self._start_mm)
        self.phase, self._phase_t0 = "rest", t_s
        return None

    def _rest(self, t_s: float, x_mm: float | None) -> TrialCommand | None:
        """0 V: the trial's start is marked once the piston has stopped; None after rest_s."""
        spec = self.spec
        resting = t_s - self._phase_t0
        if not self._marked and resting >= SETTLE_BEFORE_MARK_S:
            self._marked = True
            self.events.append((TRIAL_START, (
                f"{self._label}: voltage_v={_num(spec.voltage_v)} start_mm={_num(self._start_mm)} "
                f"travel_mm={spec.travel_mm:g} rest_s={spec.rest_s:g} tail_s={spec.tail_s:g}"),
                {"number": self.number, "voltage_v": spec.voltage_v, "start_mm": self._start_mm,
                 "travel_mm": spec.travel_mm, "rest_s": spec.rest_s, "tail_s": spec.tail_s}))
        if resting < SETTLE_BEFORE_MARK_S + spec.rest_s or x_mm is None:
            return TrialCommand(voltage_v=0.0)
        self.phase, self._phase_t0 = "step", t_s
        self._step_x0, self._step_t0 = x_mm, t_s
        return None

    def _step(self, t_s: float, x_mm: float | None) -> TrialCommand | None:
        """The open-loop voltage, on the averaged readings; None once the step has ended."""
        if self._readings:
            x_mm = sum(self._readings) / len(self._readings)
        if x_mm is not None:
            why = self._step_end(t_s, x_mm)
            if why is not None:
                self._why = f"{why} in {t_s - self._step_t0:.2f} s"
                self.phase, self._phase_t0 = "tail", t_s
                return None
        return TrialCommand(voltage_v=self.spec.voltage_v)

    def _step_end(self, t_s: float, x_mm: float) -> str | None:
        """Why the step ends at this position (its outcome set), or None while it goes on."""
        spec = self.spec
        up = spec.voltage_v > 0
        travelled = (x_mm - self._step_x0) * (1.0 if up else -1.0)
        at_stop = x_mm >= self._hi - spec.end_margin_mm if up else x_mm <= self._lo + spec.end_margin_mm
        if travelled >= spec.travel_mm:
            self._outcome = "travelled"
            return f"travelled {travelled:.2f} mm"
        if at_stop:
            self._outcome = "end_margin"
            return f"{spec.end_margin_mm:g} mm from the end stop after {travelled:.2f} mm"
        self._recent.append((t_s, x_mm))
        while len(self._recent) > 1 and t_s - self._recent[1][0] >= self._stall_window_s:
            self._recent.popleft()   # keep the newest sample at least a window old
        t0, x0 = self._recent[0]
        progress = (x_mm - x0) * (1.0 if up else -1.0)
        if t_s - t0 >= self._stall_window_s and progress < self._stall_mm:
            self._outcome = "stalled"
            return f"stalled: {progress:.2f} mm in the last {t_s - t0:.2f} s, after {travelled:.2f} mm"
        return None

    def _tail(self, t_s: float) -> None:
        """0 V for tail_s, then the trial's end is marked."""
        if t_s - self._phase_t0 < self.spec.tail_s:
            return
        self.phase = "done"
        self.done = f"{self._label}: {self._why}"
        self.events.append((TRIAL_END, f"{self.done}; outcome={self._outcome}",
                            {"number": self.number, "outcome": self._outcome}))

    @property
    def started(self) -> bool:
        return self._marked


class BodyTrial:
    """One `piston_step`: see the module docstring."""

    def __init__(self, spec: PistonStep, config: FloatConfig, number: int):
        self.spec = spec
        self.number = number
        self.phase = "start"
        self.done: str | None = None
        self.events: list[tuple[str, str, Marks]] = []
        lo, hi = config.actuator.travel_mm
        self._lo, self._hi = lo + TRAVEL_MARGIN_MM, hi - TRAVEL_MARGIN_MM
        self._from_mm = 0.0
        self._to_mm = 0.0
        self._t0 = 0.0
        self._label = f"piston_step trial {number}"

    def step(self, t_s: float, depth_m: float | None, x_mm: float | None,
             neutral_mm: float | None) -> TrialCommand:
        self.events = []
        spec = self.spec
        if self.phase == "start":
            base = spec.from_mm if spec.from_mm is not None else (
                neutral_mm if neutral_mm is not None else x_mm if x_mm is not None else 0.0)
            self._from_mm = clamp(base, self._lo, self._hi)
            self._to_mm = clamp(self._from_mm + spec.step_mm, self._lo, self._hi)
            clamped = "" if self._to_mm == self._from_mm + spec.step_mm else " (clamped to the travel)"
            self._t0 = t_s
            self.phase = "rest"
            self.events.append((TRIAL_START, (
                f"{self._label}: step_mm={_num(spec.step_mm)} from_mm={_num(self._from_mm)} "
                f"to_mm={_num(self._to_mm)} stop_depth_m={spec.stop_depth_m:g} "
                f"surface_stop_m={spec.surface_stop_m:g} rest_s={spec.rest_s:g}{clamped}"),
                {"number": self.number, "step_mm": spec.step_mm, "from_mm": self._from_mm,
                 "to_mm": self._to_mm, "stop_depth_m": spec.stop_depth_m,
                 "surface_stop_m": spec.surface_stop_m, "rest_s": spec.rest_s}))
        elapsed = t_s - self._t0
        why = outcome = None
        if depth_m is not None and depth_m > spec.stop_depth_m:
            why, outcome = f"deeper than {spec.stop_depth_m:g} m", "stop_depth"
        elif depth_m is not None and depth_m < spec.surface_stop_m:
            why, outcome = f"shallower than {spec.surface_stop_m:g} m", "surface"
        elif elapsed >= spec.duration_s:
            why, outcome = f"{spec.duration_s:g} s passed", "duration"
        if why is not None:
            self.phase = "done"
            self.done = f"{self._label}: {why} after {elapsed:.2f} s"
            self.events.append((TRIAL_END, f"{self.done}; outcome={outcome}",
                                {"number": self.number, "outcome": outcome}))
            return TrialCommand(piston_ref_mm=self._to_mm)
        if elapsed < spec.rest_s:
            return TrialCommand(piston_ref_mm=self._from_mm)
        self.phase = "step"
        return TrialCommand(piston_ref_mm=self._to_mm)

    @property
    def started(self) -> bool:
        return self.phase != "start"


def aborted_reason(trial: ActuatorTrial | BodyTrial, reason: str) -> str:
    """The trial_end reason of a trial cut short by an abort."""
    label = "actuator_step" if isinstance(trial, ActuatorTrial) else "piston_step"
    return f"{label} trial {trial.number}: aborted: {reason}; outcome=aborted"


def aborted_marks(trial: ActuatorTrial | BodyTrial) -> Marks:
    """The trial_end marks of a trial cut short by an abort."""
    return {"number": trial.number, "outcome": "aborted"}


__all__ = ["ActuatorTrial", "BodyTrial", "Marks", "TRIAL_END", "TRIAL_START", "TrialCommand", "aborted_marks",
           "aborted_reason"]
