"""What the brain learns of its float in flight: eq. 9's actuator gain, eq. 10's body gain and
time constant, from its own moves.

Both are least-squares fits on block means of the readings (the noise averages out in a block),
updated recursively, so a tick costs a few additions and a block end a few small updates:

- Actuator (eq. 9): over a block the piston moves K_x times what the believed actuator model
  with unit gain moves it (driven by the same applied voltages), plus what a steady load on the
  piston takes (a speed, eq. 7's pressure): dx = K_x dm + c T. tau_x (0.09 s) is far shorter
  than a block, so an error in it hardly matters.
- Body (eq. 10): with D_j the change of the mean depth reading from block j-1 to block j and
  x_j the mean piston over block j, D_{j+1} = phi D_j + q D_j|D_j| + beta x_j + gamma,
  phi = exp(-T/tau_b), beta = -(1 - phi) T K_b, gamma = -beta x_n (the neutral position,
  learnt here too but used only to keep the fit unbiased: the depth filter's neutral state is
  the one the brain uses). q is eq. 4's drag k_d w|w| (q about -k_d / m_p): eq. 10 is eq. 4
  linearised at one speed, and a float's drag grows with its speed. The brain flies with eq. 10,
  its tau_b the drag over the speed at the RMS speed of the blocks fitted (phi + q |D|).

A block is used only when it tells something about eq. 9 or 10: all its readings valid, deeper
than `min_depth_m` (at the surface the float is held up), the piston away from the end stops
(a stop holds it whatever the voltage), not at full buoyancy (surfacing and aborting are far
outside the linear model), and, for the fit of the body, moving. The fits forget with a time
constant (`memory_s`) so that a float that changes (a density layer moving x_n) is followed.

An estimate is offered once its standard uncertainty is below `max_rel_uncertainty` of the
value, and bounded to a factor of the configuration's (`max_factor`): beyond that the float is
not the one configured, which is for `profiler identify` to say.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from pydantic import Field

from common.model_params import ActuatorParams, BodyParams, SensorParams
from common.params import Params


class LearningParams(Params):
    """Tuning of the in-flight model learning (profiler.brain.learning)."""

    enabled: bool = Field(True, description="learn the actuator's and the body's gains in flight and plan with them")
    learn_drift: bool = Field(True, description=(
        "... and the neutral position's change with depth, from hovers at depths at least 0.8 m apart "
        "(profiler.brain.learning.DriftFit)"))
    actuator_block_s: float = Field(0.5, gt=0, le=10, description=(
        "block length of the actuator fit, s (several tau_x of eq. 9)"))
    body_block_s: float = Field(1.0, gt=0, le=30, description=(
        "block length of the body fit, s (a tenth of tau_b, eq. 10)"))
    memory_s: float = Field(900.0, gt=10, le=1e6, description="the fits forget data older than about this, s")
    min_depth_m: float = Field(0.03, ge=0, le=1000, description=(
        "learn the body only deeper than this, m: at the surface the float is held up (and waves move it)"))
    stop_margin_mm: float = Field(1.5, ge=0, le=50, description=(
        "learn only with the piston further than this from an end stop, mm"))
    min_actuator_move: float = Field(0.5, gt=0, le=100, description=(
        "an actuator block counts when the unit-gain model moved the piston at least this much, mm/V"))
    min_body_speed_m_s: float = Field(0.01, gt=0, le=1, description=(
        "a body block counts when the float moved at least this fast, m/s"))
    prior_uncertainty: float = Field(0.5, gt=0, le=10, description=(
        "before any data the configuration's gains and time constants are believed within this share (one standard "
        "deviation): the fits' prior"))
    neutral_prior_mm: float = Field(1.0, gt=0, le=100, description="... and the neutral position within this, mm")
    quadratic_drag_sigmas: float = Field(3.0, gt=0, le=100, description=(
        "the body's drag is taken to grow with its speed (eq. 4's k_d w|w|) once the fit's quadratic term is this "
        "many standard deviations below 0; until then eq. 10's drag alone, which a float with linear drag learns "
        "sooner (profiler.brain.learning.ModelLearner)"))
    plan_drag_sigmas: float = Field(0.0, ge=0, le=10, description=(
        "moves are planned on the body with the drag at the low end of what is known: tau_b this many standard "
        "deviations longer (profiler.brain.learning.planning_body)"))
    plan_rel_uncertainty: float = Field(0.25, gt=0, le=1, description=(
        "a body model this well known (the acceleration per mm, K_b / tau_b) replans the move under way, before it is"
        " known well enough to filter and hold with"))
    max_rel_uncertainty: float = Field(0.08, gt=0, le=1, description=(
        "an estimate is used once its standard uncertainty is at most this share of it"))
    max_factor: float = Field(3.0, ge=1, le=100, description=(
        "learnt values are kept within this factor of the configuration's"))
    min_change: float = Field(0.05, ge=0, le=1, description=(
        "the brain switches to a new estimate only when it differs by more than this share from the one it flies with"))
    drag_trust_share: float = Field(0.3, ge=0, le=10, description=(
        "until tau_b is learnt, the neutral position is learnt from fast moves only while the body's gain flown is "
        "within this share of the configuration's: further off, K_b or tau_b is wrong (a neutral offset of a few mm "
        "moves the first estimate of K_b by less), and a fast move's speed that the K_b flown misses would be read as "
        "a neutral offset"))


@dataclass(frozen=True, slots=True)
class LearntModel:
    """Eq. 9 and 10's parameters as learnt, each with its standard uncertainty; None: not yet."""

    actuator_gain_mm_per_s_per_v: float | None = None
    actuator_gain_uncertainty: float | None = None
    body_gain_m_per_s_per_mm: float | None = None
    body_gain_uncertainty: float | None = None
    body_time_constant_s: float | None = None
    body_time_constant_uncertainty: float | None = None

    def apply(self, actuator: ActuatorParams, body: BodyParams) -> tuple[ActuatorParams, BodyParams]:
        """The configuration's parameters with what has been learnt in their place."""
        if self.actuator_gain_mm_per_s_per_v is not None:
            actuator = actuator.model_copy(update={"gain_mm_per_s_per_v": self.actuator_gain_mm_per_s_per_v})
        if self.body_gain_m_per_s_per_mm is not None and self.body_time_constant_s is not None:
            body = body.model_copy(update={"gain_m_per_s_per_mm": self.body_gain_m_per_s_per_mm,
                                           "time_constant_s": self.body_time_constant_s})
        return actuator, body


