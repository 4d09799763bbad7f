"""The physical plant: the paper's full model (eq. 3, 4) with SI parameters (`physical:` in the
plant file, `model: physical`).

z positive down, w = dz/dt positive sinking, x positive out (the float rises), all in SI here:

    m_a dv/dt = k_F (u - k_v v) - k_fr v - k_z z,   v = dx/dt,  k_F = k_el k_f        (eq. 3)
    m_p dw/dt = -k_vol x + k_def z - k_d w|w| - g V (rho(z) - rho(0)) [- k_l w]    (eq. 4)

plus the plant file's neutral offset, drift and the leak fault, so that the net buoyancy is
k_vol (x_n(z) - x) with x_n(z) = offset + leak + drift z + (k_def z - g V (rho(z) - rho(0))) / k_vol.
The density term (water layers, docs/model.md) and the optional linear drag k_l (0 by default)
are this project's additions to eq. 4.

Linearised (eq. 7, 8) it is the identified model: K_x = k_F / c, tau_x = m_a / c with
c = k_F k_v + k_fr (eq. 9: 0.444 mm/s per V, 0.09 s), and at a sinking speed w_0
K_b = k_vol / (2 k_d |w_0|), tau_b = m_p / (2 k_d |w_0|) (eq. 10). Near w = 0 the drag
vanishes: a float hovering at neutral has almost no damping and coasts nearly as a double
integrator (docs/design.md, Two caveats of the model). The pressure load makes the steady
piston speed K_x u - (k_z / c) z, so a piston at rest with no voltage at depth is pushed in
(the spindle is back-drivable, as eq. 3 has it) unless `self_locking` is set.

Integration between samples (u held): the actuator is linear, and is solved exactly for a
depth varying quadratically over the substep (z + w t + dw/dt t²/2: its coupling to z is
k_z / c, tiny); the body takes one classical Runge-Kutta step per substep, using the exact
piston position at the stages.
Contacts are the identified plant's (end stops, surface, bottom, stall) plus the self-locking
hold: a guard violated at the end of a substep is located by bisection to under 1e-9 s, the
mode switched there and the rest of the substep integrated.

Defaults: see the derivation in sim.physical_params and each field's description; the float
mass and drag are chosen so that the paper's identification of this plant returns eq. 10
(`python benchmarks/physical_vs_identified.py --fit`).
"""
from __future__ import annotations

import math
from bisect import bisect_right

from sim.faults import TIME_TOLERANCE_S, PlantFaultSchedule
from sim.physical_params import G_M_S2, DensityPoint, PhysicalParams
from sim.plant_file import PlantConfig
from sim.state import (BODY_BOTTOM, BODY_FREE, BODY_SURFACE, PISTON_FREE, PISTON_HELD,
                       PISTON_HIGH, PISTON_LOW, PISTON_STALLED, PlantState)

# The parameters are sim.physical_params'; imported from here too by the code written before.
__all__ = ["MAX_SUBSTEP_S", "DensityPoint", "PhysicalParams", "PhysicalPlant"]

# Guards tolerate this much violation before an event is declared (rounding at a contact).
_EPS_M = 1e-15              # piston position and neutral margin, m (1e-12 mm, as sim.plant)
_EPS_Z_M = 1e-12            # depth, m (as sim.plant)
_EPS_V = 1e-12              # net piston drive, V
_BISECTION_TOLERANCE_S = 1e-9
_MAX_EVENTS_PER_STEP = 1000
#: Longest internal step, s: one substep per 50 Hz sample. Halving it changes a 60 s
#: trajectory by far less than 1e-6 m (tests/sim/test_physical.py).
MAX_SUBSTEP_S = 0.02


# --------------------------------------------------------------------------- plant

