"""The simulated float: the identified model (eq. 9, 10) and `make_plant`, which picks it or
the physical model (eq. 3, 4; sim.physical) for a plant file (sim.plant_file).

Identified model, z positive down, w = dz/dt positive sinking, x positive out (float rises):

    tau_x dv/dt + v = K_x u,   v = dx/dt,  |u| <= max_voltage_v              (eq. 9)
    tau_b dw/dt + w = -K_b (x - x_n(z)),   x_n(z) = x_n0 + d z + leak(t)     (eq. 10)

Between samples the voltage is held (zero-order hold), so the system is linear with constant
input and is integrated exactly: with the augmented state s = [v, x, w, z, L, u, 1],
ds/dt = A s and s(t + h) = expm(A h) s(t). Contacts make it hybrid: the piston is free, at
its low stop or at its high stop (or stalled by a fault); the body is free, resting at the
surface or resting on the bottom. A resting component has zero rows in A. Every guard is a
linear functional of s; a guard violated at the end of a step is located by bisection (to
under 1e-9 s, over a cached ladder of expm(A h / 2^j)), the mode is switched there and the
rest of the step propagated, possibly through further events.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from hal.types import make_record
from sim.faults import TIME_TOLERANCE_S, PlantFaultSchedule
from sim.physical import PhysicalPlant
from sim.physical_params import PhysicalParams
from sim.plant_file import InitialParams, PlantConfig, WaterParams
from sim.state import (BODY_BOTTOM, BODY_FREE, BODY_SURFACE, PISTON_FREE, PISTON_HELD,
                       PISTON_HIGH, PISTON_LOW, PISTON_STALLED, BodyMode, Plant, PistonMode,
                       PlantState)

# The plant file's models are sim.plant_file's, the physical parameters sim.physical_params';
# imported from here too by the code written before they moved.
__all__ = ["BODY_BOTTOM", "BODY_FREE", "BODY_SURFACE", "PISTON_FREE", "PISTON_HELD", "PISTON_HIGH",
           "PISTON_LOW", "PISTON_STALLED", "BodyMode", "IdentifiedPlant", "InitialParams",
           "PhysicalParams", "PhysicalPlant", "PistonMode", "Plant", "PlantConfig", "PlantState",
           "WaterParams", "make_plant"]

# --------------------------------------------------------------------------- identified plant

# Guards tolerate this much violation before an event is declared, so that rounding at a
# contact (a state projected exactly onto a stop) does not raise spurious events.
_EPS_MM = 1e-12
_EPS_M = 1e-12
_BISECTION_TOLERANCE_S = 1e-9
_MAX_EVENTS_PER_STEP = 1000
_MAX_CACHE_ENTRIES = 512
# Entries of expm(A h) that the fast path assumes zero (the piston does not feel the body;
# the leak offset grows with time only). Checked on every new propagator.
_STRUCTURAL_ZEROS = ((0, 1), (0, 2), (0, 3), (0, 4), (0, 6), (1, 2), (1, 3), (1, 4), (1, 6),
                     (4, 0), (4, 1), (4, 2), (4, 3), (4, 5))


class IdentifiedPlant:
    """The identified model (eq. 9, 10) integrated exactly, with end stops, surface, bottom
    and the plant faults (piston_stall, leak). Stateless apart from caches: `step` is a pure
    function of its arguments."""

    def __init__(self, config: PlantConfig):
        if config.model != "identified":
            raise ValueError(f"IdentifiedPlant needs model 'identified', got {config.model!r}")
        self.config = config
        act, body = config.actuator, config.body
        self._tau_x_s = act.time_constant_s
        self._k_x = act.gain_mm_per_s_per_v
        self._tau_b_s = body.time_constant_s
        self._k_b = body.gain_m_per_s_per_mm
        self._max_voltage_v = act.max_voltage_v
        self._lo_mm, self._hi_mm = act.travel_mm
        self._bottom_m = config.water.bottom_m
        self._offset_mm = config.neutral_offset_mm
        self._drift_mm_per_m = config.neutral_drift_mm_per_m
        self._neutral_bottom_mm = self._offset_mm + self._drift_mm_per_m * self._bottom_m
        self._schedule = PlantFaultSchedule(config.faults)
        self._fault_times: tuple[float, ...] = self._schedule.times
        self._a_cache: dict[tuple, np.ndarray] = {}
        self._m_cache: dict[tuple, np.ndarray] = {}
        self._coef_cache: dict[tuple, tuple[float, ...]] = {}
        self._ladder_cache: dict[tuple, tuple[np.ndarray, ...]] = {}

    # ----------------------------------------------------------------------- public

    def initial_state(self) -> PlantState:
        """At rest at config.initial, at t = 0; resting at the surface or bottom if there
        and the buoyancy keeps it there."""
        init = self.config.initial
        x_mm, z_m = init.piston_mm, init.depth_m
        stalled, _, _ = self._faults_at(0.0)
        pm = PISTON_STALLED if stalled else self._rest_piston_mode(x_mm, 0.0)
        return PlantState(0.0, 0.0, x_mm, 0.0, z_m, 0.0, (pm, self._body_mode_on_contact(x_mm, z_m, 0.0)))

    def neutral_piston_mm(self, state: PlantState) -> float:
        """x_n at the current true depth, mm: offset + drift z + leak (eq. 10, docs/faults.md)."""
        return self._offset_mm + self._drift_mm_per_m * state.depth_m + state.leak_offset_mm

    def step(self, state: PlantState, voltage_v: float, dt_s: float,
             t_s: float | None = None) -> PlantState:
        """Advance by dt_s (s) with voltage_v (V, clamped to ±max_voltage_v) held.

        t_s, if given, is the end time stamped on the new state (a caller that counts ticks
        passes k * period so that time does not accumulate rounding); default state.t_s + dt_s.
        Raises ValueError for a NaN voltage or a dt_s that is not positive and finite.
        """
        u = voltage_v
        if not -self._max_voltage_v <= u <= self._max_voltage_v:
            u = self._clamped(voltage_v)
        t0_s, v, x, w, z, leak, modes = state
        t1_s = t0_s + dt_s if t_s is None else t_s
        pm, bm = modes
        leak_rate_mm_s = 0.0
        split = False
        if self._fault_times:
            pm, v, leak_rate_mm_s, split = self._with_faults(pm, v, x, u, t0_s, dt_s)
        # A piston at a stop leaves it when the voltage pushes away; u is constant in the step.
        if pm == PISTON_LOW:
            if u > 0.0:
                pm = PISTON_FREE
        elif pm == PISTON_HIGH:
            if u < 0.0:
                pm = PISTON_FREE
        if pm != modes[0]:
            modes = (pm, bm)

        if not split:
            key = (pm, bm, leak_rate_mm_s, dt_s)
            c = self._coef_cache.get(key)
            if c is None:
                c = self._coefficients(key)
            (a00, a05, a10, a11, a15, b0, b1, b2, b3, b4, b5, b6,
             c0, c1, c2, c3, c4, c5, c6, l6) = c
            # One cached propagator row by row (faster than numpy for a 7-vector).
            x1 = a10 * v + a11 * x + a15 * u
            leak1 = leak + l6
            w1 = b0 * v + b1 * x + b2 * w + b3 * z + b4 * leak + b5 * u + b6
            z1 = c0 * v + c1 * x + c2 * w + c3 * z + c4 * leak + c5 * u + c6
            # Guards; a violation within the tolerance is rounding: snap onto the contact.
            ok = True
            if pm == PISTON_FREE:
                lo, hi = self._lo_mm, self._hi_mm
                if not lo <= x1 <= hi:
                    x1, ok = _snapped(x1, lo, hi, _EPS_MM)
            if bm == BODY_FREE:
                if not 0.0 <= z1 <= self._bottom_m:
                    z1, body_ok = _snapped(z1, 0.0, self._bottom_m, _EPS_M)
                    ok = ok and body_ok
            elif bm == BODY_SURFACE:
                if x1 - self._offset_mm - leak1 < -_EPS_MM:
                    ok = False
            elif x1 - self._neutral_bottom_mm - leak1 > _EPS_MM:
                ok = False
            if ok:
                return make_record(PlantState, (t1_s, a00 * v + a05 * u, x1, w1, z1, leak1, modes))

        s = np.array([v, x, w, z, leak, u, 1.0])
        s, pm, bm = self._evolve(s, pm, bm, u, t0_s, dt_s)
        v, x, w, z, leak = s[:5].tolist()
        # Within the guard tolerance, snap onto the contact: never above the surface, never
        # past the bottom or a stop.
        x = min(max(x, self._lo_mm), self._hi_mm)
        z = min(max(z, 0.0), self._bottom_m)
        return PlantState(t1_s, v, x, w, z, leak, (pm, bm))

    def _clamped(self, voltage_v: float) -> float:
        """A voltage beyond ±max_voltage_v at the limit; ValueError for NaN."""
        u_max = self._max_voltage_v
        if voltage_v > u_max:
            return u_max
        if voltage_v < -u_max:
            return -u_max
        raise ValueError(f"voltage_v must be a finite number, got {voltage_v!r}")

    def _with_faults(self, pm: str, v: float, x: float, u: float, t0_s: float,
                     dt_s: float) -> tuple[str, float, float, bool]:
        """(piston mode, piston speed, leak rate, whether a fault boundary splits the step)
        at t0_s under the plant faults: a stall holds the piston, its end frees it."""
        stalled, leak_rate_mm_s, next_s = self._faults_at(t0_s)
        split = next_s is not None and next_s < t0_s + dt_s - TIME_TOLERANCE_S
        if stalled:
            pm, v = PISTON_STALLED, 0.0
        elif pm == PISTON_STALLED:
            pm = self._rest_piston_mode(x, u)
        return pm, v, leak_rate_mm_s, split

    # ----------------------------------------------------------------------- modes

    def _rest_piston_mode(self, x_mm: float, u_v: float) -> str:
        """Piston mode at rest (v = 0) at x_mm with u_v applied."""
        if x_mm <= self._lo_mm + _EPS_MM and u_v <= 0.0:
            return PISTON_LOW
        if x_mm >= self._hi_mm - _EPS_MM and u_v >= 0.0:
            return PISTON_HIGH
        return PISTON_FREE

    def _body_mode_on_contact(self, x_mm: float, z_m: float, leak_mm: float) -> str:
        """Body mode at rest (w = 0) at z_m: resting where the buoyancy presses it against the
        contact (or is exactly neutral), free otherwise."""
        if z_m <= _EPS_M and x_mm - self._offset_mm - leak_mm >= -_EPS_MM:
            return BODY_SURFACE
        if z_m >= self._bottom_m - _EPS_M and x_mm - self._neutral_bottom_mm - leak_mm <= _EPS_MM:
            return BODY_BOTTOM
        return BODY_FREE

    def _faults_at(self, t_s: float) -> tuple[bool, float, float | None]:
        """(stalled, leak rate mm/s, next fault boundary s or None) at time t_s."""
        return self._schedule.at(t_s)

    def _violated(self, pm: str, bm: str, s: np.ndarray) -> bool:
        """Whether any guard of mode (pm, bm) is violated by state s."""
        return self._piston_violated(pm, s[1]) or self._body_violated(bm, s[1], s[3], s[4])

    def _piston_violated(self, pm: str, x_mm: float) -> bool:
        """A free piston past a stop (the other piston modes have no guard: u is constant)."""
        return pm == PISTON_FREE and not self._lo_mm - _EPS_MM <= x_mm <= self._hi_mm + _EPS_MM

    def _body_violated(self, bm: str, x_mm: float, z_m: float, leak_mm: float) -> bool:
        """A free body above the surface or below the bottom; a resting body no longer
        pressed against its contact (x < x_n(0) at the surface, x > x_n(bottom) on it)."""
        if bm == BODY_FREE:
            return not -_EPS_M <= z_m <= self._bottom_m + _EPS_M
        if bm == BODY_SURFACE:
            return x_mm - self._offset_mm - leak_mm < -_EPS_MM
        return x_mm - self._neutral_bottom_mm - leak_mm > _EPS_MM

    def _on_event(self, pm: str, bm: str, s: np.ndarray, u: float) -> tuple[str, str]:
        """Switch modes for every guard violated by s (in place: contacts are inelastic)."""
        if pm == PISTON_FREE:
            if s[1] < self._lo_mm - _EPS_MM:
                s[0], s[1] = 0.0, self._lo_mm
                pm = self._rest_piston_mode(self._lo_mm, u)
            elif s[1] > self._hi_mm + _EPS_MM:
                s[0], s[1] = 0.0, self._hi_mm
                pm = self._rest_piston_mode(self._hi_mm, u)
        if bm == BODY_FREE:
            if s[3] < -_EPS_M:
                s[2], s[3] = 0.0, 0.0
                bm = self._body_mode_on_contact(s[1], 0.0, s[4])
            elif s[3] > self._bottom_m + _EPS_M:
                s[2], s[3] = 0.0, self._bottom_m
                bm = self._body_mode_on_contact(s[1], self._bottom_m, s[4])
        elif self._body_violated(bm, s[1], s[3], s[4]):
            # No longer pressed against the contact: leaves it from rest (w = 0 already).
            bm = BODY_FREE
        return pm, bm

    # ----------------------------------------------------------------------- propagation

    def _a_matrix(self, pm: str, bm: str, leak_rate_mm_s: float) -> np.ndarray:
        """A of ds/dt = A s, s = [v, x, w, z, L, u, 1] (eq. 9, 10); resting parts have zero rows."""
        key = (pm, bm, leak_rate_mm_s)
        a = self._a_cache.get(key)
        if a is None:
            a = np.zeros((7, 7))
            if pm == PISTON_FREE:
                a[0, 0] = -1.0 / self._tau_x_s
                a[0, 5] = self._k_x / self._tau_x_s
                a[1, 0] = 1.0
            if bm == BODY_FREE:
                g = self._k_b / self._tau_b_s
                a[2, 1] = -g
                a[2, 2] = -1.0 / self._tau_b_s
                a[2, 3] = g * self._drift_mm_per_m
                a[2, 4] = g
                a[2, 6] = g * self._offset_mm
                a[3, 2] = 1.0
            a[4, 6] = leak_rate_mm_s
            a.setflags(write=False)
            self._a_cache[key] = a
        return a

    def _propagator(self, pm: str, bm: str, leak_rate_mm_s: float, h_s: float) -> np.ndarray:
        """expm(A h), cached per (mode, h)."""
        key = (pm, bm, leak_rate_mm_s, h_s)
        m = self._m_cache.get(key)
        if m is None:
            if not (h_s > 0.0 and math.isfinite(h_s)):
                raise ValueError(f"dt_s must be positive and finite, got {h_s!r}")
            m = expm(self._a_matrix(pm, bm, leak_rate_mm_s) * h_s)
            m.setflags(write=False)
            self._m_cache[_bounded(self._m_cache, key)] = m
        return m

    def _coefficients(self, key: tuple) -> tuple[float, ...]:
        """The entries of expm(A h) that the fast path of `step` uses."""
        m = self._propagator(*key)
        if any(m[i, j] != 0.0 for i, j in _STRUCTURAL_ZEROS):
            raise RuntimeError("expm(A h) lost its block structure; the fast path would be wrong")
        c = (m[0, 0], m[0, 5], m[1, 0], m[1, 1], m[1, 5], *m[2, :7], *m[3, :7], m[4, 6])
        c = tuple(float(e) for e in c)
        self._coef_cache[_bounded(self._coef_cache, key)] = c
        return c

    def _ladder(self, pm: str, bm: str, leak_rate_mm_s: float, h_s: float) -> tuple[np.ndarray, ...]:
        """expm(A q 2^j) for j = 0 .. levels-1, q = h / 2^levels <= the bisection tolerance.

        Bisection over a step then costs one matrix-vector product per halving instead of one
        expm, and any whole number of quanta is a product of rungs (its binary digits)."""
        key = (pm, bm, leak_rate_mm_s, h_s)
        ladder = self._ladder_cache.get(key)
        if ladder is None:
            levels = _levels(h_s)
            quantum_s = h_s / 2.0**levels   # exact: a power of two
            a = self._a_matrix(pm, bm, leak_rate_mm_s)
            ladder = tuple(expm(a * (quantum_s * 2.0**j)) for j in range(levels))
            self._ladder_cache[_bounded(self._ladder_cache, key)] = ladder
        return ladder

    def _evolve(self, s: np.ndarray, pm: str, bm: str, u: float, t0_s: float,
                h_s: float) -> tuple[np.ndarray, str, str]:
        """Propagate s over h_s from t0_s through every fault boundary and contact event."""
        done_s = 0.0
        events = 0
        while h_s - done_s > TIME_TOLERANCE_S:
            t_s = t0_s + done_s
            stalled, rate_mm_s, next_s = self._faults_at(t_s)
            if stalled:
                if pm != PISTON_STALLED:
                    pm, s[0] = PISTON_STALLED, 0.0
            elif pm == PISTON_STALLED:
                pm = self._rest_piston_mode(s[1], u)
            seg_s = h_s - done_s
            if next_s is not None and next_s - t_s < seg_s - TIME_TOLERANCE_S:
                seg_s = next_s - t_s
            s, pm, bm, events = self._segment(s, pm, bm, u, rate_mm_s, seg_s, seg_s == h_s, events)
            if events > _MAX_EVENTS_PER_STEP:
                return s, pm, bm
            done_s += seg_s
        return s, pm, bm

    def _segment(self, s: np.ndarray, pm: str, bm: str, u: float, rate_mm_s: float, seg_s: float,
                 whole_step: bool, events: int) -> tuple[np.ndarray, str, str, int]:
        """Propagate s over seg_s (no fault boundary inside) through its contact events, and
        count them; past _MAX_EVENTS_PER_STEP the rest of the segment is spent at rest."""
        # The segment in quanta of seg_s / 2^levels; `left` quanta remain.
        left = 1 << _levels(seg_s)
        whole = True
        while left:
            if (pm == PISTON_LOW and u > 0.0) or (pm == PISTON_HIGH and u < 0.0):
                pm = PISTON_FREE
            if whole:
                # Cache only whole-step propagators: partial segments (fault
                # boundaries inside a step) are rare and of arbitrary length.
                m = (self._propagator(pm, bm, rate_mm_s, seg_s) if whole_step
                     else expm(self._a_matrix(pm, bm, rate_mm_s) * seg_s))
                s1 = m @ s
            else:
                ladder = self._ladder(pm, bm, rate_mm_s, seg_s)
                s1 = s
                for j in range(left.bit_length()):
                    if left >> j & 1:
                        s1 = ladder[j] @ s1
            if not self._violated(pm, bm, s1):
                return s1, pm, bm, events
            s, at = self._to_crossing(s, pm, bm, rate_mm_s, seg_s, left)
            left -= at + 1
            pm, bm = self._on_event(pm, bm, s, u)
            whole = False
            events += 1
            if events > _MAX_EVENTS_PER_STEP:
                # Chattering on a contact (a Zeno point, e.g. exactly neutral on a stop):
                # an inelastic contact sticks, so the rest of the step is spent at rest there.
                s[0] = 0.0 if pm != PISTON_FREE else s[0]
                return s, pm, bm, events
        return s, pm, bm, events

    def _to_crossing(self, s: np.ndarray, pm: str, bm: str, rate_mm_s: float, seg_s: float,
                     left: int) -> tuple[np.ndarray, int]:
        """(s one quantum past the first crossing, the quanta before it): the guards hold at
        0 quanta (a valid mode) and not at `left`; bisection finds the last quantum where
        they still hold."""
        ladder = self._ladder(pm, bm, rate_mm_s, seg_s)
        at = 0
        for j in range(left.bit_length() - 1, -1, -1):
            if at + (1 << j) < left:
                s_try = ladder[j] @ s
                if not self._violated(pm, bm, s_try):
                    s, at = s_try, at + (1 << j)
        return ladder[0] @ s, at   # one quantum (<= 1e-9 s) past the crossing


def _snapped(value: float, lo: float, hi: float, eps: float) -> tuple[float, bool]:
    """A value outside [lo, hi]: onto the bound when within eps of it (rounding at a contact),
    True; else unchanged, False (a guard is violated)."""
    if lo - eps <= value <= hi + eps:
        return min(max(value, lo), hi), True
    return value, False


def _levels(h_s: float) -> int:
    """Halvings of h_s (s) down to the bisection tolerance."""
    return max(1, math.ceil(math.log2(h_s / _BISECTION_TOLERANCE_S)))


def _bounded(cache: dict, key: tuple) -> tuple:
    """key, after emptying cache if it has grown large (a caller varying dt_s)."""
    if len(cache) >= _MAX_CACHE_ENTRIES:
        cache.clear()
    return key


def make_plant(config: PlantConfig) -> Plant:
    """The plant model that config.model names: IdentifiedPlant or PhysicalPlant."""
    if config.model == "physical":
        return PhysicalPlant(config)
    return IdentifiedPlant(config)
