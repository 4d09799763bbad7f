"""Kalman filters on the depth and the piston, built from the model the brain believes
(profiler.brain.model).

- Piston: states (x mm, v mm/s), eq. 9 driven by the commanded voltage, measured x.
- Depth: states (z m, w m/s, b mm), eq. 10 driven by the piston estimate, measured z; b is
  the neutral piston position at the surface, a slowly drifting state (a random walk), so
  the filter finds x_n(z) = b + drift z by itself (what calibration reads).

The model and noise figures are constant, so each filter runs at its steady-state gain: the
filter is designed once (the discretised matrices, scipy's Riccati solution, the gain; the
same filter as a filterpy KalmanFilter for checks: `FilterDesign.kalman_filter`) and each tick
costs a few float operations (docs/design.md#facts-found-by-trying).
A reading whose innovation is more than `gate_sigma` standard deviations off is rejected
(predict only) and counted; after `reacquire_after` rejections in a row the filter takes
the reading anyway (a real step, not a spike) and counts a re-acquisition.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from scipy.linalg import solve_discrete_are

from common.model_params import ActuatorParams, BodyParams, SensorParams
from profiler.brain.model import V, W, X, Z, actuator_rates, body_rates, discretise

if TYPE_CHECKING:
    from filterpy.kalman import KalmanFilter


@dataclass(frozen=True, slots=True)
class FilterDesign:
    """A linear filter x' = F x + B u (+ c), z = H x + noise, at its steady-state gain."""

    F: np.ndarray
    B: np.ndarray
    c: np.ndarray
    H: np.ndarray
    Q: np.ndarray
    R: float
    K: np.ndarray            # steady-state Kalman gain
    P: np.ndarray            # steady-state posterior covariance
    innovation_std: float    # sqrt(H P_prior H' + R)

    def kalman_filter(self) -> KalmanFilter:
        """A filterpy filter with the same matrices and gain (for checks and offline work)."""
        # imported here: filterpy pulls in scipy.stats, which would slow every start-up (docs/speed.md)
        from filterpy.kalman import KalmanFilter

        n = self.F.shape[0]
        kf = KalmanFilter(dim_x=n, dim_z=1, dim_u=self.B.shape[1])
        kf.F, kf.B, kf.H, kf.Q = self.F.copy(), self.B.copy(), self.H.copy(), self.Q.copy()
        kf.R = np.array([[self.R]])
        kf.K = self.K.copy()
        kf.P = self.P.copy()
        return kf


def _design(f: np.ndarray, bd: np.ndarray, cd: np.ndarray, h: np.ndarray, qd: np.ndarray,
            r: float) -> FilterDesign:
    p_prior = solve_discrete_are(f.T, h.T, qd, np.array([[r]]))
    s = float((h @ p_prior @ h.T)[0, 0]) + r
    k = p_prior @ h.T / s
    p_post = (np.eye(f.shape[0]) - k @ h) @ p_prior
    return FilterDesign(f, bd, cd, h, qd, r, k, p_post, math.sqrt(s))


#: The filters' states in the model's indices (profiler.brain.model): the piston's (x, v), the
#: depth's (z, w), each followed by its own extra states.
PISTON_STATES = (X, V)
DEPTH_STATES = (Z, W)


def piston_design(actuator: ActuatorParams, sensors: SensorParams, accel_psd_mm2_s3: float,
                  load_psd_v2_s: float = 0.0) -> FilterDesign:
    """States (x, v): x' = v, tau_x v' + v = K_x u (eq. 9); white acceleration of PSD
    accel_psd (mm²/s³) stands for the model's error; measured x with piston_noise_mm.

    With load_psd > 0 a third state d (V): tau_x v' + v = K_x (u + d), the voltage the load
    on the piston takes (the water pressure, eq. 7), a random walk of PSD load_psd (V²/s)."""
    rates, drive = actuator_rates(actuator)
    idx = list(PISTON_STATES)
    a2, b2 = rates[np.ix_(idx, idx)], drive[idx]
    r = max(sensors.piston_noise_mm, 1e-3) ** 2
    if load_psd_v2_s > 0:
        a = np.zeros((3, 3))
        a[:2, :2], a[:2, 2] = a2, b2  # the load enters as a voltage
        b = np.append(b2, 0.0)[:, None]
        g = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
        q = np.diag([accel_psd_mm2_s3, load_psd_v2_s])
        d = discretise(a, b, np.zeros(3), sensors.dt_s, g, q)
        return _design(d.F, d.G, d.h, np.array([[1.0, 0.0, 0.0]]), d.Q, r)
    g = np.array([[0.0], [1.0]])
    d = discretise(a2, b2[:, None], np.zeros(2), sensors.dt_s, g, np.array([[accel_psd_mm2_s3]]))
    return _design(d.F, d.G, d.h, np.array([[1.0, 0.0]]), d.Q, r)


