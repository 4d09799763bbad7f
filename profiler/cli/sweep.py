"""`profiler sweep`: one mission over many simulated plants drawn from distributions, in
parallel (local processes or a Dask cluster), summarised."""
from __future__ import annotations

import argparse
import math
import os
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from common.errors import InputError
from profiler.cli import compose
from profiler.cli.common import (
    EXIT_ABORTED,
    EXIT_INTERNAL,
    EXIT_OK,
    add_calibration,
    add_config,
    package_version,
    utc_stamp,
)
from profiler.cli.terminal import sweep_progress
from profiler.brain.mission import Mission

_SHOWN_WORST = 12


def add_parser(sub: "argparse._SubParsersAction") -> None:
    w = sub.add_parser("sweep", help="fly a mission over many simulated plants drawn from distributions, "
                                     "in parallel (local processes or a Dask cluster), and summarise")
    w.add_argument("mission", metavar="MISSION.yaml", help="the mission file")
    w.add_argument("--plants", required=True, metavar="SPEC.yaml",
                   help="a plant file whose values may be distributions: {uniform: [LOW, HIGH]}, "
                        "{loguniform: [LOW, HIGH]}, {normal: {mean: M, std: S, min: A, max: B}}, {choice: [A, B]}")
    w.add_argument("--runs", type=int, default=100, help="number of runs (default 100)")
    w.add_argument("--seed", type=int, default=0,
                   help="sweep seed: run i's plant and sensor seed derive from it and i alone (default 0)")
    w.add_argument("--workers", type=int, help="local worker processes (default: the CPUs available)")
    w.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on this Dask cluster (tcp://HOST:8786) instead of local processes "
                        "(the dask extra; profiler installed on the workers)")
    w.add_argument("--out", metavar="DIR", help="results folder (default sweeps/<mission>-<UTC time>)")
    add_config(w)
    add_calibration(w)
    w.add_argument("--logs", action="store_true", help="keep an MCAP log per run in DIR (default: none, faster)")
    w.add_argument("--worst", type=int, default=3, metavar="N",
                   help="plant files for the N worst completed runs per criterion, besides every aborted "
                        "and failed one (default 3)")
    w.add_argument("--quiet", action="store_true", help="no progress bar, print only the last line")
    w.set_defaults(command_fn=command)


def _dask_client(address: str):
    """A Client to the cluster, whose workers must run this very code (InputError otherwise)."""
    try:
        from distributed import Client
    except ImportError:
        raise InputError("--scheduler needs dask.distributed, which is not installed: "
                         "pip install 'profiler[dask]'") from None
    from profiler.cli.sweep_worker import code_fingerprint

    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as e:
        raise InputError(f"--scheduler {address}: cannot connect to the Dask scheduler: {e}") from None
    try:
        theirs = client.run(code_fingerprint)
    except Exception as e:
        client.close()
        raise InputError(f"--scheduler {address}: the workers cannot run profiler ({type(e).__name__}: {e}): "
                         "install the same profiler on them") from None
    ours = code_fingerprint()
    other = sorted(addr for addr, fp in theirs.items() if fp != ours)
    if not theirs or other:
        client.close()
        raise InputError(f"--scheduler {address}: " + (
            "the cluster has no workers" if not theirs else
            f"{len(other)} of {len(theirs)} workers run other profiler code than this client "
            f"(e.g. {other[0]}): install the same version on them"))
    return client


def _local_workers(args: argparse.Namespace) -> int:
    """The number of local processes; InputError for options out of range."""
    for name, low in (("runs", 1), ("seed", 0), ("worst", 0)):
        if getattr(args, name) < low:
            raise InputError(f"--{name} {getattr(args, name)}: must be >= {low}")
    if args.scheduler and args.workers is not None:
        raise InputError("--workers is for local runs; a Dask cluster (--scheduler) has its own workers")
    workers = args.workers if args.workers is not None else len(os.sched_getaffinity(0))
    if workers < 1:
        raise InputError(f"--workers {workers}: must be >= 1")
    return workers


