"""Mission files (docs/missions.md): a name, an optional controller, limits and segments.

Loading validates everything before anything moves: unknown or duplicate keys, wrong types,
negative, infinite or impossible values (a depth beyond max_depth_m), each reported with the
line and column of the offending key. `repeat` blocks are unrolled here, so the executive and
the log see one flat list of segments.
"""
from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Union

from pydantic import Field, ValidationError, field_validator, model_validator

from common import yamlfile
from common.errors import InputError, Problem
from common.params import Params
from profiler.brain.config import FloatConfig, Limits


class Dive(Params):
    """Go to depth_m (down or up); done once settled; the timeout aborts."""

    depth_m: float = Field(gt=0, description="target depth, m")
    timeout_s: float | None = Field(None, gt=0, description="abort if not settled by then, s")
    speed_m_s: float | None = Field(None, gt=0, le=1.0, description="the most the float moves at on "
                                                                    "the way, m/s (it then flies as a profile)")


class Hold(Params):
    """Stay at depth_m (default: the previous target, else where the float is) for duration_s."""

    depth_m: float | None = Field(None, gt=0, description="depth to hold, m")
    duration_s: float = Field(gt=0, description="from the segment's start, s")


class Profile(Params):
    """Move the reference from the current target to to_depth_m at speed_m_s, then settle."""

    to_depth_m: float = Field(ge=0, description="end depth, m; 0: up to the surface, then surface")
    speed_m_s: float = Field(gt=0, le=1.0, description="vertical speed of the reference, m/s")
    timeout_s: float | None = Field(None, gt=0, description="default 1.5 |dz| / speed + 60 s")


class Surface(Params):
    """Full buoyancy until the depth stays under the surface threshold."""

    timeout_s: float | None = Field(None, gt=0, description="abort if not surfaced by then, s")
    hold_s: float = Field(0.0, ge=0, description="then stay at the surface at full buoyancy this long, s")


class ActuatorStep(Params):
    """Experiment 1 of §3.2, one trial (the actuator model, eq. 9): the inner loop moves the
    piston to start_mm, then 0 V for rest_s, then voltage_v open loop until the piston has
    travelled travel_mm (or is end_margin_mm from an end stop), then 0 V for tail_s."""

    voltage_v: float = Field(description="open-loop step voltage, V, not 0, within actuator.max_voltage_v "
                                         "(§3.2: ±2.5, ±5, ±7.5, ±10 V)")
    start_mm: float | None = Field(None, description="piston position to start from, mm; default -20 mm "
                                                     "for a positive voltage, +20 mm for a negative one (§3.2)")
    travel_mm: float = Field(40.0, gt=0, description="voltage back to 0 after this much travel, mm "
                                                     "(§3.2: about 40 mm)")
    rest_s: float = Field(2.0, gt=0, description="at rest at 0 V before the step, s (recorded: the "
                                                 "start position the fit starts from)")
    tail_s: float = Field(2.0, gt=0, description="recorded at 0 V after the step, s")
    end_margin_mm: float = Field(1.0, ge=0, description="the voltage is cut this close to an end stop, mm")
    timeout_s: float | None = Field(None, gt=0, description="abort if not done by then, s; default "
                                                            "3 times the expected duration + 30 s")

    @field_validator("voltage_v")
    @classmethod
    def _not_zero(cls, value: float) -> float:
        if value == 0.0:
            raise ValueError("voltage_v must not be 0: a step needs a voltage")
        return value

    @property
    def start_position_mm(self) -> float:
        """start_mm, or the paper's -20 mm (positive voltage) / +20 mm (negative)."""
        return self.start_mm if self.start_mm is not None else -math.copysign(20.0, self.voltage_v)


