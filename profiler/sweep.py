"""`profiler sweep`: one mission over many simulated plants drawn from distributions.

The plant spec (`--plants SPEC.yaml`) is a plant file (DESIGN.md §4) in which any value may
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

This module plans the runs, hands them to a per-run worker function on local processes or on
a Dask cluster, and summarises the results. It never imports the simulator: the worker (which
does) is given by the CLI (profiler.cli_sweep.run_one).
"""
from __future__ import annotations

import csv
import io
import json
import math
import multiprocessing
import re
import signal
import zlib
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
import yaml
from pydantic import Field, ValidationError, model_validator

from hal.errors import InputError, Problem
from hal.params import Params
from profiler import yamlfile
from profiler.metrics import SegmentReport

__all__ = ["Choice", "LogUniform", "NoLog", "Normal", "PlantSpec", "RunJob", "RunPlan", "RunResult",
           "SweepInputs", "Uniform", "check_plants", "failed_result", "format_summary", "load_spec",
           "parse_spec", "plan_runs", "DaskRuns", "LocalRuns", "segment_metrics", "summarise",
           "write_results"]

PERCENTILES = (5, 50, 95)
# per segment, what the summary gives percentiles of (over the runs that completed it)
SEGMENT_METRICS = ("duration_s", "settling_s", "overshoot_pct", "rms_error_m", "max_abs_error_m",
                   "final_error_m", "piston_travel_mm", "piston_travel_mm_per_min")
CSV_SEGMENT_FIELDS = ("outcome", "duration_s", "settling_s", "overshoot_pct", "rms_error_m",
                      "max_abs_error_m", "final_error_m", "piston_travel_mm")
# the worst runs kept per criterion: (metric, which segments, in words)
WORST_CRITERIA = (("settling_s", ("dive", "profile"), "longest settling time"),
                  ("overshoot_pct", ("dive", "profile"), "largest overshoot"),
                  ("rms_error_m", ("hold",), "largest holding error (RMS)"),
                  ("piston_travel_mm_per_min", ("hold",), "most piston travel while holding"))
MAX_LISTED_PER_KIND = 20  # failed and aborted runs listed (and their plant files written)


# --------------------------------------------------------------------------- distributions

class Uniform(Params):
    """`uniform: [low, high]`: every value in [low, high] equally likely."""

    name: ClassVar[str] = "uniform"
    low: float = Field(description="smallest value, in the key's unit")
    high: float = Field(description="largest value, in the key's unit; >= low")

    @model_validator(mode="after")
    def _ordered(self) -> "Uniform":
        if not self.low <= self.high:
            raise ValueError(f"uniform: low {self.low:g} must not be above high {self.high:g}")
        return self

    def draw(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.low, self.high))

    def typical(self) -> float:
        return 0.5 * (self.low + self.high)


class LogUniform(Params):
    """`loguniform: [low, high]`: uniform in log(value); for scales (noise, gains)."""

    name: ClassVar[str] = "loguniform"
    low: float = Field(gt=0, description="smallest value, > 0, in the key's unit")
    high: float = Field(gt=0, description="largest value, in the key's unit; >= low")

    @model_validator(mode="after")
    def _ordered(self) -> "LogUniform":
        if not self.low <= self.high:
            raise ValueError(f"loguniform: low {self.low:g} must not be above high {self.high:g}")
        return self

    def draw(self, rng: np.random.Generator) -> float:
        return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))

    def typical(self) -> float:
        return math.sqrt(self.low * self.high)


