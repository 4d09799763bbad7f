"""The float configuration: everything the brain believes about the float (docs/model.md).

Never the plant file: that is the simulated truth, which a real float does not reveal.
Defaults are the paper's identified float and Table 1's gains.
"""
from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from common import yamlfile
from common.errors import InputError
from common.model_params import ActuatorParams, BodyParams, SensorParams
from common.params import Params
from hal.serial_params import SerialParams
from profiler.brain.learning import LearningParams
from profiler.brain.link import LinkLimits


class PaperGains(Params):
    """The paper's cascade (Figure 9), Table 1. Signs as in the paper: e = z_t - z, a positive
    error (float above target) asks for less volume (piston in, x_ref down)."""

    inner_kp_v_per_mm: float = Field(15.44, gt=0, description="C_x proportional gain, V/mm (Table 1)")
    kp_mm_per_m: float = Field(-9.71, description="C_z proportional gain, mm/m (Table 1)")
    ki_mm_per_m_s: float = Field(-0.06475, description="C_z integral gain, mm/(m s) (Table 1)")
    kd_mm_s_per_m: float = Field(-32.27, description="C_z derivative gain (PID only), mm s/m (Table 1)")


class Limits(Params):
    """Mission limits; a mission's own `limits:` override these."""

    max_depth_m: float = Field(100.0, gt=0, le=11000, description=(
        "abort deeper than this, m (§2: the float's 100 m rating)"))
    max_duration_s: float = Field(3600.0, gt=0, le=3e6, description="abort a mission running longer, s")


class Settle(Params):
    """When a dive is done: inside the band with a slow estimated speed for a while."""

    band_fraction: float = Field(0.05, gt=0, lt=1, description="band half-width / target depth (§4.2: ±5 %)")
    max_speed_m_s: float = Field(0.01, gt=0, le=1, description="estimated |w| below this, m/s (docs/missions.md)")
    duration_s: float = Field(10.0, ge=0, le=3600, description="both true for this long, s (docs/missions.md)")


