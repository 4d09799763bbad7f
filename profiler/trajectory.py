"""Depth trajectories the actuator can follow: the fastest rest-to-rest move on a model.

The identified model (eq. 9, 10) is linear, so with the voltage held over steps of `dt_s`
every future state is linear in the voltages. Reaching the target at rest (v = 0, x = x_n,
w = 0, z = z_t) within N steps while |u| <= u_limit, the piston inside its travel, and
(optionally) |w| <= a speed limit and the depth never past the target is a linear-program
feasibility problem; the shortest N is found by bisection (the physical limit of docs/design.md#measuring-a-step).
With margins on the voltage and travel it is the feedforward of our controller; without, it
is the bound the benchmarks divide by.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import expm, toeplitz
from scipy.optimize import linprog

from common.model_params import ActuatorParams, BodyParams


@dataclass(frozen=True)
class Model:
    """The linear model to plan on: eq. 9 and 10 with x_n(z) = neutral_mm + drift * z."""

    actuator: ActuatorParams
    body: BodyParams
    neutral_mm: float = 0.0
    drift_mm_per_m: float = 0.0

    def continuous(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """ds/dt = A s + B u + c for s = [v mm/s, x mm, w m/s, z m]."""
        kx, tx = self.actuator.gain_mm_per_s_per_v, self.actuator.time_constant_s
        kb, tb = self.body.gain_m_per_s_per_mm, self.body.time_constant_s
        a = np.array([[-1 / tx, 0, 0, 0],
                      [1, 0, 0, 0],
                      [0, -kb / tb, -1 / tb, kb * self.drift_mm_per_m / tb],
                      [0, 0, 1, 0]], dtype=float)
        b = np.array([kx / tx, 0, 0, 0], dtype=float)
        c = np.array([0, 0, kb * self.neutral_mm / tb, 0], dtype=float)
        return a, b, c

    def discrete(self, dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact zero-order-hold step: s' = F s + G u + h."""
        return _discrete(self, round(dt_s, 12))

    def _discrete(self, dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, b, c = self.continuous()
        big = np.zeros((6, 6))
        big[:4, :4], big[:4, 4], big[:4, 5] = a, b, c
        e = expm(big * dt_s)
        return e[:4, :4], e[:4, 4], e[:4, 5]

    def neutral_at(self, depth_m: float) -> float:
        return self.neutral_mm + self.drift_mm_per_m * depth_m


@lru_cache(maxsize=256)
def _discrete(model: Model, dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return model._discrete(dt_s)


@dataclass(frozen=True)
class Limits:
    voltage_v: float
    travel_mm: tuple[float, float]
    speed_m_s: float | None = None     # |w| limit (a profile's speed)
    no_overshoot: bool = True          # the depth never goes past the target ...
    overshoot_m: float = 0.0           # ... by more than this, m (with no_overshoot)


def _solve(model: Model, start: np.ndarray, target_m: float, steps: int, dt_s: float,
           limits: Limits) -> np.ndarray | None:
    """Voltages u_0..u_{N-1} reaching rest at target_m in `steps`, or None if infeasible.

    Condensed form: the voltages are the only variables, every state a linear function of
    them through the model's impulse response (lower-triangular Toeplitz matrices).
    """
    # w and z in mm/s and mm: metres next to millimetres leave coefficients of 1e-7 that the
    # LP solver trips on.
    scale = np.array([1.0, 1.0, 1e3, 1e3])
    f, g, h = model.discrete(dt_s)
    f, g, h = f * scale[:, None] / scale[None, :], g * scale, h * scale
    n = steps
    impulse = np.empty((n, 4))   # F^k G
    free = np.empty((n + 1, 4))  # the state with u = 0
    impulse[0] = g
    free[0] = start * scale
    for k in range(n):
        if k + 1 < n:
            impulse[k + 1] = f @ impulse[k]
        free[k + 1] = f @ free[k] + h
    # rows k = 1..n: s_k = free_k + sum_{j<k} impulse[k-1-j] u_j
    lower = {i: toeplitz(impulse[:, i], np.zeros(n)) for i in (0, 1, 2, 3)}
    # Between samples a moving piston coasts on: where it would stop, x + tau_x v, must be
    # inside the travel too, or the plan would ask for more than the stops allow.
    tau = model.actuator.time_constant_s
    lower[4] = lower[1] + tau * lower[0]
    free = np.column_stack([free, free[:, 1] + tau * free[:, 0]])
    a_ub, b_ub = [], []

    def bound(i: int, low: float | None, high: float | None) -> None:
        if high is not None:
            a_ub.append(lower[i])
            b_ub.append(high - free[1:, i])
        if low is not None:
            a_ub.append(-lower[i])
            b_ub.append(free[1:, i] - low)

    # A start already at (or a hair past) a limit must not make every plan infeasible.
    lo, hi = limits.travel_mm
    x0, stop0 = free[0, 1], free[0, 4]
    lo, hi = min(lo, x0, stop0), max(hi, x0, stop0)
    bound(1, lo, hi)
    bound(4, lo, hi)
    target = target_m * 1e3
    z0 = free[0, 3]
    past = limits.overshoot_m * 1e3
    if limits.no_overshoot and target >= z0:
        bound(3, 0.0, target + past)
    elif limits.no_overshoot:
        bound(3, max(target - past, 0.0), None)
    else:
        bound(3, 0.0, None)
    if limits.speed_m_s is not None:
        speed = max(limits.speed_m_s * 1e3, abs(free[0, 2]))
        bound(2, -speed, speed)
    rest = np.array([0.0, model.neutral_at(target_m), 0.0, target])
    a_eq = np.stack([impulse[::-1, i] for i in range(4)])      # s_n's row of each state
    b_eq = rest - free[n, :4]
    res = linprog(np.zeros(n), A_ub=np.vstack(a_ub), b_ub=np.concatenate(b_ub), A_eq=a_eq,
                  b_eq=b_eq, bounds=[(-limits.voltage_v, limits.voltage_v)] * n, method="highs")
    if res.status != 0:
        return None
    return np.asarray(res.x)


@dataclass(frozen=True)
class Plan:
    """A planned move: voltages held over `dt_s`, from `start` (s = [v, x, w, z])."""

    dt_s: float
    voltages_v: np.ndarray
    start: np.ndarray
    target_m: float
    model: Model

    @property
    def duration_s(self) -> float:
        return len(self.voltages_v) * self.dt_s

    def sample(self, dt_s: float) -> np.ndarray:
        """States and voltage every dt_s from the start, columns [v, x, w, z, u]; the last
        row is the rest state at the target. dt_s must divide the plan's step."""
        ratio = round(self.dt_s / dt_s)
        if ratio < 1 or abs(ratio * dt_s - self.dt_s) > 1e-9:
            raise ValueError(f"tick {dt_s} s does not divide the plan step {self.dt_s} s")
        f, g, h = self.model.discrete(self.dt_s)
        fs, gs, hs = zip(*(self.model.discrete(m * dt_s) for m in range(ratio)))
        n = len(self.voltages_v)
        grid = np.empty((n + 1, 4))
        grid[0] = self.start
        for k in range(n):
            grid[k + 1] = f @ grid[k] + g * self.voltages_v[k] + h
        out = np.empty((n * ratio + 1, 5))
        for m in range(ratio):
            out[m:n * ratio:ratio, :4] = grid[:n] @ fs[m].T + np.outer(self.voltages_v, gs[m]) + hs[m]
            out[m:n * ratio:ratio, 4] = self.voltages_v
        out[-1, :4] = grid[-1]
        out[-1, 4] = 0.0
        return out


def fastest(model: Model, start: np.ndarray | tuple, target_m: float, limits: Limits,
            dt_s: float = 0.1, max_duration_s: float = 1200.0, max_steps: int = 2000) -> Plan | None:
    """The shortest plan (to within dt_s) to rest at target_m, or None if none exists
    within max_duration_s. Each try is a feasibility LP; the number of steps is bracketed
    from a first guess (the move at the terminal speed of half the travel), grown by a
    quarter until feasible, then bisected."""
    start = np.asarray(start, dtype=float)
    kb = model.body.gain_m_per_s_per_mm
    lo, hi = limits.travel_mm
    speed = kb * 0.25 * (hi - lo)
    if limits.speed_m_s is not None:
        speed = min(speed, limits.speed_m_s)
    guess_s = abs(target_m - start[3]) / speed + 0.5 * model.body.time_constant_s
    n_max = min(int(max_duration_s / dt_s), max_steps)  # the LP is dense: N² memory
    n_hi = min(max(4, int(math.ceil(guess_s / dt_s))), n_max)
    n_lo = 0  # infeasible (or zero-length)
    best = _solve(model, start, target_m, n_hi, dt_s, limits)
    while best is None:
        if n_hi >= n_max:
            return None
        n_lo = n_hi
        n_hi = min(max(n_hi + 1, int(n_hi * 1.25)), n_max)
        best = _solve(model, start, target_m, n_hi, dt_s, limits)
    if n_lo == 0:
        # The guess was feasible: look below it the same way.
        probe = int(n_hi / 1.25)
        while probe >= 1:
            u = _solve(model, start, target_m, probe, dt_s, limits)
            if u is None:
                n_lo = probe
                break
            n_hi, best = probe, u
            probe = int(probe / 1.25)
    while n_hi - n_lo > 1:
        mid = (n_lo + n_hi) // 2
        u = _solve(model, start, target_m, mid, dt_s, limits)
        if u is None:
            n_lo = mid
        else:
            n_hi, best = mid, u
    return Plan(dt_s, best, start, target_m, model)
