"""`profiler sweep`: plant specs, reproducibility, local processes and Dask alike, failures kept."""
import csv
import json
import re
from pathlib import Path

import pytest

from common.errors import InputError
from profiler.tools import sweep
from profiler.cli import main
from profiler.cli.sweep_worker import run_one
from common.yamlfile import parse
from sim.plant import PlantConfig

from tests.helpers import ROOT, write


MISSION = """\
name: sweep-test
controller: pi
limits: {max_depth_m: 4.5, max_duration_s: 600}
segments:
  - dive: {depth_m: 1.0, timeout_s: 200}
  - hold: {duration_s: 10}
  - surface: {timeout_s: 200}
"""

SPEC = """\
body.time_constant_s: {uniform: [8.0, 12.0]}
body:
  gain_m_per_s_per_mm: {loguniform: [0.013, 0.018]}
neutral_offset_mm: {normal: {mean: 0.0, std: 1.0, min: -2.0, max: 2.0}}
sensors:
  depth_noise_m: {choice: [0.001, 0.002]}
  piston_noise_mm: 0.3
"""


def spec_of(text: str, file: str = "spec.yaml") -> sweep.PlantSpec:
    return sweep.parse_spec(parse(text, file))


def problems(text: str, runs: int = 20) -> list[str]:
    """The problems a spec's check reports (parsing, then the drawn plants), as strings."""
    with pytest.raises(InputError) as e:
        spec = spec_of(text)
        sweep.check_plants(spec, sweep.plan_runs(spec, 0, runs), PlantConfig.model_validate)
    return [str(p) for p in e.value.problems]


def comparable(out: Path) -> tuple[str, dict]:
    """runs.csv and summary.json of a sweep, without what may differ between equal sweeps:
    the timing, the code's fingerprint and the folder named in the re-run commands."""
    summary = json.loads((out / "summary.json").read_text())
    summary.pop("execution")
    summary["sweep"].pop("code_sha256")  # the code's, and the repository may change meanwhile
    text = json.dumps(summary).replace(str(out), "DIR")
    return (out / "runs.csv").read_text(), json.loads(text)


# --------------------------------------------------------------------------- the spec

def test_a_spec_draws_each_key_in_its_range_reproducibly():
    spec = spec_of(SPEC)
    assert [d.name for d in spec.draws] == ["body.time_constant_s", "body.gain_m_per_s_per_mm",
                                           "neutral_offset_mm", "sensors.depth_noise_m"]
    plans = sweep.plan_runs(spec, 7, 50)
    for p in plans:
        PlantConfig.model_validate(p.plant)  # nested and dotted keys merged into one plant
        assert 8.0 <= p.plant["body"]["time_constant_s"] <= 12.0
        assert 0.013 <= p.plant["body"]["gain_m_per_s_per_mm"] <= 0.018
        assert -2.0 <= p.plant["neutral_offset_mm"] <= 2.0
        assert p.plant["sensors"]["depth_noise_m"] in (0.001, 0.002)
        assert p.plant["sensors"]["piston_noise_mm"] == 0.3
    offsets = [p.plant["neutral_offset_mm"] for p in plans]
    assert len(set(offsets)) == 50 and 0.5 < sum(abs(x) for x in offsets) / 50 < 1.0
    assert {p.plant["sensors"]["depth_noise_m"] for p in plans} == {0.001, 0.002}
    # run i depends on the seed and i only: not on the number of runs ...
    assert sweep.plan_runs(spec, 7, 3, first=40)[2] == plans[42]
    assert sweep.plan_runs(spec, 8, 50)[42] != plans[42]
    assert len({p.sensor_seed for p in plans}) == 50
    # ... nor on the spec's other keys: a key added leaves the others' draws as they were
    more = spec_of(SPEC + "neutral_drift_mm_per_m: {uniform: [-0.1, 0.1]}\n")
    again = sweep.plan_runs(more, 7, 50)[42]
    assert {k: v for k, v in again.plant.items() if k != "neutral_drift_mm_per_m"} == plans[42].plant
    assert again.sensor_seed == plans[42].sensor_seed


def test_a_drawn_plant_file_reads_back_exactly():
    spec = spec_of(SPEC + "faults:\n  - {kind: leak, at_s: {uniform: [5, 50]}, rate_mm_per_min: 0.5}\n"
                          "actuator: {travel_mm: [-20.0, 20.0]}\n")
    plan = sweep.plan_runs(spec, 0, 5)[3]
    assert 5 <= plan.plant["faults"][0]["at_s"] <= 50
    text = sweep.plant_yaml(plan.plant, ["a header"])
    assert text.startswith("# a header\n")
    assert PlantConfig.model_validate(parse(text).data) == PlantConfig.model_validate(plan.plant)