def depth_design(body: BodyParams, sensors: SensorParams, drift_mm_per_m: float,
                 accel_psd_m2_s3: float, neutral_psd_mm2_s: float) -> FilterDesign:
    """States (z, w, b): z' = w, tau_b w' + w = -K_b (x - b - drift z) (eq. 10), b' = 0 plus
    a random walk of PSD neutral_psd (mm²/s); white acceleration accel_psd (m²/s³) for the
    model's error; input the piston position x (mm); measured z, with the sensor's noise
    and its quantisation (uniform, res²/12)."""
    rates, _ = body_rates(body, 0.0, drift_mm_per_m)
    _, per_mm = body_rates(body, 1.0, drift_mm_per_m)  # what 1 mm of b adds
    idx = list(DEPTH_STATES)
    a = np.zeros((3, 3))
    a[:2, :2], a[:2, 2] = rates[np.ix_(idx, idx)], per_mm[idx]
    b = np.zeros((3, 1))
    b[:2, 0] = rates[idx, X]
    g = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    q = np.diag([accel_psd_m2_s3, neutral_psd_mm2_s])
    d = discretise(a, b, np.zeros(3), sensors.dt_s, g, q)
    r = sensors.depth_noise_m ** 2 + sensors.depth_resolution_m ** 2 / 12.0
    return _design(d.F, d.G, d.h, np.array([[1.0, 0.0, 0.0]]), d.Q, max(r, 1e-10))


class FilterStep(NamedTuple):
    """What one step of a filter did: its posterior, and what happened to the reading."""

    x: tuple[float, ...]
    innovation: float | None      # reading minus prediction; None when there was no reading
    rejected: bool                # the reading was an outlier and was not used


class LinearFilter:
    """Steady-state Kalman filter with outlier gating, unrolled for speed.

    `step(reading, u)` predicts with input u over one sample period, then updates with the
    reading (or not, if None or rejected). Counters: `rejected`, `reacquired`.

    With `still` (a second design of the same model with less process noise) the filter
    uses that one's gain while |u| < still_below: a piston that is not driven does not move,
    so its estimate can average the noise much longer than while it travels.
    """

    def __init__(self, design: FilterDesign, gate_sigma: float = 6.0, reacquire_after: int = 25,
                 still: FilterDesign | None = None, still_below: float = 0.0):
        self.design = design
        self.gate_sigma = gate_sigma
        self.reacquire_after = reacquire_after
        self._f = design.F.tolist()
        self._b = design.B[:, 0].tolist()
        self._gains = (design.K[:, 0].tolist(), gate_sigma * design.innovation_std)
        still = still or design
        self._still = (still.K[:, 0].tolist(), gate_sigma * still.innovation_std)
        self._still_below = still_below
        self._n = design.F.shape[0]
        self._predict = _predictor(self._f, self._b)
        self.x: list[float] | None = None
        self.rejected = 0
        self.reacquired = 0
        self._in_a_row = 0

    def initialise(self, x: list[float]) -> None:
        self.x = list(x)

    def predict(self, u: float) -> list[float]:
        """The prior after one period with input u (the state is not changed)."""
        assert self.x is not None
        return self._predict(self.x, u)

    def step(self, reading: float | None, u: float) -> FilterStep:
        """`update`, and what it did with the reading."""
        rejected = self.rejected
        innovation = self.update(reading, u)
        assert self.x is not None
        return FilterStep(tuple(self.x), innovation, self.rejected != rejected)

    def update(self, reading: float | None, u: float) -> float | None:
        """Predict with input u over one period, then correct with the reading (None: no
        reading); the innovation (reading minus prediction), or None without a reading."""
        x = self.x
        if x is None:
            raise RuntimeError("filter used before initialise()")  # a bug of ours
        prior = self._predict(x, u)
        if reading is None:
            self.x = prior
            return None
        gain, gate = self._still if -self._still_below < u < self._still_below else self._gains
        r = reading - prior[0]
        if abs(r) > gate:
            self._in_a_row += 1
            if self._in_a_row <= self.reacquire_after:
                self.rejected += 1
                self.x = prior
                return r
            # Not a spike: the reading has moved. Follow it, from the reading itself.
            self.reacquired += 1
            self._in_a_row = 0
            prior[0] = reading
            self.x = prior
            return r
        self._in_a_row = 0
        if self._n == 2:  # unrolled: this runs twice every tick
            self.x = [prior[0] + gain[0] * r, prior[1] + gain[1] * r]
        elif self._n == 3:
            self.x = [prior[0] + gain[0] * r, prior[1] + gain[1] * r, prior[2] + gain[2] * r]
        else:
            self.x = [p + k * r for p, k in zip(prior, gain)]
        return r