class Estimation(Params):
    """Tuning of the Kalman filters (profiler.brain.estimation): the process noise stands for what
    the model gets wrong, the measurement noise comes from `sensors`."""

    depth_accel_psd_m2_s3: float = Field(
        1e-6, gt=0, description="white vertical acceleration the body model misses, m²/s³")
    neutral_psd_mm2_s: float = Field(
        1e-2, gt=0, description=(
            "random walk of the neutral piston position, mm²/s: learns an untold offset of a few mm in about 20 s"))
    neutral_prior_mm: float = Field(
        1.0, ge=0, le=100, description=(
            "standard uncertainty of the believed neutral position before the float has moved, mm (as "
            "learning.neutral_prior_mm): until it is known as well as the filter's steady state, the ticks that tell "
            "it weigh more than that gain (profiler.brain.estimation.NeutralVariance); a calibration sets its own "
            "uncertainty here (docs/controller.md#learning-its-float-in-flight-profilerbrainlearningpy)"))
    neutral_drift_prior_mm_per_m: float = Field(
        0.5, ge=0, le=100, description=(
            "standard uncertainty of the believed neutral_drift_mm_per_m, mm/m: a move of dz m leaves the neutral "
            "position at the new depth known less well by this times dz (profiler.brain.estimation.DepthSpread)"))
    piston_accel_psd_mm2_s3: float = Field(
        100.0, gt=0, description="white piston acceleration the actuator model misses while driven, mm²/s³")
    piston_still_psd_mm2_s3: float = Field(
        0.01, gt=0, description=(
            "... while the voltage is under still_below_v: an undriven piston does not move, mm²/s³"))
    still_below_v: float = Field(0.5, ge=0, description="the piston counts as undriven under this voltage, V")
    piston_load_psd_v2_s: float = Field(
        1e-7, ge=0, description=(
            "the load on the piston (the water pressure of eq. 7), as the voltage the motor spends on it: a random "
            "walk of this PSD, V²/s (docs/controller.md: holding on the physical plant 2.4 -> 1.0 mm RMS at 2 m, 4.4 "
            "-> 1.7 mm after a dive to 3 m); 0: no load state, eq. 9 as identified"))
    neutral_min_depth_m: float = Field(
        0.05, ge=0, description=(
            "the neutral position is learnt only deeper than this, m: at the surface the float is held up, not "
            "neutral"))
    neutral_stop_margin_mm: float = Field(
        0.0, ge=0, description=(
            "the neutral position is learnt only with the piston further than this from an end stop, mm (0: also "
            "against a stop, under control: a float too heavy for the piston pins it at the high stop, and the "
            "neutral estimate must then run to the stop for neutral_out_of_reach)"))
    neutral_max_speed_m_s: float = Field(
        0.02, gt=0, description=(
            "... and only while the estimated vertical speed is under this, m/s, until the float's own moves confirm "
            "the body model (profiler.brain.learning): a move's acceleration that the model misses may be the body's "
            "gain, not x_n"))
    first_move_one_way: bool = Field(
        True, description=(
            "... except in the float's first move, where the neutral position is learnt at speed too, but only as "
            "the weight that brakes the move sooner (heavier in a dive, lighter in an ascent): until the piston has "
            "crossed neutral to brake, a neutral offset and a body gain look alike, and read this way either only "
            "brakes the move earlier (docs/controller.md#learning-its-float-in-flight-profilerbrainlearningpy)"))
    first_move_gain: float = Field(
        2.0, ge=1, le=10, description=(
            "... and this many times as fast as the filter's design learns it (the ballast is what a float's first "
            "move knows least; docs/controller.md: on a float 5 mm heavy, the first 1 m dive 2.6-3.3 % past its "
            "target at 1, 0.8-1.9 % at 2)"))
    gate_sigma: float = Field(6.0, gt=2, le=100, description="a reading this many innovation sigmas off is an outlier")
    reacquire_after: int = Field(25, ge=1, le=10000, description="... unless this many in a row: then it is followed")


