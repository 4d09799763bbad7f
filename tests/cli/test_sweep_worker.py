"""One run of a sweep (profiler.cli.sweep_worker.run_one): a run that fails is reported with its
traceback, and the sweep goes on, summarised and written with it."""
import csv
import json

from profiler.cli.sweep_worker import run_one
from profiler.tools import sweep
from tests.cli.test_sweep import MISSION, SPEC, spec_of


def test_a_failing_run_is_reported_and_the_sweep_goes_on(tmp_path):
    spec = spec_of(SPEC)
    plans = sweep.plan_runs(spec, 0, 4)
    # a plant the worker cannot build: it raises inside the run, after the sweep's checks
    plans[2] = sweep.RunPlan(2, plans[2].sensor_seed, {"body": {"time_constant_s": -1.0}}, plans[2].drawn)
    inputs = sweep.SweepInputs(MISSION, "m.yaml", sweep_seed=0, spec_file="spec.yaml")
    jobs = [sweep.RunJob(p.index, p.sensor_seed, p.plant, sweep.plant_yaml(p.plant), inputs) for p in plans]
    with sweep.LocalRuns(run_one, jobs, 1) as runs:
        results = sorted(runs, key=lambda r: r.index)
    assert [r.status for r in results] == ["completed", "completed", "failed", "completed"]
    failed = results[2]
    assert "ValidationError" in failed.reason and "time_constant_s" in failed.reason
    assert "Traceback" in failed.error

    segments = [("dive", "dive to 1 m"), ("hold", "hold for 10 s"), ("surface", "surface")]
    summary = sweep.summarise(plans, results, spec, segments, {"seed": 0}, worst=1)
    assert summary["outcomes"]["failed"] == 1 and summary["outcomes"]["completed"] == 3
    assert summary["failures"][0]["run"] == 2 and summary["failures"][0]["sensor_seed"] == plans[2].sensor_seed
    assert summary["worst"][0]["run"] == 2 and summary["worst"][0]["status"] == "failed"
    assert summary["segments"][0]["done"] == 3
    out = tmp_path / "out"
    sweep.prepare_out(out)
    sweep.write_results(out, summary, plans, results, spec, 3, lambda p: [f"run {p.index}"],
                        lambda p, path: f"profiler simulate m.yaml --plant {path} --seed {p.sensor_seed}")
    assert "time_constant_s: -1.0" in (out / "run-0002.plant.yaml").read_text()
    rows = list(csv.DictReader((out / "runs.csv").read_text().splitlines()))
    assert rows[2]["status"] == "failed" and "ValidationError" in rows[2]["reason"]
    assert json.loads((out / "summary.json").read_text())["failures"][0]["traceback"].startswith("Traceback")
    sweep.prepare_out(out)  # an earlier sweep's folder is reused: its files are replaced
    assert list(out.iterdir()) == []