class Normal(Params):
    """`normal: {mean, std, min, max}`: Gaussian, truncated to [min, max] when given (drawn
    by the inverse CDF: one uniform number per draw, no rejection loop)."""

    name: ClassVar[str] = "normal"
    mean: float = Field(description="mean, in the key's unit")
    std: float = Field(ge=0, description="standard deviation, in the key's unit")
    min: float | None = Field(None, description="truncate below this (none: no bound)")
    max: float | None = Field(None, description="truncate above this (none: no bound)")

    @model_validator(mode="after")
    def _bounds(self) -> "Normal":
        lo = -math.inf if self.min is None else self.min
        hi = math.inf if self.max is None else self.max
        if not lo < hi:
            raise ValueError(f"normal: min {lo:g} must be below max {hi:g}")
        if self.std == 0 and not lo <= self.mean <= hi:
            raise ValueError(f"normal: std 0 and mean {self.mean:g} outside [min, max]")
        return self

    def draw(self, rng: np.random.Generator) -> float:
        from scipy.special import ndtr, ndtri

        u = float(rng.random())
        if self.std == 0:
            return float(self.mean)
        if self.min is None and self.max is None:
            return float(self.mean + self.std * ndtri(min(max(u, 1e-300), 1.0 - 2 ** -53)))
        lo = 0.0 if self.min is None else float(ndtr((self.min - self.mean) / self.std))
        hi = 1.0 if self.max is None else float(ndtr((self.max - self.mean) / self.std))
        if not hi > lo:  # a window in the far tail: the nearest bound
            return float(self.min if self.min is not None and self.mean < self.min else self.max)
        x = self.mean + self.std * float(ndtri(lo + (hi - lo) * u))
        if not math.isfinite(x):
            x = self.mean
        if self.min is not None:
            x = max(x, self.min)
        if self.max is not None:
            x = min(x, self.max)
        return float(x)

    def typical(self) -> float:
        x = self.mean
        if self.min is not None:
            x = max(x, self.min)
        if self.max is not None:
            x = min(x, self.max)
        return x


class Choice(Params):
    """`choice: [a, b, ...]`: one of the listed values, each equally likely."""

    name: ClassVar[str] = "choice"
    options: tuple[Any, ...] = Field(min_length=1, description="the values, any plant-file value")

    def draw(self, rng: np.random.Generator) -> Any:
        return self.options[int(rng.integers(len(self.options)))]

    def typical(self) -> Any:
        return self.options[0]


Distribution = Uniform | LogUniform | Normal | Choice
DISTRIBUTIONS: dict[str, type[Params]] = {d.name: d for d in (Uniform, LogUniform, Normal, Choice)}


# --------------------------------------------------------------------------- the spec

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
                                         "(DESIGN.md §4), with distributions as values"))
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
                    problems.append(doc.problem(loc + (key,), f"bad key {yamlfile.quote(key)}: empty part in a dotted key"))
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


# --------------------------------------------------------------------------- jobs and results

@dataclass(frozen=True)
class SweepInputs:
    """What every run shares: the texts (not paths), so a worker on another machine needs no files."""

    mission_text: str
    mission_file: str
    config_text: str = ""
    config_file: str = "<default float configuration>"
    calibration_text: str | None = None
    calibration_file: str = ""
    sweep_seed: int = 0
    spec_file: str = ""


@dataclass(frozen=True)
class RunJob:
    """One run for the worker. With log_path the worker writes an MCAP log there; with
    return_log (a remote worker) it writes it to a temporary file and returns its bytes."""

    index: int
    sensor_seed: int
    plant: Any
    plant_text: str
    inputs: SweepInputs
    log_path: str | None = None
    return_log: bool = False


@dataclass(frozen=True)
class RunResult:
    index: int
    sensor_seed: int
    status: Literal["completed", "aborted", "unfinished", "failed"]
    reason: str = ""                 # why it ended (the last event's reason), or the error
    duration_s: float = math.nan     # simulated
    ticks: int = 0
    segments: tuple[dict, ...] = ()  # segment_metrics of each segment it reached
    error: str = ""                  # a failed run's traceback
    wall_s: float = math.nan
    log_bytes: bytes | None = field(default=None, repr=False)


def segment_metrics(s: SegmentReport) -> dict[str, Any]:
    """One segment of one run, as the summary and runs.csv use it."""
    step = s.step
    has_target = s.target_m is not None
    return {"segment": s.index, "kind": s.kind, "description": s.description, "outcome": s.outcome,
            "reason": s.reason, "duration_s": s.duration_s,
            "settling_s": step.settling_s if step else None,
            "overshoot_pct": step.overshoot_pct if step else None,
            "rms_error_m": s.rms_error_m if has_target else None,
            "max_abs_error_m": s.max_abs_error_m if has_target and s.samples else None,
            "final_error_m": s.final_depth_m - s.target_m if has_target else None,
            "piston_travel_mm": s.piston_travel_mm, "piston_travel_mm_per_min": s.travel_mm_per_min,
            "final_integrator_mm": s.final_integrator_mm}