class PistonStep(Params):
    """Experiment 2 of §3.2, one trial (the body model, eq. 10): the inner loop alone (no depth
    loop) holds the piston at from_mm for rest_s, then at from_mm + step_mm until the float is
    deeper than stop_depth_m, shallower than surface_stop_m, or duration_s has passed."""

    step_mm: float = Field(description="piston step, mm, not 0 (§3.2: 0 -> ±9, ±13, ±17, ±21 mm); "
                                       "positive: out, the float rises")
    from_mm: float | None = Field(None, description="piston position before the step, mm; default "
                                                    "the neutral position the brain believes at the "
                                                    "segment's start (§3.2: the central position)")
    stop_depth_m: float = Field(gt=0, description="a sinking trial ends deeper than this, m (keep it "
                                                  "off the bottom: §3.2 recorded until the bottom)")
    surface_stop_m: float = Field(0.3, gt=0, description="a rising trial ends shallower than this, m "
                                                         "(§3.2: until the surface)")
    rest_s: float = Field(2.0, gt=0, description="piston held at from_mm before the step, s (recorded)")
    duration_s: float = Field(120.0, gt=0, description="the trial ends after this long at the most, s")

    @field_validator("step_mm")
    @classmethod
    def _not_zero(cls, value: float) -> float:
        if value == 0.0:
            raise ValueError("step_mm must not be 0: a step needs a size")
        return value

    @model_validator(mode="after")
    def _stops_ordered(self) -> "PistonStep":
        if not self.surface_stop_m < self.stop_depth_m:
            raise ValueError(f"surface_stop_m {self.surface_stop_m:g} m must be shallower than "
                             f"stop_depth_m {self.stop_depth_m:g} m")
        return self


SegmentSpec = Union[Dive, Hold, Profile, Surface, ActuatorStep, PistonStep]
KINDS: dict[str, type[Params]] = {"dive": Dive, "hold": Hold, "profile": Profile, "surface": Surface,
                                  "actuator_step": ActuatorStep, "piston_step": PistonStep}
EXPERIMENT_KINDS = ("actuator_step", "piston_step")


class MissionLimits(Params):
    """The mission's own limits; a key not given is the float configuration's (`limits:`)."""

    max_depth_m: float | None = Field(None, gt=0, le=11000, description=(
        "abort deeper than this, m; null: the float configuration's limits.max_depth_m"))
    max_duration_s: float | None = Field(None, gt=0, le=3e6, description=(
        "abort after this long, s; null: the float configuration's limits.max_duration_s"))


class MissionHead(Params):
    """The mission's keys other than its segments."""

    name: str = Field(min_length=1, max_length=100, pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$",
                      description="used in log file names: letters, digits, . _ -")
    controller: Literal["tracking", "pi", "pid"] | None = Field(
        None, description="tracking: the project's (the default); pi, pid: the paper's (Table 1)")
    limits: MissionLimits = MissionLimits()
    # checked segment by segment (_segments), so that every segment's problems are reported
    segments: Any = Field(json_schema_extra={"doc_type": "list"}, description=(
        "the segments, flown in order: each one segment kind or a repeat block (below)"))


@dataclass(frozen=True)
class Segment:
    """One unrolled segment: its kind, parameters and where it is written."""

    index: int
    kind: Literal["dive", "hold", "profile", "surface", "actuator_step", "piston_step"]
    spec: SegmentSpec
    line: int | None

    def describe(self) -> str:
        s = self.spec
        if isinstance(s, Dive):
            return f"dive to {s.depth_m:g} m"
        if isinstance(s, Hold):
            at = f" at {s.depth_m:g} m" if s.depth_m is not None else ""
            return f"hold{at} for {s.duration_s:g} s"
        if isinstance(s, Profile):
            if s.to_depth_m == 0:
                return f"profile up to the surface at {s.speed_m_s:g} m/s"
            return f"profile to {s.to_depth_m:g} m at {s.speed_m_s:g} m/s"
        if isinstance(s, ActuatorStep):
            return f"actuator step {s.voltage_v:+g} V from {s.start_position_mm:+g} mm"
        if isinstance(s, PistonStep):
            return f"piston step {s.step_mm:+g} mm"
        if isinstance(s, Surface) and s.hold_s:
            return f"surface, stay {s.hold_s:g} s"
        return "surface"


@dataclass(frozen=True)
class Mission:
    name: str
    controller: Literal["tracking", "pi", "pid"] | None
    limits: Limits
    segments: tuple[Segment, ...]
    file: str
    text: str


MAX_SEGMENTS = 100_000  # an unrolled mission longer than this is a typo in a repeat count


