"""The float's brain: one tick = estimate, decide, control (DESIGN.md §3).

Pure with respect to time: everything it knows arrives in the Sample, so the same code flies
the float, runs in simulation as fast as the CPU allows, and replays a log.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from hal.types import Sample
from profiler.config import FloatConfig
from profiler.control import PidState, inner_voltage, pid_step
from profiler.estimation import Kinematic, kinematic_gains, kinematic_step
from profiler.executive import Event, Executive, State
from profiler.mission import Mission

# Until the project's own controller lands, a mission that names none gets the paper's PID:
# the better damped of the two (17 % against 34 % overshoot, DESIGN.md §2).
DEFAULT_CONTROLLER = "pid"


@dataclass(frozen=True, slots=True)
class Tick:
    """Everything one tick decided, as the log's /float/state shows it."""

    t_s: float
    depth_m: float | None
    depth_est_m: float | None
    velocity_est_m_s: float | None
    piston_mm: float | None
    piston_est_mm: float | None
    piston_ref_mm: float
    voltage_v: float
    target_depth_m: float | None
    reference_depth_m: float | None
    integrator_mm: float
    state: str
    segment: int | None
    p_mm: float
    i_mm: float
    d_mm: float
    saturated: bool
    events: tuple[Event, ...]


def _valid(reading: float | None) -> float | None:
    return reading if reading is not None and math.isfinite(reading) else None


class Brain:
    """Estimator + executive + controller for one mission."""

    def __init__(self, mission: Mission, config: FloatConfig, *, integrator_mm: float | None = None):
        self.mission = mission
        self.config = config
        self.controller = mission.controller or DEFAULT_CONTROLLER
        sensors = config.sensors
        dt = sensors.dt_s
        quant = sensors.depth_resolution_m / math.sqrt(12.0)  # uniform quantisation noise
        self._depth_gains = kinematic_gains(dt, math.hypot(sensors.depth_noise_m, quant),
                                            config.estimation.depth_accel_psd_m2_s3)
        self._piston_gains = kinematic_gains(dt, sensors.piston_noise_mm,
                                             config.estimation.piston_accel_psd_mm2_s3)
        self._depth: Kinematic | None = None
        self._piston: Kinematic | None = None
        start = config.neutral_offset_mm if integrator_mm is None else integrator_mm
        self._pid = PidState(start, None)
        self._last_t: float | None = None
        self.executive = Executive(mission, config)

    @property
    def finished(self) -> bool:
        return self.executive.finished

    @property
    def state(self) -> State:
        return self.executive.state

    def request_abort(self, reason: str) -> None:
        self.executive.request_abort(reason)

    def tick(self, sample: Sample) -> Tick:
        cfg = self.config
        depth = _valid(sample.depth_m)
        piston = _valid(sample.piston_mm)
        self._depth = kinematic_step(self._depth, depth, self._depth_gains)
        self._piston = kinematic_step(self._piston, piston, self._piston_gains)
        z_est = self._depth.position if self._depth else None
        w_est = self._depth.velocity if self._depth else None
        x_est = self._piston.position if self._piston else None

        decision = self.executive.step(sample.t_s, z_est, w_est, depth is not None)
        dt = sample.t_s - self._last_t if self._last_t is not None else cfg.sensors.dt_s
        self._last_t = sample.t_s
        travel = cfg.actuator.travel_mm
        # The paper's controller acts on the raw readings (§4.1); the estimate stands in for
        # a reading that is missing.
        z = depth if depth is not None else z_est
        x = piston if piston is not None else x_est
        ref = decision.reference_depth_m
        if ref is None or z is None or dt <= 0:
            # Full buoyancy (surface, abort) or nothing to control on: the integrator keeps
            # its value, it is the neutral position the next dive starts from.
            p = d = 0.0
            piston_ref = travel[1]
            saturated = False
            self._pid = PidState(self._pid.integral_mm, None)
        else:
            if decision.reference_reset:
                self._pid = PidState(self._pid.integral_mm, None)  # no derivative kick
            self._pid, terms = pid_step(self._pid, ref - z, cfg.paper, self.controller == "pid",
                                        travel, dt)
            p, d, piston_ref, saturated = terms.p_mm, terms.d_mm, terms.piston_ref_mm, terms.saturated
        voltage = inner_voltage(piston_ref, x, cfg.paper, cfg.actuator) if x is not None else 0.0
        if self.finished:
            voltage = 0.0 if decision.state == State.DONE else voltage
        i = self._pid.integral_mm
        return Tick(sample.t_s, depth, z_est, w_est, piston, x_est, piston_ref, voltage,
                    decision.target_depth_m, ref, i, decision.state.value, decision.segment,
                    p, i, d, saturated, tuple(self.executive.events))
