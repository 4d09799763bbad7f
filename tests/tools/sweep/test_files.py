"""A sweep's files (profiler.tools.sweep.files): one CSV row per planned run, runs not run said
so, run names sorted as numbers, and an output folder that is not a sweep's refused."""
from __future__ import annotations

import csv

import pytest

from common.errors import InputError
from profiler.tools.sweep.files import CSV_SEGMENT_FIELDS, prepare_out, run_name, runs_csv
from profiler.tools.sweep.runs import RunResult
from profiler.tools.sweep.spec import plan_runs
from tests.cli.test_sweep import SPEC, spec_of


def test_runs_csv_has_a_row_per_planned_run_with_its_draws():
    spec = spec_of(SPEC)
    plans = plan_runs(spec, 0, 3)
    done = RunResult(1, plans[1].sensor_seed, "aborted", reason="depth 4.6 m beyond max\nmore", duration_s=12.5,
                     ticks=625, segments=[{"segment": 0, "outcome": "aborted", "duration_s": 12.5}])
    rows = list(csv.DictReader(runs_csv(plans, [done], spec, 1).splitlines()))
    assert [r["run"] for r in rows] == ["0", "1", "2"]
    assert rows[0]["status"] == "not_run" and rows[0]["reason"] == "not run"
    assert (rows[1]["status"], rows[1]["reason"], rows[1]["ticks"]) == ("aborted", "depth 4.6 m beyond max", "625")
    assert rows[1]["seg0_outcome"] == "aborted" and len(rows[1]) == 6 + len(spec.draws) + len(CSV_SEGMENT_FIELDS)
    assert float(rows[2][spec.draws[0].name]) == pytest.approx(plans[2].drawn[0])


def test_run_names_sort_as_numbers():
    assert run_name(7, 10) == "run-0007" and run_name(12345, 20000) == "run-12345"
    assert sorted(run_name(i, 20000) for i in (9999, 10000)) == ["run-09999", "run-10000"]


def test_an_output_folder_is_made_reused_or_refused(tmp_path):
    out = tmp_path / "out"
    prepare_out(out)
    (out / "summary.json").write_text("{}")
    (out / "run-0001.plant.yaml").write_text("")
    (out / "notes.txt").write_text("mine")
    prepare_out(out)  # an earlier sweep's: its files go, the rest stays
    assert [p.name for p in out.iterdir()] == ["notes.txt"]
    with pytest.raises(InputError, match="not empty and holds no earlier sweep"):
        prepare_out(out)
    with pytest.raises(InputError, match="must be a folder"):
        prepare_out(out / "notes.txt")
