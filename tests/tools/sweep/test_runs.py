"""Running a sweep's runs (profiler.tools.sweep.runs): a worker process that dies loses no run, and
stopping keeps the runs in progress and cancels the rest."""
from profiler.cli.sweep_worker import run_one
from profiler.tools import sweep
from profiler.tools.sweep.runs import failed_result
from tests.cli.test_sweep import MISSION, SPEC, spec_of


def _crash_on_run_0(job: sweep.RunJob) -> sweep.RunResult:
    """A worker whose process dies (as by a segfault or the OOM killer) on run 0."""
    if job.index == 0:
        import os

        os._exit(3)
    return run_one(job)


def _jobs(runs: int) -> list[sweep.RunJob]:
    inputs = sweep.SweepInputs(MISSION, "m.yaml", sweep_seed=0, spec_file="spec.yaml")
    return [sweep.RunJob(p.index, p.sensor_seed, p.plant, sweep.plant_yaml(p.plant), inputs)
            for p in sweep.plan_runs(spec_of(SPEC), 0, runs)]


def test_a_worker_process_that_dies_loses_no_run():
    with sweep.LocalRuns(_crash_on_run_0, _jobs(3), 2) as runs:
        results = {r.index: r for r in runs}
    assert sorted(results) == [0, 1, 2]
    assert results[0].status == "failed" and "BrokenProcessPool" in results[0].reason


def test_stopping_keeps_the_runs_in_progress_and_cancels_the_rest():
    with sweep.LocalRuns(run_one, _jobs(8), 2) as runs:
        first = next(iter(runs))
        rest = runs.stop()  # the pool has handed at most a few more to its processes
    got = [first.index] + [r.index for r in rest]
    assert len(set(got)) == len(got) and len(got) < 8
    assert all(r.status == "completed" for r in [first, *rest])


def test_a_failed_result_carries_the_error_and_its_trace():
    job = _jobs(1)[0]
    r = failed_result(job, "ValueError: bad", "Traceback ...")
    assert (r.index, r.sensor_seed, r.status, r.reason, r.error) == (0, job.sensor_seed, "failed", "ValueError: bad",
                                                                    "Traceback ...")
    assert failed_result(job, "lost").error == "lost"