#: eq. 10's body fit among the quadratic one's parameters (phi, q, beta, gamma): all but q
_EQ10 = [0, 2, 3]


class _Fit:
    """Bayesian linear regression y = h theta + e, e ~ N(0, r), from a prior N(theta0, p0),
    updated recursively. The covariance grows by 1/keep per update (older data counts less),
    never past the prior's. r is the larger of the noise the sensors' configuration implies
    and the residuals' running mean square."""

    def __init__(self, theta0: np.ndarray, p0: np.ndarray, r: float, keep: float):
        self.theta = np.asarray(theta0, dtype=float).copy()
        self.p = np.asarray(p0, dtype=float).copy()
        self._p0 = np.diag(self.p).copy()
        self._r0 = r
        self._sq = r
        self.keep = keep
        self.count = 0

    def update(self, h: np.ndarray, y: float) -> None:
        r = max(self._r0, self._sq)
        p_h = self.p @ h
        s = float(h @ p_h) + r
        residual = y - float(h @ self.theta)
        gain = p_h / s
        self.theta = self.theta + gain * residual
        p = self.p - np.outer(gain, p_h)
        p = 0.5 * (p + p.T) / self.keep
        d = np.diag(p)
        if np.any(d > self._p0):  # never less known than before any data
            scale = np.sqrt(np.minimum(1.0, self._p0 / np.maximum(d, 1e-300)))
            p = p * np.outer(scale, scale)
        self.p = p
        if self.count >= 2:  # the first residuals are mostly the prior's
            self._sq = self.keep * self._sq + (1.0 - self.keep) * max(residual * residual - float(h @ p_h), 0.0)
        self.count += 1


