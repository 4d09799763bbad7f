"""What the brain learns of its float in flight: eq. 9's actuator gain, eq. 10's body gain and
time constant, from its own moves.

Both are least-squares fits on block means of the readings (the noise averages out in a block),
updated recursively, so a tick costs a few additions and a block end a 3x3 update:

- Actuator (eq. 9): over a block the piston moves K_x times what the believed actuator model
  with unit gain moves it (driven by the same applied voltages), plus what a steady load on the
  piston takes (a speed, eq. 7's pressure): dx = K_x dm + c T. tau_x (0.09 s) is far shorter
  than a block, so an error in it hardly matters.
- Body (eq. 10): with D_j the change of the mean depth reading from block j-1 to block j and
  x_j the mean piston over block j, D_{j+1} = phi D_j + beta x_j + gamma, phi = exp(-T/tau_b),
  beta = -(1 - phi) T K_b, gamma = -beta x_n (the neutral position, learnt here too but used
  only to keep the fit unbiased: the depth filter's neutral state is the one the brain uses).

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
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from hal.params import ActuatorParams, BodyParams, Params


class LearningParams(Params):
    """Tuning of the in-flight model learning (profiler.learning)."""

    enabled: bool = Field(True, description="learn the actuator's and the body's gains in flight and plan with them")
    actuator_block_s: float = Field(0.5, gt=0, le=10, description="block length of the actuator fit, s (several tau_x of eq. 9)")
    body_block_s: float = Field(1.0, gt=0, le=30, description="block length of the body fit, s (a tenth of tau_b, eq. 10)")
    memory_s: float = Field(900.0, gt=10, le=1e6, description="the fits forget data older than about this, s")
    min_depth_m: float = Field(0.3, ge=0, le=1000, description="learn only deeper than this, m: near the surface the float is held up and waves move it")
    stop_margin_mm: float = Field(1.5, ge=0, le=50, description="learn only with the piston further than this from an end stop, mm")
    min_actuator_move: float = Field(0.5, gt=0, le=100, description="an actuator block counts when the unit-gain model moved the piston at least this much, mm/V")
    min_body_speed_m_s: float = Field(0.01, gt=0, le=1, description="a body block counts when the float moved at least this fast, m/s")
    max_rel_uncertainty: float = Field(0.08, gt=0, le=1, description="an estimate is used once its standard uncertainty is at most this share of it")
    max_factor: float = Field(3.0, ge=1, le=100, description="learnt values are kept within this factor of the configuration's")
    min_change: float = Field(0.05, ge=0, le=1, description="the brain switches to a new estimate only when it differs by more than this share from the one it flies with")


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


class _Rls:
    """Recursive least squares with exponential forgetting; residual variance tracked too."""

    def __init__(self, n: int, forget: float):
        self.theta = np.zeros(n)
        self.p = np.eye(n) * 1e6
        self.forget = forget
        self.count = 0
        self._sq = 0.0      # forgotten sum of squared a-priori residuals
        self._w = 0.0       # ... and of their weights

    def update(self, phi: np.ndarray, y: float) -> None:
        p_phi = self.p @ phi
        denom = self.forget + float(phi @ p_phi)
        residual = y - float(phi @ self.theta)
        gain = p_phi / denom
        self.theta = self.theta + gain * residual
        self.p = (self.p - np.outer(gain, p_phi)) / self.forget
        self.p = 0.5 * (self.p + self.p.T)
        if self.count >= len(self.theta):  # the first residuals are the prior's, not noise
            self._sq = self.forget * self._sq + residual * residual / (denom / self.forget)
            self._w = self.forget * self._w + 1.0
        self.count += 1

    @property
    def noise_var(self) -> float:
        return self._sq / self._w if self._w > 0 else math.inf

    def covariance(self) -> np.ndarray:
        return self.p * self.noise_var


class ModelLearner:
    """Learns eq. 9 and 10's gains from the tick's readings; see the module's text.

    `update` once per tick with the readings (None when missing), the piston estimate, the
    voltage applied over the last period and whether the brain is controlling depth (not at
    full buoyancy, not in an experiment); `model` is what has been learnt so far.
    """

    def __init__(self, params: LearningParams, actuator: ActuatorParams, body: BodyParams, dt_s: float):
        self.params = params
        self._actuator0, self._body0 = actuator, body
        self._dt = dt_s
        self._lo, self._hi = actuator.travel_mm
        self._lag = math.exp(-dt_s / actuator.time_constant_s)
        self._na = max(2, round(params.actuator_block_s / dt_s))
        self._nb = max(2, round(params.body_block_s / dt_s))
        self._ta, self._tb = self._na * dt_s, self._nb * dt_s
        self._act = _Rls(2, math.exp(-self._ta / params.memory_s))
        self._body = _Rls(3, math.exp(-self._tb / params.memory_s))
        # the believed actuator with unit gain: its speed (mm/s per V) and position (mm/V)
        self._v_unit = 0.0
        self._m_unit = 0.0
        self._a_block = self._new_block()
        self._a_prev: tuple[float, float] | None = None   # (mean reading, mean unit position)
        self._b_block = self._new_block()
        self._b_prev: tuple[float, float] | None = None   # (mean depth, mean piston)
        self._b_delta: float | None = None                 # D_j, m
        self.model = LearntModel()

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
        if not (controlling and away and deep) or piston_est_mm is None or depth_m is None:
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
        # D_{j+1} = phi D_j + beta x_j + gamma, with x_j this block's... the block between the
        # two changes is `prev`
        self._body.update(np.array([last, prev[1], 1.0]), delta)
        self._offer_body()

    def _bounded(self, value: float, configured: float) -> float | None:
        f = self.params.max_factor
        if not math.isfinite(value) or value <= 0:
            return None
        return min(max(value, configured / f), configured * f)

    def _offer_actuator(self) -> None:
        rls = self._act
        if rls.count < 8:
            return
        k = float(rls.theta[0])
        sd = math.sqrt(max(rls.covariance()[0, 0], 0.0))
        if k <= 0 or sd > self.params.max_rel_uncertainty * k:
            return
        k_b = self._bounded(k, self._actuator0.gain_mm_per_s_per_v)
        if k_b is None:
            return
        self.model = _replace(self.model, actuator_gain_mm_per_s_per_v=k_b, actuator_gain_uncertainty=sd)

    def _offer_body(self) -> None:
        rls = self._body
        if rls.count < 10:
            return
        phi, beta = float(rls.theta[0]), float(rls.theta[1])
        if not 0.0 < phi < 1.0 or beta >= 0.0:
            return
        t = self._tb
        tau = -t / math.log(phi)
        gain = -beta / ((1.0 - phi) * t)
        # their uncertainties, to first order (the delta method)
        cov = rls.covariance()[:2, :2]
        d_tau = np.array([t / (phi * math.log(phi) ** 2), 0.0])
        d_gain = np.array([-beta / ((1.0 - phi) ** 2 * t), -1.0 / ((1.0 - phi) * t)])
        sd_tau = math.sqrt(max(float(d_tau @ cov @ d_tau), 0.0))
        sd_gain = math.sqrt(max(float(d_gain @ cov @ d_gain), 0.0))
        limit = self.params.max_rel_uncertainty
        if sd_tau > limit * tau or sd_gain > limit * gain:
            return
        tau_b = self._bounded(tau, self._body0.time_constant_s)
        gain_b = self._bounded(gain, self._body0.gain_m_per_s_per_mm)
        if tau_b is None or gain_b is None:
            return
        self.model = _replace(self.model, body_gain_m_per_s_per_mm=gain_b, body_gain_uncertainty=sd_gain,
                              body_time_constant_s=tau_b, body_time_constant_uncertainty=sd_tau)


def _replace(model: LearntModel, **changes: float) -> LearntModel:
    from dataclasses import replace

    return replace(model, **changes)


def differs(new: float | None, old: float, share: float) -> bool:
    """Is `new` (None: nothing learnt) more than `share` away from `old`?"""
    return new is not None and abs(new - old) > share * abs(old)