class Tracking(Params):
    """The project's controller (profiler.brain.tracking): a planned move plus feedback. The
    feedback is a second-order loop on the depth error designed on the believed body with
    no drag damping (a hovering float is close to a double integrator, docs/design.md#two-caveats-of-the-model)."""

    plan_voltage_fraction: float = Field(
        0.65, gt=0, le=1, description=(
            "the plan uses this share of max_voltage_v; the rest is the feedback's (an actuator 30 % slower than "
            "believed can still follow)"))
    replan_error_m: float = Field(
        0.05, gt=0, description="replan from where the float is when it is this far from the plan, m")
    replan_interval_s: float = Field(3.0, gt=0, le=600, description="... but not more often than this, s")
    model_replan_error_m: float = Field(
        0.02, gt=0, description=(
            "a model learnt during a move replans it when, on the new model, the float would leave the plan by "
            "more than this, m (the plan is followed otherwise: profiler.brain.tracking.plan_holds)"))
    unconfirmed_aim_short: float = Field(
        0.2, ge=0, lt=0.5, description=(
            "until the float's own moves confirm the body model (profiler.brain.learning), a move from rest aims this "
            "share of its length short of the target, and the rest is planned once the model is confirmed or the "
            "first plan ends: what the model got wrong is taken up before the target, not past it"))
    replan_overshoot_fraction: float = Field(
        0.02, ge=0, lt=1, description=(
            "when no move without overshoot fits (the float is behind its plan, or a slower float than believed), the"
            " replan may pass the target by this share of the remaining move, then by 2.5, 5, 10 and 25 times that, "
            "then by what the fastest move needs"))
    plan_travel_reserve_mm: float = Field(
        1.5, ge=0, description="the plan keeps this far from the end stops, mm")
    plan_step_s: float = Field(0.2, gt=0, le=5, description="the plan's voltage is held at least this long, s")
    plan_steps: int = Field(40, ge=10, le=1000, description=(
        "longer moves hold each voltage longer, to keep about this many steps (the LP's size)"))
    track_bandwidth_rad_s: float = Field(0.2, gt=0, le=10, description=(
        "depth loop natural frequency while moving, rad/s"))
    hold_bandwidth_rad_s: float = Field(0.25, gt=0, le=10, description=(
        "depth loop natural frequency while holding, rad/s: an error e of the neutral estimate holds the float off "
        "by e a / omega² (a = K_b / tau_b: 0.1 mm is 15 mm at 0.1 rad/s, 2.5 mm at 0.25)"))
    damping: float = Field(0.9, gt=0, le=10, description="depth loop damping ratio while moving")
    arrival_bandwidth_rad_s: float = Field(0.5, gt=0, le=10, description=(
        "depth loop natural frequency (with the moving loop's damping) for arrival_s after a move's plan ends, "
        "rad/s: what the move left (an unknown neutral, a model off) is taken up fast, before the cheap hold"))
    arrival_s: float = Field(20.0, ge=0, le=3600, description=(
        "how long the arrival's loop lasts after a move's plan ends, s (then blended into the hold's)"))
    arrival_smoothing_s: float = Field(1.0, ge=0, le=60, description=(
        "while arriving, the piston command is low-passed with this time constant, s (see hold_smoothing_s)"))
    hold_damping: float = Field(0.7, gt=0, le=10, description=(
        "depth loop damping ratio while holding: the velocity term carries most of the estimates' noise to the "
        "piston (0.9: more travel; 0.5: the physical plant, with less drag damping near a hover, hunts)"))
    inner_kp_v_per_mm: float = Field(15.44, gt=0, description="piston loop gain, V/mm (Table 1's C_x)")
    hold_smoothing_s: float = Field(1.1, ge=0, description=(
        "while holding, the piston command is low-passed with this time constant, s (each stage, "
        "hold_smoothing_poles): what is left in it is mostly the estimates' noise, and piston travel is energy "
        "(docs/controller.md#holding: 0.25 rad/s, damping 0.7 and two stages of 1.1 s)"))
    hold_smoothing_poles: int = Field(2, ge=1, le=2, description=(
        "... in this many first-order stages: two cut the noise above the loop's 0.3 rad/s as much as one stage "
        "of 3 s for far less lag at it. One stage of 3 s left the loop on a float with no drag near a hover (the "
        "physical plant) a damping of 0.18: it hunted at 0.3 rad/s, 9 mm either side"))

    @model_validator(mode="after")
    def _hold_loop_damped(self) -> "Tracking":
        damping = hold_loop_damping(self)
        if damping < MIN_HOLD_LOOP_DAMPING:
            raise ValueError(
                f"the hold's loop (hold_bandwidth_rad_s {self.hold_bandwidth_rad_s}, hold_damping {self.hold_damping}, "
                f"hold_smoothing_s {self.hold_smoothing_s} in {self.hold_smoothing_poles} stage(s)) would have a "
                f"damping of {damping:.2f} on a float with no drag near a hover (at least {MIN_HOLD_LOOP_DAMPING}): "
                "it would hunt; less smoothing or a lower hold_bandwidth_rad_s")
        return self


#: the least damping the hold's loop may have on a float without drag (Tracking's check)
MIN_HOLD_LOOP_DAMPING = 0.1


def hold_loop_damping(tracking: Tracking) -> float:
    """The damping ratio of the hold's least damped closed-loop poles on a body with no drag
    damping (z'' = -a dx, a hovering float), with the command's low-pass in the loop:
    (T s + 1)^n s² + 2 zeta omega s + omega² = 0 (k_z and k_w scale with 1 / a, so a drops
    out). 1.0 when no pole pair is complex; negative for an unstable loop."""
    omega, zeta = tracking.hold_bandwidth_rad_s, tracking.hold_damping
    lag = np.array([1.0])
    if tracking.hold_smoothing_s > 0:
        for _ in range(tracking.hold_smoothing_poles):
            lag = np.polymul(lag, [tracking.hold_smoothing_s, 1.0])
    poles = np.roots(np.polyadd(np.polymul(lag, [1.0, 0.0, 0.0]), [2.0 * zeta * omega, omega ** 2]))
    pairs = [p for p in poles if abs(p.imag) > 1e-12]
    if not pairs:
        return 1.0 if all(p.real < 0 for p in poles) else -1.0
    return float(min(-p.real / abs(p) for p in pairs))