@pytest.mark.parametrize("text, expected", [
    ("body:\n  time_constant_s: {uniform: [12, 8]}\n",
     "spec.yaml:2:21: uniform: low 12 must not be above high 8"),
    ("neutral_offset_mm: {normal: {mean: 0}}\n", "spec.yaml:1:21: missing key 'std'"),
    ("neutral_offset_mm: {normal: {mean: 0, std: -1}}\n", "spec.yaml:1:39: std: input should be greater"),
    ("neutral_offset_mm: {normal: {mean: 0, std: 1, sd: 2}}\n", "spec.yaml:1:47: unknown key 'sd'"),
    ("sensors:\n  depth_noise_m: {choice: 0.002}\n", "spec.yaml:2:19: choice takes a list"),
    ("sensors.depth_noise_m: {loguniform: [0, 0.1]}\n", "spec.yaml:1:25: low: input should be greater than 0"),
    ("body:\n  time_constant_s: 9\nbody.time_constant_s: 10\n",
     "spec.yaml:3:1: body.time_constant_s is given twice"),
    ("body:\n  tau_s: {uniform: [7, 13]}\n", "spec.yaml:2:3: unknown key 'tau_s'"),
    ("body:\n  time_constant_s: {uniforn: [7, 13]}\n",
     "spec.yaml:2:3: body.time_constant_s: input should be a valid number (got dict) "
     "(a distribution is one of: uniform, loguniform, normal, choice)"),
    ("neutral_offset_mm: {uniform: [0, .inf]}\n", "spec.yaml:1:34: inf is not a finite number"),
    ("- 1\n", "spec.yaml:1:1: a plant spec must be a mapping"),
])
def test_spec_errors_name_file_line_and_column(text, expected):
    found = problems(text)
    assert any(p.startswith(expected) for p in found), found


def test_a_spec_whose_draws_are_impossible_names_the_runs_and_the_key():
    found = problems("model: identified\n"
                     "body.time_constant_s: {normal: {mean: 1.0, std: 2.0}}\n", runs=50)
    assert re.match(r"spec\.yaml:2:1: run \d+ draws an invalid plant: body\.time_constant_s: "
                    r"input should be greater than or equal to 0\.5 \(got -", found[0]), found
    assert re.match(r"spec\.yaml: \d+ of 50 runs draw an invalid plant: narrow the distributions", found[-1])


