"""Pre-flight checks: will this mission, on this float, with this calibration, succeed?

Before anything moves, the inputs are cross-checked against each other: the neutral position
must be one the piston can reach with room to sink and to rise, every depth must be inside
the limits and the water, and each segment's expected duration (from the trajectory planner,
profiler.trajectory, on the believed model) must fit its timeout and the whole mission its
max_duration_s. `check` raises InputError with every problem and its place; it returns the
FlightPlan that `describe` prints. The checks of the hardware itself (handshake, readings,
a bench move) are profiler.bench's.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from common import yamlfile
from common.errors import InputError, Problem
from common.model_params import ActuatorParams, BodyParams
from profiler.calibration import CalibrationFile, apply_calibration
from profiler.config import FloatConfig, Tracking
from profiler.mission import ActuatorStep, Dive, Hold, Mission, PistonStep, Profile, Surface
from profiler.trajectory import Limits, Model, fastest

DEFAULT_CONTROLLER = "tracking"  # profiler.brain's: a mission that names none flies ours


@dataclass(frozen=True)
class Margins:
    """How much room the checks ask for. Defaults with their reasons."""

    # neutral this far inside each end stop, mm: a fifth of half the travel (±25 mm) to sink and to rise on
    neutral_reserve_mm: float = 5.0
    # the paper's PI/PID take about 2.8 times the minimum time for a step (Carneiro et al. 2023, §4.2)
    paper_time_factor: float = 3.0
    tracking_time_factor: float = 1.3   # ours: within 1.3 times the planned move (the project's target)
    bottom_clearance_m: float = 0.05    # a target this close to the bottom cannot be held off it, m


@dataclass(frozen=True)
class SegmentPlan:
    index: int
    description: str
    expected_s: float
    timeout_s: float | None
    line: int | None


@dataclass(frozen=True)
class FlightPlan:
    """What the float will fly with, as checked."""

    mission: Mission
    controller: str
    config_source: str                 # the file, or "defaults"
    calibration_source: str | None
    neutral_surface_mm: float
    neutral_drift_mm_per_m: float
    water_depth_m: float | None
    water_source: str
    segments: tuple[SegmentPlan, ...]

    @property
    def expected_s(self) -> float:
        return sum(s.expected_s for s in self.segments)


def _minutes(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    return f"{m} min {s:02d} s" if m else f"{s} s"


def describe(plan: FlightPlan, config: FloatConfig) -> list[str]:
    """Lines saying what the float will fly with."""
    lim = plan.mission.limits
    act = config.actuator
    cal = (f"{plan.calibration_source}: neutral {plan.neutral_surface_mm:+.2f} mm at the surface, "
           f"drift {plan.neutral_drift_mm_per_m:+.3f} mm/m" if plan.calibration_source else
           f"none: neutral believed {plan.neutral_surface_mm:+.2f} mm at the surface "
           f"(neutral_offset_mm), drift {plan.neutral_drift_mm_per_m:+.3f} mm/m")
    water = (f"{plan.water_depth_m:g} m ({plan.water_source})" if plan.water_depth_m is not None
             else "unknown (--water-depth M checks the depths against it)")
    lines = [f"mission {plan.mission.name} ({plan.mission.file}): {len(plan.segments)} segments, "
             f"controller {plan.controller}",
             f"float configuration: {plan.config_source}",
             f"limits: max depth {lim.max_depth_m:g} m, max duration {lim.max_duration_s:g} s; "
             f"travel [{act.travel_mm[0]:g}, {act.travel_mm[1]:g}] mm, max voltage {act.max_voltage_v:g} V; "
             f"water density {config.water_density_kg_m3:g} kg/m³",
             f"calibration: {cal}",
             f"water depth: {water}"]
    shown = plan.segments if len(plan.segments) <= 30 else plan.segments[:30]
    for s in shown:
        limit = f" (timeout {s.timeout_s:g} s)" if s.timeout_s is not None else ""
        lines.append(f"  {s.index:>3}  {s.description:<36} expected {s.expected_s:7.1f} s{limit}")
    if len(plan.segments) > len(shown):
        lines.append(f"  ... and {len(plan.segments) - len(shown)} more segments")
    lines.append(f"expected duration: {_minutes(plan.expected_s)} ({plan.expected_s:.0f} s of "
                 f"max_duration_s {lim.max_duration_s:g} s)")
    return lines


@lru_cache(maxsize=512)
def _planned_s(actuator: ActuatorParams, body: BodyParams, tracking: Tracking, dt_s: float,
               neutral_mm: float, drift: float, z0: float, target_m: float,
               speed: float | None) -> float | None:
    """The planner's rest-to-rest move time, with the margins our controller plans with
    (profiler.tracking); None when no move fits."""
    lo, hi = actuator.travel_mm
    reserve = min(tracking.plan_travel_reserve_mm, 0.25 * (hi - lo))
    limits = Limits(tracking.plan_voltage_fraction * actuator.max_voltage_v, (lo + reserve, hi - reserve),
                    speed, no_overshoot=abs(target_m - z0) > 0.1)
    model = Model(actuator, body, neutral_mm, drift)
    fastest_m_s = body.gain_m_per_s_per_mm * 0.25 * (hi - lo)
    if speed is not None:
        fastest_m_s = min(fastest_m_s, speed)
    guess_s = abs(target_m - z0) / fastest_m_s + 0.5 * body.time_constant_s
    step = max(1, round(max(tracking.plan_step_s, guess_s / tracking.plan_steps) / dt_s)) * dt_s
    start = np.array([0.0, model.neutral_at(z0), 0.0, z0])
    plan = fastest(model, start, target_m, limits, dt_s=step, max_duration_s=4 * guess_s + 60)
    return None if plan is None else plan.duration_s


@dataclass(frozen=True)
class Inputs:
    """Everything the checks look at; places come from the files' texts."""

    mission: Mission
    config: FloatConfig
    config_file: str | None = None
    config_text: str = ""
    calibration: CalibrationFile | None = None
    calibration_source: str | None = None
    calibration_text: str = ""
    water_depth_m: float | None = None
    water_source: str = ""
    water_place: Problem | None = None  # where the water depth was given, for messages