@dataclass
class _Sweep:
    """A planned sweep: its inputs, its runs, where its results go and how to re-run one."""

    args: argparse.Namespace
    mission: Mission
    controller: str
    spec: Any
    plans: list
    out: Path
    inputs: Any
    calibration: compose.LoadedCalibration | None

    def plant_path(self, plan) -> Path:
        from profiler.tools import sweep

        return self.out / f"{sweep.run_name(plan.index, self.args.runs)}.plant.yaml"

    def rerun(self, plan, path: Path) -> str:
        args = self.args
        extra = [*(["--config", args.config] if args.config else []),
                 *(["--calibration", args.calibration] if args.calibration else [])]
        return shlex.join(["profiler", "simulate", args.mission, "--plant", str(path),
                           "--seed", str(plan.sensor_seed), *extra])

    def header(self, plan) -> list[str]:
        args = self.args
        return [f"run {plan.index} of: profiler sweep {args.mission} --plants {args.plants} --seed {args.seed} "
                f"(profiler {package_version()})",
                f"re-run it alone: {self.rerun(plan, self.plant_path(plan))}"]

    def jobs(self, on_cluster: bool) -> list:
        from profiler.tools import sweep

        args = self.args
        return [sweep.RunJob(p.index, p.sensor_seed, p.plant,  # the plant text goes into a run's log
                             sweep.plant_yaml(p.plant, [*self.header(p)[:1], f"sensor seed {p.sensor_seed}"]),
                             self.inputs,
                             log_path=str(self.out / f"{sweep.run_name(p.index, args.runs)}.mcap")
                             if args.logs and not on_cluster else None,
                             return_log=args.logs and on_cluster) for p in self.plans]


def _plan(args: argparse.Namespace) -> _Sweep:
    """Every input checked and every run planned (InputError, nothing started)."""
    from profiler.tools import sweep

    config, config_text, calibration, mission = compose.load_inputs(args)
    controller = compose.build_brain(mission, config, calibration.file if calibration else None).controller
    spec = sweep.load_spec(args.plants)
    plans = sweep.plan_runs(spec, args.seed, args.runs)
    sweep.check_plants(spec, plans, compose.plant_from_data)
    out = Path(args.out) if args.out else Path("sweeps") / f"{mission.name}-{utc_stamp()}"
    inputs = sweep.SweepInputs(mission.text, mission.file, config_text,
                               str(args.config) if args.config else "<default float configuration>",
                               calibration.text if calibration else None,
                               calibration.source if calibration else "", args.seed, str(args.plants))
    return _Sweep(args, mission, controller, spec, plans, out, inputs, calibration)


def _backend(args: argparse.Namespace, client, workers: int, jobs: list) -> tuple[Any, str, dict[str, Any]]:
    """The runs (on the cluster, or in local processes), where they run, and that as a record."""
    from profiler.tools import sweep
    from profiler.cli.sweep_worker import run_one

    if client is not None:
        threads = client.nthreads()
        where = f"Dask cluster {args.scheduler} ({len(threads)} workers, {sum(threads.values())} threads)"
        execution = {"backend": "dask", "scheduler": args.scheduler, "workers": len(threads),
                     "threads": sum(threads.values())}
        return sweep.DaskRuns(client, run_one, jobs), where, execution
    where = f"{workers} local process{'es' if workers > 1 else ''}"
    return sweep.LocalRuns(run_one, jobs, workers), where, {"backend": "local", "workers": workers}


def _collect(runs, total: int, quiet: bool, client) -> tuple[list, bool]:
    """The results as they come; on Ctrl-C those of the runs in progress too (a second
    Ctrl-C drops them). True with them when interrupted."""
    results: list = []
    interrupted = False
    try:
        with runs, sweep_progress(total, not quiet) as progress:
            try:
                for result in runs:
                    results.append(result)
                    if progress is not None:
                        progress(result)
            except KeyboardInterrupt:  # stop: keep what has run, and what is running
                interrupted = True
                print("profiler sweep: interrupted: finishing the runs in progress (Ctrl-C again: "
                      "drop them)", file=sys.stderr, flush=True)
                try:
                    results.extend(runs.stop())
                except KeyboardInterrupt:
                    pass
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if client is not None:
            client.close()
    return results, interrupted


