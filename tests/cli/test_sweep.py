"""`profiler sweep`: plant specs, reproducibility, local processes and Dask alike, failures kept."""
import csv
import json
from pathlib import Path

import pytest

from common.errors import InputError
from common.yamlfile import parse
from profiler.cli import main
from profiler.cli import sweep as sweep_command
from profiler.tools import sweep
from sim.plant import PlantConfig
from tests.helpers import command_args, write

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


@pytest.mark.parametrize("options, said", [
    (["--runs", "0"], "--runs 0: must be >= 1"),
    (["--workers", "0"], "--workers 0: must be >= 1"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers is for local runs"),
])
def test_the_command_refuses_options_out_of_range_before_any_run(tmp_path, options, said):
    args = command_args(sweep_command, write(tmp_path, "m.yaml", MISSION), "--plants",
                        write(tmp_path, "spec.yaml", SPEC), "--out", tmp_path / "out", *options)
    assert args.command_fn is sweep_command.command and args.worst == 3
    with pytest.raises(InputError, match=said):
        sweep_command.command(args)
    assert not (tmp_path / "out").exists()
