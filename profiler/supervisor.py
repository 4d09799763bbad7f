"""The safety supervisor: the float must come back (DESIGN.md §5).

It watches what the float actually has (the readings, the estimates, the commands) once per
tick and reports faults. Each fault either rides through (a single wild reading: the filter
rejected it) or aborts to the surface. It decides two more things the executive cannot:

- `open_loop`: the piston sensor is the fault, so full buoyancy is reached open loop (the
  full voltage toward the high stop for the full-travel time, DESIGN.md §4);
- `drop_weight`: the piston cannot bring the float up (stalled below neutral, or a neutral
  position beyond the travel), or after an abort the float is not rising at full buoyancy.
  Never otherwise.

No depth reading at all for `link_timeout_s` is the executive's abort (silence, dropout).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from profiler.config import FloatConfig


@dataclass(frozen=True, slots=True)
class Fault:
    kind: str          # see FAULT_KINDS
    reason: str        # for the log and the operator: what was seen, with the numbers
    abort: bool        # False: rode through


#: What the supervisor can report; README "Faults" lists how each is detected.
FAULT_KINDS = ("reading_out_of_range", "depth_outlier", "depth_frozen", "piston_outlier",
               "piston_frozen", "piston_invalid", "piston_stall", "neutral_drift",
               "neutral_out_of_reach", "not_rising")


class Supervisor:
    """Fault detection over the tick's signals. `check` once per tick; read the flags."""

    def __init__(self, config: FloatConfig):
        s = config.safety
        self.config = config
        self._dt = config.sensors.dt_s
        self._frozen_ticks = max(2, round(s.frozen_after_s / self._dt))
        self._window = max(2, round(s.stall_window_s / self._dt))
        self._drift_window = max(2, round(s.neutral_window_s / self._dt))
        self._depth_same = 0
        self._piston_same = 0
        self._last_depth: float | None = None
        self._last_piston: float | None = None
        self._piston_invalid_s = 0.0
        self._pistons: deque[tuple[float | None, float, int]] = deque(maxlen=self._window)  # reading, model, rejected
        # |model steps| over the window: a bound on how far the model moved the piston in it
        self._steps: deque[float] = deque(maxlen=self._window - 1)
        self._path_mm = 0.0
        self._neutrals: deque[float] = deque(maxlen=self._drift_window)
        self._hold_since: float | None = None
        self._abort_since: float | None = None
        self._last_outlier_t = -1e9
        self._last_range_t = -1e9
        self._rejected = (0, 0)
        self._stalled = False
        self._v_model = 0.0   # the actuator model's piston speed, mm/s
        self._x_model = 0.0   # the actuator model's piston position, mm (only its changes count)
        self._lag = math.exp(-self._dt / config.actuator.time_constant_s)
        self._speed_per_v = (1.0 - self._lag) * config.actuator.gain_mm_per_s_per_v
        self._depth_noisy = config.sensors.depth_noise_m > 0
        self._piston_noisy = config.sensors.piston_noise_mm > 0
        self._neutral_limit_mm = config.actuator.travel_mm[1] - s.neutral_margin_mm
        self._depth_suspect = False
        self.open_loop = False
        self.drop_weight = False
        self.faults: list[Fault] = []

    def check(self, t_s: float, depth_m: float | None, piston_mm: float | None, voltage_v: float,
              state: str, holding: bool, rejected: tuple[int, int], z_est: float | None,
              w_est: float | None, neutral_mm: float | None, x_est: float | None,
              out_of_range: str = "") -> list[Fault]:
        """This tick's new faults. `depth_m`, `piston_mm`: the readings (None if invalid);
        `voltage_v`: the voltage applied over the last period; `holding`: a hold is settled;
        `rejected`: the depth and piston filters' outlier counts; `out_of_range`: what the
        brain found impossible in this tick's readings (it took them as missing)."""
        cfg = self.config
        s = cfg.safety
        out: list[Fault] = []
        aborting = state == "abort" or state == "aborted"

        # Outliers: the filters rejected a reading. Ride through; say so at most every 10 s.
        if out_of_range:
            if t_s - self._last_range_t >= 10.0:  # say so at most every 10 s
                out.append(Fault("reading_out_of_range", out_of_range + " (taken as missing)", False))
                self._last_range_t = t_s
            if out_of_range.startswith("depth"):
                self._depth_suspect = True  # see below
        if rejected != self._rejected:
            if t_s - self._last_outlier_t >= 10.0:
                which = "depth" if rejected[0] != self._rejected[0] else "piston"
                out.append(Fault(f"{which}_outlier", f"{which} reading rejected: far off the "
                                 f"prediction (rejected so far: depth {rejected[0]}, piston {rejected[1]})",
                                 False))
                self._last_outlier_t = t_s
            self._rejected = rejected

        # A reading that stops changing, on a sensor whose noise says it always changes.
        if depth_m is not None:
            self._depth_same = self._depth_same + 1 if depth_m == self._last_depth else 0
            self._last_depth = depth_m
            if self._depth_noisy and self._depth_same == self._frozen_ticks:
                out.append(Fault("depth_frozen", f"depth reading frozen at {depth_m:.3f} m for "
                                 f"{s.frozen_after_s:g} s", True))
                self._depth_suspect = True
        if piston_mm is not None:
            self._piston_same = self._piston_same + 1 if piston_mm == self._last_piston else 0
            self._last_piston = piston_mm
            self._piston_invalid_s = 0.0
            if self._piston_noisy and self._piston_same == self._frozen_ticks:
                out.append(Fault("piston_frozen", f"piston reading frozen at {piston_mm:.2f} mm for "
                                 f"{s.frozen_after_s:g} s", True))
                self.open_loop = True
        elif depth_m is not None:
            # Only the piston reading is missing (both missing is the link: the executive's).
            self._piston_invalid_s += self._dt
            if abs(self._piston_invalid_s - cfg.link_timeout_s) < 0.5 * self._dt:
                out.append(Fault("piston_invalid", f"no valid piston reading for "
                                 f"{cfg.link_timeout_s:g} s", True))
                self.open_loop = True

        # A piston that does not follow its command: over the window, the actuator model
        # (eq. 9, driven by the voltages applied) moved it by a real amount and the readings
        # show almost none of it, away from the end stops.
        self._v_model = v_model = self._lag * self._v_model + self._speed_per_v * voltage_v
        step_mm = v_model * self._dt
        self._x_model += step_mm
        self._pistons.append((piston_mm, self._x_model, rejected[1]))
        steps = self._steps
        step_mm = abs(step_mm)
        self._path_mm += step_mm - steps[0] if len(steps) == self._window - 1 else step_mm
        steps.append(step_mm)
        # A window with rejected piston readings is a noisy sensor, not a stalled piston; the
        # ends of the window are averaged over a fifth of it each, so that one noisy reading
        # does not make a stall. The model's path over the window bounds what it expects
        # (the margin covers the running sum's rounding): most ticks need no more.
        if (self._path_mm > s.stall_min_move_mm - 1e-6 and len(self._pistons) == self._window
                and not self.open_loop and not self._stalled
                and self._pistons[0][2] == rejected[1] and piston_mm is not None):
            lo, hi = cfg.actuator.travel_mm
            n = max(1, self._window // 5)
            head = [self._pistons[i] for i in range(n)]
            tail = [self._pistons[-1 - i] for i in range(n)]
            if all(r is not None for r, _, _ in head + tail):
                expected = (sum(m for _, m, _ in tail) - sum(m for _, m, _ in head)) / n
                moved = (sum(r for r, _, _ in tail) - sum(r for r, _, _ in head)) / n
                at_stop = (expected > 0 and piston_mm > hi - 1.0) or (expected < 0 and piston_mm < lo + 1.0)
                if (abs(expected) > s.stall_min_move_mm and not at_stop
                        and abs(moved) < s.stall_fraction * abs(expected)):
                    out.append(Fault("piston_stall", f"piston does not follow its command: moved "
                                     f"{moved:+.2f} mm in {s.stall_window_s:g} s where the model says "
                                     f"{expected:+.1f} mm", True))
                    self._stalled = True
                    if neutral_mm is not None and x_est is not None and x_est < neutral_mm + 1.0:
                        self.drop_weight = True  # stuck heavy: the piston cannot bring it up

        # The neutral position: a leak, a drifting depth reading or a density change moves it.
        if neutral_mm is not None:
            if neutral_mm > self._neutral_limit_mm and state in ("dive", "hold", "profile"):
                hi = cfg.actuator.travel_mm[1]
                out.append(Fault("neutral_out_of_reach", f"neutral piston position {neutral_mm:.2f} mm "
                                 f"is beyond what the piston can reach ({hi:g} mm)", True))
                self.drop_weight = True
            if holding:
                self._neutrals.append(neutral_mm)
                if len(self._neutrals) == self._drift_window:
                    change = self._neutrals[-1] - self._neutrals[0]
                    rate = 60.0 * change / s.neutral_window_s
                    if abs(rate) > s.max_neutral_rate_mm_per_min and not aborting:
                        out.append(Fault("neutral_drift", f"neutral position moving at {rate:+.2f} mm/min "
                                         "while holding: a leak, or a drifting depth reading", True))
                        self._neutrals.clear()
            else:
                self._neutrals.clear()

        # After an abort: full buoyancy should bring it up. If it does not rise, let go.
        if aborting:
            if self._abort_since is None:
                self._abort_since = t_s
            rising = w_est is not None and w_est < -s.rising_speed_m_s
            surfacing = z_est is not None and z_est < cfg.surface_threshold_m
            # A faulty depth sensor cannot tell: then trust full buoyancy, keep the weight.
            if (not self.drop_weight and not self._depth_suspect
                    and t_s - self._abort_since > s.not_rising_after_s and not rising and not surfacing):
                out.append(Fault("not_rising", f"not rising {s.not_rising_after_s:g} s after the abort "
                                 "at full buoyancy", False))
                self.drop_weight = True
        if out:
            self.faults.extend(out)
        return out
