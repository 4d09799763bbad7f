"""Each benchmark's table, benchmarks/results/<name>.md, is what its script renders from the
committed <name>.json (`python benchmarks/<name>.py --table`), stamped with the commit and the
reference loop the JSON records, or saying that it records none; nothing is run."""
from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCHMARKS = ROOT / "benchmarks"
RESULTS = BENCHMARKS / "results"
SCRIPTS = sorted(p.stem for p in RESULTS.glob("*.json"))


def _script(name: str, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS))  # stamp, control: imported by name, as when run
    spec = importlib.util.spec_from_file_location(f"bench_table_{name}", BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)
    spec.loader.exec_module(module)
    return module


def test_every_result_has_its_script_and_table():
    assert SCRIPTS, "no results in benchmarks/results/"
    for name in SCRIPTS:
        assert (BENCHMARKS / f"{name}.py").is_file(), f"benchmarks/results/{name}.json: no benchmarks/{name}.py"
        assert (RESULTS / f"{name}.md").is_file(), f"run python benchmarks/{name}.py --table"


@pytest.mark.parametrize("name", SCRIPTS)
def test_the_table_is_the_committed_results(name, monkeypatch):
    results = json.loads((RESULTS / f"{name}.json").read_text(encoding="utf-8"))
    rendered = _script(name, monkeypatch).markdown(results)
    committed = (RESULTS / f"{name}.md").read_text(encoding="utf-8")
    assert rendered == committed, f"benchmarks/results/{name}.md: run python benchmarks/{name}.py --table"
    stamp = rendered.splitlines()[4]
    assert stamp.startswith("commit "), stamp
    if not results.get("commit"):
        assert "not recorded (the results predate the stamp)" in stamp
    else:
        assert results["commit"][:7] in stamp


def test_the_stamp_says_what_the_results_record(monkeypatch):
    stamp = _script("stamp", monkeypatch)
    assert stamp.stamp_line({"commit": "0123abc+dirty", "reference_loop_s": 0.42}).startswith(
        "commit 0123abc+dirty, reference loop 0.42 s (10 million Python additions")
    assert stamp.stamp_line({"commit": "f" * 40}).startswith(f"commit {'f' * 10}, reference loop not recorded")
    assert stamp.stamp_line({"reference_loop_s": [0.3, 0.4]}).startswith(
        "commit not recorded (the results predate the stamp), reference loop 0.3 s before the runs, 0.4 s after")
    head = stamp.commit()
    assert head == "unknown" or head.removesuffix("+dirty").isalnum()