class PhysicalPlant:
    """Eq. 3 and 4 (module docstring) with end stops, surface, bottom, self-locking and the plant
    faults (piston_stall, leak). Same interface as sim.plant.IdentifiedPlant: `step` is a pure
    function of its arguments."""

    def __init__(self, config: PlantConfig, max_substep_s: float = MAX_SUBSTEP_S):
        if config.model != "physical":
            raise ValueError(f"PhysicalPlant needs model 'physical', got {config.model!r}")
        if not (max_substep_s > 0.0 and math.isfinite(max_substep_s)):
            raise ValueError(f"max_substep_s must be positive and finite, got {max_substep_s!r}")
        self.config = config
        p = config.physical
        c = p.damping_n_s_per_m
        self._tau_a_s = p.actuator_mass_kg / c
        self._k_u = p.motor_force_gain_n_per_v / c                   # m/s per V
        self._q = p.pressure_load_n_per_m / c                        # m/s per m of depth
        self._hold_v_per_m = p.pressure_load_n_per_m / p.motor_force_gain_n_per_v
        self._self_locking = p.self_locking
        k_vol_n_per_m = p.volume_gain_n_per_mm * 1e3
        self._a = k_vol_n_per_m / p.float_mass_kg                    # 1/s²
        self._d = p.drag_coefficient_kg_per_m / p.float_mass_kg      # 1/m
        self._l = p.linear_drag_n_s_per_m / p.float_mass_kg          # 1/s
        self._offset_m = config.neutral_offset_mm * 1e-3
        # x_n(z) slope, m/m: the plant file's drift plus hull deformation (eq. 4).
        self._slope = config.neutral_drift_mm_per_m * 1e-3 + p.hull_deformation_n_per_m / k_vol_n_per_m
        self._layers_z = tuple(pt.depth_m for pt in p.density_layers)
        self._layers_rho = tuple(pt.density_kg_per_m3 for pt in p.density_layers)
        self._layered = bool(self._layers_z)
        self._rho0 = self._rho(0.0) if self._layered else 0.0
        # Piston travel equivalent of a density excess, m per kg/m³ (g V / k_vol).
        self._m_per_rho = G_M_S2 * p.displaced_volume_m3 / k_vol_n_per_m
        self._max_voltage_v = config.actuator.max_voltage_v
        self._lo_mm, self._hi_mm = config.actuator.travel_mm
        self._lo_m, self._hi_m = self._lo_mm * 1e-3, self._hi_mm * 1e-3
        self._bottom_m = config.water.bottom_m
        self._schedule = PlantFaultSchedule(config.faults)
        self._max_substep_s = max_substep_s

    # ----------------------------------------------------------------------- public

    def initial_state(self) -> PlantState:
        """At rest at config.initial, at t = 0, with 0 V; resting at a stop, the surface or the
        bottom if there and the forces press it against it."""
        init = self.config.initial
        x_m, z_m = init.piston_mm * 1e-3, init.depth_m
        stalled, _, _ = self._schedule.at(0.0)
        pm = PISTON_STALLED if stalled else self._rest_piston(x_m, z_m, 0.0)
        return PlantState(0.0, 0.0, init.piston_mm, 0.0, z_m, 0.0,
                          (pm, self._rest_body(x_m, z_m, 0.0)))

    def neutral_piston_mm(self, state: PlantState) -> float:
        """x_n at the current true depth, mm: where the net buoyancy is zero (eq. 4), with the
        offset, drift, hull deformation, density layers and leak."""
        return 1e3 * self._heavy_m(0.0, state.depth_m, state.leak_offset_mm * 1e-3)

    def step(self, state: PlantState, voltage_v: float, dt_s: float,
             t_s: float | None = None) -> PlantState:
        """Advance by dt_s (s) with voltage_v (V, clamped to ±max_voltage_v) held.

        t_s, if given, is the end time stamped on the new state; default state.t_s + dt_s.
        Raises ValueError for a NaN voltage or a dt_s that is not positive and finite.
        """
        u = voltage_v
        if not -self._max_voltage_v <= u <= self._max_voltage_v:
            if u > self._max_voltage_v:
                u = self._max_voltage_v
            elif u < -self._max_voltage_v:
                u = -self._max_voltage_v
            else:
                raise ValueError(f"voltage_v must be a finite number, got {voltage_v!r}")
        if not (dt_s > 0.0 and math.isfinite(dt_s)):
            raise ValueError(f"dt_s must be positive and finite, got {dt_s!r}")
        t0_s = state.t_s
        t1_s = t0_s + dt_s if t_s is None else t_s
        v, x, w, z, leak = (state.piston_velocity_mm_s * 1e-3, state.piston_mm * 1e-3,
                            state.velocity_m_s, state.depth_m, state.leak_offset_mm * 1e-3)
        pm, bm = state.modes
        schedule = self._schedule
        done_s = 0.0
        while dt_s - done_s > TIME_TOLERANCE_S:
            seg_s = dt_s - done_s
            rate_m_s = 0.0
            if schedule.times:
                t = t0_s + done_s
                stalled, rate_mm_s, next_s = schedule.at(t)
                rate_m_s = rate_mm_s * 1e-3
                if next_s is not None and next_s - t < seg_s - TIME_TOLERANCE_S:
                    seg_s = next_s - t
                if stalled:
                    pm, v = PISTON_STALLED, 0.0
                elif pm == PISTON_STALLED:
                    pm = self._rest_piston(x, z, u)
            if pm != PISTON_FREE and pm != PISTON_STALLED:
                # At rest (a stop, or held): the new voltage may release it.
                pm = self._rest_piston(x, z, u)
            n = max(1, math.ceil(seg_s / self._max_substep_s - 1e-9))
            h_s = seg_s / n
            for _ in range(n):
                v1, x1, w1, z1, leak1 = self._advance(v, x, w, z, leak, pm, bm, u, h_s, rate_m_s)
                if self._violated(v, v1, x1, z1, leak1, pm, bm, u):
                    v1, x1, w1, z1, leak1, pm, bm = self._through_events(
                        v, x, w, z, leak, pm, bm, u, h_s, rate_m_s)
                v, x, w, z, leak = v1, x1, w1, z1, leak1
            done_s += seg_s
        # Back to mm as increments, so that a piston at rest keeps its exact position (a round
        # trip through metres would move it by rounding); at a stop, exactly the stop.
        if x <= self._lo_m:
            x_mm = self._lo_mm
        elif x >= self._hi_m:
            x_mm = self._hi_mm
        else:
            x_mm = min(max(state.piston_mm + (x - state.piston_mm * 1e-3) * 1e3, self._lo_mm), self._hi_mm)
        leak_mm = state.leak_offset_mm + (leak - state.leak_offset_mm * 1e-3) * 1e3
        # Within the guard tolerances, snap onto the contacts.
        z = min(max(z, 0.0), self._bottom_m)
        return PlantState(t1_s, v * 1e3, x_mm, w, z, leak_mm, (pm, bm))

    # ----------------------------------------------------------------------- forces

    def _rho(self, z_m: float) -> float:
        """Water density at z_m, kg/m³: linear between the layer points, constant beyond."""
        zs, rhos = self._layers_z, self._layers_rho
        if z_m <= zs[0]:
            return rhos[0]
        if z_m >= zs[-1]:
            return rhos[-1]
        i = bisect_right(zs, z_m)
        return rhos[i - 1] + (rhos[i] - rhos[i - 1]) * (z_m - zs[i - 1]) / (zs[i] - zs[i - 1])

    def _heavy_m(self, x_m: float, z_m: float, leak_m: float) -> float:
        """x_n(z) - x, m: the net downward buoyancy force over k_vol (positive: heavy)."""
        n = self._offset_m + leak_m + self._slope * z_m - x_m
        if self._layered:
            n -= self._m_per_rho * (self._rho(z_m) - self._rho0)
        return n

    def _rest_piston(self, x_m: float, z_m: float, u: float) -> str:
        """Piston mode at rest (v = 0): stays against a stop (or, self-locking, where it is)
        unless the net drive k_F u - k_z z (eq. 3) moves it away."""
        drive_v = u - self._hold_v_per_m * z_m
        if x_m <= self._lo_m + _EPS_M:
            return PISTON_FREE if drive_v > _EPS_V else PISTON_LOW
        if x_m >= self._hi_m - _EPS_M:
            if drive_v < -_EPS_V and (u < 0.0 or not self._self_locking):
                return PISTON_FREE
            return PISTON_HIGH
        if self._self_locking and not ((u > 0.0 and drive_v > _EPS_V) or u < 0.0):
            return PISTON_HELD  # u < 0 implies drive_v < 0: the load helps, the motor drives
        return PISTON_FREE

    def _rest_body(self, x_m: float, z_m: float, leak_m: float) -> str:
        """Body mode at rest (w = 0) at z_m: resting where the buoyancy presses it against the
        contact (or is exactly neutral), free otherwise."""
        if z_m <= _EPS_Z_M and self._heavy_m(x_m, 0.0, leak_m) <= _EPS_M:
            return BODY_SURFACE
        if z_m >= self._bottom_m - _EPS_Z_M and self._heavy_m(x_m, self._bottom_m, leak_m) >= -_EPS_M:
            return BODY_BOTTOM
        return BODY_FREE

    # ----------------------------------------------------------------------- propagation

    def _advance(self, v: float, x: float, w: float, z: float, leak: float, pm: str, bm: str,
                 u: float, h: float, rate: float) -> tuple[float, float, float, float, float]:
        """(v, x, w, z, leak) after h s in modes (pm, bm), ignoring guards."""
        hm = 0.5 * h
        a, d, lin, s, n0 = self._a, self._d, self._l, self._slope, self._offset_m
        body_free = bm == BODY_FREE
        k1 = 0.0
        if body_free:
            if self._layered:
                k1 = a * self._heavy_m(x, z, leak) - (d * abs(w) + lin) * w
            else:
                k1 = a * (n0 + leak + s * z - x) - (d * abs(w) + lin) * w
        if pm == PISTON_FREE:
            # Eq. 3 with z(t) = z + w t + k1 t²/2: tau dv/dt + v = f(t) = a0 + a1 t + a2 t²,
            # solved exactly: v = p(t) + (v - p(0)) exp(-t / tau), p = f - tau f' + tau² f''.
            tau = self._tau_a_s
            q = self._q
            a0 = self._k_u * u - q * z
            a1 = -q * w
            a2 = -0.5 * q * k1
            b1 = a1 - 2.0 * tau * a2                   # p(t) = p0 + b1 t + a2 t²
            p0 = a0 - tau * a1 + 2.0 * tau * tau * a2
            c0 = v - p0
            g1 = -math.expm1(-h / tau)
            gm = -math.expm1(-hm / tau)
            v1 = p0 + b1 * h + a2 * h * h + c0 * (1.0 - g1)
            x1 = x + h * (p0 + h * (0.5 * b1 + h * a2 / 3.0)) + c0 * tau * g1
            xm = x + hm * (p0 + hm * (0.5 * b1 + hm * a2 / 3.0)) + c0 * tau * gm
        else:
            v1, x1, xm = 0.0, x, x
        leak_m = leak + rate * hm
        leak1 = leak + rate * h
        if not body_free:
            return v1, x1, 0.0, z, leak1
        # Eq. 4, one classical Runge-Kutta step; the piston is exact at the stages.
        if self._layered:
            wa, za = w + hm * k1, z + hm * w
            k2 = a * self._heavy_m(xm, za, leak_m) - (d * abs(wa) + lin) * wa
            wb, zb = w + hm * k2, z + hm * wa
            k3 = a * self._heavy_m(xm, zb, leak_m) - (d * abs(wb) + lin) * wb
            wc, zc = w + h * k3, z + h * wb
            k4 = a * self._heavy_m(x1, zc, leak1) - (d * abs(wc) + lin) * wc
        else:
            wa, za = w + hm * k1, z + hm * w
            k2 = a * (n0 + leak_m + s * za - xm) - (d * abs(wa) + lin) * wa
            wb, zb = w + hm * k2, z + hm * wa
            k3 = a * (n0 + leak_m + s * zb - xm) - (d * abs(wb) + lin) * wb
            wc, zc = w + h * k3, z + h * wb
            k4 = a * (n0 + leak1 + s * zc - x1) - (d * abs(wc) + lin) * wc
        h6 = h / 6.0
        return (v1, x1, w + h6 * (k1 + 2.0 * (k2 + k3) + k4),
                z + h6 * (w + 2.0 * (wa + wb) + wc), leak1)

    def _back_driven(self, v0: float, v1: float, u: float) -> bool:
        """Self-locking only: the piston, having stopped, now moves against the voltage."""
        if not self._self_locking or (v0 * v1 > 0.0) or v1 == 0.0:
            return False
        return not (u > 0.0) if v1 > 0.0 else not (u < 0.0)

    def _violated(self, v0: float, v1: float, x1: float, z1: float, leak1: float, pm: str,
                  bm: str, u: float) -> bool:
        """Whether the state (v1, x1, z1, leak1) reached from piston speed v0 leaves mode (pm, bm)."""
        if pm == PISTON_FREE:
            if not self._lo_m - _EPS_M <= x1 <= self._hi_m + _EPS_M:
                return True
            if self._self_locking and self._back_driven(v0, v1, u):
                return True
        elif pm != PISTON_STALLED and self._rest_piston(x1, z1, u) != pm:
            return True
        if bm == BODY_FREE:
            return not -_EPS_Z_M <= z1 <= self._bottom_m + _EPS_Z_M
        return self._rest_body(x1, z1, leak1) != bm

    def _through_events(self, v: float, x: float, w: float, z: float, leak: float, pm: str,
                        bm: str, u: float, h: float, rate: float) -> tuple:
        """Integrate h s from (v, x, w, z, leak) through every contact event; returns the state
        and the modes at the end."""
        left = h
        events = 0
        while left > TIME_TOLERANCE_S:
            s1 = self._advance(v, x, w, z, leak, pm, bm, u, left, rate)
            if not self._violated(v, s1[0], s1[1], s1[3], s1[4], pm, bm, u):
                v, x, w, z, leak = s1
                break
            # Bisection for the first crossing: the guards hold after 0 s, not after `left`.
            ok_s, bad_s = 0.0, left
            while bad_s - ok_s > _BISECTION_TOLERANCE_S:
                mid_s = 0.5 * (ok_s + bad_s)
                sm = self._advance(v, x, w, z, leak, pm, bm, u, mid_s, rate)
                if self._violated(v, sm[0], sm[1], sm[3], sm[4], pm, bm, u):
                    bad_s = mid_s
                else:
                    ok_s = mid_s
            v0 = v
            v, x, w, z, leak = self._advance(v, x, w, z, leak, pm, bm, u, bad_s, rate)
            v, x, w, z, pm, bm = self._on_event(v0, v, x, w, z, leak, pm, bm, u)
            left -= bad_s
            events += 1
            if events > _MAX_EVENTS_PER_STEP:
                raise RuntimeError(f"more than {_MAX_EVENTS_PER_STEP} events in one step of {h} s")
        # Within the guard tolerances, snap onto the contacts.
        return (v, min(max(x, self._lo_m), self._hi_m), w, min(max(z, 0.0), self._bottom_m),
                leak, pm, bm)

    def _on_event(self, v0: float, v: float, x: float, w: float, z: float, leak: float, pm: str,
                  bm: str, u: float) -> tuple[float, float, float, float, str, str]:
        """Switch modes for every guard violated by the state (contacts are inelastic)."""
        if pm == PISTON_FREE:
            if x < self._lo_m - _EPS_M:
                v, x = 0.0, self._lo_m
                pm = self._rest_piston(x, z, u)
            elif x > self._hi_m + _EPS_M:
                v, x = 0.0, self._hi_m
                pm = self._rest_piston(x, z, u)
            elif self._back_driven(v0, v, u):
                v = 0.0
                pm = self._rest_piston(x, z, u)
        elif pm != PISTON_STALLED:
            pm = self._rest_piston(x, z, u)
        if bm == BODY_FREE:
            if z < -_EPS_Z_M:
                w, z = 0.0, 0.0
                bm = self._rest_body(x, z, leak)
            elif z > self._bottom_m + _EPS_Z_M:
                w, z = 0.0, self._bottom_m
                bm = self._rest_body(x, z, leak)
        else:
            bm = self._rest_body(x, z, leak)
        return v, x, w, z, pm, bm

