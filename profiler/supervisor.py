"""The safety supervisor: the float must come back (docs/faults.md).

It watches what the float actually has (the readings, the estimates, the commands) once per
tick and reports faults. Each fault either rides through (a single wild reading: the filter
rejected it) or aborts to the surface. Each detector is a class of its own, tested alone
(tests/test_supervisor.py) for what it must catch and for what it must not. It decides two
more things the executive cannot:

- `open_loop`: the piston sensor is the fault, so full buoyancy is reached open loop (the
  full voltage toward the high stop for the full-travel time);
- `drop_weight`: the float cannot come up by itself: the piston is stuck heavy or the neutral
  position is beyond the travel (once the float is below the surface), or, at full buoyancy
  (surfacing, or after an abort), the depth readings do not show it rising, or no surfacing
  can be confirmed within `safety.ascent_timeout_s`. Never at the surface.

No depth reading at all for `link_timeout_s` is the executive's abort (silence, dropout).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from common.model_params import ActuatorParams
from profiler.config import FloatConfig


@dataclass(frozen=True, slots=True)
class Fault:
    kind: str          # see FAULT_KINDS
    reason: str        # for the log and the operator: what was seen, with the numbers
    abort: bool        # False: rode through


#: What the supervisor can report; docs/faults.md lists how each is detected.
FAULT_KINDS = ("reading_out_of_range", "depth_outlier", "depth_frozen", "piston_outlier",
               "piston_frozen", "piston_invalid", "piston_stall", "neutral_drift",
               "neutral_out_of_reach", "not_rising", "ascent_timeout")

#: A frozen-reading alarm may be false at most this often per run of equal readings.
FROZEN_FALSE_ALARM = 1e-12


def change_probability(noise: float, resolution: float) -> float:
    """The chance that two readings of a still quantity differ: white Gaussian noise of std
    `noise` on a quantiser of step `resolution` (0: none), the quantity at the middle of a step
    (where it is smallest)."""
    if noise <= 0:
        return 0.0
    if resolution <= 0:
        return 1.0
    phi = lambda x: 0.5 * math.erfc(-x / math.sqrt(2.0))  # noqa: E731 (the normal CDF)
    same = 0.0
    for k in range(-50, 51):
        p_k = phi((k + 0.5) * resolution / noise) - phi((k - 0.5) * resolution / noise)
        same += p_k * p_k
    return max(0.0, 1.0 - same)


class FrozenReading:
    """A reading that stops changing, judged against how often this sensor's readings have
    changed so far (not against the noise the configuration claims: a sensor quieter than
    configured, on a quantised reading, repeats itself for long stretches while the float
    holds still).

    The change rate is a forgotten average over `memory_s` of readings outside long runs,
    taken at a `margin` (0.35) of its value because it varies with where the float sits in a
    quantisation step (from 0.09 in the middle of a 2 mm step to 0.5 at its edge with 0.5 mm
    of noise) and the average lags the float's slow wander; a run of equal readings is a fault once it is longer than
    `min_ticks` and so long that, at that rate, it would happen by chance less than
    FROZEN_FALSE_ALARM of the time. A sensor that has never been seen to change (no noise
    configured and none seen) is never judged.
    """

    def __init__(self, min_ticks: int, dt_s: float, memory_s: float = 30.0, prior_rate: float = 0.0,
                 margin: float = 0.35):
        self._min_ticks = min_ticks
        self._keep = math.exp(-dt_s / memory_s)
        self._seen = 0
        self._prior_weight = 2 * min_ticks   # the prior counts as this many readings
        self._rate = prior_rate
        self._margin = margin
        self._last: float | None = None
        # the longest run of equal readings in each of the last six blocks of memory_s / 3
        self._block_len = max(1, round(memory_s / 3.0 / dt_s))
        self._block_ticks = 0
        self._block_max: deque[int] = deque([0], maxlen=6)
        self.run = 0
        self.frozen = False

    def limit_ticks(self) -> float:
        """The run length that is a fault now (inf: not judged)."""
        p = self._margin * self._rate
        if p <= 1e-6:
            return math.inf
        # never less than twice the longest run of the last minute or so: the sensor's own
        # record, which follows the float into the middle of a step faster than the rate
        recent = 2.0 * max(self._block_max)
        if p >= 1.0:
            return max(float(self._min_ticks), recent)
        return max(self._min_ticks, recent, math.log(FROZEN_FALSE_ALARM) / math.log(1.0 - p))

    def update(self, reading: float) -> bool:
        """True on the tick the run of equal readings becomes a fault."""
        first = self._last is None
        same = reading == self._last
        self._last = reading
        if same:
            self.run += 1
        else:
            if not self.frozen:
                self._block_max[-1] = max(self._block_max[-1], self.run)
            self.run = 0
            self.frozen = False
        self._block_ticks += 1
        if self._block_ticks >= self._block_len:
            self._block_ticks = 0
            self._block_max.append(0)
        if first:
            return False
        if self.run < self._min_ticks:
            # outside long runs: what this sensor does when it works (a running mean until
            # the memory is full, so that the configuration's prior gives way quickly)
            self._seen += 1
            w = max(1.0 - self._keep, 1.0 / (self._prior_weight + self._seen))
            self._rate += w * ((0.0 if same else 1.0) - self._rate)
        if not self.frozen and self.run >= self._min_ticks and self.run >= self.limit_ticks():
            self.frozen = True
            return True
        return False


class PistonStall:
    """A piston that does not follow its command: over `window` ticks the actuator model
    (eq. 9, driven by the voltages applied) moved it by a real amount and the readings show
    almost none of it. The model's every step is stopped at the end stops (less `stop_margin_mm`)
    from where the piston is estimated to be, so a piston held by a stop is not a stall."""

    def __init__(self, config: FloatConfig):
        s, act = config.safety, config.actuator
        dt = config.sensors.dt_s
        self.window = max(2, round(s.stall_window_s / dt))
        self._lag = math.exp(-dt / act.time_constant_s)
        self._speed_per_v = (1.0 - self._lag) * act.gain_mm_per_s_per_v
        self._dt = dt
        self._v_model = 0.0
        self._x_model = 0.0   # the sum of the model's (stopped) steps, mm: only changes count
        lo, hi = act.travel_mm
        margin = max(1.0, 3.0 * config.sensors.piston_noise_mm)
        self._lo, self._hi = lo + margin, hi - margin
        self._min_move = s.stall_min_move_mm
        self._fraction = s.stall_fraction
        self._samples: deque[tuple[float | None, float, int]] = deque(maxlen=self.window)
        self._steps: deque[float] = deque(maxlen=self.window - 1)
        self._path_mm = 0.0
        self.stalled = False

    def set_actuator(self, actuator: ActuatorParams) -> None:
        """Judge with the actuator learnt in flight (profiler.learning): a piston half as fast
        as configured is not a stalled one."""
        self._lag = math.exp(-self._dt / actuator.time_constant_s)
        self._speed_per_v = (1.0 - self._lag) * actuator.gain_mm_per_s_per_v

    def update(self, piston_mm: float | None, piston_est_mm: float | None, voltage_v: float,
               rejected: int) -> tuple[float, float] | None:
        """(moved mm, expected mm) over the window on the tick a stall is found, else None."""
        self._v_model = v = self._lag * self._v_model + self._speed_per_v * voltage_v
        step = v * self._dt
        if piston_est_mm is not None:
            # a stop holds the piston whatever the voltage (from beyond a stop: no further out)
            x = piston_est_mm
            to = x + step
            if step > 0.0 and to > self._hi:
                step = self._hi - x if x < self._hi else 0.0
            elif step < 0.0 and to < self._lo:
                step = self._lo - x if x > self._lo else 0.0
        self._x_model += step
        self._samples.append((piston_mm, self._x_model, rejected))
        steps = self._steps
        size = step if step >= 0.0 else -step
        self._path_mm += size - steps[0] if len(steps) == self.window - 1 else size
        steps.append(size)
        # A window with rejected piston readings is a noisy sensor, not a stalled piston; the
        # ends of the window are averaged over a fifth of it each, so that one noisy reading
        # does not make a stall. The model's path over the window bounds what it expects
        # (the margin covers the running sum's rounding): most ticks need no more.
        samples = self._samples
        if (self.stalled or self._path_mm <= self._min_move - 1e-6 or len(samples) < self.window
                or samples[0][2] != rejected or piston_mm is None):
            return None
        n = max(1, self.window // 5)
        head = [samples[i] for i in range(n)]
        tail = [samples[-1 - i] for i in range(n)]
        if any(r is None for r, _, _ in head + tail):
            return None
        expected = (sum(m for _, m, _ in tail) - sum(m for _, m, _ in head)) / n
        moved = (sum(r for r, _, _ in tail) - sum(r for r, _, _ in head)) / n  # type: ignore[misc]
        if abs(expected) > self._min_move and abs(moved) < self._fraction * abs(expected):
            self.stalled = True
            return moved, expected
        return None


class Ascent:
    """At full buoyancy (a surface segment, or after an abort): does the float come up?

    Judged from the depth readings themselves (an estimate that is still learning can show a
    climb the readings do not): the change of the median reading between the two halves of
    the last `window_s`. Not rising `not_rising_after_s` after full buoyancy was asked for,
    while below the surface: the weight goes. Readings that cannot tell (missing, or
    flagged frozen) for `ascent_timeout_s` without a confirmed surfacing: the weight goes too
    (an ascent that cannot be confirmed in bounded time, as on a profiling float's ascent
    time-out).
    """

    def __init__(self, config: FloatConfig):
        s = config.safety
        self._dt = config.sensors.dt_s
        self._n = max(4, round(s.rising_window_s / self._dt))
        self._readings: deque[tuple[float, float]] = deque(maxlen=self._n)
        self._since: float | None = None
        self._after_s = s.not_rising_after_s
        self._timeout_s = min(s.ascent_timeout_s, 0.8 * config.surface_timeout_s)
        self._speed = s.rising_speed_m_s
        self._surface_m = config.surface_threshold_m
        self._fresh_s = max(1.0, config.link_timeout_s)
        self.last_depth_m: float | None = None
        self.last_depth_t_s: float | None = None

    def reading(self, t_s: float, depth_m: float | None, trusted: bool) -> None:
        """Every tick: the depth reading (None: missing), and whether it can be believed."""
        if depth_m is None or not trusted:
            return
        self._readings.append((t_s, depth_m))
        self.last_depth_m, self.last_depth_t_s = depth_m, t_s

    def below_surface(self, t_s: float) -> bool:
        """The last believable reading says the float is below the surface layer (or there
        has been none for long: then it cannot be known to be up)."""
        if self.last_depth_m is None or self.last_depth_t_s is None:
            return True
        return self.last_depth_m >= self._surface_m

    def rise_m_s(self, t_s: float) -> float | None:
        """The upward speed the readings show (m/s, positive up), None if they cannot tell."""
        r = self._readings
        if self.last_depth_t_s is None or t_s - self.last_depth_t_s > self._fresh_s or len(r) < self._n // 2:
            return None
        span = r[-1][0] - r[0][0]
        if span < 0.5 * self._n * self._dt:
            return None
        half = len(r) // 2
        first = sorted(z for _, z in list(r)[:half])
        second = sorted(z for _, z in list(r)[half:])
        return -(second[len(second) // 2] - first[len(first) // 2]) / (0.5 * span)

    def check(self, t_s: float, full_buoyancy: bool) -> Fault | None:
        """The fault that lets the weight go, on the tick it is found."""
        if not full_buoyancy:
            self._since = None
            return None
        if self._since is None:
            self._since = t_s
        elapsed = t_s - self._since
        if elapsed <= self._after_s or not self.below_surface(t_s):
            return None
        rise = self.rise_m_s(t_s)
        if rise is not None:
            if rise < self._speed:
                return Fault("not_rising", f"not rising {elapsed:.0f} s after full buoyancy was asked "
                             f"for: the depth readings show {rise:+.3f} m/s upward at "
                             f"{self.last_depth_m:.2f} m", False)
            return None
        if elapsed > self._timeout_s:
            where = ("no depth reading" if self.last_depth_m is None else
                     f"last believable depth reading {self.last_depth_m:.2f} m at t = {self.last_depth_t_s:.1f} s")
            return Fault("ascent_timeout", f"surfacing not confirmed {elapsed:.0f} s after full buoyancy "
                         f"was asked for ({where})", False)
        return None


class Supervisor:
    """Fault detection over the tick's signals. `check` once per tick; read the flags."""

    def set_actuator(self, actuator: ActuatorParams) -> None:
        """The actuator the brain has learnt and flies with, for the detectors that model it."""
        self._stall.set_actuator(actuator)

    def __init__(self, config: FloatConfig):
        s = config.safety
        self.config = config
        self._dt = config.sensors.dt_s
        frozen_ticks = max(2, round(s.frozen_after_s / self._dt))
        self._drift_window = max(2, round(s.neutral_window_s / self._dt))
        # Each sensor starts believed to change as its configured noise says; what it is seen
        # to do takes over.
        sensors = config.sensors
        self._depth_frozen = FrozenReading(frozen_ticks, self._dt, prior_rate=change_probability(
            sensors.depth_noise_m, sensors.depth_resolution_m))
        # (the piston reading has no quantisation step to wander in: its rate is taken whole)
        self._piston_frozen = FrozenReading(frozen_ticks, self._dt, prior_rate=change_probability(
            sensors.piston_noise_mm, 0.0), margin=1.0)
        self._stall = PistonStall(config)
        self.ascent = Ascent(config)
        self._piston_invalid_s = 0.0
        self._neutrals: deque[float] = deque(maxlen=self._drift_window)
        self._last_outlier_t = -1e9
        self._last_range_t = -1e9
        self._rejected = (0, 0)
        self._neutral_limit_mm = config.actuator.travel_mm[1] - s.neutral_margin_mm
        self._high_stop_mm = config.actuator.travel_mm[1] - 1.0
        self._heavy = ""            # why the float cannot come up by itself, once known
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
        if out_of_range and t_s - self._last_range_t >= 10.0:
            out.append(Fault("reading_out_of_range", out_of_range + " (taken as missing)", False))
            self._last_range_t = t_s
        if rejected != self._rejected:
            if t_s - self._last_outlier_t >= 10.0:
                which = "depth" if rejected[0] != self._rejected[0] else "piston"
                out.append(Fault(f"{which}_outlier", f"{which} reading rejected: far off the "
                                 f"prediction (rejected so far: depth {rejected[0]}, piston {rejected[1]})",
                                 False))
                self._last_outlier_t = t_s
            self._rejected = rejected

        depth_trusted = True
        if depth_m is not None:
            if self._depth_frozen.update(depth_m):
                run_s = self._depth_frozen.run * self._dt
                out.append(Fault("depth_frozen", f"depth reading frozen at {depth_m:.3f} m for "
                                 f"{run_s:.2f} s", True))
            depth_trusted = not self._depth_frozen.frozen
        self.ascent.reading(t_s, depth_m, depth_trusted)
        if piston_mm is not None:
            self._piston_invalid_s = 0.0
            if self._piston_frozen.update(piston_mm):
                run_s = self._piston_frozen.run * self._dt
                out.append(Fault("piston_frozen", f"piston reading frozen at {piston_mm:.2f} mm for "
                                 f"{run_s:.2f} s", True))
                self.open_loop = True
        elif depth_m is not None:
            # Only the piston reading is missing (both missing is the link: the executive's).
            self._piston_invalid_s += self._dt
            if abs(self._piston_invalid_s - cfg.link_timeout_s) < 0.5 * self._dt:
                out.append(Fault("piston_invalid", f"no valid piston reading for "
                                 f"{cfg.link_timeout_s:g} s", True))
                self.open_loop = True

        if not self.open_loop:
            stall = self._stall.update(piston_mm, x_est, voltage_v, rejected[1])
            if stall is not None:
                moved, expected = stall
                out.append(Fault("piston_stall", f"piston does not follow its command: moved "
                                 f"{moved:+.2f} mm in {s.stall_window_s:g} s where the model says "
                                 f"{expected:+.1f} mm", True))
                if neutral_mm is not None and x_est is not None and x_est < neutral_mm + 1.0:
                    self._heavy = "the piston is stuck heavier than neutral"

        # The neutral position: a leak, a drifting depth reading or a density change moves it.
        if neutral_mm is not None:
            if neutral_mm > self._neutral_limit_mm and state in ("dive", "hold", "profile"):
                hi = cfg.actuator.travel_mm[1]
                out.append(Fault("neutral_out_of_reach", f"neutral piston position {neutral_mm:.2f} mm "
                                 f"is beyond what the piston can reach ({hi:g} mm)", True))
                self._heavy = "the neutral position is beyond the piston's reach"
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

        # The float cannot come up by itself: let go, but never at the surface.
        if not self.drop_weight:
            if self._heavy and aborting and self.ascent.below_surface(t_s):
                self.drop_weight = True
            # Full buoyancy: asked for (surfacing, aborting), or what the controller itself
            # commands with the piston at its high stop: a float that does not rise then is
            # heavier than the piston can correct.
            pinned = x_est is not None and x_est > self._high_stop_mm and state in ("dive", "hold", "profile")
            ascent = self.ascent.check(t_s, aborting or state == "surface" or pinned)
            if ascent is not None:
                # a segment that cannot surface is an abort (already one after an abort)
                out.append(Fault(ascent.kind, ascent.reason, not aborting))
                self.drop_weight = True
        if out:
            self.faults.extend(out)
        return out

    @property
    def drop_reason(self) -> str:
        """Why the weight goes (or went), for the event."""
        if self._heavy:
            return f"drop weight released: {self._heavy}"
        last = next((f for f in reversed(self.faults) if f.kind in ("not_rising", "ascent_timeout")), None)
        return f"drop weight released: {last.reason}" if last else "drop weight released"