def failed_result(job: RunJob, error: str, trace: str = "", wall_s: float = math.nan) -> RunResult:
    return RunResult(job.index, job.sensor_seed, "failed", reason=error, error=trace or error,
                     wall_s=wall_s)


class NoLog:
    """A run log that keeps nothing (runner.fly's StateLog): a sweep's runs without --logs."""

    def state(self, *fields: object) -> None:
        pass

    def truth(self, *fields: object) -> None:
        pass

    def event(self, *fields: object) -> None:
        pass

    def timing(self, *fields: object) -> None:
        pass

    def link(self, *fields: object) -> None:
        pass


# --------------------------------------------------------------------------- running

Worker = Callable[[RunJob], RunResult]


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group: the parent stops the sweep, the workers finish
    # the run they are in instead of dying with a traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _error_text(e: BaseException) -> str:
    return f"{type(e).__name__}: {e}".strip()


class LocalRuns:
    """The jobs on `workers` local processes (spawned: no fork of a threaded parent), or in
    this process when workers is 1. Use as a context manager; iterate for each result as it
    comes. A job whose process fails (the pool breaks) becomes a failed result. `stop()`
    (Ctrl-C) cancels the runs not started and returns those that were running, once done."""

    def __init__(self, worker: Worker, jobs: Sequence[RunJob], workers: int):
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self._worker, self._jobs, self._workers = worker, list(jobs), workers
        self._pool: ProcessPoolExecutor | None = None
        self._futures: dict[Future, RunJob] = {}
        self._yielded: set[Future] = set()

    def __enter__(self) -> "LocalRuns":
        if self._workers > 1:
            self._pool = ProcessPoolExecutor(max_workers=min(self._workers, max(1, len(self._jobs))),
                                             mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_ignore_sigint)
            self._futures = {self._pool.submit(self._worker, job): job for job in self._jobs}
        return self

    def __iter__(self) -> Iterator[RunResult]:
        if self._pool is None:
            for job in self._jobs:
                yield self._worker(job)
            return
        for f in as_completed(self._futures):
            self._yielded.add(f)
            yield self._result(f)

    def _result(self, f: Future) -> RunResult:
        try:
            return f.result()
        except Exception as e:  # the worker process died, or the result did not pickle
            return failed_result(self._futures[f], _error_text(e))

    def stop(self) -> list[RunResult]:
        if self._pool is None:
            return []  # the run in progress was in this process: interrupted with it
        for f in self._futures:
            f.cancel()
        running = [f for f in self._futures if f not in self._yielded and not f.cancelled()]
        wait(running)
        self._yielded.update(running)
        return [self._result(f) for f in running]

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)


class DaskRuns:
    """The same jobs through a dask.distributed Client (client.map, as_completed), as
    LocalRuns. A task that fails on the cluster (a worker that died: KilledWorker) becomes a
    failed result. `stop()` cancels what has not finished and returns what had."""

    def __init__(self, client: Any, worker: Worker, jobs: Sequence[RunJob]):
        self._client, self._worker, self._jobs = client, worker, list(jobs)
        self._futures: list[Any] = []
        self._job_of: dict[str, RunJob] = {}
        self._yielded: set[str] = set()

    def __enter__(self) -> "DaskRuns":
        self._futures = self._client.map(self._worker, self._jobs, pure=False)
        self._job_of = {f.key: job for f, job in zip(self._futures, self._jobs)}
        return self

    def __iter__(self) -> Iterator[RunResult]:
        from distributed import as_completed as dask_completed

        for f in dask_completed(self._futures):
            self._yielded.add(f.key)
            yield self._result(f)

    def _result(self, f: Any) -> RunResult:
        try:
            result = f.result()
        except Exception as e:
            result = failed_result(self._job_of[f.key], _error_text(e))
        f.release()
        return result

    def stop(self) -> list[RunResult]:
        self._client.cancel([f for f in self._futures if not f.done()])
        done = [f for f in self._futures if f.key not in self._yielded and f.status == "finished"]
        self._yielded.update(f.key for f in done)
        return [self._result(f) for f in done]

    def __exit__(self, *exc: object) -> None:
        pending = [f for f in self._futures if not f.done()]
        if pending:
            self._client.cancel(pending)


