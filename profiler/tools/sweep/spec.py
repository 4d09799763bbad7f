"""The plant spec of a sweep, and the runs planned from it.

The plant spec (`--plants SPEC.yaml`) is a plant file (docs/model.md) in which any value may
be a distribution instead of a number:

    body.time_constant_s: {uniform: [7.07, 13.13]}       # low, high
    body.gain_m_per_s_per_mm: {loguniform: [0.011, 0.02]}  # low, high, both > 0
    neutral_offset_mm: {normal: {mean: 0, std: 1.5, min: -3, max: 3}}  # min, max optional
    sensors:
      depth_noise_m: {choice: [0.001, 0.002, 0.003]}    # one of these, equally likely
      piston_noise_mm: 0.3                                # a fixed value passes through

Dotted keys (`body.time_constant_s`) and nested mappings mean the same; a key inside a
fault (`faults: [{kind: leak, at_s: {uniform: [50, 150]}, ...}]`) may be drawn too.

Seeds: run i of sweep seed S draws each distributed key from its own stream,
`SeedSequence(S, spawn_key=(i, 0, crc32(key)))`, and its sensor noise seed is the first word
of `SeedSequence(S, spawn_key=(i, 1))`. So a run depends only on (S, i, its key's
distribution): run 42 is the same in a sweep of 100 runs and of 10000, and adding a key to a
spec leaves the other keys' draws unchanged.
"""
from __future__ import annotations

import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import ValidationError

from common import yamlfile
from common.errors import InputError, Problem
from profiler.tools.sweep.distributions import DISTRIBUTIONS

__all__ = ["Draw", "PlantSpec", "RunPlan", "check_plants", "dotted", "load_spec", "parse_spec",
           "plan_runs", "plant_yaml", "sensor_seed"]


Path_ = tuple[str | int, ...]


def dotted(path: Path_) -> str:
    """('body', 'time_constant_s') -> 'body.time_constant_s'; ('faults', 0, 'at_s') -> 'faults.0.at_s'."""
    return ".".join(str(p) for p in path)


@dataclass(frozen=True)
class _Slot:
    index: int  # into PlantSpec.draws


@dataclass(frozen=True)
class Draw:
    """One distributed key of a spec."""

    path: Path_
    distribution: Any  # one of Uniform, LogUniform, Normal, Choice
    line: int | None
    column: int | None

    @property
    def name(self) -> str:
        return dotted(self.path)

    @property
    def stream(self) -> int:
        """The key's own random stream: its spawn_key word (crc32 of the dotted name)."""
        return zlib.crc32(self.name.encode())


@dataclass(frozen=True)
class PlantSpec:
    """A parsed plant spec: the plant data with a slot at each drawn key, the draws, and where
    each plant key is written in the spec (for FILE:LINE:COLUMN errors)."""

    file: str
    text: str
    template: Any
    draws: tuple[Draw, ...]
    places: dict[Path_, tuple[int, int]]

    def fill(self, values: Sequence[Any]) -> Any:
        """The plant data with slot i replaced by values[i]."""
        def put(node: Any) -> Any:
            if isinstance(node, _Slot):
                return values[node.index]
            if isinstance(node, dict):
                return {k: put(v) for k, v in node.items()}
            if isinstance(node, tuple):
                return tuple(put(v) for v in node)
            return node
        return put(self.template)

    def draw(self, sweep_seed: int, run: int) -> tuple[Any, ...]:
        """Run `run`'s value of every distributed key (see the module's doc for the seeds)."""
        return tuple(d.distribution.draw(np.random.default_rng(
            np.random.SeedSequence(sweep_seed, spawn_key=(run, 0, d.stream)))) for d in self.draws)

    def typical(self) -> Any:
        """The plant with every distribution at its typical value (midpoint, mean, first choice)."""
        return self.fill([d.distribution.typical() for d in self.draws])

    def document(self, data: Any) -> yamlfile.Document:
        """A Document over plant paths, so that yamlfile.problems_from places a PlantConfig
        error on the spec's key that produced it."""
        return yamlfile.Document(self.file, data, self.text, keys=dict(self.places),
                                 values=dict(self.places))


def load_spec(path: str | Path) -> PlantSpec:
    """Read and parse a plant spec; InputError with FILE:LINE:COLUMN for every problem."""
    return parse_spec(yamlfile.load(path))


