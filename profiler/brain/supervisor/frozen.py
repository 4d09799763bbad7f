"""Frozen readings: a sensor whose reading stops changing, judged against how often its
readings have been seen to change (FrozenReading), and the two faults made of it:
`depth_frozen` and `piston_frozen`. Both abort."""
from __future__ import annotations

import math
from collections import deque

from profiler.brain.config import FloatConfig
from profiler.brain.supervisor.fault import Fault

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
    configured and none seen) is never judged. The rate is learnt only while the measured
    quantity is still, its estimated rate under `still_below` (inf: always): a moving one's
    readings change with its motion, far more often than a still one's.
    """

    def __init__(self, min_ticks: int, dt_s: float, memory_s: float = 30.0, prior_rate: float = 0.0,
                 margin: float = 0.35, kind: str = "frozen",
                 describe: str = "reading frozen at {reading:g} for {run_s:.2f} s", still_below: float = math.inf):
        self.kind = kind
        self._still_below = still_below
        self._describe = describe   # the fault's reason, of the reading and the run's length, s
        self._dt_s = dt_s
        self._min_ticks = min_ticks
        self._forget = 1.0 - math.exp(-dt_s / memory_s)   # a new reading's weight once the memory is full
        self._seen = 0
        self._prior_weight = 2 * min_ticks   # the prior counts as this many readings
        self._memory_full = False            # a new reading's weight is `_forget` from now on
        self._rate = prior_rate
        self._margin = margin
        self._last: float | None = None
        # the longest run of equal readings in each of the last six blocks of memory_s / 3
        self._block_len = max(1, round(memory_s / 3.0 / dt_s))
        self._block_left = self._block_len   # ticks until the next block starts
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

    def check(self, reading: float | None, rate: float | None = None) -> Fault | None:
        """The fault (aborting) on the tick the run of equal readings becomes one; a missing
        reading (None) is not judged. `rate`: the quantity's estimated rate of change (None:
        none, taken as still), for learning the change rate only while still."""
        if reading is None:
            return None
        last = self._last
        self._last = reading
        if reading == last:
            run = self.run = self.run + 1
            changed = 0.0
        else:
            # a run ends (none, most ticks, on a noisy sensor); a run being frozen is a fault,
            # not the sensor's record
            run = self.run
            if run:
                if not self.frozen and run > self._block_max[-1]:
                    self._block_max[-1] = run
                run = self.run = 0
                self.frozen = False
            changed = 1.0
        left = self._block_left - 1
        if left:
            self._block_left = left
        else:
            self._block_left = self._block_len
            self._block_max.append(0)
        if run < self._min_ticks:
            if last is None or (rate is not None and not -self._still_below < rate < self._still_below):
                return None
            # outside long runs: what this sensor does when it works (a running mean until
            # the memory is full, so that the configuration's prior gives way quickly)
            w = self._forget if self._memory_full else self._weight()
            self._rate += w * (changed - self._rate)
            return None
        if not self.frozen and run >= self.limit_ticks():
            self.frozen = True
            return Fault(self.kind, self._describe.format(reading=reading, run_s=run * self._dt_s), True)
        return None

    def _weight(self) -> float:
        """The next reading's weight in the change rate, until the memory is full."""
        self._seen += 1
        w = 1.0 / (self._prior_weight + self._seen)
        if w > self._forget:
            return w
        self._memory_full = True
        return self._forget


def frozen_after_ticks(config: FloatConfig) -> int:
    """The shortest run of equal readings that can be a fault (`safety.frozen_after_s`), ticks."""
    return max(2, round(config.safety.frozen_after_s / config.sensors.dt_s))


#: A float is still, for the depth sensor's change rate, while its motion crosses at most
#: this fraction of a quantisation step per tick.
STILL_STEP_FRACTION = 0.05


class DepthFrozen(FrozenReading):
    """`depth_frozen`: the depth reading has stopped changing. The sensor starts believed to
    change as its configured noise and quantisation step say; what it is seen to do while the
    float is still takes over (a dive crosses a 2 mm step every few ticks: its rate says
    nothing of how long a quiet sensor repeats itself at the hold that follows). Aborts;
    while `frozen`, the readings are not believed (the ascent's judgement)."""

    def __init__(self, config: FloatConfig):
        sensors = config.sensors
        # still: the estimated speed under a twentieth of a quantisation step per tick, m/s
        # (inf: no quantiser, any motion is within the noise)
        res = sensors.depth_resolution_m
        super().__init__(frozen_after_ticks(config), sensors.dt_s,
                         prior_rate=change_probability(sensors.depth_noise_m, res),
                         kind="depth_frozen", describe="depth reading frozen at {reading:.3f} m for {run_s:.2f} s",
                         still_below=STILL_STEP_FRACTION * res / sensors.dt_s if res > 0 else math.inf)


class PistonFrozen(FrozenReading):
    """`piston_frozen`: the piston reading has stopped changing. It has no quantisation step
    to wander in: its change rate is taken whole (margin 1). Aborts, and the piston's own
    sensor being at fault, full buoyancy is reached open loop."""

    def __init__(self, config: FloatConfig):
        sensors = config.sensors
        super().__init__(frozen_after_ticks(config), sensors.dt_s,
                         prior_rate=change_probability(sensors.piston_noise_mm, 0.0), margin=1.0,
                         kind="piston_frozen", describe="piston reading frozen at {reading:.2f} mm for {run_s:.2f} s")
