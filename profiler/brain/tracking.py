"""The project's depth controller: a planned move, model feedforward, feedback on the error.

Two degrees of freedom. When the target changes, `profiler.brain.trajectory` plans the fastest
rest-to-rest move the believed model allows within a share of the voltage and travel (and a
profile's speed), from the estimated state; the plan gives the depth, speed, piston and
voltage to follow. Feedback acts on the tracking error of the Kalman estimates (never the raw
readings, so sensor noise does not move the piston):

    x_cmd = x_n,est(z) + (x_plan - x_n,plan) + k_z (z - z_plan) + k_w (w - w_plan)
    u     = u_plan + k_x (x_cmd - x_est)

x_n,est is the depth filter's neutral-position state, which plays the integrator's part
(zero steady error) without its overshoot. k_z and k_w place the depth loop's poles at
natural frequency omega and damping zeta on the body with no drag damping (z'' = -a dx,
a = K_b / tau_b), the worst case near hover (docs/design.md#two-caveats-of-the-model): k_z = omega² / a,
k_w = 2 zeta omega / a. omega is higher while a move is under way than while holding, so a
holding float does not chase noise.
"""
from __future__ import annotations

import math
from dataclasses import replace
from itertools import chain, repeat
from typing import NamedTuple

import numpy as np

from hal.types import make_record
from common.model_params import ActuatorParams, BodyParams
from profiler.brain.config import FloatConfig
from profiler.brain.control import clamp
from profiler.brain.model import LinearModel
from profiler.brain.trajectory import PlanLimits, fastest


class TrackingTerms(NamedTuple):
    p_mm: float                  # k_z (z - z_plan)
    i_mm: float                  # the neutral estimate the command is built on
    d_mm: float                  # k_w (w - w_plan)
    piston_ref_mm: float
    voltage_v: float
    reference_depth_m: float
    saturated: bool


def loop_gains(body: BodyParams, damping: float, omega_rad_s: float) -> tuple[float, float]:
    """(k_z mm/m, k_w mm per m/s) for poles at omega with this damping on `body`."""
    a = body.gain_m_per_s_per_mm / body.time_constant_s
    return omega_rad_s ** 2 / a, 2.0 * damping * omega_rad_s / a


def plan_holds(model: LinearModel, rows: list, w_m_s: float, z_m: float, shift_mm: float,
               dt_s: float, tolerance_m: float, max_voltage_v: float) -> bool:
    """Whether `model` says the float, from speed `w_m_s` at depth `z_m`, stays within
    `tolerance_m` of the plan's rest `rows` (v, x, w, z, u each dt_s, for a neutral `shift_mm`
    below the model's) with its piston on the plan's, and whether its actuator can move the
    piston so within `max_voltage_v` (eq. 9 solved for u). The body is stepped by eq. 10
    (Euler: dt_s is a small part of tau_b), then held a body time constant on the plan's end."""
    kx, tx = model.actuator.gain_mm_per_s_per_v, model.actuator.time_constant_s
    kb, tb = model.body.gain_m_per_s_per_mm, model.body.time_constant_s
    v_prev = rows[0][0]
    for r in rows[1:]:  # the voltage the plan's piston speed takes on this actuator
        if abs((tx * (r[0] - v_prev) / dt_s + r[0]) / kx) > max_voltage_v:
            return False
        v_prev = r[0]
    w, z = w_m_s, z_m
    for r in chain(rows, repeat(rows[-1], max(1, round(tb / dt_s)))):
        x_mm = r[1] + shift_mm
        w += dt_s * (-kb * (x_mm - model.neutral_at(z)) - w) / tb
        z += dt_s * w
        if abs(z - r[3]) > tolerance_m:
            return False
    return True


