"""`piston_stall`: a piston that does not follow its command. Aborts; when the piston is stuck
heavier than neutral, the drop weight goes too (profiler.brain.supervisor.decisions.DropWeight)."""
from __future__ import annotations

import math
from collections import deque
from itertools import islice

from common.model_params import ActuatorParams
from profiler.brain.config import FloatConfig
from profiler.brain.supervisor.fault import Fault


class PistonStall:
    """A piston that does not follow its command: over `window` ticks the actuator model
    (eq. 9, driven by the voltages applied) moved it by a real amount and the readings show
    almost none of it. The model's every step is stopped at the end stops (less `stop_margin_mm`)
    from where the piston is estimated to be, so a piston held by a stop is not a stall."""

    def __init__(self, config: FloatConfig):
        s, act = config.safety, config.actuator
        dt = config.sensors.dt_s
        self.window = max(2, round(s.stall_window_s / dt))
        self._ends = max(1, self.window // 5)   # readings averaged at each end of the window
        self._window_s = s.stall_window_s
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
        self._full_steps = self.window - 1
        self._min_path_mm = self._min_move - 1e-6
        self._path_mm = 0.0
        self.stalled = False

    def set_actuator(self, actuator: ActuatorParams) -> None:
        """Judge with the actuator learnt in flight (profiler.brain.learning): a piston half as fast
        as configured is not a stalled one."""
        self._lag = math.exp(-self._dt / actuator.time_constant_s)
        self._speed_per_v = (1.0 - self._lag) * actuator.gain_mm_per_s_per_v

    def check(self, piston_mm: float | None, piston_est_mm: float | None, voltage_v: float,
              rejected: int) -> Fault | None:
        """The fault on the tick a stall is found. `piston_mm`: the reading (None: missing);
        `piston_est_mm`: the estimate (None: none); `voltage_v`: the voltage applied over the
        last period; `rejected`: the piston filter's outlier count so far."""
        self._v_model = v = self._lag * self._v_model + self._speed_per_v * voltage_v
        step = v * self._dt
        if piston_est_mm is not None and not self._lo <= piston_est_mm + step <= self._hi:
            step = self._stopped(step, piston_est_mm)
        x_model = self._x_model = self._x_model + step
        samples = self._samples
        samples.append((piston_mm, x_model, rejected))
        steps = self._steps
        size = step if step >= 0.0 else -step
        if len(steps) == self._full_steps:
            path_mm = self._path_mm = self._path_mm + (size - steps[0])
        else:
            path_mm = self._path_mm = self._path_mm + size
        steps.append(size)
        # A window with rejected piston readings is a noisy sensor, not a stalled piston. The
        # model's path over the window bounds what it expects (the margin covers the running
        # sum's rounding): most ticks need no more.
        if (path_mm <= self._min_path_mm or self.stalled or len(samples) < self.window
                or samples[0][2] != rejected or piston_mm is None):
            return None
        return self._judge()

    def _stopped(self, step_mm: float, piston_est_mm: float) -> float:
        """The model's step (mm) as the end stops allow it from the estimate (mm): a stop holds
        the piston whatever the voltage (and from beyond a stop, no further out)."""
        x = piston_est_mm
        to = x + step_mm
        if step_mm > 0.0 and to > self._hi:
            return self._hi - x if x < self._hi else 0.0
        if step_mm < 0.0 and to < self._lo:
            return self._lo - x if x > self._lo else 0.0
        return step_mm

    def _judge(self) -> Fault | None:
        """A full window: the fault if the readings show too little of the model's motion. Its
        ends are averaged over a fifth of it each, so that one noisy reading does not make a
        stall."""
        n = self._ends
        head_r, head_m, _ = zip(*islice(self._samples, n))            # the oldest, oldest first
        tail_r, tail_m, _ = zip(*islice(reversed(self._samples), n))  # the newest, newest first
        if None in head_r or None in tail_r:
            return None
        expected = (sum(tail_m) - sum(head_m)) / n
        moved = (sum(tail_r) - sum(head_r)) / n
        if abs(expected) > self._min_move and abs(moved) < self._fraction * abs(expected):
            self.stalled = True
            return Fault("piston_stall", f"piston does not follow its command: moved {moved:+.2f} mm in "
                         f"{self._window_s:g} s where the model says {expected:+.1f} mm", True)
        return None
