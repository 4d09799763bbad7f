"""Pre-flight checks: will this mission, on this float, with this calibration, succeed?

Before anything moves, the inputs are cross-checked against each other: the neutral position
must be one the piston can reach with room to sink and to rise, every depth must be inside
the limits and the water, and each segment's expected duration (from the trajectory planner,
profiler.brain.trajectory, on the believed model) must fit its timeout and the whole mission its
max_duration_s. `check` raises InputError with every problem and its place; it returns the
FlightPlan that `describe` prints. The checks of the hardware itself (handshake, readings,
a bench move) are profiler.tools.bench's.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

from common import yamlfile
from common.errors import InputError, Problem
from common.model_params import ActuatorParams, BodyParams
from profiler.tools.calibration import CalibrationFile, apply_calibration
from profiler.brain.config import FloatConfig, Tracking
from profiler.brain.mission import ActuatorStep, Dive, Hold, Mission, PistonStep, Profile, Segment, SegmentSpec, Surface
from profiler.brain.model import LinearModel
from profiler.brain.trajectory import PlanLimits, fastest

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
    (profiler.brain.tracking); None when no move fits."""
    lo, hi = actuator.travel_mm
    reserve = min(tracking.plan_travel_reserve_mm, 0.25 * (hi - lo))
    limits = PlanLimits(tracking.plan_voltage_fraction * actuator.max_voltage_v, (lo + reserve, hi - reserve),
                        speed, no_overshoot=abs(target_m - z0) > 0.1)
    model = LinearModel(actuator, body, neutral_mm, drift)
    fastest_m_s = body.gain_m_per_s_per_mm * 0.25 * (hi - lo)
    if speed is not None:
        fastest_m_s = min(fastest_m_s, speed)
    guess_s = abs(target_m - z0) / fastest_m_s + 0.5 * body.time_constant_s
    step = max(1, round(max(tracking.plan_step_s, guess_s / tracking.plan_steps) / dt_s)) * dt_s
    start = model.rest(z0)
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


def _at(mission: Mission, seg: Segment, message: str) -> Problem:
    """A problem of one segment, at its line."""
    return Problem(f"segment {seg.index} ({seg.describe()}): {message}", mission.file, seg.line)


def _bottom_problem(spec: SegmentSpec, bottom_m: float, band: float, margins: Margins, source: str) -> str | None:
    """What is wrong with a segment's depth in water `bottom_m` deep, or None."""
    clear_m = bottom_m - margins.bottom_clearance_m
    if isinstance(spec, (Dive, Profile)):
        depth = spec.depth_m if isinstance(spec, Dive) else spec.to_depth_m
        if depth * (1 + band) > clear_m:
            return (f"{depth:g} m is too close to the bottom at {bottom_m:g} m ({source}): the float must settle "
                    f"within ±{band * 100:g} % of it; it would rest on the bottom and time out")
    elif isinstance(spec, Hold) and spec.depth_m is not None and spec.depth_m > clear_m:
        return f"{spec.depth_m:g} m is at or below the bottom at {bottom_m:g} m ({source})"
    elif isinstance(spec, PistonStep) and spec.stop_depth_m >= bottom_m:
        return (f"stop_depth_m {spec.stop_depth_m:g} m is at or below the bottom at {bottom_m:g} m ({source}): "
                "the trial would never end")
    return None


def _bottom_problems(inp: Inputs, config: FloatConfig, margins: Margins) -> list[Problem]:
    """Every target too close to the bottom, once per line of the mission file."""
    if inp.water_depth_m is None:
        return []
    out: list[Problem] = []
    seen: set[int | None] = set()
    for seg in inp.mission.segments:
        if seg.line in seen:
            continue
        message = _bottom_problem(seg.spec, inp.water_depth_m, config.settle.band_fraction, margins,
                                  inp.water_source)
        if message is not None:
            seen.add(seg.line)
            out.append(_at(inp.mission, seg, message))
    return out