class CalibrateParams(Params):
    """`profiler calibrate` (profiler.tools.calibration): where it holds, when its neutral-position
    estimate has converged, when it gives up."""

    depth_m: float = Field(2.0, gt=0, le=11000, description=(
        "depth to calibrate at when no --depth is given, m (mid-water in the 5 m test pool, §2)"))
    target_uncertainty_mm: float = Field(
        0.05, gt=0, description=(
            "converged once the estimate's standard uncertainty is at most this, mm (half of docs/design.md#targets' "
            "0.1 mm: the truth within about 2 sigma)"))
    min_window_s: float = Field(20.0, gt=0, description="the estimate uses at least this much of the hold, s")
    window_step_s: float = Field(5.0, gt=0, description=(
        "the windows tried start this far apart from the hold's start, s"))
    evaluate_every_s: float = Field(1.0, gt=0, description="the estimate is recomputed this often while holding, s")
    hold_timeout_s: float = Field(300.0, gt=0, le=86400, description=(
        "no convergence after this long holding a depth: exit 4, s (docs/design.md#targets: 120 s)"))
    dive_timeout_s: float = Field(300.0, gt=0, le=86400, description="the dive to each depth aborts after this long, s")
    surface_timeout_s: float = Field(300.0, gt=0, le=7200, description="timeout of the final surface segment, s")
    hold_tolerance_m: float = Field(0.1, gt=0, le=10, description=(
        "the float holds the depth while its estimated depth is this close to the target, m (the ±5 % band at 2 m)"))
    hold_lost_s: float = Field(10.0, gt=0, le=3600, description=(
        "further off than hold_tolerance_m for this long: it cannot hold, exit 4, s"))
    body_model_uncertainty: float = Field(
        0.3, ge=0, description=(
            "relative uncertainty of the believed body model's inertia tau_b / K_b (eq. 10; the ±30 % model error of "
            "docs/design.md#targets)"))
    hover_damping_fraction: float = Field(
        0.5, ge=0, le=1, description=(
            "share of eq. 10's linear damping a hovering float has: between 0 (quadratic drag, "
            "docs/design.md#two-caveats-of-the-model) and 1 (eq. 10); the rest is counted as uncertainty"))


class Safety(Params):
    """Thresholds of the safety supervisor (profiler.brain.supervisor); docs/faults.md."""

    frozen_after_s: float = Field(0.5, gt=0, le=60, description=(
        "a noisy reading unchanged this long is frozen, s (2 mm noise on a 2 mm step: 25 equal samples happen about "
        "once in 1e10)"))
    depth_range_margin_m: float = Field(1.0, gt=0, le=100, description=(
        "a depth reading above the surface by more than this is out of range, m"))
    piston_range_margin_mm: float = Field(3.0, gt=0, le=50, description=(
        "a piston reading this far outside the travel is out of range, mm"))
    stall_window_s: float = Field(1.0, gt=0, le=60, description="command-versus-motion check window, s")
    stall_min_move_mm: float = Field(2.0, gt=0, description=(
        "checked only when the actuator model moved the piston at least this much in the window, mm"))
    stall_fraction: float = Field(0.2, gt=0, lt=1, description=(
        "a piston that moved less than this share of what was asked is stalled"))
    neutral_window_s: float = Field(60.0, gt=0, le=3600, description=(
        "the neutral estimate's rate is measured over this, s (while holding)"))
    max_neutral_rate_mm_per_min: float = Field(2.0, gt=0, description=(
        "abort when the neutral estimate moves faster while holding, mm/min (docs/faults.md: a 0.5 mm/min leak is "
        "followed)"))
    neutral_margin_mm: float = Field(1.0, ge=0, description=(
        "abort and drop the weight when the neutral position is this close to the high stop, mm"))
    not_rising_after_s: float = Field(30.0, gt=0, le=600, description=(
        "at full buoyancy (surfacing, or after an abort), drop the weight if the depth readings do not show the float"
        " rising by then, s"))
    rising_speed_m_s: float = Field(0.01, gt=0, le=1, description="... rising means faster upward than this, m/s")
    rising_window_s: float = Field(10.0, gt=0, le=600, description=(
        "... over this window of depth readings (the change of their median between its halves), s"))
    ascent_timeout_s: float = Field(90.0, gt=0, le=86400, description=(
        "at full buoyancy, drop the weight when no surfacing can be confirmed by then (readings missing or frozen: a "
        "float that cannot be seen rising is let go in bounded time), s; at most 0.8 surface_timeout_s, so that it "
        "goes before the run gives up"))


