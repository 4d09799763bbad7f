"""The float's brain: one tick = estimate, decide, control (docs/design.md#the-tick).

Pure with respect to time: everything it knows arrives in the Sample, so the same code flies
the float, runs in simulation as fast as the CPU allows, and replays a log.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from hal.types import Sample, make_record
from profiler.brain.config import FloatConfig
from profiler.brain.control import PidState, clamp, inner_voltage, pid_step
from profiler.brain.estimation import LinearFilter, NeutralLearning, depth_design, piston_design, rebuilt
from profiler.brain.executive import ABORTING, Decision, Executive, ExecutiveInput, State
from profiler.brain.learning import DriftFit, ModelLearner, differs, planning_body
from profiler.brain.mission import Mission, planned_moves
from profiler.brain.records import MissionEvent, Tick
from profiler.brain.supervisor import Supervisor, SupervisorInput
from profiler.brain.tracking import TrackingController, TrackingTerms

__all__ = ["DEFAULT_CONTROLLER", "Brain", "Command", "Tick", "planned_moves"]

# A mission that names no controller gets ours ("tracking"); "pi" and "pid" are the paper's.
DEFAULT_CONTROLLER = "tracking"

# States the tick tests every time, looked up once (an enum member's attribute look-up is slow)
_HOLD, _DONE = State.HOLD, State.DONE
_FULL_BUOYANCY = (*ABORTING, State.DONE)   # the states in which nothing is controlled


class Command(NamedTuple):
    """What the controller commands this tick, with its terms: TrackingTerms' fields in its
    order (`i_mm` is the depth loop's integrator), so that the tick takes either in one
    unpacking."""

    p_mm: float
    i_mm: float
    d_mm: float
    piston_ref_mm: float
    voltage_v: float
    reference_depth_m: float | None
    saturated: bool


class Brain:
    """Estimators + executive + controller for one mission."""

    def __init__(self, mission: Mission, config: FloatConfig, *, neutral_mm: float | None = None):
        self.mission = mission
        self.config = config
        self.controller = mission.controller or DEFAULT_CONTROLLER
        est = config.estimation
        self.piston_filter = LinearFilter(
            piston_design(config.actuator, config.sensors, est.piston_accel_psd_mm2_s3,
                          est.piston_load_psd_v2_s),
            est.gate_sigma, est.reacquire_after,
            still=piston_design(config.actuator, config.sensors, est.piston_still_psd_mm2_s3,
                                est.piston_load_psd_v2_s),
            still_below=est.still_below_v)
        self.depth_filter = LinearFilter(
            depth_design(config.body, config.sensors, config.neutral_drift_mm_per_m,
                         est.depth_accel_psd_m2_s3, est.neutral_psd_mm2_s),
            est.gate_sigma, est.reacquire_after)
        # What the brain believes x_n at the surface is before it has seen anything.
        self._neutral0 = config.neutral_offset_mm if neutral_mm is None else neutral_mm
        self._pid = PidState(self._neutral0, None)
        # is the body flown confirmed by its own moves (_body_confirmed): not before it moves
        self._body_known = self._confirmed = not config.learning.enabled
        # ... and its drag: a confirmed a = K_b / tau_b far from the configuration's says K_b
        # or tau_b is off, and until tau_b is learnt a fast move's speed that the K_b flown
        # misses is not read as the neutral position (learning.drag_trust_share)
        self._drag_known = self._body_known
        self._tracking = self._new_tracking(config.actuator, config.body, None)
        if self._tracking is not None:
            self._tracking.prepare(planned_moves(mission), self._neutral0)
        self._last_t: float | None = None
        self._last_u = 0.0
        self.executive = Executive(mission, config)
        self.supervisor = Supervisor(config)
        self._hold_since: float | None = None
        self._abort_t: float | None = None
        self._dropped = False
        # Per-tick constants, looked up once (the tick runs 50 times a second for hours).
        lo, hi = config.actuator.travel_mm
        safety = config.safety
        self._travel_mm = (lo, hi)
        # the readings a sensor in working order gives: depth, then piston (low, high)
        self._reading_ranges = (-safety.depth_range_margin_m, 2 * config.limits.max_depth_m + 10,
                                lo - safety.piston_range_margin_mm, hi + safety.piston_range_margin_mm)
        self._neutral_min_depth_m = est.neutral_min_depth_m
        # With a load state (estimation.piston_load_psd_v2_s) the piston filter has a third
        # state: the voltage the load on the piston takes; our controller pays it back.
        self._piston_load = est.piston_load_psd_v2_s > 0
        self._piston_states = [0.0, 0.0, 0.0] if self._piston_load else [0.0, 0.0]
        self.load_v = 0.0   # V, the piston filter's load estimate (0 without the load state)
        self._drift_mm_per_m = config.neutral_drift_mm_per_m
        # What it learns of its float in flight; ours plans, feeds back and filters with it.
        self.learner = ModelLearner(config.learning, config.actuator, config.body, config.sensors,
                                    self._neutral0) \
            if config.learning.enabled else None
        self.actuator, self.body = config.actuator, config.body  # the model it flies with
        self.model_updates = 0
        # the drift of the neutral position with depth, learnt from hovers at several depths
        self._drift_fit = DriftFit(config.sensors.dt_s) \
            if config.learning.enabled and config.learning.learn_drift else None
        self.drift_updates = 0
        self._tau_sd: float | None = None
        self.model_update_times_s: list[float | None] = []
        self._learnt = None
        self._plan_learnt = None
        # ... and from what
        self._known_from = self._known_body = None
        self._experiment = False
        self._stop_margin_mm = est.neutral_stop_margin_mm
        # what each tick teaches of x_n (profiler.brain.estimation): how well it is known, one
        # way at speed in the first move
        self._neutral = NeutralLearning(self.depth_filter.design, est.neutral_prior_mm,
                                        est.neutral_drift_prior_mm_per_m, est.neutral_max_speed_m_s,
                                        config.settle.max_speed_m_s, est.first_move_one_way, est.first_move_gain)
        self._full_buoyancy = False  # the last tick asked for full buoyancy (surface, abort)

    @property
    def finished(self) -> bool:
        return self.executive.finished

    @property
    def state(self) -> State:
        return self.executive.state

    def request_abort(self, reason: str) -> None:
        self.executive.request_abort(reason)

    def _estimate(self, depth: float | None, piston: float | None) -> tuple[
            float | None, float | None, float | None, float | None, float | None]:
        """(z, w, x_n at the surface, x, v) estimates; None until a first reading."""
        pf, df = self.piston_filter, self.depth_filter
        xs = pf.x
        if xs is not None:
            x_before = xs[0]
            pf.update(piston, self._last_u)
            xs = pf.x
            x, v = xs[0], xs[1]
            if self._piston_load:
                self.load_v = xs[2]
            # The end stops hold the piston whatever the model predicts.
            lo, hi = self._travel_mm
            if x > hi or x < lo:
                x, v = clamp(x, lo, hi), 0.0
                pf.x = [x, v, *xs[2:]]
            # The body moved with the piston as it was over the last period.
            x_body = 0.5 * (x + x_before)
        elif piston is not None:
            pf.initialise([piston, *self._piston_states[1:]])
            x, v = piston, 0.0
            x_body = x
        else:
            x = v = None
            x_body = self._neutral0
        zs = df.x
        if zs is None:
            if depth is None:
                return None, None, None, x, v
            df.initialise([depth, 0.0, self._neutral0])
            z, w, b = df.x
            return z, w, b, x, v
        b_before = zs[2]
        df.update(depth, x_body)
        z, w, b = df.x
        if z < 0.0:
            # The float cannot rise above the surface: there it is held, not rising.
            z, w = 0.0, max(w, 0.0)
        # Held up at the surface, buoyancy is not eq. 10's: learn nothing of x_n. Nor at full
        # buoyancy (surfacing, aborting): the climb is far outside the linear model's range
        # (quadratic drag), and what eq. 10 would read from it is not x_n.
        informative = z >= self._neutral_min_depth_m and self._neutral_informative(x_body)
        b = self._neutral.take(b_before, b, z, w, informative, self._drag_known, self._full_buoyancy)
        df.x = [z, w, b]
        return z, w, b, x, v

    def _neutral_informative(self, x_body: float | None) -> bool:
        """Does this tick's motion tell the neutral position (eq. 10 near a hover, under
        control), speed aside (`_estimate`: not faster than `estimation.neutral_max_speed_m_s`
        until the body and its drag are known: drag grows with the square of the speed, eq. 10
        is linear, and a K_b off reads as x_n)? Not while the brain asks for full buoyancy, nor
        with the piston within `estimation.neutral_stop_margin_mm` of a stop."""
        if self._full_buoyancy:
            return False
        if x_body is None:
            return True
        margin = self._stop_margin_mm
        if margin <= 0.0:
            return True
        lo, hi = self._travel_mm
        return lo + margin < x_body < hi - margin

    def _learn(self, depth: float | None, piston: float | None, x_est: float | None) -> None:
        """Feed the learner this tick's readings; fly (and plan) with what it has learnt."""
        learner = self.learner
        assert learner is not None
        learner.update(depth, piston, x_est, self._last_u, not self._full_buoyancy and not self._experiment)
        if self._tracking is not None and learner.model is not self._learnt:
            self._learnt = learner.model
            self._consider(learner.model)
        if self._tracking is not None and learner.plan_model is not self._plan_learnt:
            self._plan_learnt = learner.plan_model
            if learner.plan_model is not learner.model:
                self._consider_plan(learner.plan_model)
        # what the next ticks' neutral learning needs, computed once per change, not per tick
        if learner.plan_model is not self._known_from or self.body is not self._known_body:
            self._known_from, self._known_body = learner.plan_model, self.body
            self._body_known = self._body_confirmed()
            # K_b = a tau_b: known once tau_b is learnt, or while near the configuration's
            self._drag_known = self._body_known and (
                learner.model.body_time_constant_uncertainty is not None
                or not differs(self.body.gain_m_per_s_per_mm, self.config.body.gain_m_per_s_per_mm,
                               self.config.learning.drag_trust_share))
            # once confirmed, for planning, for good: a later move aiming short is only slower
            self._confirmed = self._confirmed or self._body_known
            if self._tracking is not None:
                self._tracking.confirm(self._confirmed)

    def _body_confirmed(self) -> bool:
        """Is the body the filter flies with (eq. 10's acceleration per mm, K_b / tau_b) what
        this float's own moves show? Until then a move's acceleration that the model misses
        may be the body's gain, not the neutral position, and is not learnt as one."""
        learner = self.learner
        if learner is None:
            return True
        known = learner.plan_model
        if known.body_gain_m_per_s_per_mm is None or known.body_time_constant_s is None:
            return False
        a_known = known.body_gain_m_per_s_per_mm / known.body_time_constant_s
        a_flown = self.body.gain_m_per_s_per_mm / self.body.time_constant_s
        return abs(a_known / a_flown - 1.0) < self.config.learning.min_change

    def tick(self, sample: Sample) -> Tick:
        """One tick: check the readings, estimate, learn, supervise, decide, control."""
        t_s = sample.t_s
        depth, piston, out_of_range = self._readings(sample)
        z_est, w_est, b_est, x_est, v_est = self._estimate(depth, piston)
        if self.learner is not None:
            self._learn(depth, piston, x_est)
        if (self._drift_fit is not None and z_est is not None and b_est is not None and x_est is not None
                and self._drift_fit.due()):
            self._learn_drift(z_est, w_est, b_est, x_est)
            b_est = self.depth_filter.x[2]
        neutral = (b_est + self._drift_mm_per_m * z_est
                   if b_est is not None and z_est is not None else None)
        faults = self._supervise(t_s, depth, piston, neutral, x_est, out_of_range, w_est)
        # ExecutiveInput's fields, in its order (t_s, depth_m, velocity_m_s, depth_valid, ...):
        # a reading flagged frozen is not a valid one (it cannot confirm a surfacing)
        now = make_record(ExecutiveInput, (t_s, z_est, w_est, depth is not None and self.supervisor.depth_trusted,
                                           x_est, v_est, neutral, piston))
        decision = self.executive.step(now)
        dt = t_s - self._last_t if self._last_t is not None else self.config.sensors.dt_s
        self._last_t = t_s
        # the command in one unpacking (Command's fields, TrackingTerms' in the same order):
        # read every tick, a named tuple's attributes one by one cost more
        p, integrator, d, piston_ref, voltage, reference, saturated = self._command(
            decision, t_s, depth, piston, z_est, w_est, b_est, x_est, v_est, neutral, dt)
        decided = decision.state
        self._full_buoyancy = ((decision.reference_depth_m is None and not self._experiment)
                               or decided in _FULL_BUOYANCY)
        if decided == _DONE:
            voltage = 0.0
        if self.supervisor.open_loop:
            voltage, piston_ref = self._open_loop(t_s, decided, voltage, piston_ref)
        self._last_u = voltage
        state = decided._value_  # not .value: a property, this runs every tick
        segment = decision.segment
        events: tuple[MissionEvent, ...] = ()
        drop = False  # events, and the drop weight, are rare
        if faults or self.executive.events or self.supervisor.drop_weight:
            events, drop = self._events(t_s, state, segment, faults, decided)
        # Tick's fields, in its order (the reference simulation's test checks every one)
        return make_record(Tick, (t_s, depth, piston, z_est, w_est, x_est, piston_ref, voltage,
                                  decision.target_depth_m, reference, integrator, p, d, state, segment,
                                  saturated, events, drop))

    def _readings(self, sample: Sample) -> tuple[float | None, float | None, str]:
        """The sample's readings, a reading no sensor in working order gives taken as missing;
        and what was out of range, in words ("" when nothing was)."""
        depth, piston = sample.depth_m, sample.piston_mm
        depth_low, depth_high, piston_low, piston_high = self._reading_ranges
        if (depth is None or depth_low <= depth <= depth_high) and (
                piston is None or piston_low <= piston <= piston_high):
            return depth, piston, ""
        out_of_range = []
        if depth is not None and not depth_low <= depth <= depth_high:  # NaN too
            if math.isfinite(depth):
                out_of_range.append(f"depth reading {depth:.3f} m is out of range")
            depth = None
        if piston is not None and not piston_low <= piston <= piston_high:
            if math.isfinite(piston):
                lo, hi = self._travel_mm
                out_of_range.append(f"piston reading {piston:.2f} mm is outside the travel [{lo:g}, {hi:g}] mm")
            piston = None
        return depth, piston, "; ".join(out_of_range)

    def _command(self, decision: Decision, t_s: float, depth: float | None, piston: float | None,
                 z_est: float | None, w_est: float | None, b_est: float | None, x_est: float | None,
                 v_est: float | None, neutral: float | None, dt: float) -> Command | TrackingTerms:
        """What the controller commands on the executive's decision: an experiment's, full
        buoyancy (or nothing to control on), ours (tracking) or the paper's (PI, PID); from
        this tick's readings and estimates (the brain's, passed as they are: read every tick)."""
        (_, _, target, ref, reference_reset, speed_m_s, trial_voltage, trial_piston_ref) = decision
        self._experiment = trial_voltage is not None or trial_piston_ref is not None
        if self._experiment:
            return self._trial_command(decision, x_est if x_est is not None else piston, neutral)
        tracking = self._tracking
        if tracking is not None:
            z, x = z_est, x_est  # ours acts on the estimates only
        else:
            # the paper's on the raw readings (§4.1), the estimate standing in for a missing one
            z = depth if depth is not None else z_est
            x = piston if piston is not None else x_est
        if ref is None or z is None or x is None or dt <= 0:
            return self._full_buoyancy_command(ref, x, neutral)
        if tracking is not None:
            # z and x are set: so are the velocities and the neutral position, which each
            # filter gives with them
            return tracking.step(t_s, ref if target is None else target, speed_m_s, z, w_est, b_est, x,
                                 v_est, self.load_v)
        # the paper's PI or PID on the depth error, and its inner loop
        cfg = self.config
        if reference_reset:
            self._pid = PidState(self._pid.integral_mm, None)  # no derivative kick
        self._pid, terms = pid_step(self._pid, ref - z, cfg.paper, self.controller == "pid", self._travel_mm, dt)
        voltage = inner_voltage(terms.piston_ref_mm, x, cfg.paper, cfg.actuator)
        return make_record(Command, (terms.p_mm, self._pid.integral_mm, terms.d_mm, terms.piston_ref_mm,
                                     voltage, ref, terms.saturated))

    def _trial_command(self, decision: Decision, xi: float | None, neutral: float | None) -> Command:
        """An experiment segment (profiler.brain.experiment): no depth loop; an open-loop voltage,
        or the inner loop alone on the piston (`xi`: its estimate, else its reading)."""
        cfg = self.config
        if decision.voltage_v is not None:
            u_max = cfg.actuator.max_voltage_v
            voltage = clamp(decision.voltage_v, -u_max, u_max)
            piston_ref = xi if xi is not None else 0.0   # no reference: where it is
        else:
            piston_ref = decision.piston_ref_mm
            voltage = inner_voltage(piston_ref, xi, cfg.paper, cfg.actuator) if xi is not None else 0.0
        self._pid = PidState(self._pid.integral_mm, None)
        if self._tracking is not None and decision.reference_reset:
            # a plan from before the trial is stale; what was learnt is not
            self._tracking = self._new_tracking(self.actuator, self.body, self._tau_sd)
        return make_record(Command, (0.0, self._integrator(neutral), 0.0, piston_ref, voltage,
                                     decision.reference_depth_m, False))

    def _full_buoyancy_command(self, ref: float | None, x: float | None,
                               neutral: float | None) -> Command:
        """Full buoyancy (surface, abort) or nothing to control on: the integrator keeps its
        value, it is the neutral position the next dive starts from."""
        piston_ref = self._travel_mm[1]
        self._pid = PidState(self._pid.integral_mm, None)
        if self._tracking is not None:
            self._tracking.interrupt()
        voltage = inner_voltage(piston_ref, x, self.config.paper, self.config.actuator) if x is not None else 0.0
        return make_record(Command, (0.0, self._integrator(neutral), 0.0, piston_ref, voltage, ref, False))

    def _integrator(self, neutral: float | None) -> float:
        """The depth loop's integrator when it does not run: the paper's keeps its value, ours
        is the neutral position believed at the current depth."""
        if self._tracking is None:
            return self._pid.integral_mm
        return self._neutral0 if neutral is None else neutral

    def _events(self, t_s: float, state: str, segment: int | None, faults: list,
                decided: State) -> tuple[tuple[MissionEvent, ...], bool]:
        """The tick's events (the supervisor's faults, the executive's, the drop weight's) and
        whether to release the drop weight now."""
        events: tuple[MissionEvent, ...] = ()
        if faults or self.executive.events:
            events = tuple(MissionEvent(t_s, "fault", state, state,
                                        f"{f.kind}: {f.reason}" + ("" if f.abort else " (ride through)"),
                                        segment) for f in faults) + tuple(self.executive.events)
        supervisor = self.supervisor
        drop = supervisor.drop_weight and not self._dropped and decided in ABORTING
        if drop:
            self._dropped = True
            events += (MissionEvent(t_s, "drop_weight", state, state, supervisor.drop_reason, segment),)
        return events, drop

    def _new_tracking(self, actuator, body, tau_sd: float | None) -> TrackingController | None:
        """Our controller, planning on `body` with the drag it is least sure of
        (profiler.brain.learning.planning_body); None for the paper's."""
        if self.controller != "tracking":
            return None
        tracking = TrackingController(self.config)
        tracking.confirm(self._confirmed)
        if self.config.learning.enabled:
            tracking.set_model(actuator, planning_body(body, tau_sd, self.config.learning, self.config.body))
        return tracking

    def _learn_drift(self, z_m: float, w_m_s: float | None, b_mm: float, x_mm: float) -> None:
        """Feed the drift fit a hover sample; fly with the drift it finds once it differs."""
        assert self._drift_fit is not None
        hovering = (not self._full_buoyancy and not self._experiment and z_m > 0.3 and w_m_s is not None
                    and abs(w_m_s) < 0.003 and abs(x_mm - b_mm - self._drift_mm_per_m * z_m) < 1.0)
        slope = self._drift_fit.update(z_m, b_mm, hovering)
        if slope is None or abs(slope) < 0.1:
            return
        self._drift_fit.shift(slope)
        self._drift_mm_per_m += slope
        self.drift_updates += 1
        # the same neutral here, referred to the surface with the new drift
        z, w, b = self.depth_filter.x
        self._rebuild_depth_filter(self.body)
        self.depth_filter.x = [z, w, b - slope * z]
        if self._tracking is not None:
            self._tracking.set_drift(self._drift_mm_per_m)

    def _rebuild_depth_filter(self, body) -> None:
        """The depth filter on `body` and the drift flown, its state kept; its neutral's variance
        measured against the new design's steady state."""
        est = self.config.estimation
        self.depth_filter = rebuilt(self.depth_filter, depth_design(
            body, self.config.sensors, self._drift_mm_per_m, est.depth_accel_psd_m2_s3, est.neutral_psd_mm2_s))
        self._neutral.variance.redesign(self.depth_filter.design)

    def _consider_plan(self, learnt) -> None:
        """A first estimate of the actuator or the body, good enough to replan the move under
        way with."""
        assert self._tracking is not None
        cfg = self.config
        actuator, body = learnt.apply(self.actuator, self.body)
        tracking, share = self._tracking, cfg.learning.min_change
        new_actuator = differs(actuator.gain_mm_per_s_per_v, tracking.actuator.gain_mm_per_s_per_v, share)
        new_body = (differs(body.gain_m_per_s_per_mm, tracking.body.gain_m_per_s_per_mm, share)
                    or differs(body.time_constant_s, tracking.body.time_constant_s, share))
        if not (new_actuator or new_body):
            return
        self.model_update_times_s.append(self._last_t)
        # only what changed: the rest stays what the brain flies with
        tracking.set_model(actuator if new_actuator else tracking.actuator,
                           planning_body(body, learnt.body_time_constant_uncertainty, cfg.learning, cfg.body)
                           if new_body else tracking.body)

    def _consider(self, learnt) -> None:
        """Fly with what has been learnt once it differs enough from the model flown with:
        the filters are rebuilt on it (their states kept) and the controller plans and feeds
        back with it."""
        share = self.config.learning.min_change
        actuator, body = learnt.apply(self.config.actuator, self.config.body)
        if not (differs(actuator.gain_mm_per_s_per_v, self.actuator.gain_mm_per_s_per_v, share)
                or differs(body.gain_m_per_s_per_mm, self.body.gain_m_per_s_per_mm, share)
                or differs(body.time_constant_s, self.body.time_constant_s, share)):
            # What the brain flies with stands; a move planned on a first estimate (a
            # provisional body that this one did not confirm) goes back to it.
            tracking, cfg = self._tracking, self.config
            flown = planning_body(self.body, self._tau_sd, cfg.learning, cfg.body)
            if tracking is not None and (tracking.body != flown or tracking.actuator != self.actuator):
                tracking.set_model(self.actuator, flown)
            return
        self.actuator, self.body = actuator, body
        self.supervisor.set_actuator(actuator)
        self.model_updates += 1
        self.model_update_times_s.append(self._last_t)
        cfg, est = self.config, self.config.estimation
        self.piston_filter = rebuilt(self.piston_filter, piston_design(
            actuator, cfg.sensors, est.piston_accel_psd_mm2_s3, est.piston_load_psd_v2_s),
            still=piston_design(actuator, cfg.sensors, est.piston_still_psd_mm2_s3,
                                est.piston_load_psd_v2_s), still_below=est.still_below_v)
        self._rebuild_depth_filter(body)
        assert self._tracking is not None
        self._tau_sd = learnt.body_time_constant_uncertainty
        self._tracking.set_model(actuator, planning_body(body, self._tau_sd, cfg.learning, cfg.body))

    def _supervise(self, t_s: float, depth: float | None, piston: float | None, neutral: float | None,
                   x_est: float | None, out_of_range: str, w_est: float | None) -> list:
        """Run the supervisor on this tick; its aborts reach the executive this very tick."""
        state = self.executive.state
        if state == _HOLD:
            self._hold_since = t_s if self._hold_since is None else self._hold_since
        else:
            self._hold_since = None
        holding = self._hold_since is not None and t_s - self._hold_since > 60.0
        # SupervisorInput's fields in order: t_s, depth_m, piston_mm, voltage_v, state, holding,
        # depth_rejected, piston_rejected, neutral_mm, piston_est_mm, out_of_range, speed_m_s
        faults = self.supervisor.check(make_record(SupervisorInput, (
            t_s, depth, piston, self._last_u, state, holding, self.depth_filter.rejected,
            self.piston_filter.rejected, neutral, x_est, out_of_range, w_est)))
        for f in faults:
            if f.abort:
                self.executive.request_abort(f"{f.kind}: {f.reason}")
        return faults

    def _open_loop(self, t_s: float, state: State, voltage: float, piston_ref: float) -> tuple[float, float]:
        """With the piston sensor at fault, full buoyancy open loop: the full voltage toward
        the high stop for the full-travel time (and a half), then nothing (docs/design.md#safety)."""
        if not self.supervisor.open_loop or state not in ABORTING:
            return voltage, piston_ref
        if self._abort_t is None:
            self._abort_t = t_s
        act = self.config.actuator
        lo, hi = act.travel_mm
        full_travel_s = 1.5 * (hi - lo) / act.max_speed_mm_s
        return (act.max_voltage_v if t_s - self._abort_t < full_travel_s else 0.0), hi
