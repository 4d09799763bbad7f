"""What a sweep's run is given (RunJob, SweepInputs) and gives back (RunResult), and the runs
carried out by a worker function on local processes (LocalRuns) or a Dask cluster (DaskRuns)."""
from __future__ import annotations

import math
import multiprocessing
import signal
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed, wait
from dataclasses import dataclass, field
from typing import Any, Literal

from profiler.flight.metrics import SegmentReport

__all__ = ["DaskRuns", "LocalRuns", "RunJob", "RunResult", "SweepInputs", "Worker",
           "failed_result", "segment_metrics"]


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