class ModelLearner:
    """Learns eq. 9 and 10's gains from the tick's readings; see the module's text.

    `update` once per tick with the readings (None when missing), the piston estimate, the
    voltage applied over the last period and whether the brain is controlling depth (not at
    full buoyancy, not in an experiment); `model` is what has been learnt so far.
    """

    def __init__(self, params: LearningParams, actuator: ActuatorParams, body: BodyParams,
                 sensors: SensorParams, neutral_mm: float = 0.0):
        dt_s = sensors.dt_s
        self.params = params
        self._actuator0, self._body0 = actuator, body
        self._dt = dt_s
        self._lo, self._hi = actuator.travel_mm
        self._lag = math.exp(-dt_s / actuator.time_constant_s)
        self._na = max(2, round(params.actuator_block_s / dt_s))
        self._nb = max(2, round(params.body_block_s / dt_s))
        self._ta, self._tb = self._na * dt_s, self._nb * dt_s
        prior = params.prior_uncertainty
        # Actuator: dx = K_x dm + c T, the load's speed c from 0 +- 1 mm/s.
        k0 = actuator.gain_mm_per_s_per_v
        self._act = _Fit(np.array([k0, 0.0]), np.diag([(prior * k0) ** 2, 1.0]),
                         2.0 * max(sensors.piston_noise_mm, 1e-3) ** 2 / self._na,
                         math.exp(-self._ta / params.memory_s))
        # Body: D_{j+1} = phi D_j + beta x_j + gamma, gamma = -beta x_n. The prior on gamma is
        # the believed neutral position within neutral_prior_mm: with the piston held still
        # (at a stop, early in a move) the data tell beta x + gamma, and that pins beta.
        # Beside it the same fit with a drag that grows with the speed, q D_j|D_j| (eq. 4's
        # k_d w|w|, q about -k_d / m_p): a float whose drag is quadratic, read with phi alone,
        # has its drag at speed taken for the drag of a slow float and its acceleration per mm
        # 25-35 % too high (the physical plant: tau_b 6 s), and moves planned on that brake too
        # late. q's prior is 0 within the configuration's drag all quadratic at the speed of a
        # move (K_b over a quarter of the travel, the planner's first guess). Flown with only
        # once q is plainly there: the extra term costs a float with linear drag time to learn
        # tau_b. Eq. 10's fit is the quadratic one without q (`_EQ10` of its parameters).
        tb = self._tb
        phi0 = math.exp(-tb / body.time_constant_s)
        beta0 = -(1.0 - phi0) * tb * body.gain_m_per_s_per_mm
        z_var = (sensors.depth_noise_m ** 2 + sensors.depth_resolution_m ** 2 / 12.0) / self._nb
        keep = math.exp(-tb / params.memory_s)
        move_m = body.gain_m_per_s_per_mm * 0.25 * (self._hi - self._lo) * tb  # D at a move's speed
        theta0 = np.array([phi0, 0.0, beta0, -beta0 * neutral_mm])
        sd0 = np.array([prior * (1.0 - phi0), prior * (1.0 - phi0) / move_m, prior * beta0,
                        beta0 * params.neutral_prior_mm])
        self._body_q = _Fit(theta0, np.diag(sd0 ** 2), 6.0 * z_var, keep)
        self._body = _Fit(theta0[_EQ10], np.diag(sd0[_EQ10] ** 2), 6.0 * z_var, keep)
        self.quadratic_drag = False  # flying with the quadratic fit (once it shows, for good)
        self._b_square = 0.0         # the fitted blocks' D_j², weighted as the fits forget, m²
        self._b_weight = 0.0
        # the believed actuator with unit gain: its speed (mm/s per V) and position (mm/V)
        self._v_unit = 0.0
        self._m_unit = 0.0
        self._a_block = self._new_block()
        self._a_prev: tuple[float, float] | None = None   # (mean reading, mean unit position)
        self._b_block = self._new_block()
        self._b_prev: tuple[float, float] | None = None   # (mean depth, mean piston)
        self._b_delta: float | None = None                 # D_j, m
        self.model = LearntModel()       # what the brain filters, plans and holds with
        self.plan_model = LearntModel()  # ... and what a move under way may be planned with sooner

    @staticmethod
    def _new_block() -> list[float]:
        return [0, 0.0, 0.0, 1.0]  # ticks, sum a, sum b, usable (1.0) or not (0.0)

    def update(self, depth_m: float | None, piston_mm: float | None, piston_est_mm: float | None,
               voltage_v: float, controlling: bool) -> None:
        p = self.params
        # the unit-gain actuator driven by the voltage of the last period (eq. 9, exact per tick)
        self._v_unit = self._lag * self._v_unit + (1.0 - self._lag) * voltage_v
        self._m_unit += self._v_unit * self._dt
        lo, hi, margin = self._lo, self._hi, p.stop_margin_mm
        away = piston_est_mm is not None and lo + margin < piston_est_mm < hi - margin
        deep = depth_m is not None and depth_m > p.min_depth_m
        a = self._a_block
        a[0] += 1
        # the piston's own law holds at any depth: only the body's needs the float in the water
        if piston_mm is None or not (controlling and away):
            a[3] = 0.0
        else:
            a[1] += piston_mm
            a[2] += self._m_unit
        if a[0] == self._na:
            self._end_actuator_block(a)
            self._a_block = self._new_block()
        b = self._b_block
        b[0] += 1
        # (a piston held by a stop is where the stop is: the body's law still holds there)
        if not (controlling and deep) or piston_est_mm is None or depth_m is None:
            b[3] = 0.0
        else:
            b[1] += depth_m
            b[2] += piston_est_mm
        if b[0] == self._nb:
            self._end_body_block(b)
            self._b_block = self._new_block()

    def _end_actuator_block(self, a: list[float]) -> None:
        if not a[3]:
            self._a_prev = None
            return
        n = a[0]
        here = (a[1] / n, a[2] / n)
        prev, self._a_prev = self._a_prev, here
        if prev is None:
            return
        moved_unit = here[1] - prev[1]
        if abs(moved_unit) < self.params.min_actuator_move:
            return
        if abs(here[0] - prev[0]) < 0.25 * self._actuator0.gain_mm_per_s_per_v * abs(moved_unit):
            # a piston that hardly follows is a fault for the supervisor (a stall), not a gain
            return
        self._act.update(np.array([moved_unit, self._ta]), here[0] - prev[0])
        self._offer_actuator()

    def _end_body_block(self, b: list[float]) -> None:
        if not b[3]:
            self._b_prev, self._b_delta = None, None
            return
        n = b[0]
        here = (b[1] / n, b[2] / n)
        prev, self._b_prev = self._b_prev, here
        if prev is None:
            return
        delta = here[0] - prev[0]
        last, self._b_delta = self._b_delta, delta
        if last is None:
            return
        if max(abs(delta), abs(last)) < self.params.min_body_speed_m_s * self._tb:
            return
        # D_{j+1} = phi D_j + q D_j|D_j| + beta x_j + gamma, x_j the mean piston over the block
        # between the two changes (`prev`)
        h = np.array([last, last * abs(last), prev[1], 1.0])
        self._body_q.update(h, delta)
        self._body.update(h[_EQ10], delta)
        keep = self._body.keep
        self._b_square = keep * self._b_square + last * last
        self._b_weight = keep * self._b_weight + 1.0
        self._offer_body()

    def _bounded(self, value: float, configured: float) -> float | None:
        f = self.params.max_factor
        if not math.isfinite(value) or value <= 0:
            return None
        return min(max(value, configured / f), configured * f)

    def _offer_actuator(self) -> None:
        fit = self._act
        if fit.count < 4:
            return
        k = float(fit.theta[0])
        sd = math.sqrt(max(fit.p[0, 0], 0.0))
        if k <= 0 or sd > self.params.plan_rel_uncertainty * k:
            return
        k_b = self._bounded(k, self._actuator0.gain_mm_per_s_per_v)
        if k_b is None:
            return
        learnt = dict(actuator_gain_mm_per_s_per_v=k_b, actuator_gain_uncertainty=sd)
        if sd <= self.params.max_rel_uncertainty * k:
            self.model = _replace(self.model, **learnt)
            self.plan_model = _replace(self.plan_model, **learnt)
        elif self.model.actuator_gain_mm_per_s_per_v is None:
            # At one voltage the gain and the load's speed are one number, the speed at that
            # voltage: what a move under way needs, known from its first blocks; the
            # filters wait for the two apart (a change of voltage).
            self.plan_model = _replace(self.plan_model, **learnt)

    def _offer_body(self) -> None:
        """What starts and stops a move is the acceleration per mm of piston, a = K_b / tau_b
        (eq. 10 near a hover): beta = -(1 - phi) T K_b is about -a T², known from the first
        blocks of a move. tau_b (the drag: phi) takes much longer, and is taken from the fit
        only once it is known to `max_rel_uncertainty`; until then the one believed (the
        configuration's, or what was learnt before), and K_b = a tau_b."""
        fit = self._body
        if fit.count < 3:
            return
        t = self._tb
        limit = self.params.max_rel_uncertainty
        tau_known = self.model.body_time_constant_s or self._body0.time_constant_s
        tau_sd = self.model.body_time_constant_uncertainty
        quad = self._body_q
        if not self.quadratic_drag and \
                quad.theta[1] < -self.params.quadratic_drag_sigmas * math.sqrt(max(quad.p[1, 1], 0.0)):
            # what eq. 10's fit alone said of tau_b is the drag at speed, not the float's: start
            # again from the configuration's
            self.quadratic_drag = True
            tau_known, tau_sd = self._body0.time_constant_s, None
        if self.quadratic_drag:
            # the drag as one time constant: both parts at the RMS speed of the blocks fitted,
            # phi + q |D|, the drag over the speed there (the secant, not eq. 8's tangent, twice
            # as steep, which would have a move count on drag that is gone once it slows)
            speed_block_m = math.sqrt(self._b_square / self._b_weight)
            j = np.array([1.0, speed_block_m])
            phi, beta = float(j @ quad.theta[:2]), float(quad.theta[2])
            cov = np.array([[float(j @ quad.p[:2, :2] @ j), float(j @ quad.p[:2, 2])],
                            [float(j @ quad.p[:2, 2]), float(quad.p[2, 2])]])
        else:
            phi, beta = float(fit.theta[0]), float(fit.theta[1])
            cov = fit.p[:2, :2]
        if beta >= 0.0:
            return
        if 0.0 < phi < 1.0:
            tau = -t / math.log(phi)
            # d tau / d phi, to first order (the delta method)
            sd_tau = t / (phi * math.log(phi) ** 2) * math.sqrt(max(cov[0, 0], 0.0))
            if sd_tau <= limit * tau and (tau_sd is None or sd_tau < tau_sd or
                                           abs(tau - tau_known) > 2.0 * tau_sd):
                tau_known, tau_sd = tau, sd_tau
        phi_known = math.exp(-t / tau_known)
        # beta = -(1 - phi) T K_b and K_b = a tau: a = -beta / ((1 - phi) T tau)
        scale = (1.0 - phi_known) * t * tau_known
        a = -beta / scale
        sd_a = math.sqrt(max(cov[1, 1], 0.0)) / scale
        tau_b = self._bounded(tau_known, self._body0.time_constant_s)
        if tau_b is None:
            return
        # K_b on the tau_b flown: with both at their bounds, K_b = a tau_known over the bounded
        # tau_b would be the configuration's acceleration, not the float's (a float with
        # quadratic drag, slow: its drag over its speed is small, tau_b long)
        gain = a * tau_b
        gain_b = self._bounded(gain, self._body0.gain_m_per_s_per_mm)
        if gain_b is None:
            return
        if tau_sd is None and gain_b != gain:
            # K_b = a tau_b past its bound with tau_b not yet learnt: a is what the data say,
            # the believed tau_b is not, so tau_b gives way (a float with half the gain and
            # twice the drag believed, a x0.25: K_b at its bound with the believed tau_b would
            # plan on a third more acceleration than it has)
            tau_b = self._bounded(gain_b / a, self._body0.time_constant_s)
        learnt = dict(body_gain_m_per_s_per_mm=gain_b, body_gain_uncertainty=sd_a * tau_b,
                      body_time_constant_s=tau_b, body_time_constant_uncertainty=tau_sd)
        if sd_a <= self.params.plan_rel_uncertainty * a and self.model.body_gain_m_per_s_per_mm is None:
            # good enough to plan the move under way with, not yet to filter and hold with
            self.plan_model = _replace(self.model, **learnt)
        if sd_a <= limit * a:
            self.model = self.plan_model = _replace(self.model, **learnt)


