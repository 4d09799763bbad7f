"""The executive: an explicit state machine that runs a mission's segments (docs/missions.md).

States and the triggers that move between them are all in TRANSITIONS below. A segment state
is named after its segment's kind; NEXT means "the next segment's kind, or done after the
last". Whatever state the float is in, an abort leads to ABORT (full buoyancy until it has
surfaced) and then ABORTED. The executive reads no clock: time comes from the samples.

The experiment segments (actuator_step, piston_step) each run a trial (profiler.brain.experiment)
that tells the brain what to do instead of the depth loop, and marks its start and end with
`trial_start` and `trial_end` events, which are not transitions (from_state == to_state); an
abort during a trial ends it with a `trial_end` whose reason says `outcome=aborted`.
"""
from __future__ import annotations

from enum import StrEnum
from typing import NamedTuple

from common.records import by_name
from hal.types import make_record
from profiler.brain.config import FloatConfig
from profiler.brain.experiment import (
    TRIAL_END,
    ActuatorTrial,
    BodyTrial,
    TrialCommand,
    aborted_marks,
    aborted_reason,
)
from profiler.brain.mission import ActuatorStep, Dive, Hold, Mission, PistonStep, Profile, Segment, Surface
from profiler.brain.records import MissionEvent


class State(StrEnum):
    IDLE = "idle"          # before the first sample
    DIVE = "dive"
    HOLD = "hold"
    PROFILE = "profile"
    SURFACE = "surface"
    ACTUATOR_STEP = "actuator_step"  # experiment 1 trial (profiler.brain.experiment)
    PISTON_STEP = "piston_step"      # experiment 2 trial (profiler.brain.experiment)
    ABORT = "abort"        # aborted: full buoyancy until surfaced
    DONE = "done"          # final: the mission completed (exit 0)
    ABORTED = "aborted"    # final: aborted and surfaced, or surfacing timed out (exit 3)


class Trigger(StrEnum):
    START = "start"                # the first sample arrived
    SEGMENT_DONE = "segment_done"  # settled, duration elapsed, or surfaced
    ABORT = "abort"                # a limit, a timeout, silence, or a stop request
    SURFACED = "surfaced"          # after an abort: at the surface (or gave up waiting)


NEXT = "next"
SEGMENT_STATES = (State.DIVE, State.HOLD, State.PROFILE, State.SURFACE, State.ACTUATOR_STEP,
                  State.PISTON_STEP)
EXPERIMENT_STATES = (State.ACTUATOR_STEP, State.PISTON_STEP)
TRANSITIONS: dict[State, dict[Trigger, State | str]] = {
    State.IDLE: {Trigger.START: NEXT, Trigger.ABORT: State.ABORT},
    **{s: {Trigger.SEGMENT_DONE: NEXT, Trigger.ABORT: State.ABORT} for s in SEGMENT_STATES},
    State.ABORT: {Trigger.SURFACED: State.ABORTED},
    State.DONE: {},
    State.ABORTED: {},
}
FINAL = (State.DONE, State.ABORTED)
# (an enum member's attribute look-up is slow and the tick reads these every time: once here)
_IDLE, _PROFILE, _ABORT = State.IDLE, State.PROFILE, State.ABORT
_NO_ABORT_CAUSE = (*FINAL, State.ABORT)   # the states in which nothing more aborts
ABORTING = (State.ABORT, State.ABORTED)   # after an abort
_NO_TRIAL_COMMAND = TrialCommand()


@by_name
class ExecutiveInput(NamedTuple):
    """What the executive is told each tick: the brain's estimates (None until a first
    reading). The experiment segments also need the piston's and the believed neutral piston
    position at the current depth. Made every tick, so a named tuple read by name only
    (common.records)."""

    t_s: float
    depth_m: float | None
    velocity_m_s: float | None
    depth_valid: bool                       # this tick has a depth reading
    piston_mm: float | None = None
    piston_velocity_mm_s: float | None = None
    neutral_mm: float | None = None
    piston_reading_mm: float | None = None  # this tick's reading


class Decision(NamedTuple):
    """What the controller should do this tick."""

    state: State
    segment: int | None
    target_depth_m: float | None     # the segment's goal; None when none (surface, abort)
    reference_depth_m: float | None  # what the controller tracks now; None = full buoyancy
    reference_reset: bool            # the reference jumped this tick (no derivative kick)
    speed_m_s: float | None          # a profile's speed: the most the float should move at
    # An experiment segment (profiler.brain.experiment): no depth loop, but an open-loop voltage or
    # the inner loop alone on a piston position. Both None otherwise.
    voltage_v: float | None = None
    piston_ref_mm: float | None = None