def _summary(plan: _Sweep, results: list, interrupted: bool, execution: dict[str, Any], wall: float) -> dict:
    from profiler.tools import sweep
    from profiler.cli.sweep_worker import code_fingerprint

    args, mission = plan.args, plan.mission
    meta = {"mission": mission.name, "mission_file": str(args.mission), "plants": str(args.plants),
            "config": args.config, "calibration": plan.calibration.source if plan.calibration else None,
            "controller": plan.controller, "seed": args.seed, "runs": args.runs, "profiler": package_version(),
            "code_sha256": code_fingerprint(), "interrupted": interrupted}
    summary = sweep.summarise(plan.plans, results, plan.spec, [(s.kind, s.describe()) for s in mission.segments],
                              meta, worst=args.worst)
    run_walls = [r.wall_s for r in results if math.isfinite(r.wall_s)]
    summary["execution"] = {**execution, "wall_s": wall, "runs_per_s": len(results) / wall if wall > 0 else None,
                            "run_wall_s_median": float(sorted(run_walls)[len(run_walls) // 2]) if run_walls else None,
                            "run_wall_s_max": max(run_walls) if run_walls else None}
    return summary


def _print_summary(summary: dict, out: Path) -> None:
    from profiler.tools import sweep

    for line in sweep.format_summary(summary):
        print(line)
    if summary["worst"]:
        print(f"worst runs (plant files in {out}; each command re-runs one alone):")
        for w in summary["worst"][:_SHOWN_WORST]:
            print(f"  run {w['run']}: {'; '.join(w['why'])}")
            print(f"    {w['command']}")
        if len(summary["worst"]) > _SHOWN_WORST:
            print(f"  ... and {len(summary['worst']) - _SHOWN_WORST} more in {out / 'summary.json'} (worst)")


def command(args: argparse.Namespace) -> int:
    from profiler.tools import sweep

    workers = _local_workers(args)
    plan = _plan(args)
    mission, out = plan.mission, plan.out
    client = _dask_client(args.scheduler) if args.scheduler else None
    try:
        sweep.prepare_out(out)
    except InputError:
        if client is not None:
            client.close()
        raise
    jobs = plan.jobs(on_cluster=client is not None)
    runs, where, execution = _backend(args, client, workers, jobs)
    if not args.quiet:
        print(f"sweep {mission.name} over {args.plants}: {args.runs} runs, seed {args.seed}, controller "
              f"{plan.controller}, on {where}; results in {out}", flush=True)
    wall0 = time.perf_counter()
    results, interrupted = _collect(runs, len(jobs), args.quiet, client)
    wall = time.perf_counter() - wall0
    summary = _summary(plan, results, interrupted, execution, wall)
    sweep.write_results(out, summary, plan.plans, results, plan.spec, len(mission.segments), plan.header,
                        plan.rerun)
    if not args.quiet:
        _print_summary(summary, out)
    logs = sum(1 for r in results if r.log_bytes is not None) if client is not None else \
        (len(results) if args.logs else 0)
    failed = summary["outcomes"]["failed"]
    what = "INTERRUPTED" if interrupted else "done"
    print(f"sweep {mission.name} {what}: {len(results)} of {args.runs} runs in {wall:.1f} s on {where} "
          f"({len(results) / wall if wall > 0 else math.inf:.2f} runs/s); {summary['outcomes']['aborted']} aborted, "
          f"{failed} failed; wrote {out / 'summary.json'}, {out / 'runs.csv'}, {len(summary['worst'])} plant files"
          + (f", {logs} logs" if logs else ""))
    if failed:
        print(f"profiler sweep: {failed} runs failed with an error (a bug: their tracebacks are in "
              f"{out / 'summary.json'} under failures)", file=sys.stderr)
    return EXIT_ABORTED if interrupted else EXIT_INTERNAL if failed else EXIT_OK