def retreat_m(rows: list, target_m: float) -> float:
    """How far the plan's depth (rows' fourth column, m) ever goes back from the target
    after having come closer to it, m: 0 for a plan that only approaches."""
    toward = 1.0 if target_m >= rows[0][3] else -1.0
    best = toward * rows[0][3]
    most = 0.0
    for r in rows:
        z = toward * r[3]
        if z > best:
            best = z
        elif best - z > most:
            most = best - z
    return most


class TrackingController:
    """Plans on target changes, then follows the plan; holds after it."""

    BLEND_S = 5.0  # from one loop's gains to the next, s
    ARRIVED_M, ARRIVED_M_S = 0.002, 0.001  # the arrival is over within these of the target, at rest

    def __init__(self, config: FloatConfig):
        self.config = config
        tr = config.tracking
        # The model it plans and feeds back with: the configuration's, until set_model.
        self.actuator, self.body = config.actuator, config.body
        self.drift_mm_per_m = config.neutral_drift_mm_per_m
        self._set_gains(self.body)
        self._arrival_s = tr.arrival_s
        self._arrived_since_s = math.inf
        self._dt = config.sensors.dt_s
        self._target: float | None = None
        self._speed: float | None = None
        self._rows: list[tuple[float, float, float, float, float]] = []
        self._t0 = 0.0
        self._plan_end_s = 0.0
        self._plan_neutral = (0.0, 0.0)  # (neutral_mm, drift) the plan was made with
        self._smoothed: float | None = None
        self._stage = 0.0  # the hold's low-pass: its first stage
        self._predive = False
        self._replan_now = False
        self._check_plan = False  # the model changed: does the plan still hold?
        # Is the body planned on confirmed by the float's own moves (the brain says)? Until
        # then a move aims short (tracking.unconfirmed_aim_short); _short: the plan does.
        self.confirmed = True
        self._short = False
        self._final = False  # the rest of a move that aimed short: to the target
        # plans by (start, target, speed, neutral bucket): (rows, duration s, the neutral mm
        # the plan was solved for), or None for a move that does not fit
        self._cache: dict[tuple, tuple[list, float, float] | None] = {}
        self.plans = 0
        self.cache_hits = 0
        self.replans = 0
        self.plan_failures = 0
        # Per-tick constants, looked up once.
        self._travel_mm = config.actuator.travel_mm
        self._max_voltage_v = config.actuator.max_voltage_v
        self._inner_kp_v_per_mm = tr.inner_kp_v_per_mm
        self._replan_error_m, self._replan_interval_s = tr.replan_error_m, tr.replan_interval_s
        # the hold's low-pass on the command: its gain per tick, or None for none
        self._smoothing = min(1.0, self._dt / tr.hold_smoothing_s) if tr.hold_smoothing_s > 0 else None
        self._two_poles = tr.hold_smoothing_poles == 2
        self._arrival_smoothing = min(1.0, self._dt / tr.arrival_smoothing_s) if tr.arrival_smoothing_s > 0 else None

    def set_drift(self, drift_mm_per_m: float) -> None:
        """The neutral position's change with depth, mm/m, learnt (profiler.brain.learning.DriftFit):
        plans made with another are forgotten."""
        self.drift_mm_per_m = drift_mm_per_m
        self._cache.clear()

    def _set_gains(self, body: BodyParams) -> None:
        """The three loops' (k_z, k_w) on this body: moving, arriving, holding."""
        tr = self.config.tracking
        self._track = loop_gains(body, tr.damping, tr.track_bandwidth_rad_s)
        self._arrive = loop_gains(body, tr.damping, tr.arrival_bandwidth_rad_s)
        self._hold = loop_gains(body, tr.hold_damping, tr.hold_bandwidth_rad_s)

    def set_model(self, actuator: ActuatorParams, body: BodyParams) -> None:
        """Plan and feed back with this model from now on (what the brain has learnt of its
        float, profiler.brain.learning). The move under way keeps its plan; the next plan, replan
        and the gains use the new model, and plans made for the old one are forgotten."""
        self.actuator, self.body = actuator, body
        self._set_gains(body)
        self._cache.clear()
        # A move under way (not a profile: its speed limit, not the model, sets its pace) is
        # planned again from where the float is, on the new model, only if that model says
        # the plan no longer holds: replanning a float that is on its plan, late in the move,
        # can only find a worse move from where it is (one that brakes past rest and comes back).
        self._check_plan = self._plan_end_s > 0 and not self._predive and self._speed is None

    def confirm(self, confirmed: bool) -> None:
        """Whether the body planned on is confirmed; a move aiming short is planned again to
        its target once it is."""
        if confirmed and not self.confirmed and self._short:
            self._replan_now = True
        self.confirmed = confirmed

    def interrupt(self) -> None:
        """The brain flew without this controller (full buoyancy, no readings): the next step
        starts a new move, even to the target of the last one (a dive after a surface)."""
        self._target = None

    def _plan(self, t_s: float, target_m: float, speed: float | None, z: float, w: float,
              neutral_mm: float, x: float, v: float) -> None:
        cfg = self.config
        drift = self.drift_mm_per_m
        model = LinearModel(self.actuator, self.body, neutral_mm, drift)
        self._t0 = t_s
        self._plan_neutral = (neutral_mm, drift)
        self._arrival_s = cfg.tracking.arrival_s
        self._arrived_since_s = math.inf
        neutral_here = model.neutral_at(max(z, 0.0))
        self._short = False  # (a predive plans nothing: its move is planned when it ends)
        if z < cfg.surface_threshold_m and x > neutral_here + 1.0 and target_m > z:
            # Buoyant at the surface: the model knows no surface, so first bring the piston to
            # neutral (the float stays up), then plan the dive from rest.
            self._predive = True
            self._rows = [(0.0, neutral_here, 0.0, max(z, 0.0), 0.0)]
            self._plan_end_s = t_s
            return
        self._predive = False
        near_rest = abs(w) < 0.005 and abs(v) < 0.5 and abs(x - neutral_here) < 0.5
        aim = self._aim(target_m, speed, z)
        self._short = aim != target_m
        target_m = aim
        key = self._key(z, target_m, speed, neutral_mm)
        cached = self._cache.get(key) if near_rest else None
        if cached is None:
            cached = self._solve(target_m, speed, z, w, neutral_mm, x, v)
            self.plans += 1
        else:
            self.cache_hits += 1
        if cached is None:
            # Nothing fits even with the whole authority and a bounded overshoot (a neutral
            # position outside the travel, say): feedback alone, on the target itself.
            self.plan_failures += 1
            self._rows = [(0.0, model.neutral_at(target_m), 0.0, target_m, 0.0)]
            self._plan_end_s = t_s
            return
        # The rows are absolute piston positions for the neutral the plan was solved for: the
        # command shifts them by the difference to the estimate (step), so that neutral, not
        # the one of this tick, is the plan's (a cached plan was solved for a neighbour).
        self._rows, duration_s, solved_neutral_mm = cached
        self._plan_neutral = (solved_neutral_mm, drift)
        self._plan_end_s = t_s + duration_s

    def _aim(self, target_m: float, speed: float | None, z: float) -> float:
        """Where this plan ends: the target, or short of it while the body is not confirmed
        (a move of more than 0.1 m, not a profile: its speed limit paces it)."""
        share = self.config.tracking.unconfirmed_aim_short
        if self.confirmed or speed is not None or share <= 0 or abs(target_m - z) <= 0.1 or self._final:
            return target_m
        return target_m - share * (target_m - z)

    def _key(self, z: float, target_m: float, speed: float | None, neutral_mm: float) -> tuple:
        # Plans shift with the neutral estimate (see step), so 1 mm buckets are close enough;
        # a start within 1 cm of the planned one is left to the feedback.
        # Anywhere in the surface layer starts from the surface.
        z = 0.0 if z < self.config.surface_threshold_m else z
        return (round(z * 50) / 50, round(target_m, 3), speed, round(neutral_mm))

    def prepare(self, moves: list[tuple[float, float, float | None]], neutral_mm: float) -> None:
        """Plan ahead the moves a mission will make from rest, (start m, target m, speed or
        None), so that the tick that starts them does not wait for the LP (on the float a
        tick has 20 ms, and the LP takes longer). Only the first move that aims short is
        planned short: the body is confirmed during it, and the later ones aim at their
        targets (a later move flown unconfirmed is planned when it starts)."""
        short = False
        for z0, target_m, speed in moves:
            aim = target_m if short else self._aim(target_m, speed, z0)
            short = short or aim != target_m
            key = self._key(z0, aim, speed, neutral_mm)
            if key not in self._cache:
                x0 = neutral_mm + self.drift_mm_per_m * max(z0, 0.0)
                self._cache[key] = self._solve(aim, speed, z0, 0.0, neutral_mm, x0, 0.0)

    def _solve(self, target_m: float, speed: float | None, z: float, w: float, neutral_mm: float,
               x: float, v: float) -> tuple[list, float, float] | None:
        """The plan's rows every tick, its duration and the neutral it was solved for, or None:
        the LP (profiler.brain.trajectory)."""
        cfg = self.config
        tr = cfg.tracking
        model = LinearModel(self.actuator, self.body, neutral_mm, self.drift_mm_per_m)
        lo, hi = cfg.actuator.travel_mm
        u_max = cfg.actuator.max_voltage_v
        reserve = min(tr.plan_travel_reserve_mm, 0.25 * (hi - lo))
        # The surface holds a rising float: it starts there at rest, not moving up, and a
        # piston still above neutral only keeps it there (the model knows no surface: from
        # there it would rise, and no plan keeps z >= 0).
        if z < cfg.surface_threshold_m:
            w = max(w, 0.0)
            if target_m > z:
                x = min(x, model.neutral_at(max(z, 0.0)))
        start = np.array([v, clamp(x, lo, hi), w, max(z, 0.0)])
        # Small corrections may start moving away from the target: no overshoot constraint.
        # A float that is behind its plan may find no move within the plan's share of the
        # authority: then the whole voltage and travel, then a bounded overshoot.
        strict = abs(target_m - z) > 0.1
        past_m = tr.replan_overshoot_fraction * abs(target_m - z)
        tries = [PlanLimits(tr.plan_voltage_fraction * u_max, (lo + reserve, hi - reserve), speed,
                            no_overshoot=strict)]
        if strict:
            tries += [PlanLimits(u_max, (lo, hi), speed, no_overshoot=True, overshoot_m=f * past_m)
                      for f in (0.0, 1.0, 2.5, 5.0, 10.0, 25.0)]
            tries.append(PlanLimits(u_max, (lo, hi), speed, no_overshoot=False))
        for i, limits in enumerate(tries):
            plan = self._fastest(model, start, target_m, speed, limits)
            if plan is None:
                continue
            rows = self._rows_of(plan)
            if i == 0 and retreat_m(rows, target_m) > self.ARRIVED_M:
                # The plan's share of the authority stops a moving float at the target only by
                # bringing it back (it brakes to rest short of it with the piston far from
                # neutral, and returns while the piston does): the whole authority, if quicker.
                full = self._fastest(model, start, target_m, speed,
                                     replace(limits, voltage_v=u_max, travel_mm=(lo, hi)))
                if full is not None and full.duration_s < plan.duration_s:
                    plan, rows = full, self._rows_of(full)
            return rows, plan.duration_s, neutral_mm
        return None

    def _rows_of(self, plan) -> list[tuple[float, float, float, float, float]]:
        """A plan's rows (v, x, w, z, u) every tick."""
        return [tuple(r) for r in plan.sample(self._dt).tolist()]

    def _fastest(self, model: LinearModel, start: np.ndarray, target_m: float, speed: float | None,
                 limits: PlanLimits):
        cfg = self.config
        tr = cfg.tracking
        lo, hi = cfg.actuator.travel_mm
        z = float(start[3])
        # The plan's step must be a whole number of ticks; long moves take longer steps so the
        # LP stays small (config.tracking.plan_steps).
        fastest_m_s = self.body.gain_m_per_s_per_mm * 0.25 * (hi - lo)
        if speed is not None:
            fastest_m_s = min(fastest_m_s, speed)
        guess_s = abs(target_m - z) / fastest_m_s + 0.5 * self.body.time_constant_s
        step = max(1, round(max(tr.plan_step_s, guess_s / tr.plan_steps) / self._dt)) * self._dt
        return fastest(model, start, target_m, limits, dt_s=step, max_duration_s=4 * guess_s + 60)

    def _note_arrival(self, t_s: float, after_s: float, at_target: bool) -> None:
        """The arrival is over once the float has been at the target, still, for BLEND_S."""
        if not at_target:
            self._arrived_since_s = math.inf
        elif self._arrived_since_s == math.inf:
            self._arrived_since_s = t_s
        elif t_s - self._arrived_since_s >= self.BLEND_S:
            self._arrival_s = after_s

    def _smooth(self, x_cmd: float, after_s: float) -> float:
        """Before the hold (step low-passes the hold's command itself): none while moving;
        while arriving, what is left in the command is mostly the estimates' noise, low-passed
        less than holding (a stiffer loop tolerates less lag)."""
        smoothing = self._arrival_smoothing if after_s >= self.BLEND_S else None
        if smoothing is not None and self._smoothed is not None:
            self._smoothed += (x_cmd - self._smoothed) * smoothing
        else:
            self._smoothed = x_cmd
        return self._smoothed

    def _gains(self, after_s: float) -> tuple[float, float]:
        """(k_z, k_w) this long after the plan's end, before the hold (step takes the hold's,
        `_hold`, from the arrival's end + BLEND_S): the moving loop's, the arrival's (stiff:
        what the move left is taken up fast), blended over BLEND_S, then blended into the
        hold's (soft: cheap in piston travel)."""
        if after_s <= 0:
            return self._track
        arrive = self._arrival_s
        if after_s < self.BLEND_S:
            a, b, f = self._track, self._arrive, after_s / self.BLEND_S
        elif after_s < arrive:
            return self._arrive
        else:
            a, b, f = self._arrive, self._hold, (after_s - arrive) / self.BLEND_S
        return a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])

    def _follow(self, t_s: float, target_m: float, speed_m_s: float | None, z: float, w: float,
                neutral_mm: float, x: float, v: float) -> tuple[int, list]:
        """The plan's row index this tick and the rows, planned again where the plan no longer
        holds: a predive done, the float off its plan (or the model just learnt better), a
        plan that aimed short ended."""
        k = round((t_s - self._t0) / self._dt)
        rows = self._rows
        off_plan = (k < len(rows) and abs(z - rows[k][3]) > self._replan_error_m
                    and t_s - self._t0 >= self._replan_interval_s)
        if not (self._check_plan or self._predive or self._replan_now or self._short or off_plan):
            return k, rows  # most ticks: on a plan that holds, nothing to plan again
        tr = self.config.tracking
        if self._check_plan:
            self._check_plan = False
            if not self._replan_now and k < len(rows) - 1:
                model = LinearModel(self.actuator, self.body, neutral_mm, self.drift_mm_per_m)
                self._replan_now = not plan_holds(model, rows[k:], w, z, neutral_mm - self._plan_neutral[0],
                                                  self._dt, tr.model_replan_error_m, self._max_voltage_v)
        if self._predive:
            if x < rows[0][1] + 0.5 and abs(v) < 0.5:
                self._plan(t_s, target_m, speed_m_s, z, w, neutral_mm, x, v)
                k, rows = 0, self._rows
        elif k < len(rows) and (self._replan_now or off_plan):
            # The float is not where the plan expected: the model is off (or has just been
            # learnt better). Plan again from here.
            self._replan_now = False
            self.replans += 1
            self._plan(t_s, target_m, speed_m_s, z, w, neutral_mm, x, v)
            k, rows = 0, self._rows
        if self._short and k >= len(rows) - 1:
            # a plan that aimed short has ended: the rest of the move, to the target
            self._final = True
            self._plan(t_s, target_m, speed_m_s, z, w, neutral_mm, x, v)
            k, rows = 0, self._rows
        return k, rows

    def step(self, t_s: float, target_m: float, speed_m_s: float | None, z: float, w: float,
             neutral_mm: float, x: float, v: float, load_v: float = 0.0) -> TrackingTerms:
        """One tick: estimates z (m), w (m/s), the neutral position at the surface (mm), the
        piston x (mm) and its speed v (mm/s), and the voltage the load on the piston takes
        (V, profiler.brain.estimation.piston_design), which the command pays back."""
        # A new target is a new move; a profile's speed limit ending at its own target is not.
        if target_m != self._target or (speed_m_s is not None and speed_m_s != self._speed):
            self._target, self._speed = target_m, speed_m_s
            self._final = False
            self._plan(t_s, target_m, speed_m_s, z, w, neutral_mm, x, v)
        k, rows = self._follow(t_s, target_m, speed_m_s, z, w, neutral_mm, x, v)
        last = len(rows) - 1
        if k < last:
            _, x_p, w_p, z_p, u_p = rows[k]
        else:
            _, x_p, w_p, z_p, _ = rows[-1]  # the plan's end: hold there
            u_p = 0.0
        after = t_s - self._plan_end_s
        blend = self.BLEND_S
        # the rest of a hold (most ticks): the hold's gains and low-pass (arrival_s >= 0)
        holding = after >= self._arrival_s + blend
        if holding:
            k_z, k_w = self._hold
        else:
            if self._arrival_s > after > blend:
                self._note_arrival(t_s, after, abs(z - z_p) < self.ARRIVED_M and abs(w) < self.ARRIVED_M_S)
            k_z, k_w = self._gains(after)
        plan_n, drift = self._plan_neutral
        # the neutral here with the drift known now; the plan's offset with the plan's own
        neutral_here = neutral_mm + self.drift_mm_per_m * z
        if self._predive:
            # At the surface, bringing the piston to neutral before the dive: the surface,
            # not the feedback, holds the float up (a float a few cm down there, held by a
            # stiff loop, would keep the piston from ever reaching neutral).
            p = d = 0.0
        else:
            p = k_z * (z - z_p)
            d = k_w * (w - w_p)
        lo, hi = self._travel_mm
        raw = neutral_here + (x_p - plan_n - drift * z_p) + p + d
        x_cmd = lo if raw < lo else hi if raw > hi else raw  # clamp, inline: every tick
        if not holding:
            x_cmd = self._stage = self._smooth(x_cmd, after)
        elif self._smoothing is not None and self._smoothed is not None:
            # two first-order stages (one if tracking.hold_smoothing_poles says so)
            g = self._smoothing
            if self._two_poles:
                self._stage += (x_cmd - self._stage) * g
                x_cmd = self._smoothed = self._smoothed + (self._stage - self._smoothed) * g
            else:
                x_cmd = self._smoothed = self._smoothed + (x_cmd - self._smoothed) * g
        else:
            self._smoothed = self._stage = x_cmd
        error = x_cmd - x
        u_max = self._max_voltage_v
        u_raw = u_p + self._inner_kp_v_per_mm * error - load_v
        u = -u_max if u_raw < -u_max else u_max if u_raw > u_max else u_raw
        return make_record(TrackingTerms, (p, neutral_here, d, x_cmd, u, z_p, x_cmd != raw or u != u_raw))