class _Timeline:
    """The mission flown on the believed float, segment by segment: where the float is (its
    depth and piston position) and how long each segment is expected to take."""

    def __init__(self, config: FloatConfig, controller: str, margins: Margins):
        self.config = config
        self.factor = margins.tracking_time_factor if controller == "tracking" else margins.paper_time_factor
        self.neutral0, self.drift = config.neutral_offset_mm, config.neutral_drift_mm_per_m
        self.depth = 0.0
        self.x = self.neutral0

    def fly(self, spec: SegmentSpec) -> tuple[float, float | None, str | None]:
        """The segment's expected duration, its timeout and what makes it impossible (or None);
        the float is then where the segment leaves it."""
        if isinstance(spec, (Dive, Profile)):
            return self._move(spec)
        if isinstance(spec, Hold):
            if spec.depth_m is not None:
                self.depth, self.x = spec.depth_m, self.neutral0 + self.drift * spec.depth_m
            return spec.duration_s, None, None
        if isinstance(spec, Surface):
            return self._surface(), spec.timeout_s or self.config.surface_timeout_s, None
        if isinstance(spec, ActuatorStep):
            return self._actuator_step(spec), spec.timeout_s, None
        assert isinstance(spec, PistonStep)
        return self._piston_step(spec), None, None

    def _planned(self, z0: float, target: float, speed: float | None) -> float | None:
        if abs(target - z0) < 1e-9:
            return 0.0
        c = self.config
        return _planned_s(c.actuator, c.body, c.tracking, c.sensors.dt_s, self.neutral0, self.drift, z0, target, speed)

    def _move(self, spec: Dive | Profile) -> tuple[float, float | None, str | None]:
        target = spec.depth_m if isinstance(spec, Dive) else spec.to_depth_m
        if isinstance(spec, Profile):
            # a profile's reference moves at its speed, which every controller follows
            t = self._planned(self.depth, target, spec.speed_m_s)
        else:
            t = self._planned(self.depth, target, None)
            t = None if t is None else self.factor * t
        trouble = None
        if t is None:
            trouble = f"the planner finds no move from {self.depth:g} m to {target:g} m with this float's actuator"
            t = 0.0
        if isinstance(spec, Profile):
            t = max(t, abs(target - self.depth) / spec.speed_m_s)
            timeout = spec.timeout_s or 1.5 * abs(target - self.depth) / spec.speed_m_s + 60.0
        else:
            timeout = spec.timeout_s or self.config.dive_timeout_s
        self.depth, self.x = target, self.neutral0 + self.drift * target
        return t + self.config.settle.duration_s, timeout, trouble

    def _surface(self) -> float:
        c, hi = self.config, self.config.actuator.travel_mm[1]
        rise_mm = hi - (self.neutral0 + self.drift * self.depth)
        piston_s = max(0.0, hi - self.x) / c.actuator.max_speed_mm_s
        climb = max(0.0, self.depth - c.surface_threshold_m)
        rise_s = climb / (c.body.gain_m_per_s_per_mm * rise_mm) + c.body.time_constant_s \
            if climb > 0 and rise_mm > 0 else 0.0
        self.depth, self.x = 0.0, hi
        return piston_s + rise_s + c.surface_duration_s

    def _actuator_step(self, spec: ActuatorStep) -> float:
        act = self.config.actuator
        start = spec.start_position_mm
        expected = (abs(start - self.x) / act.max_speed_mm_s + spec.rest_s
                    + spec.travel_mm / (act.gain_mm_per_s_per_v * abs(spec.voltage_v)) + spec.tail_s)
        self.x = start + math.copysign(spec.travel_mm, spec.voltage_v)
        return expected

    def _piston_step(self, spec: PistonStep) -> float:
        body = self.config.body
        speed_m_s = body.gain_m_per_s_per_mm * abs(spec.step_mm)
        end = spec.stop_depth_m if spec.step_mm < 0 else spec.surface_stop_m
        expected = spec.rest_s + min(spec.duration_s, abs(end - self.depth) / speed_m_s + body.time_constant_s)
        self.depth, self.x = end, self.neutral0 + spec.step_mm
        return expected


def _segment_plans(mission: Mission, config: FloatConfig, controller: str, margins: Margins,
                   problems: list[Problem]) -> tuple[SegmentPlan, ...]:
    """Each segment's expected duration; a segment that cannot be flown or that would outlast
    its timeout is added to `problems` (a repeated block's once)."""
    timeline = _Timeline(config, controller, margins)
    plans: list[SegmentPlan] = []
    reported: set[tuple] = set()
    for seg in mission.segments:
        expected, timeout, trouble = timeline.fly(seg.spec)
        if trouble is not None:
            problems.append(_at(mission, seg, trouble))
        key = (seg.line, round(expected, 1), timeout)
        if timeout is not None and expected > timeout and key not in reported:
            reported.add(key)
            problems.append(_at(mission, seg, f"expected to take {expected:.0f} s (the planner, controller "
                                              f"{controller}), more than its timeout of {timeout:g} s"))
        plans.append(SegmentPlan(seg.index, seg.describe(), expected, timeout, seg.line))
    return tuple(plans)


def _duration_problem(inp: Inputs, plan: FlightPlan) -> Problem | None:
    """The mission outlasting its max_duration_s, at the key that sets it, or None."""
    limit = inp.mission.limits.max_duration_s
    if plan.expected_s <= limit:
        return None
    message = (f"max_duration_s: the mission is expected to take {plan.expected_s:.0f} s, more than "
               f"max_duration_s {limit:g} s")
    mdoc = _doc(inp.mission.text, inp.mission.file)
    if mdoc is not None and ("limits", "max_duration_s") in mdoc.keys:
        return mdoc.problem(("limits", "max_duration_s"), message)
    cdoc = _doc(inp.config_text, inp.config_file)
    return _place(cdoc, ("limits", "max_duration_s"), inp.config_file or inp.mission.file,
                  message + (" (the float configuration's)" if inp.config_file else " (the default)"))


def check(inp: Inputs, margins: Margins = Margins()) -> FlightPlan:
    """Every cross-check of the inputs; InputError lists each problem with its place."""
    mission = inp.mission
    config = inp.config if inp.calibration is None else apply_calibration(inp.config, inp.calibration)
    controller = mission.controller or DEFAULT_CONTROLLER
    problems = _neutral_problems(inp, max(_targets(mission), default=0.0), margins)
    if problems:
        raise InputError(problems)  # durations planned on an impossible float mean nothing
    problems += _bottom_problems(inp, config, margins)
    segments = _segment_plans(mission, config, controller, margins, problems)
    plan = FlightPlan(mission, controller, inp.config_file or "defaults", inp.calibration_source,
                      config.neutral_offset_mm, config.neutral_drift_mm_per_m, inp.water_depth_m,
                      inp.water_source, segments)
    too_long = _duration_problem(inp, plan)
    if too_long is not None:
        problems.append(too_long)
    if problems:
        raise InputError(problems)
    return plan
