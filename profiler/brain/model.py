"""The linear model the brain believes (eq. 9 and 10), written once, and its one exact
discretisation, for the Kalman filters (profiler.brain.estimation) and the planner
(profiler.brain.trajectory).

    tau_x dv/dt + v = K_x u,                dx/dt = v           (eq. 9, the actuator)
    tau_b dw/dt + w = -K_b (x - x_n(z)),    dz/dt = w           (eq. 10, the body)

with x_n(z) = neutral_mm + drift_mm_per_m z. The state is s = [v mm/s, x mm, w m/s, z m]
(indices V, X, W, Z), the input the motor voltage u (V): ds/dt = A s + B u + c, where c is
what the neutral position at the surface adds. Each part of the model has its own rows
(`actuator_rates`, `body_rates`), so that a filter of one part takes them alone, in the
order it needs, by these indices. With u held over each step (zero-order hold) the model is
integrated exactly (`discretise`).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import expm

from common.model_params import ActuatorParams, BodyParams

__all__ = ["STATES", "V", "W", "X", "Z", "Discrete", "LinearModel", "actuator_rates", "body_rates",
           "discretise"]

#: Where each state sits in s: piston speed (mm/s), piston position (mm), vertical speed
#: (m/s, positive sinking), depth (m, positive down).
V, X, W, Z = 0, 1, 2, 3
STATES = ("piston_speed_mm_s", "piston_mm", "speed_m_s", "depth_m")


def actuator_rates(actuator: ActuatorParams) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 9: (A, B), the rows V and X of ds/dt = A s + B u (the other rows zero). The
    actuator does not feel the body."""
    kx, tx = actuator.gain_mm_per_s_per_v, actuator.time_constant_s
    a = np.zeros((4, 4))
    a[V, V] = -1 / tx
    a[X, V] = 1.0
    b = np.zeros(4)
    b[V] = kx / tx
    return a, b


def body_rates(body: BodyParams, neutral_mm: float = 0.0,
               drift_mm_per_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 10: (A, c), the rows W and Z of ds/dt = A s + c (the other rows zero); c is
    linear in neutral_mm, so body_rates(body, 1.0)[1] is the push of 1 mm of it."""
    kb, tb = body.gain_m_per_s_per_mm, body.time_constant_s
    a = np.zeros((4, 4))
    a[W, X] = -kb / tb
    a[W, W] = -1 / tb
    a[W, Z] = kb * drift_mm_per_m / tb
    a[Z, W] = 1.0
    c = np.zeros(4)
    c[W] = kb * neutral_mm / tb
    return a, c


@dataclass(frozen=True, slots=True)
class Discrete:
    """One step of dt_s: s' = F s + G u + h, with process noise of covariance Q (None when no
    noise was given)."""

    F: np.ndarray
    G: np.ndarray         # (n, inputs)
    h: np.ndarray
    Q: np.ndarray | None


def discretise(a: np.ndarray, b: np.ndarray, c: np.ndarray, dt_s: float,
               g: np.ndarray | None = None, q_c: np.ndarray | None = None) -> Discrete:
    """Exact zero-order-hold discretisation of ds/dt = a s + b u + c (b: n x inputs) over
    dt_s (s), one matrix exponential; with white process noise g w, E[w w'] = q_c, also its
    covariance over the step (Van Loan's method)."""
    n, m = a.shape[0], b.shape[1]
    big = np.zeros((n + m + 1, n + m + 1))
    big[:n, :n], big[:n, n:n + m], big[:n, n + m] = a, b, c
    e = expm(big * dt_s)
    f, gd, hd = e[:n, :n], e[:n, n:n + m], e[:n, n + m]
    if g is None or q_c is None:
        return Discrete(f, gd, hd, None)
    vl = np.zeros((2 * n, 2 * n))
    vl[:n, :n], vl[:n, n:], vl[n:, n:] = -a, g @ q_c @ g.T, a.T
    ev = expm(vl * dt_s)
    qd = ev[n:, n:].T @ ev[:n, n:]
    return Discrete(f, gd, hd, 0.5 * (qd + qd.T))


@dataclass(frozen=True)
class LinearModel:
    """Eq. 9 and 10 with x_n(z) = neutral_mm + drift_mm_per_m z (mm, mm/m)."""

    actuator: ActuatorParams
    body: BodyParams
    neutral_mm: float = 0.0
    drift_mm_per_m: float = 0.0

    def continuous(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, c) of ds/dt = A s + B u + c, s = [v, x, w, z] (B and c vectors)."""
        a_act, b = actuator_rates(self.actuator)
        a_body, c = body_rates(self.body, self.neutral_mm, self.drift_mm_per_m)
        return a_act + a_body, b, c

    def discrete(self, dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(F, G, h) of the exact step s' = F s + G u + h over dt_s (s), cached."""
        return _discrete(self, round(dt_s, 12))

    def neutral_at(self, depth_m: float) -> float:
        """x_n at this depth, mm."""
        return self.neutral_mm + self.drift_mm_per_m * depth_m

    def rest(self, depth_m: float) -> np.ndarray:
        """The state at rest at this depth: the piston at neutral, nothing moving."""
        s = np.zeros(4)
        s[X], s[Z] = self.neutral_at(depth_m), depth_m
        return s


@lru_cache(maxsize=256)
def _discrete(model: LinearModel, dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a, b, c = model.continuous()
    d = discretise(a, b[:, None], c, dt_s)
    return d.F, d.G[:, 0], d.h