def _predictor(f: list[list[float]], b: list[float]):
    """x, u -> F x + B u as a list, unrolled for the filters' 2 and 3 states (this runs twice
    every tick), in the same order of operations as the general sum."""
    n = len(f)
    if n == 2:
        (f00, f01), (f10, f11) = f
        b0, b1 = b

        def predict2(x: list[float], u: float) -> list[float]:
            x0, x1 = x
            return [f00 * x0 + f01 * x1 + b0 * u, f10 * x0 + f11 * x1 + b1 * u]
        return predict2
    if n == 3:
        (f00, f01, f02), (f10, f11, f12), (f20, f21, f22) = f
        b0, b1, b2 = b

        def predict3(x: list[float], u: float) -> list[float]:
            x0, x1, x2 = x
            return [f00 * x0 + f01 * x1 + f02 * x2 + b0 * u,
                    f10 * x0 + f11 * x1 + f12 * x2 + b1 * u,
                    f20 * x0 + f21 * x1 + f22 * x2 + b2 * u]
        return predict3

    def predict(x: list[float], u: float) -> list[float]:
        return [sum(fi[j] * x[j] for j in range(n)) + b[i] * u for i, fi in enumerate(f)]
    return predict


def rebuilt(old: LinearFilter, design: FilterDesign, **still) -> LinearFilter:
    """A filter on a new design that goes on from `old`'s state and counters."""
    new = LinearFilter(design, old.gate_sigma, old.reacquire_after, **still)
    new.x = None if old.x is None else list(old.x)
    new.rejected, new.reacquired, new._in_a_row = old.rejected, old.reacquired, old._in_a_row
    return new


class FirstMoveNeutral:
    """The depth filter's neutral estimate (mm at the surface) on ticks too fast to learn it
    from (profiler.brain.tick): kept, except in the float's first move
    (`estimation.first_move_one_way`). There what the filter learns is summed over the move
    and taken only as far as it makes the float heavier in a dive (lighter in an ascent), the
    move's direction the sign of its speed when it began: extra acceleration toward the target
    may be weight or body gain, and either way braking sooner is right; read as weight, less
    acceleration than believed (a weaker body) would brake the move later. The sum, not each
    tick, is clipped: the filter's noise is not rectified; times `gain`
    (`estimation.first_move_gain`), fed back to the filter, it learns that many times as fast
    as its design (the same estimate at rest, sooner)."""

    def __init__(self, enabled: bool, gain: float):
        self.enabled, self.gain = enabled, gain
        self.sign: float | None = None  # the move's direction (+-1); None: not begun, 0: over
        self._base = self._sum = 0.0

    def fast(self, b_before: float, b: float, w_m_s: float) -> float:
        """The estimate on a fast tick, the filter's update `b` from `b_before`, at speed w (m/s)."""
        sign = self.sign
        if sign == 0.0 or not self.enabled:
            return b_before
        if sign is None:
            sign = self.sign = 1.0 if w_m_s > 0 else -1.0
            self._base, self._sum = b_before, 0.0
        self._sum += b - b_before
        return self._base + self.gain * sign * max(0.0, sign * self._sum)

    def end(self) -> None:
        """The first move is over, if it had begun."""
        if self.sign is not None:
            self.sign = 0.0


class NeutralVariance:
    """The variance of the depth filter's neutral state (mm²), kept beside a filter that runs at
    its design's steady-state gain: that gain is right for a neutral position that only wanders
    (`estimation.neutral_psd_mm2_s`), not for one believed to a millimetre before the float has
    moved (`estimation.neutral_prior_mm`), nor after a move has spread it (`DepthSpread`).

    A scalar Kalman recursion on the neutral state alone: each tick adds the random walk's
    variance q; a tick that learns the neutral position adds the information j that holds the
    steady state where it is (1/P_ss = 1/(P_ss + q) + j), and scales the design's update of the
    neutral state by the variance it leaves over P_ss. At the steady state the scale is 1: the
    design's filter exactly. A tick stepped without learning (`NeutralLearning`: the surface,
    full buoyancy, a stop, once the body is confirmed) leaves its variance growing, so the
    readings that do tell weigh the more."""

    def __init__(self, design: FilterDesign):
        self.redesign(design)
        self.variance_mm2 = self._steady

    def redesign(self, design: FilterDesign) -> None:
        """The filter was rebuilt on a new design (a learnt body, a drift): its steady state."""
        self._steady = float(design.P[2, 2])   # the depth filter's state: (z, w, x_n)
        self._q = float(design.Q[2, 2])
        self._info = 1.0 / self._steady - 1.0 / (self._steady + self._q)

    def loosen(self, extra_mm2: float) -> None:
        """The neutral position is known less well by this much variance, mm²."""
        self.variance_mm2 += extra_mm2

    def step(self, learning: bool) -> float:
        """One tick: the scale of the design's update of the neutral state this tick (0 when
        not learning, 1 at the steady state, more while it knows less)."""
        prior = self.variance_mm2 + self._q
        if not learning:
            self.variance_mm2 = prior
            return 0.0
        post = 1.0 / (1.0 / prior + self._info)
        if post <= self._steady:
            post = self._steady
        self.variance_mm2 = post
        return post / self._steady