def test_the_cli_reports_a_bad_spec_with_its_place_and_exit_2(tmp_path, capsys):
    mission = write(tmp_path, "m.yaml", MISSION)
    spec = write(tmp_path, "spec.yaml", "body:\n  time_constant_s: {uniform: [7]}\n")
    out = tmp_path / "out"
    assert main(["sweep", str(mission), "--plants", str(spec), "--runs", "2", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{spec}:2:21: uniform takes [low, high]" in err and "Traceback" not in err
    assert not out.exists()  # nothing started
    assert main(["sweep", str(mission), "--plants", str(tmp_path / "none.yaml"), "--runs", "2"]) == 2
    assert "none.yaml: no such file" in capsys.readouterr().err
    good = write(tmp_path, "good.yaml", SPEC)
    assert main(["sweep", str(mission), "--plants", str(good), "--runs", "0"]) == 2
    assert main(["sweep", str(mission), "--plants", str(good), "--workers", "2",
                 "--scheduler", "tcp://127.0.0.1:1"]) == 2
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    assert main(["sweep", str(mission), "--plants", str(good), "--runs", "1",
                 "--out", str(tmp_path / "busy")]) == 2
    assert "not empty and holds no earlier sweep" in capsys.readouterr().err


# --------------------------------------------------------------------------- running

@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        yield cluster


def test_a_sweep_is_reproducible_and_the_same_on_processes_in_process_and_dask(tmp_path, capsys, dask_cluster):
    mission = write(tmp_path, "m.yaml", MISSION)
    spec = write(tmp_path, "spec.yaml", SPEC)
    args = ["sweep", str(mission), "--plants", str(spec), "--runs", "4", "--seed", "11", "--worst", "1"]
    local, serial, dask = (tmp_path / n for n in ("local", "serial", "dask"))
    assert main([*args, "--workers", "2", "--out", str(local), "--logs"]) == 0
    printed = capsys.readouterr().out
    assert main([*args, "--workers", "1", "--out", str(serial)]) == 0
    assert main([*args, "--scheduler", dask_cluster.scheduler_address, "--out", str(dask), "--logs"]) == 0
    capsys.readouterr()

    assert comparable(local) == comparable(serial) == comparable(dask)
    runs_csv, summary = comparable(local)
    rows = list(csv.DictReader(runs_csv.splitlines()))
    _check_four_completed_runs(rows, summary)
    execution = json.loads((dask / "summary.json").read_text())["execution"]
    assert execution["backend"] == "dask" and execution["workers"] == 2
    assert "median [5th, 95th percentile]" in printed and "dive to 1 m" in printed
    assert "worst runs" in printed and "profiler simulate" in printed
    _check_one_log_per_run(local, dask, rows)


def _check_four_completed_runs(rows: list[dict], summary: dict) -> None:
    """The sweep's runs.csv rows and summary: four runs, all completed, the dive's settling."""
    assert [int(r["run"]) for r in rows] == list(range(4))
    assert {r["status"] for r in rows} == {"completed"}
    assert all(8 <= float(r["body.time_constant_s"]) <= 12 for r in rows)
    assert summary["outcomes"]["completed"] == 4 and summary["outcomes"]["failed"] == 0
    dive = summary["segments"][0]
    assert dive["done"] == 4 and dive["settling_s"]["n"] == 4
    settling = dive["settling_s"]
    assert settling["p5"] <= settling["p50"] <= settling["p95"] <= settling["max"]
    assert "rms_error_m" in summary["segments"][1] and "overshoot_pct" not in summary["segments"][1]
    assert set(summary["parameters"]) == {"body.time_constant_s", "body.gain_m_per_s_per_mm",
                                          "neutral_offset_mm", "sensors.depth_noise_m"}


def _check_one_log_per_run(local: Path, dask: Path, rows: list[dict]) -> None:
    """--logs: one log per run, locally written or sent back by Dask, with its seed and plant."""
    for folder in (local, dask):
        assert sorted(p.name for p in folder.glob("*.mcap")) == [f"run-{i:04d}.mcap" for i in range(4)]
    from profiler.log import read_log

    contents = read_log(local / "run-0003.mcap")
    assert contents.metadata["run"]["seed"] == rows[3]["sensor_seed"]
    assert "plant.yaml" in contents.attachments


def test_a_worst_runs_plant_file_and_command_re_run_it_alone(tmp_path, capsys):
    mission = write(tmp_path, "m.yaml", MISSION)
    spec = write(tmp_path, "spec.yaml", SPEC)
    out = tmp_path / "out"
    assert main(["sweep", str(mission), "--plants", str(spec), "--runs", "3", "--workers", "1",
                 "--worst", "1", "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    worst = summary["worst"][0]
    assert worst["plant_file"] == f"run-{worst['run']:04d}.plant.yaml"
    command = worst["command"].split()
    assert command[:2] == ["profiler", "simulate"] and (out / worst["plant_file"]).is_file()
    assert worst["command"] in (out / worst["plant_file"]).read_text()
    log = tmp_path / "again.mcap"
    capsys.readouterr()
    assert main([*command[1:], "--log", str(log), "--quiet"]) == 0
    assert main(["report", str(log), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)["segments"]
    row = next(r for r in csv.DictReader((out / "runs.csv").read_text().splitlines()) if int(r["run"]) == worst["run"])
    for i, seg in enumerate(again):
        for key in ("settling_s", "overshoot_pct", "rms_error_m", "piston_travel_mm"):
            if seg.get(key) is not None:
                assert seg[key] == pytest.approx(float(row[f"seg{i}_{key}"]), rel=1e-9, abs=1e-9), (i, key)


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


def test_aborts_are_grouped_by_cause():
    assert sweep.reason_group("depth 4.612 m beyond max_depth_m 4.5 m") == \
        sweep.reason_group("depth 4.530 m beyond max_depth_m 4.5 m") == "depth # m beyond max_depth_m # m"
    assert sweep.reason_group("segment 3 over its timeout 300 s") == "segment # over its timeout # s"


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


def test_the_example_plant_specs_are_valid():
    specs = sorted((ROOT / "sweeps").glob("*.yaml"))
    assert specs
    for path in specs:
        spec = sweep.load_spec(path)
        assert spec.draws, path
        sweep.check_plants(spec, sweep.plan_runs(spec, 0, 200), PlantConfig.model_validate)