def _segments(items: Any, loc: tuple, doc: yamlfile.Document, problems: list[Problem],
              out: list[tuple[str, SegmentSpec, tuple]]) -> None:
    if not isinstance(items, tuple) or not items:
        problems.append(doc.problem(loc, "segments must be a non-empty list"))
        return
    for i, item in enumerate(items):
        here = loc + (i,)
        if not isinstance(item, dict):
            problems.append(doc.problem(here, f"a segment must be a mapping such as "
                                              f"'dive: {{depth_m: 1.5}}', not {yamlfile.quote(item)}"))
            continue
        if "repeat" in item:
            extra = sorted(set(item) - {"repeat", "segments"}, key=str)
            for key in extra:
                problems.append(doc.problem(here + (key,), f"unknown key {yamlfile.quote(key)} in a repeat block "
                                                           "(it takes 'repeat' and 'segments')"))
            count = item["repeat"]
            if not isinstance(count, int) or isinstance(count, bool) or count < 1:
                problems.append(doc.problem(here + ("repeat",),
                                            f"repeat must be a whole number >= 1, got {yamlfile.quote(count)}"))
                continue
            if "segments" not in item:
                problems.append(doc.problem(here, "a repeat block needs 'segments'"))
                continue
            block: list[tuple[str, SegmentSpec, tuple]] = []
            _segments(item["segments"], here + ("segments",), doc, problems, block)
            if len(out) + count * len(block) > MAX_SEGMENTS:
                problems.append(doc.problem(here + ("repeat",), f"repeat {count} unrolls to more than "
                                                                f"{MAX_SEGMENTS} segments"))
                continue
            out.extend(block * count)
            continue
        if len(item) != 1:
            problems.append(doc.problem(here, f"a segment has exactly one kind "
                                              f"({', '.join(KINDS)}), got {', '.join(map(str, item))}"))
            continue
        (kind, body), = item.items()
        if kind not in KINDS:
            problems.append(doc.problem(here + (kind,), f"unknown segment {yamlfile.quote(kind)} "
                                                        f"(one of {', '.join(KINDS)}, repeat)"))
            continue
        body = {} if body is None else body
        if not isinstance(body, dict):
            problems.append(doc.problem(here + (kind,), f"{kind} takes a mapping of parameters, "
                                                        f"got {yamlfile.quote(body)}"))
            continue
        try:
            spec = KINDS[kind].model_validate(body)
        except ValidationError as e:
            problems.extend(_suggest(yamlfile.problems_from(e, doc, here + (kind,)), KINDS[kind]))
            continue
        if isinstance(spec, Dive) and spec.speed_m_s is not None:
            # a dive at a limited speed is a profile: the reference moves at that speed
            out.append(("profile", Profile(to_depth_m=spec.depth_m, speed_m_s=spec.speed_m_s,
                                           timeout_s=spec.timeout_s), here + (kind,)))
        else:
            out.append((kind, spec, here + (kind,)))


def _suggest(problems: list[Problem], model: type[Params]) -> list[Problem]:
    """An unknown key's problem with the nearest known key: "did you mean"."""
    out = []
    for p in problems:
        m = _UNKNOWN.match(p.message)
        if m:
            close = difflib.get_close_matches(m.group(1), list(model.model_fields), n=1, cutoff=0.6)
            known = ", ".join(model.model_fields)
            hint = f": did you mean {close[0]!r}?" if close else f" (known: {known})"
            p = Problem(p.message + hint, p.file, p.line, p.column)
        out.append(p)
    return out


_UNKNOWN = re.compile(r"^unknown key '([^']*)'$")


def _experiment_problems(kind: str, spec: ActuatorStep | PistonStep, loc: tuple,
                         doc: yamlfile.Document, config: FloatConfig) -> list[Problem]:
    """An experiment must stay inside the float's voltage and piston travel."""
    act = config.actuator
    lo, hi = act.travel_mm
    out: list[Problem] = []
    if isinstance(spec, ActuatorStep):
        if abs(spec.voltage_v) > act.max_voltage_v:
            out.append(doc.problem(loc + ("voltage_v",), f"{kind}.voltage_v: {spec.voltage_v:g} V is beyond "
                                                         f"max_voltage_v {act.max_voltage_v:g} V"))
        start = spec.start_position_mm
        end = start + math.copysign(spec.travel_mm, spec.voltage_v)
        if not lo <= start <= hi:
            out.append(doc.problem(loc + ("start_mm",) if spec.start_mm is not None else loc,
                                   f"{kind}: start {start:+g} mm is outside the travel [{lo:g}, {hi:g}] mm"))
        elif not lo <= end <= hi:
            out.append(doc.problem(loc + ("travel_mm",) if "travel_mm" in spec.model_fields_set else loc,
                                   f"{kind}: {spec.travel_mm:g} mm of travel from {start:+g} mm would end at "
                                   f"{end:+g} mm, beyond the end stop (travel [{lo:g}, {hi:g}] mm)"))
    else:
        if spec.from_mm is not None and not lo <= spec.from_mm <= hi:
            out.append(doc.problem(loc + ("from_mm",), f"{kind}.from_mm: {spec.from_mm:+g} mm is outside "
                                                       f"the travel [{lo:g}, {hi:g}] mm"))
        elif spec.from_mm is not None and not lo <= spec.from_mm + spec.step_mm <= hi:
            out.append(doc.problem(loc + ("step_mm",), f"{kind}: {spec.from_mm:+g} mm {spec.step_mm:+g} mm "
                                                       f"is outside the travel [{lo:g}, {hi:g}] mm"))
        elif abs(spec.step_mm) >= hi - lo:
            out.append(doc.problem(loc + ("step_mm",), f"{kind}.step_mm: {spec.step_mm:+g} mm is more than "
                                                       f"the whole travel [{lo:g}, {hi:g}] mm"))
    return out