class FloatConfig(Params):
    """What the brain believes (`--config FLOAT.yaml`); every key optional."""

    model: Literal["identified", "physical"] = Field("identified", description="model the parameters describe")
    actuator: ActuatorParams = ActuatorParams()
    body: BodyParams = BodyParams()
    sensors: SensorParams = SensorParams()
    neutral_offset_mm: float = Field(0.0, description=(
        "believed x_n at the surface before calibration, mm (the paper assumes 0)"))
    neutral_drift_mm_per_m: float = Field(0.0, description="believed d x_n / dz, mm/m")
    estimation: Estimation = Estimation()
    tracking: Tracking = Tracking()
    learning: LearningParams = Field(LearningParams(), description=(
        "what the brain learns of its float in flight (profiler.brain.learning)"))
    safety: Safety = Safety()
    paper: PaperGains = PaperGains()
    limits: Limits = Limits()
    settle: Settle = Settle()
    surface_threshold_m: float = Field(0.2, gt=0, le=10, description=(
        "at the surface when shallower, m (docs/missions.md)"))
    surface_duration_s: float = Field(10.0, ge=0, le=600, description="... for this long, s (docs/missions.md)")
    water_density_kg_m3: float = Field(997.0, gt=900, lt=1100, description=(
        "turns pressure into depth, kg/m³ (997: fresh water, the pool; about 1025 at sea)"))
    dive_timeout_s: float = Field(600.0, gt=0, le=86400, description="timeout of a dive that gives none, s")
    surface_timeout_s: float = Field(600.0, gt=0, le=7200, description=(
        "timeout of a surface segment that gives none, s"))
    link_timeout_s: float = Field(0.2, gt=0, le=10, description=(
        "abort after no depth reading for this long, s (docs/design.md#safety: a few ticks)"))
    calibration: str | None = Field(None, description="calibration file, relative to this file")
    calibrate: CalibrateParams = Field(CalibrateParams(), description=(
        "profiler calibrate's settings (profiler.tools.calibration)"))
    serial: SerialParams = Field(SerialParams(), description=(
        "the serial link and the I/O board's calibration (profiler run --hal serial)"))
    link: LinkLimits = Field(LinkLimits(), description=(
        "when the serial link cannot be trusted: abort (profiler.brain.link)"))


def load_config(path: str | Path | None) -> tuple[FloatConfig, str]:
    """The float configuration at `path` (the paper's float when None), and its text."""
    if path is None:
        return FloatConfig(), ""
    return parse_config(yamlfile.load(path))


def parse_config(doc: yamlfile.Document) -> tuple[FloatConfig, str]:
    """A float configuration from parsed YAML (a file, or the float.yaml embedded in a log)."""
    if doc.data is None or doc.data == {}:
        return FloatConfig(), doc.text
    if not isinstance(doc.data, dict):
        raise InputError(doc.problem((), "a float configuration must be a mapping of keys"))
    return yamlfile.validate(FloatConfig, doc), doc.text