class DriftFit:
    """The neutral position's change with depth (eq. 10's x_n(z) = x_n,0 + drift z), from the
    depth filter's neutral estimate while hovering at different depths: a drift the
    configuration got wrong shows as a surface-referred estimate that moves with the depth.
    A least-squares line of the estimate against the depth, one sample a second, forgotten
    over `memory_s`; offered once the depths span `min_span_m` and the slope's standard
    uncertainty (the samples counted as `correlation` times fewer: the filter's estimate is
    slow) is below `max_sd` mm/m."""

    def __init__(self, dt_s: float, memory_s: float = 1800.0, min_span_m: float = 0.8,
                 max_sd: float = 0.1, correlation: float = 20.0):
        self._every = max(1, round(1.0 / dt_s))
        self._keep = math.exp(-1.0 / memory_s)
        self._min_span_m, self._max_sd, self._correlation = min_span_m, max_sd, correlation
        self._k = 0
        self._n = self._sz = self._sb = self._szz = self._szb = self._sbb = 0.0
        self._zmin, self._zmax = math.inf, -math.inf

    def due(self) -> bool:
        """Count a tick: is a sample taken on this one (one a second)? `update` follows on
        the ticks that are."""
        self._k += 1
        return not self._k % self._every

    def update(self, depth_m: float, neutral_surface_mm: float, hovering: bool) -> float | None:
        """A hover sample (depth, the filter's neutral at the surface), on a tick `due` said
        is one; the slope of the neutral against the depth (mm/m) when it is known, else None."""
        if not hovering:
            return None
        k = self._keep
        z, b = depth_m, neutral_surface_mm
        self._n = k * self._n + 1.0
        self._sz = k * self._sz + z
        self._sb = k * self._sb + b
        self._szz = k * self._szz + z * z
        self._szb = k * self._szb + z * b
        self._sbb = k * self._sbb + b * b
        self._zmin, self._zmax = min(self._zmin, z), max(self._zmax, z)
        if self._zmax - self._zmin < self._min_span_m or self._n < 20:
            return None
        n = self._n
        var_z = self._szz / n - (self._sz / n) ** 2
        if var_z <= 1e-6:
            return None
        slope = (self._szb / n - self._sz * self._sb / n ** 2) / var_z
        intercept = self._sb / n - slope * self._sz / n
        resid = max(self._sbb / n - 2 * intercept * self._sb / n - 2 * slope * self._szb / n
                    + intercept ** 2 + 2 * intercept * slope * self._sz / n + slope ** 2 * self._szz / n, 0.0)
        sd = math.sqrt(resid / (var_z * max(n / self._correlation, 1.0)))
        return slope if sd <= self._max_sd else None

    def shift(self, slope: float) -> None:
        """The estimates are re-referred to a drift `slope` mm/m larger: b -> b - slope z."""
        self._sbb += -2 * slope * self._szb + slope ** 2 * self._szz
        self._sb -= slope * self._sz
        self._szb -= slope * self._szz


def planning_body(body: BodyParams, time_constant_sd_s: float | None, params: LearningParams,
                  configured: BodyParams) -> BodyParams:
    """The body to plan moves on: `body`'s acceleration per mm (K_b / tau_b) with the drag at
    the low end of what is known of it, tau_b + `plan_drag_sigmas` standard deviations (the
    prior's, `prior_uncertainty` of the configuration's, when nothing is learnt yet): a float
    with less drag than believed coasts further, and a move planned for more drag overshoots.
    At most `max_factor` times the configuration's tau_b."""
    sd = time_constant_sd_s if time_constant_sd_s is not None else \
        params.prior_uncertainty * configured.time_constant_s
    tau = min(body.time_constant_s + params.plan_drag_sigmas * sd,
              params.max_factor * configured.time_constant_s)
    a = body.gain_m_per_s_per_mm / body.time_constant_s
    return body.model_copy(update={"time_constant_s": tau, "gain_m_per_s_per_mm": a * tau})


def _replace(model: LearntModel, **changes: float) -> LearntModel:
    return replace(model, **changes)


def differs(new: float | None, old: float, share: float) -> bool:
    """Is `new` (None: nothing learnt) more than `share` away from `old`?"""
    return new is not None and abs(new - old) > share * abs(old)