def _limits_alone(doc: yamlfile.Document) -> MissionLimits:
    """The mission's own limits when the rest of its head is wrong, to check depths anyway."""
    try:
        return MissionLimits.model_validate(doc.data.get("limits") or {})
    except ValidationError:
        return MissionLimits()


def parse_mission(doc: yamlfile.Document, config: FloatConfig) -> Mission:
    """Validate a parsed mission file against the float configuration."""
    if not isinstance(doc.data, dict):
        raise InputError(doc.problem((), "a mission must be a mapping with name and segments"))
    problems: list[Problem] = []
    head = _head(doc, problems)
    flat: list[tuple[str, SegmentSpec, tuple]] = []
    if "segments" in doc.data:
        _segments(doc.data["segments"], ("segments",), doc, problems, flat)
    own = head.limits if head else _limits_alone(doc)
    limits = Limits(max_depth_m=own.max_depth_m or config.limits.max_depth_m,
                    max_duration_s=own.max_duration_s or config.limits.max_duration_s)
    problems += _segment_problems(flat, limits, doc, config)
    if problems:
        raise InputError(problems)
    segments = tuple(Segment(i, kind, spec, doc.place(loc)[0])  # type: ignore[arg-type]
                     for i, (kind, spec, loc) in enumerate(flat))
    assert head is not None
    return Mission(head.name, head.controller, limits, segments, doc.file, doc.text)


def _head(doc: yamlfile.Document, problems: list[Problem]) -> MissionHead | None:
    """The mission's keys other than its segments; None, with its problems added to
    `problems`, when they are wrong (the segments are checked all the same)."""
    try:
        return yamlfile.validate(MissionHead, doc)
    except InputError as e:  # report the segments' problems too, all in one go
        for p in e.problems:
            place = next((loc for loc, where in doc.keys.items()
                          if where == (p.line, p.column) and len(loc) == 2 and loc[0] == "limits"), None)
            problems.extend(_suggest([p], MissionLimits if place else MissionHead))
        return None


def _segment_problems(flat: list[tuple[str, SegmentSpec, tuple]], limits: Limits, doc: yamlfile.Document,
                      config: FloatConfig) -> list[Problem]:
    """The segments' depths beyond max_depth_m and experiments beyond the float's reach, each
    written segment once (a repeated block's segment is the same line)."""
    out: list[Problem] = []
    seen: set[tuple] = set()
    for kind, spec, loc in flat:
        if loc in seen:
            continue
        seen.add(loc)
        for key in ("depth_m", "to_depth_m", "stop_depth_m"):
            depth = getattr(spec, key, None)
            if depth is not None and depth > limits.max_depth_m:
                out.append(doc.problem(loc + (key,), f"{kind}.{key}: {depth:g} m is beyond "
                                                     f"max_depth_m {limits.max_depth_m:g} m"))
        if isinstance(spec, (ActuatorStep, PistonStep)):
            out.extend(_experiment_problems(kind, spec, loc, doc, config))
    return out


def load_mission(path: str | Path, config: FloatConfig) -> Mission:
    """Read and validate a mission file; InputError lists every problem with its place."""
    return parse_mission(yamlfile.load(path), config)


def planned_moves(mission: Mission) -> list[tuple[float, float, float | None]]:
    """The moves from rest a mission makes, as (start m, target m, speed m/s or None): a dive,
    a hold at a new depth, a profile; from the previous target, or the surface."""
    moves, previous = [], 0.0
    for seg in mission.segments:
        spec = seg.spec
        target = getattr(spec, "depth_m", None) if seg.kind in ("dive", "hold") else \
            getattr(spec, "to_depth_m", None) if seg.kind == "profile" else None
        speed = getattr(spec, "speed_m_s", None) if seg.kind == "profile" else None
        if seg.kind == "surface":
            previous = 0.0
        elif target is not None:
            if target != previous:
                moves.append((previous, target, speed))
            previous = target
    return moves
