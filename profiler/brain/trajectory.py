"""Depth trajectories the actuator can follow: the fastest rest-to-rest move on a model.

The identified model (eq. 9, 10; profiler.brain.model) is linear, so with the voltage held over steps of `dt_s`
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

import numpy as np
from scipy.linalg import toeplitz
from scipy.optimize import linprog

from profiler.brain.model import V, W, X, Z, LinearModel

# The coasting stop of the piston, x + tau_x v: a fifth row beside the model's states.
_STOP = 4


@dataclass(frozen=True)
class PlanLimits:
    """What a plan may use: |u| <= voltage_v (V), the piston within travel_mm (mm), and more."""

    voltage_v: float
    travel_mm: tuple[float, float]
    speed_m_s: float | None = None     # |w| limit (a profile's speed)
    no_overshoot: bool = True          # the depth never goes past the target ...
    overshoot_m: float = 0.0           # ... by more than this, m (with no_overshoot)


def _solve(model: LinearModel, start: np.ndarray, target_m: float, steps: int, dt_s: float,
           limits: PlanLimits) -> np.ndarray | None:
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
    lower = {i: toeplitz(impulse[:, i], np.zeros(n)) for i in (V, X, W, Z)}
    # Between samples a moving piston coasts on: where it would stop, x + tau_x v, must be
    # inside the travel too, or the plan would ask for more than the stops allow.
    tau = model.actuator.time_constant_s
    lower[_STOP] = lower[X] + tau * lower[V]
    free = np.column_stack([free, free[:, X] + tau * free[:, V]])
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
    x0, stop0 = free[0, X], free[0, _STOP]
    lo, hi = min(lo, x0, stop0), max(hi, x0, stop0)
    bound(X, lo, hi)
    bound(_STOP, lo, hi)
    target = target_m * 1e3
    z0 = free[0, Z]
    past = limits.overshoot_m * 1e3
    if limits.no_overshoot and target >= z0:
        bound(Z, 0.0, target + past)
    elif limits.no_overshoot:
        bound(Z, max(target - past, 0.0), None)
    else:
        bound(Z, 0.0, None)
    if limits.speed_m_s is not None:
        speed = max(limits.speed_m_s * 1e3, abs(free[0, W]))
        bound(W, -speed, speed)
    rest = model.rest(target_m) * scale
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
    model: LinearModel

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


def fastest(model: LinearModel, start: np.ndarray | tuple, target_m: float, limits: PlanLimits,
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
    guess_s = abs(target_m - start[Z]) / speed + 0.5 * model.body.time_constant_s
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