def _doc(text: str, file: str | None) -> yamlfile.Document | None:
    if not file or not text:
        return None
    try:
        return yamlfile.parse(text, file)
    except InputError:
        return None


def _place(doc: yamlfile.Document | None, loc: tuple, file: str | None, message: str) -> Problem:
    if doc is not None and (tuple(loc) in doc.keys):
        return doc.problem(loc, message)
    return Problem(message, file)


def _neutral_problems(inp: Inputs, deepest_m: float, margins: Margins) -> list[Problem]:
    cfg = inp.config
    lo, hi = cfg.actuator.travel_mm
    r = min(margins.neutral_reserve_mm, 0.25 * (hi - lo))
    low, high = lo + r, hi - r
    reach = (f"the piston's travel is [{lo:g}, {hi:g}] mm and keeps {r:g} mm on each side to sink "
             f"and rise on: neutral must be within [{low:g}, {high:g}] mm")

    def outside(x: float) -> str | None:
        if x > high:
            return "the float would be too heavy to rise: it aborts at once and drops its weight"
        if x < low:
            return ("the brain would keep the piston at its inner stop: a float that is not this light "
                    "sinks to the bottom, one that is cannot dive")
        return None

    out: list[Problem] = []
    if inp.calibration is not None:
        cal = inp.calibration
        doc = _doc(inp.calibration_text, inp.calibration_source)
        why = outside(cal.neutral_piston_mm)
        if why:
            return [_place(doc, ("neutral_piston_mm",), inp.calibration_source,
                           f"neutral_piston_mm: {cal.neutral_piston_mm:g} mm is out of the piston's reach: "
                           f"{reach}; {why}")]
        for z in (0.0, deepest_m):
            x = cal.neutral_at(z)
            why = outside(x)
            if why:
                out.append(_place(doc, ("neutral_drift_mm_per_m",), inp.calibration_source,
                                  f"neutral_drift_mm_per_m: {cal.neutral_drift_mm_per_m:g} mm/m puts the neutral "
                                  f"position at {x:+.2f} mm at {z:g} m: {reach}; {why}"))
                break
        return out
    doc = _doc(inp.config_text, inp.config_file)
    why = outside(cfg.neutral_offset_mm)
    if why:
        return [_place(doc, ("neutral_offset_mm",), inp.config_file,
                       f"neutral_offset_mm: {cfg.neutral_offset_mm:g} mm is out of the piston's reach: {reach}; {why}")]
    x = cfg.neutral_offset_mm + cfg.neutral_drift_mm_per_m * deepest_m
    why = outside(x)
    if why:
        out.append(_place(doc, ("neutral_drift_mm_per_m",), inp.config_file,
                          f"neutral_drift_mm_per_m: {cfg.neutral_drift_mm_per_m:g} mm/m puts the neutral position "
                          f"at {x:+.2f} mm at {deepest_m:g} m: {reach}; {why}"))
    return out