class DepthSpread:
    """How much less the neutral position is known after a move (`estimation.neutral_drift_prior_mm_per_m`):
    the believed drift (x_n's change with depth) is itself known to sd mm/m, so a move of dz m
    from where the float last rested leaves x_n at the new depth uncertain by a further sd dz
    (one error for the whole move, not one per tick). `step` gives the variance this tick adds
    (mm², for `NeutralVariance.loosen`)."""

    def __init__(self, sd_mm_per_m: float, rest_below_m_s: float):
        self.sd_mm_per_m, self.rest_below_m_s = sd_mm_per_m, rest_below_m_s
        self._anchor_m: float | None = None
        self._added = 0.0

    def step(self, z_m: float, w_m_s: float) -> float:
        if self._anchor_m is None or -self.rest_below_m_s < w_m_s < self.rest_below_m_s:
            self._anchor_m, self._added = z_m, 0.0  # at rest: x_n here is what the filter learns
            return 0.0
        total = (self.sd_mm_per_m * (z_m - self._anchor_m)) ** 2
        extra = total - self._added
        if extra <= 0.0:
            return 0.0
        self._added = total
        return extra


class NeutralLearning:
    """What the depth filter's neutral state takes from each tick (profiler.brain.tick): the
    filter's update where the tick tells x_n, scaled on slow ticks of a confirmed body by how
    little it is known yet (`NeutralVariance`, loosened after each move by `DepthSpread`); in the
    float's first move at speed, one way (`FirstMoveNeutral`); nothing where the tick does not
    tell it."""

    def __init__(self, design: FilterDesign, prior_mm: float, drift_prior_mm_per_m: float,
                 max_speed_m_s: float, rest_below_m_s: float, one_way: bool, first_move_gain: float):
        self.first_move = FirstMoveNeutral(one_way, first_move_gain)
        self.variance = NeutralVariance(design)
        self.variance.loosen(prior_mm ** 2)
        self.spread = DepthSpread(drift_prior_mm_per_m, rest_below_m_s)
        self.max_speed_m_s = max_speed_m_s

    def take(self, b_before: float, b: float, z_m: float, w_m_s: float, informative: bool,
             drag_known: bool, full_buoyancy: bool) -> float:
        """The neutral estimate after this tick (mm at the surface): `b` is the filter's update
        from `b_before`; `informative`: the tick's motion tells x_n, speed aside; `drag_known`:
        the body and its drag are known (until then a fast move's acceleration that the model
        misses may be the body's, not x_n)."""
        fast = not -self.max_speed_m_s <= w_m_s <= self.max_speed_m_s
        first = self.first_move
        if not informative:
            b = b_before
            if full_buoyancy and first.sign:
                first.end()
        elif fast and not drag_known:
            b = b_before if first.sign == 0.0 else first.fast(b_before, b, w_m_s)
        elif first.sign:  # (most ticks: an attribute, not a call)
            first.end()  # slowed down (or its drag known): the first move is over
        # Slow on a body its own moves have confirmed, x_n is learnt as fast as a Kalman filter
        # knowing it that well would. At speed (eq. 10 least right there), or before the body is
        # known (what the model misses may be the body's), at the design's rate, which holds the
        # variance where it is (the steady state's balance of the random walk and the readings):
        # learnt faster there, the paper's PI on a body twice as strong read its turns as x_n and
        # lost its depth estimate to the jumps.
        if not fast and drag_known:
            scale = self.variance.step(b != b_before)
            if scale:
                b = b_before + scale * (b - b_before)
        spread = self.spread.step(z_m, w_m_s)
        if spread:  # (a move away from where the float rested: most ticks add nothing)
            self.variance.loosen(spread)
        return b