# --------------------------------------------------------------------------- summary

_NUMBER = re.compile(r"(?<![\w.])[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?(?![\w])")


def reason_group(reason: str) -> str:
    """An abort reason with its numbers as '#': 'depth 4.612 m beyond max_depth_m 4.5 m' and
    'depth 4.530 m beyond ...' are the same cause."""
    return _NUMBER.sub("#", reason.removeprefix("surfaced after abort: "))


def _finite(x: Any) -> float | None:
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) else None


def _stats(values: Sequence[tuple[float, int]]) -> dict[str, Any]:
    """Percentiles of (value, run) pairs, and the run with the largest value."""
    if not values:
        return {"n": 0}
    x = np.array([v for v, _ in values])
    p = np.percentile(x, PERCENTILES)
    worst = max(values, key=lambda vr: (vr[0], -vr[1]))
    return {"n": len(values), **{f"p{q}": float(v) for q, v in zip(PERCENTILES, p)},
            "max": worst[0], "max_run": worst[1]}


def summarise(plans: Sequence[RunPlan], results: Sequence[RunResult], spec: PlantSpec,
              segments: Sequence[tuple[str, str]], meta: dict[str, Any], worst: int = 3) -> dict[str, Any]:
    """The sweep's summary (summary.json without its `execution` and `files` parts): per
    segment percentiles over the runs that completed it, outcomes and abort causes, failures,
    the worst runs. Deterministic: the same plans and results give the same summary."""
    by_index = {r.index: r for r in results}
    planned = len(plans)
    done = [by_index[p.index] for p in plans if p.index in by_index]
    count = {k: sum(r.status == k for r in done) for k in ("completed", "aborted", "unfinished", "failed")}
    outcomes = {"runs": planned, "finished": len(done), "not_run": planned - len(done), **count,
                **{f"{k}_share": (v / len(done) if done else None) for k, v in count.items()}}

    groups: dict[str, list[RunResult]] = {}
    for r in done:
        if r.status == "aborted":
            groups.setdefault(reason_group(r.reason), []).append(r)
    aborts = []
    for cause, rs in sorted(groups.items(), key=lambda kv: (-len(kv[1]), kv[0])):
        where: dict[str, int] = {}
        for r in rs:
            seg = next((s for s in r.segments if s["outcome"] == "aborted"), None)
            name = f"{seg['segment']} {seg['description']}" if seg else "outside a segment"
            where[name] = where.get(name, 0) + 1
        aborts.append({"cause": cause, "runs": len(rs), "share": len(rs) / len(done),
                       "segments": dict(sorted(where.items(), key=lambda kv: -kv[1])), "example": rs[0].reason, "example_runs": [r.index for r in rs[:10]]})

    seg_rows = []
    for i, (kind, description) in enumerate(segments):
        per = [next((s for s in r.segments if s["segment"] == i), None) for r in done]
        reached = [(s, r) for s, r in zip(per, done) if s is not None]
        completed = [(s, r) for s, r in reached if s["outcome"] == "done"]
        row: dict[str, Any] = {"segment": i, "kind": kind, "description": description,
                               "reached": len(reached), "done": len(completed),
                               "aborted": sum(s["outcome"] == "aborted" for s, _ in reached)}
        for m in SEGMENT_METRICS:
            vals = [(v, r.index) for s, r in completed if (v := _finite(s.get(m))) is not None]
            if vals:
                row[m] = _stats(vals)
        seg_rows.append(row)

    params = {}
    for j, d in enumerate(spec.draws):
        vals = [(v, p.index) for p in plans if (v := _finite(p.drawn[j])) is not None]
        entry: dict[str, Any] = {"distribution": {d.distribution.name: d.distribution.model_dump()}}
        if vals:
            s = _stats(vals)
            entry.update({k: s[k] for k in ("n", *(f"p{q}" for q in PERCENTILES))})
            entry["min"] = min(v for v, _ in vals)
            entry["max"] = s["max"]
        params[d.name] = entry

    return {"sweep": meta, "outcomes": outcomes, "aborts": aborts,
            "failures": [{"run": r.index, "sensor_seed": r.sensor_seed, "error": r.reason,
                          "traceback": r.error} for r in done if r.status == "failed"],
            "segments": seg_rows, "parameters": params, "worst": _worst(done, worst)}