def _targets(mission: Mission) -> list[float]:
    out = []
    for seg in mission.segments:
        s = seg.spec
        for key in ("depth_m", "to_depth_m", "stop_depth_m"):
            v = getattr(s, key, None)
            if v is not None:
                out.append(v)
    return out


def check(inp: Inputs, margins: Margins = Margins()) -> FlightPlan:
    """Every cross-check of the inputs; InputError lists each problem with its place."""
    mission = inp.mission
    config = inp.config if inp.calibration is None else apply_calibration(inp.config, inp.calibration)
    controller = mission.controller or DEFAULT_CONTROLLER
    targets = _targets(mission)
    deepest = max(targets, default=0.0)
    problems = _neutral_problems(inp, deepest, margins)
    if problems:
        raise InputError(problems)  # durations planned on an impossible float mean nothing
    mdoc = _doc(mission.text, mission.file)

    def at(seg, message: str) -> Problem:
        return Problem(f"segment {seg.index} ({seg.describe()}): {message}", mission.file, seg.line)

    bottom = inp.water_depth_m
    band = config.settle.band_fraction
    seen: set[int] = set()
    if bottom is not None:
        for seg in mission.segments:
            if seg.line in seen:
                continue
            s = seg.spec
            if isinstance(s, (Dive, Profile)):
                depth = s.depth_m if isinstance(s, Dive) else s.to_depth_m
                if depth * (1 + band) > bottom - margins.bottom_clearance_m:
                    seen.add(seg.line)
                    problems.append(at(seg, f"{depth:g} m is too close to the bottom at {bottom:g} m "
                                            f"({inp.water_source}): the float must settle within ±{band * 100:g} % "
                                            f"of it; it would rest on the bottom and time out"))
            elif isinstance(s, Hold) and s.depth_m is not None and s.depth_m > bottom - margins.bottom_clearance_m:
                seen.add(seg.line)
                problems.append(at(seg, f"{s.depth_m:g} m is at or below the bottom at {bottom:g} m "
                                        f"({inp.water_source})"))
            elif isinstance(s, PistonStep) and s.stop_depth_m >= bottom:
                seen.add(seg.line)
                problems.append(at(seg, f"stop_depth_m {s.stop_depth_m:g} m is at or below the bottom at "
                                        f"{bottom:g} m ({inp.water_source}): the trial would never end"))

    act, body = config.actuator, config.body
    lo, hi = act.travel_mm
    factor = margins.tracking_time_factor if controller == "tracking" else margins.paper_time_factor
    neutral0, drift = config.neutral_offset_mm, config.neutral_drift_mm_per_m
    settle_s = config.settle.duration_s

    def _planned(z0: float, target: float, speed: float | None) -> float | None:
        if abs(target - z0) < 1e-9:
            return 0.0
        return _planned_s(act, body, config.tracking, config.sensors.dt_s, neutral0, drift, z0, target, speed)

    def move_s(z0: float, target: float, speed: float | None) -> float | None:
        t = _planned(z0, target, speed)
        return None if t is None else factor * t

    plans: list[SegmentPlan] = []
    depth = 0.0
    x = neutral0
    reported: set[tuple] = set()
    for seg in mission.segments:
        s = seg.spec
        timeout: float | None = None
        if isinstance(s, (Dive, Profile)):
            target = s.depth_m if isinstance(s, Dive) else s.to_depth_m
            speed = s.speed_m_s if isinstance(s, Profile) else None
            # a profile's reference moves at its speed, which every controller follows
            t = move_s(depth, target, speed) if speed is None else \
                (None if (p := _planned(depth, target, speed)) is None else p)
            if t is None:
                problems.append(at(seg, f"the planner finds no move from {depth:g} m to {target:g} m "
                                        f"with this float's actuator"))
                t = 0.0
            if isinstance(s, Profile):
                t = max(t, abs(target - depth) / s.speed_m_s)
                timeout = s.timeout_s or 1.5 * abs(target - depth) / s.speed_m_s + 60.0
            else:
                timeout = s.timeout_s or config.dive_timeout_s
            expected = t + settle_s
            depth, x = target, neutral0 + drift * target
        elif isinstance(s, Hold):
            expected = s.duration_s
            if s.depth_m is not None:
                depth, x = s.depth_m, neutral0 + drift * s.depth_m
        elif isinstance(s, Surface):
            rise_mm = hi - (neutral0 + drift * depth)
            piston_s = max(0.0, hi - x) / act.max_speed_mm_s
            climb = max(0.0, depth - config.surface_threshold_m)
            expected = piston_s + (climb / (body.gain_m_per_s_per_mm * rise_mm) + body.time_constant_s
                                   if climb > 0 and rise_mm > 0 else 0.0) + config.surface_duration_s
            timeout = s.timeout_s or config.surface_timeout_s
            depth, x = 0.0, hi
        elif isinstance(s, ActuatorStep):
            start = s.start_position_mm
            expected = (abs(start - x) / act.max_speed_mm_s + s.rest_s
                        + s.travel_mm / (act.gain_mm_per_s_per_v * abs(s.voltage_v)) + s.tail_s)
            timeout = s.timeout_s
            x = start + math.copysign(s.travel_mm, s.voltage_v)
        else:
            assert isinstance(s, PistonStep)
            speed_m_s = body.gain_m_per_s_per_mm * abs(s.step_mm)
            end = s.stop_depth_m if s.step_mm < 0 else s.surface_stop_m
            expected = s.rest_s + min(s.duration_s, abs(end - depth) / speed_m_s + body.time_constant_s)
            depth, x = end, neutral0 + s.step_mm
        key = (seg.line, round(expected, 1), timeout)
        if timeout is not None and expected > timeout and key not in reported:
            reported.add(key)
            problems.append(at(seg, f"expected to take {expected:.0f} s (the planner, controller {controller}), "
                                    f"more than its timeout of {timeout:g} s"))
        plans.append(SegmentPlan(seg.index, seg.describe(), expected, timeout, seg.line))
    plan = FlightPlan(mission, controller, inp.config_file or "defaults", inp.calibration_source,
                      neutral0, drift, bottom, inp.water_source, tuple(plans))
    limit = mission.limits.max_duration_s
    if plan.expected_s > limit:
        message = (f"max_duration_s: the mission is expected to take {plan.expected_s:.0f} s, more than "
                   f"max_duration_s {limit:g} s")
        if mdoc is not None and ("limits", "max_duration_s") in mdoc.keys:
            problems.append(mdoc.problem(("limits", "max_duration_s"), message))
        else:
            cdoc = _doc(inp.config_text, inp.config_file)
            problems.append(_place(cdoc, ("limits", "max_duration_s"), inp.config_file or mission.file,
                                   message + (" (the float configuration's)" if inp.config_file else " (the default)")))
    if problems:
        raise InputError(problems)
    return plan