class Executive:
    """Runs the segments. `step` once per tick with the estimates; read `events` after."""

    def __init__(self, mission: Mission, config: FloatConfig):
        self.mission = mission
        self.config = config
        self.state = State.IDLE
        self.index: int | None = None
        self.events: list[MissionEvent] = []
        self.abort_reason: str | None = None
        self.surfacing_unconfirmed = False  # aborted, and no surfacing seen by surface_timeout_s
        self._t0 = 0.0
        self._seg_t0 = 0.0
        self._target: float | None = None
        self._ref_start = 0.0
        self._since: float | None = None   # when the done condition became continuously true
        self._last_depth_t: float | None = None
        self._stop_reason: str | None = None
        self._end_reason: str | None = None   # request_segment_done's, until used
        self._reset = False
        self._trial: ActuatorTrial | BodyTrial | None = None   # the experiment segment's trial
        self._trial_command = _NO_TRIAL_COMMAND
        self._trial_timeout_s: float | None = None
        self._limit_s: float | None = None      # the segment's timeout (a trial's: its own)
        self._now: ExecutiveInput | None = None   # this tick's input
        self._done = self._settled   # the segment's "is it done?", set at its start
        self.trials = 0                                         # trials begun so far
        self._abort_limits = (mission.limits.max_depth_m, mission.limits.max_duration_s,
                              config.link_timeout_s)

    # -- transitions -------------------------------------------------------------------
    def _fire(self, trigger: Trigger, t_s: float, reason: str, depth_m: float | None) -> None:
        nxt = TRANSITIONS[self.state].get(trigger)
        if nxt is None:
            raise RuntimeError(f"no transition from {self.state} on {trigger}")  # a bug of ours
        from_state, from_index = self.state, self.index
        if nxt == NEXT:
            i = 0 if self.index is None else self.index + 1
            if i < len(self.mission.segments):
                self._begin(self.mission.segments[i], t_s, depth_m)
                nxt = self.state
            else:
                self.state = State.DONE
                nxt = State.DONE
        else:
            self.state = State(nxt)
            if self.state == State.ABORT:
                if self._trial is not None and self._trial.started and self._trial.done is None:
                    self.events.append(MissionEvent(t_s, TRIAL_END, from_state.value, from_state.value,
                                             aborted_reason(self._trial, reason), from_index,
                                             aborted_marks(self._trial)))
                self._trial = None
                self.abort_reason = reason
                self._target = None
                self._since = None
                self._seg_t0 = t_s
        # A segment_done event names the segment that ended; the others the current one.
        segment = from_index if trigger == Trigger.SEGMENT_DONE else self.index
        self.events.append(MissionEvent(t_s, trigger.value, from_state.value, str(nxt), reason, segment))

    def _begin(self, seg: Segment, t_s: float, depth_m: float | None) -> None:
        previous = self._target if self._target is not None else depth_m
        self.index = seg.index
        self.state = State(seg.kind)
        self._seg_t0 = t_s
        self._since = None
        spec = seg.spec
        if isinstance(spec, Dive):
            self._target = spec.depth_m
            self._done = self._settled
        elif isinstance(spec, Hold):
            self._target = spec.depth_m if spec.depth_m is not None else previous
            self._done = self._hold_done
        elif isinstance(spec, Profile):
            self._ref_start = previous if previous is not None else 0.0
            self._target = spec.to_depth_m
            self._done = self._profile_done
        else:
            self._target = None
            self._done = self._surface_done if isinstance(spec, Surface) else self._experiment_done
        self._trial = None
        if isinstance(spec, ActuatorStep):
            self._trial = ActuatorTrial(spec, self.config, self.trials)
        elif isinstance(spec, PistonStep):
            self._trial = BodyTrial(spec, self.config, self.trials)
        if self._trial is not None:
            self.trials += 1
            self._trial_timeout_s = None
        self._limit_s = self._timeout_s(seg)
        self._reset = True

    def request_abort(self, reason: str) -> None:
        """Abort at the next tick (a signal, a supervisor outside the executive)."""
        if self._stop_reason is None:
            self._stop_reason = reason

    def request_segment_done(self, reason: str) -> None:
        """End the current segment at the next tick as if it were done, with `reason` (a
        supervisor outside the executive: `profiler calibrate` ends a hold once its
        neutral-position estimate has converged, profiler.tools.calibration.Calibrator)."""
        self._end_reason = reason

    @property
    def finished(self) -> bool:
        return self.state in FINAL

    # -- the tick ----------------------------------------------------------------------
    def _timeout_s(self, seg: Segment) -> float | None:
        spec = self.mission.segments[seg.index].spec
        if isinstance(spec, Dive):
            return spec.timeout_s or self.config.dive_timeout_s
        if isinstance(spec, Profile):
            return spec.timeout_s or 1.5 * abs(spec.to_depth_m - self._ref_start) / spec.speed_m_s + 60.0
        if isinstance(spec, Surface):
            return (spec.timeout_s or self.config.surface_timeout_s) + spec.hold_s
        if isinstance(spec, ActuatorStep):
            return spec.timeout_s or self._trial_timeout_s
        return None  # a hold, or a piston_step: its duration_s ends it

    def _held(self, condition: bool, t_s: float, duration_s: float) -> bool:
        """True once `condition` has held continuously for duration_s."""
        if not condition:
            self._since = None
            return False
        if self._since is None:
            self._since = t_s
        return t_s - self._since >= duration_s

    def step(self, now: ExecutiveInput) -> Decision:
        """Advance with this tick's estimates."""
        if self.events:
            self.events = []
        self._reset = False
        self._now = now
        self._trial_command = _NO_TRIAL_COMMAND
        t_s, depth_m = now.t_s, now.depth_m
        if now.depth_valid:
            self._last_depth_t = t_s
        if self.state == _IDLE:
            self._t0 = t_s
            self._last_depth_t = t_s
            self._fire(Trigger.START, t_s, f"mission {self.mission.name} started", depth_m)
        if self.state not in _NO_ABORT_CAUSE:
            reason = self._abort_cause(t_s, depth_m)
            if reason:
                self._fire(Trigger.ABORT, t_s, reason, depth_m)
        # One segment may finish and the next begin in the same tick.
        while self.state in SEGMENT_STATES:
            seg = self.mission.segments[self.index]  # type: ignore[index]
            if self._end_reason is not None:
                done, self._end_reason = self._end_reason, None
            else:
                done = self._done(seg, t_s, depth_m, now.velocity_m_s)
            if done:
                self._fire(Trigger.SEGMENT_DONE, t_s, done, depth_m)
                continue
            # fixed at the segment's start, but for a trial's (it knows it once it has begun)
            limit = self._limit_s if self._trial is None else self._timeout_s(seg)
            if limit is not None and t_s - self._seg_t0 > limit:
                self._fire(Trigger.ABORT, t_s, f"segment {seg.index} ({seg.describe()}) timed out "
                                               f"after {limit:g} s", depth_m)
            break
        state = self.state
        if state == _ABORT:
            self._surfacing(t_s, depth_m, now.depth_valid)
            state = self.state
        if state == _PROFILE:
            speed = self.mission.segments[self.index].spec.speed_m_s  # type: ignore[index,union-attr]
            return make_record(Decision, (state, self.index, self._target, self._reference(t_s),
                                          self._reset, speed, None, None))
        # _reference(t_s) but for a profile's
        reference = self._target if state in SEGMENT_STATES else None
        if state in EXPERIMENT_STATES:
            cmd = self._trial_command
            return make_record(Decision, (state, self.index, self._target, reference, self._reset,
                                          None, cmd.voltage_v, cmd.piston_ref_mm))
        return make_record(Decision, (state, self.index, self._target, reference, self._reset, None, None, None))

    def _surfacing(self, t_s: float, depth_m: float | None, depth_valid: bool) -> None:
        """After an abort: surfaced once held above the surface threshold, or given up on."""
        cfg = self.config
        surfaced = depth_m is not None and depth_valid and self._held(
            depth_m < cfg.surface_threshold_m, t_s, cfg.surface_duration_s)
        if surfaced:
            self._fire(Trigger.SURFACED, t_s, f"surfaced after abort: {self.abort_reason}", depth_m)
        elif t_s - self._seg_t0 > cfg.surface_timeout_s:
            self.surfacing_unconfirmed = True
            self._fire(Trigger.SURFACED, t_s, f"surfacing not confirmed after "
                                              f"{cfg.surface_timeout_s:g} s", depth_m)

    def _abort_cause(self, t_s: float, depth_m: float | None) -> str | None:
        if self._stop_reason:
            return self._stop_reason
        max_depth_m, max_duration_s, link_timeout_s = self._abort_limits
        if depth_m is not None and depth_m > max_depth_m:
            return f"depth {depth_m:.3f} m beyond max_depth_m {max_depth_m:g} m"
        if t_s - self._t0 > max_duration_s:
            return f"mission over max_duration_s {max_duration_s:g} s"
        if self._last_depth_t is not None and t_s - self._last_depth_t > link_timeout_s:
            return f"no depth reading for {t_s - self._last_depth_t:.2f} s"
        return None

    # -- is the segment done? One per kind, chosen at the segment's start (_begin) ------
    def _hold_done(self, seg: Segment, t_s: float, depth_m: float | None,
                   velocity_m_s: float | None) -> str | None:
        duration_s = seg.spec.duration_s  # type: ignore[union-attr]
        return f"held for {duration_s:g} s" if t_s - self._seg_t0 >= duration_s else None

    def _surface_done(self, seg: Segment, t_s: float, depth_m: float | None,
                      velocity_m_s: float | None) -> str | None:
        cfg = self.config
        up = depth_m is not None and self._held(depth_m < cfg.surface_threshold_m, t_s,
                                                cfg.surface_duration_s + seg.spec.hold_s)  # type: ignore[union-attr]
        return f"at the surface after {t_s - self._seg_t0:.1f} s" if up else None

    def _profile_done(self, seg: Segment, t_s: float, depth_m: float | None,
                      velocity_m_s: float | None) -> str | None:
        if self._target == 0.0:
            # up to the surface: at its speed, then full buoyancy until surfaced
            cfg = self.config
            up = self._reference(t_s) is None and depth_m is not None and self._held(
                depth_m < cfg.surface_threshold_m, t_s, cfg.surface_duration_s)
            return f"at the surface after {t_s - self._seg_t0:.1f} s" if up else None
        if self._reference(t_s) != self._target:
            return None  # the reference is still moving
        return self._settled(seg, t_s, depth_m, velocity_m_s)

    def _settled(self, seg: Segment, t_s: float, depth_m: float | None,
                 velocity_m_s: float | None) -> str | None:
        """A dive's done-check (and a profile's, at its end): settled at the target."""
        target = self._target
        assert target is not None
        s = self.config.settle
        settled = (depth_m is not None and velocity_m_s is not None
                   and abs(depth_m - target) <= s.band_fraction * target
                   and abs(velocity_m_s) < s.max_speed_m_s)
        if self._held(settled, t_s, s.duration_s):
            return f"settled at {target:g} m after {t_s - self._seg_t0:.1f} s"
        return None

    def _experiment_done(self, seg: Segment, t_s: float, depth_m: float | None,
                         velocity_m_s: float | None) -> str | None:
        return self._trial_step(seg, t_s, depth_m) if self._trial is not None else None

    def _trial_step(self, seg: Segment, t_s: float, depth_m: float | None) -> str | None:
        """Step the experiment segment's trial; its marks become events; done once it is."""
        trial = self._trial
        assert trial is not None
        now = self._now
        assert now is not None
        if isinstance(trial, ActuatorTrial):
            if self._trial_timeout_s is None:
                self._trial_timeout_s = 3.0 * trial.expected_duration_s(self.config, now.piston_mm) + 30.0
            self._trial_command = trial.step(t_s, now.piston_mm, now.piston_velocity_mm_s,
                                             now.piston_reading_mm)
        else:
            self._trial_command = trial.step(t_s, depth_m, now.piston_mm, now.neutral_mm)
        for kind, reason, marks in trial.events:
            self.events.append(MissionEvent(t_s, kind, self.state.value, self.state.value, reason, seg.index,
                                     marks))
        if trial.done is not None:
            self._trial = None
            return trial.done
        return None

    def _reference(self, t_s: float) -> float | None:
        if self.state == State.PROFILE:
            spec = self.mission.segments[self.index].spec  # type: ignore[index]
            assert isinstance(spec, Profile) and self._target is not None
            travelled = spec.speed_m_s * (t_s - self._seg_t0)
            dz = self._target - self._ref_start
            if travelled >= abs(dz):
                return self._target if self._target > 0.0 else None  # up to 0 m: then surface
            return self._ref_start + (travelled if dz > 0 else -travelled)
        return self._target if self.state in SEGMENT_STATES else None