def _worst(done: Sequence[RunResult], k: int) -> list[dict[str, Any]]:
    """Failed and aborted runs first (up to MAX_LISTED_PER_KIND each), then the k worst
    completed runs by each of WORST_CRITERIA; one entry per run, its reasons together."""
    entries: dict[int, dict[str, Any]] = {}

    def add(r: RunResult, why: str) -> None:
        e = entries.setdefault(r.index, {"run": r.index, "sensor_seed": r.sensor_seed,
                                         "status": r.status, "why": []})
        e["why"].append(why)

    for status in ("failed", "aborted", "unfinished"):
        for r in [r for r in done if r.status == status][:MAX_LISTED_PER_KIND]:
            add(r, f"{status}: {r.reason.splitlines()[0] if r.reason else ''}")
    completed = [r for r in done if r.status == "completed"]
    for metric, kinds, words in WORST_CRITERIA:
        scored = []
        for r in completed:
            cands = [(v, s) for s in r.segments if s["kind"] in kinds and s["outcome"] == "done"
                     and (v := _finite(s.get(metric))) is not None]
            if cands:
                v, s = max(cands, key=lambda vs: vs[0])
                scored.append((v, r, s))
        scored.sort(key=lambda t: (-t[0], t[1].index))
        for v, r, s in scored[:k]:
            add(r, f"{words}: {_metric_text(metric, v)} in segment {s['segment']} ({s['description']})")
    return list(entries.values())


def _metric_text(metric: str, v: float) -> str:
    if metric.endswith("_m"):
        return f"{v * 1000:.1f} mm"
    unit = {"_s": "s", "_pct": "%", "_per_min": "mm/min", "_mm": "mm"}
    for suffix, u in unit.items():
        if metric.endswith(suffix):
            return f"{v:.1f} {u}"
    return f"{v:g}"


# --------------------------------------------------------------------------- files

def _json_safe(x: Any) -> Any:
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    return x


def _cell(x: Any) -> str:
    if x is None:
        return ""
    if isinstance(x, float):
        return repr(x) if math.isfinite(x) else ""
    if isinstance(x, (dict, list, tuple)):
        return json.dumps(_json_safe(x))
    return str(x)


def runs_csv(plans: Sequence[RunPlan], results: Sequence[RunResult], spec: PlantSpec,
             segment_count: int) -> str:
    """One row per planned run: outcome, every drawn value, every segment's numbers."""
    by_index = {r.index: r for r in results}
    head = ["run", "sensor_seed", "status", "reason", "duration_s", "ticks",
            *(d.name for d in spec.draws),
            *(f"seg{i}_{f}" for i in range(segment_count) for f in CSV_SEGMENT_FIELDS)]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(head)
    for p in plans:
        r = by_index.get(p.index)
        segs = {s["segment"]: s for s in r.segments} if r else {}
        reason = (r.reason.splitlines()[0] if r.reason else "") if r else "not run"
        row = [p.index, p.sensor_seed, r.status if r else "not_run", reason,
               r.duration_s if r else None, r.ticks if r else None, *p.drawn]
        for i in range(segment_count):
            s = segs.get(i, {})
            row.extend(s.get(f) for f in CSV_SEGMENT_FIELDS)
        w.writerow([_cell(c) for c in row])
    return buf.getvalue()


def run_name(index: int, runs: int) -> str:
    return f"run-{index:0{max(4, len(str(max(runs - 1, 0))))}d}"


SWEEP_FILES = ("summary.json", "runs.csv")