def parse_spec(doc: yamlfile.Document) -> PlantSpec:
    data = {} if doc.data is None else doc.data
    if not isinstance(data, dict):
        raise InputError(doc.problem((), "a plant spec must be a mapping of plant-file keys "
                                         "(docs/model.md), with distributions as values"))
    problems: list[Problem] = []
    places: dict[Path_, tuple[int, int]] = {}
    draws: list[Draw] = []

    def place(loc: tuple) -> tuple[int, int]:
        line, column = doc.place(loc)
        return (line or 1, column or 1)

    def distribution(kind: str, value: Any, loc: tuple) -> Any:
        model = DISTRIBUTIONS[kind]
        if kind == "choice":
            if not isinstance(value, tuple):
                problems.append(doc.problem(loc, "choice takes a list of values: {choice: [a, b, ...]}"))
                return None
            kwargs: Any = {"options": value}
        elif kind == "normal":
            if not isinstance(value, dict):
                problems.append(doc.problem(loc, "normal takes a mapping: {normal: {mean: M, std: S}} "
                                                 "(min and max optional)"))
                return None
            kwargs = value
        else:
            if isinstance(value, tuple) and len(value) == 2:
                kwargs = {"low": value[0], "high": value[1]}
            elif isinstance(value, dict):
                kwargs = value
            else:
                problems.append(doc.problem(loc, f"{kind} takes [low, high]: {{{kind}: [1.0, 2.0]}}"))
                return None
        try:
            return model.model_validate(kwargs)
        except ValidationError as e:  # a check across fields has no key of its own: no "file: "
            problems.extend(Problem(p.message.removeprefix("file: "), p.file, p.line, p.column)
                            for p in yamlfile.problems_from(e, doc, loc))
            return None

    def walk(value: Any, loc: tuple, path: Path_) -> Any:
        if isinstance(value, dict) and len(value) == 1 and next(iter(value)) in DISTRIBUTIONS:
            kind = next(iter(value))
            dist = distribution(kind, value[kind], loc + (kind,))
            if dist is None:
                return None
            line, column = places.get(path, place(loc))
            draws.append(Draw(path, dist, line, column))
            return _Slot(len(draws) - 1)
        if isinstance(value, dict):
            out: dict[Any, Any] = {}
            for key, item in value.items():
                parts: list[Any] = key.split(".") if isinstance(key, str) else [key]
                if any(p == "" for p in parts):
                    problems.append(doc.problem(loc + (key,), f"bad key {yamlfile.quote(key)}: "
                                                              "empty part in a dotted key"))
                    continue
                here = place(loc + (key,))
                for i in range(1, len(parts) + 1):
                    places.setdefault(path + tuple(parts[:i]), here)
                node = walk(item, loc + (key,), path + tuple(parts))
                for part in reversed(parts[1:]):
                    node = {part: node}
                merge(out, parts[0], node, path, here)
            return out
        if isinstance(value, tuple):
            for i in range(len(value)):
                places.setdefault(path + (i,), place(loc + (i,)))
            return tuple(walk(item, loc + (i,), path + (i,)) for i, item in enumerate(value))
        return value

    def merge(dst: dict, key: Any, value: Any, path: Path_, here: tuple[int, int]) -> None:
        if key not in dst:
            dst[key] = value
        elif isinstance(dst[key], dict) and isinstance(value, dict):
            for k, v in value.items():
                merge(dst[key], k, v, path + (key,), here)
        else:
            problems.append(Problem(f"{dotted(path + (key,))} is given twice", doc.file, *here))

    template = walk(data, (), ())
    if problems:
        raise InputError(problems)
    return PlantSpec(doc.file, doc.text, template, tuple(draws), places)


# --------------------------------------------------------------------------- planning

@dataclass(frozen=True)
class RunPlan:
    """What run `index` flies: its plant (plant-file data) and sensor seed."""

    index: int
    sensor_seed: int
    plant: Any
    drawn: tuple[Any, ...]  # the value of each of the spec's draws, in order


def sensor_seed(sweep_seed: int, run: int) -> int:
    """Run `run`'s sensor noise seed (`profiler simulate --seed`), a 32-bit number."""
    return int(np.random.SeedSequence(sweep_seed, spawn_key=(run, 1)).generate_state(1)[0])


def plan_runs(spec: PlantSpec, sweep_seed: int, runs: int, first: int = 0) -> list[RunPlan]:
    if sweep_seed < 0:
        raise InputError(f"--seed {sweep_seed}: must be >= 0")
    plans = []
    for i in range(first, first + runs):
        drawn = spec.draw(sweep_seed, i)
        plans.append(RunPlan(i, sensor_seed(sweep_seed, i), spec.fill(drawn), drawn))
    return plans


_TYPE_ERRORS = ("float_type", "int_type", "string_type", "bool_type", "tuple_type", "model_type",
                "literal_error", "union_tag_invalid", "model_attributes_type", "dict_type")


def _plant_problems(spec: PlantSpec, error: ValidationError, data: Any, prefix: str = "") -> list[Problem]:
    problems = yamlfile.problems_from(error, spec.document(data))
    out = []
    for p, err in zip(problems, error.errors()):
        message = p.message
        value = err.get("input")
        if err["type"] in _TYPE_ERRORS and isinstance(value, dict) and len(value) == 1:
            message += f" (a distribution is one of: {', '.join(DISTRIBUTIONS)})"
        out.append(Problem(prefix + message, p.file, p.line, p.column))
    return out


def check_plants(spec: PlantSpec, plans: Sequence[RunPlan], validate: Callable[[Any], object],
                 shown: int = 3) -> None:
    """Validate the typical plant, then every run's (`validate` raises pydantic's
    ValidationError: the simulator's PlantConfig.model_validate). InputError, at the spec's
    keys, for the first problems found; nothing is run."""
    typical = spec.typical()
    try:
        validate(typical)
    except ValidationError as e:
        raise InputError(_plant_problems(spec, e, typical)) from None
    bad: list[Problem] = []
    bad_runs = 0
    for plan in plans:
        try:
            validate(plan.plant)
        except ValidationError as e:
            bad_runs += 1
            if bad_runs <= shown:
                bad.extend(_plant_problems(spec, e, plan.plant, f"run {plan.index} draws an invalid plant: "))
    if bad:
        tail = Problem(f"{bad_runs} of {len(plans)} runs draw an invalid plant: narrow the distributions "
                       "(normal takes min and max)", spec.file)
        raise InputError(bad + [tail])


def plant_yaml(plant: Any, header: Sequence[str] = ()) -> str:
    """A plant file with every drawn float at full precision (repr), so it reads back exactly."""
    def plain(node: Any) -> Any:
        if isinstance(node, dict):
            return {k: plain(v) for k, v in node.items()}
        if isinstance(node, (tuple, list)):
            return [plain(v) for v in node]
        return node
    body = "" if plant in (None, {}) else yaml.safe_dump(plain(plant), sort_keys=False, default_flow_style=False)
    return "".join(f"# {h}\n" for h in header) + body
