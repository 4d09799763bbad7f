"""SimHal: the Hal protocol over the simulated plant and sensors. The HAL is the clock
(docs/design.md#the-tick): each `read()` after the first advances the plant by one sample period."""
from __future__ import annotations

import math

import numpy as np

from hal.errors import HalError
from hal.types import Sample, Truth, make_record
from sim.faults import TIME_TOLERANCE_S, DensityLayer
from sim.plant import PlantConfig, PlantState, make_plant
from sim.sensors import Sensors


class SimHal:
    """A simulated float behind the Hal protocol, as fast as the CPU allows.

    Sample k is at t_s = k / rate (counted, not accumulated). The first `read()` returns the
    initial state at t_s = 0; each later one first applies the last commanded voltage
    (0 V until the first command) over one period. Deterministic for a seed.
    """

    def __init__(self, config: PlantConfig, seed: int = 0):
        self.config = config
        self._plant = make_plant(config)   # identified or physical, as the plant file says
        self._sensors = Sensors(config.sensors, config.faults, np.random.default_rng(seed),
                                np.random.default_rng([seed, 1]))
        self._measure = self._sensors.measure
        self._neutral_at = self._plant.neutral_piston_mm
        # Sudden changes of x_n, applied between periods: density layers and the drop weight.
        self._steps = sorted((f.at_s, f.neutral_step_mm) for f in config.faults
                             if isinstance(f, DensityLayer))
        self.drop_weight_released = False
        self._period_s = 1.0 / config.sensors.rate_hz
        self._max_voltage_v = config.actuator.max_voltage_v
        self._state: PlantState = self._plant.initial_state()
        self._tick = -1          # index of the last sample; -1 before the first read
        self._voltage_v = 0.0
        self._failsafe = False
        self._closed = False

    @property
    def sample_period_s(self) -> float:
        """1 / sensors.rate_hz, s."""
        return self._period_s

    @property
    def state(self) -> PlantState:
        """The plant at the last sample (simulation only, for tests and tools)."""
        return self._state

    def read(self) -> Sample:
        """The next sample: t_s = 0 first, then one period later each call."""
        if self._closed:
            raise HalError("read() on a closed SimHal")
        self._tick = tick = self._tick + 1
        state = self._state
        if tick:
            state = self._state = self._plant.step(state, self._voltage_v, self._period_s,
                                                   tick * self._period_s)
            if self._steps:
                while self._steps and self._steps[0][0] <= state.t_s + TIME_TOLERANCE_S:
                    state = self._shift_neutral(self._steps.pop(0)[1])
        return self._measure(state.t_s, state.depth_m, state.piston_mm)

    def command(self, voltage_v: float) -> None:
        """Voltage (V, clamped to ±max_voltage_v) applied over the next period; ignored after
        failsafe(), which holds full buoyancy."""
        if self._closed:
            raise HalError("command() on a closed SimHal")
        u_max = self._max_voltage_v
        if not -u_max <= voltage_v <= u_max:
            if not math.isfinite(voltage_v):
                raise ValueError(f"voltage_v must be finite, got {voltage_v!r}")
            voltage_v = min(max(voltage_v, -u_max), u_max)
        if not self._failsafe:
            self._voltage_v = voltage_v

    def _shift_neutral(self, step_mm: float) -> PlantState:
        self._state = self._state._replace(leak_offset_mm=self._state.leak_offset_mm + step_mm)
        return self._state

    def drop_weight(self) -> None:
        """Release the drop weight: the float loses drop_weight_mm of piston-equivalent
        weight, x_n moves inward by that much (it rises). Once; never raises."""
        if not self.drop_weight_released and not self._closed:
            self.drop_weight_released = True
            self._shift_neutral(-self.config.drop_weight_mm)

    def failsafe(self) -> None:
        """+max_voltage_v from now on: piston out to its stop, full buoyancy (the firmware's
        watchdog action). Never raises, so that it is safe in error paths."""
        self._failsafe = True
        self._voltage_v = self._max_voltage_v

    def truth(self) -> Truth:
        """The true float at the instant of the last sample (the initial state before any)."""
        s = self._state
        return make_record(Truth, (s.t_s, s.depth_m, s.velocity_m_s, s.piston_mm, self._neutral_at(s)))

    def close(self) -> None:
        """Idempotent."""
        self._closed = True

    def __enter__(self) -> "SimHal":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