def prepare_out(out: Path) -> None:
    """Create DIR, or clear an earlier sweep's files from it. A folder that is not empty and
    holds no summary.json is not ours: InputError."""
    if out.exists() and not out.is_dir():
        raise InputError(Problem("--out must be a folder, this is a file", str(out)))
    if out.is_dir() and any(out.iterdir()):
        if not (out / "summary.json").is_file():
            raise InputError(Problem("--out: this folder is not empty and holds no earlier sweep "
                                     "(summary.json): choose another", str(out)))
        for p in out.iterdir():
            if p.name in SWEEP_FILES or (p.name.startswith("run-") and
                                         p.name.endswith((".plant.yaml", ".mcap"))):
                p.unlink()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(Problem(f"cannot create the folder: {e}", str(out))) from None


def write_results(out: Path, summary: dict[str, Any], plans: Sequence[RunPlan],
                  results: Sequence[RunResult], spec: PlantSpec, segment_count: int,
                  plant_header: Callable[[RunPlan], list[str]], rerun: Callable[[RunPlan, Path], str]) -> None:
    """summary.json, runs.csv, a plant file for each of the worst runs (summary['worst'] gets
    each one's file and re-run command), and the logs the results carry back."""
    by_plan = {p.index: p for p in plans}
    runs = len(plans)
    for entry in summary["worst"]:
        plan = by_plan[entry["run"]]
        path = out / f"{run_name(plan.index, runs)}.plant.yaml"
        path.write_text(plant_yaml(plan.plant, plant_header(plan)), encoding="utf-8")
        entry["plant_file"] = path.name
        entry["command"] = rerun(plan, path)
    for r in results:
        if r.log_bytes is not None:
            (out / f"{run_name(r.index, runs)}.mcap").write_bytes(r.log_bytes)
    (out / "runs.csv").write_text(runs_csv(plans, results, spec, segment_count), encoding="utf-8")
    (out / "summary.json").write_text(json.dumps(_json_safe(summary), indent=1, allow_nan=False) + "\n",
                                      encoding="utf-8")


# --------------------------------------------------------------------------- text

def _pct_text(stats: dict[str, Any] | None, scale: float = 1.0, digits: int = 1) -> str:
    if not stats or not stats.get("n"):
        return "-"
    p = [stats[f"p{q}"] * scale for q in PERCENTILES]
    return f"{p[1]:.{digits}f} [{p[0]:.{digits}f}, {p[2]:.{digits}f}]"


def format_summary(summary: dict[str, Any]) -> list[str]:
    """The summary as the lines `profiler sweep` prints."""
    o = summary["outcomes"]
    n = max(o["finished"], 1)
    lines = [f"outcomes: {o['completed']} completed ({100 * o['completed'] / n:.1f} %), "
             f"{o['aborted']} aborted ({100 * o['aborted'] / n:.1f} %), {o['failed']} failed"
             + (f", {o['unfinished']} unfinished" if o["unfinished"] else "")
             + (f"; {o['not_run']} not run (interrupted)" if o["not_run"] else "")]
    for a in summary["aborts"]:
        where = ", ".join(f"segment {k}: {v}" for k, v in a["segments"].items())
        lines.append(f"  aborted, {a['runs']} run{'s' if a['runs'] > 1 else ''} ({100 * a['share']:.1f} %): "
                     f"{a['cause']} [{where}]")
    for f in summary["failures"][:MAX_LISTED_PER_KIND]:
        lines.append(f"  FAILED run {f['run']} (seed {f['sensor_seed']}): {f['error'].splitlines()[0]}")
    lines.append("per segment, over the runs that completed it: median [5th, 95th percentile]")
    lines.append(f"{'seg':>3}  {'segment':<24} {'done':>9}  {'settle s':<20} {'overshoot %':<20} "
                 f"{'rms err mm':<20} {'piston mm/min':<20}")
    for s in summary["segments"]:
        lines.append(f"{s['segment']:>3}  {s['description'][:24]:<24} {s['done']:>4}/{o['finished']:<4}  "
                     f"{_pct_text(s.get('settling_s')):<20} {_pct_text(s.get('overshoot_pct')):<20} "
                     f"{_pct_text(s.get('rms_error_m'), 1000.0):<20} "
                     f"{_pct_text(s.get('piston_travel_mm_per_min')):<20}")
    return lines
