"""Smoke tests of benchmarks/campaign.py and benchmarks/safety.py: a few short runs through
their functions, and their pass/fail logic on synthetic rows (a few seconds).

    python -m pytest tests/test_benchmarks_campaign.py
"""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load(name: str):
    path = ROOT / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"bench_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def campaign():
    return _load("campaign")


SHORT = "name: short\nlimits: {max_depth_m: 4.5, max_duration_s: 300}\nsegments:\n" \
        "  - dive: {depth_m: 1.0, timeout_s: 120}\n  - hold: {duration_s: 20}\n  - surface: {timeout_s: 120}\n"


def test_campaign_one_short_run(campaign, monkeypatch):
    monkeypatch.setitem(campaign.MISSIONS, "short", SHORT)
    case = {"controller": "tracking", "float": "nominal", "class": "nominal", "band": "pm30",
            "plant": {}, "mission": "short", "seed": 0}
    rows = campaign.run_cases([case], workers=1, progress=False)
    campaign.add_bounds(rows, [case], workers=1)
    (row,) = rows
    assert row["status"] == "completed" and row["exit_status"] == 0
    assert row["drop_weight"] is False and row["faults"] == [] and row["abort_reason"] is None
    (dive,) = row["dives"]
    assert dive["start_m"] == 0.0 and dive["target_m"] == 1.0
    assert 5.0 < dive["bound_s"] < 30.0
    assert dive["ratio"] == pytest.approx(dive["settling_s"] / dive["bound_s"], rel=1e-2)
    (hold,) = row["holds"]
    assert hold["rms_error_m"] is not None and hold["steady_offset_m"] is not None
    assert campaign.mission_text("short", "pi").splitlines()[1] == "controller: pi"


def test_campaign_plan_is_large_and_deterministic(campaign):
    cases = campaign.plan()
    assert sum(c["controller"] == "tracking" for c in cases) >= 500
    assert cases == campaign.plan()
    assert {c["class"] for c in cases} == set(campaign.CLASSES)


def _row(overshoot_pct=1.0, ratio=1.1, rms_m=0.0005, steady_m=0.0002, band="pm30", status="completed",
         drop=False):
    return {"controller": "tracking", "float": "f", "class": "nominal", "band": band, "mission": "m",
            "seed": 0, "status": status, "drop_weight": drop, "exit_status": 0 if status == "completed" else 3,
            "dives": [{"segment": 0, "overshoot_pct": overshoot_pct, "ratio": ratio}],
            "holds": [{"segment": 1, "rms_error_m": rms_m, "steady_offset_m": steady_m}]}


def _passed(campaign, rows, prefix):
    found = [c for c in campaign.criteria(rows, "tracking") if c["name"].startswith(prefix)]
    assert found, prefix
    return all(c["passed"] for c in found)


def test_campaign_criteria(campaign):
    good = [_row() for _ in range(500)]
    assert all(c["passed"] for c in campaign.criteria(good, "tracking"))
    assert not _passed(campaign, good[:10], "fault-free")  # too few runs
    assert not _passed(campaign, good + [_row(overshoot_pct=6.0, band="x0.5-2")], "dives within x0.5-x2: overshoot")
    assert _passed(campaign, good + [_row(overshoot_pct=4.0, band="x0.5-2")], "dives within x0.5-x2: overshoot")
    assert not _passed(campaign, good + [_row(overshoot_pct=3.0)], "dives within ±30 %: overshoot")
    assert not _passed(campaign, good + [_row(ratio=1.4)], "dives within ±30 %: settling")
    assert not _passed(campaign, good + [_row(ratio=None)], "dives within ±30 %: settling")  # unsettled
    assert not _passed(campaign, good + [_row(ratio=2.6, band="physical")], "dives physical")
    assert not _passed(campaign, good + [_row(rms_m=0.0031)], "holds identified-model floats: RMS")
    assert _passed(campaign, good + [_row(rms_m=0.0045, band="physical")], "holds physical")
    assert not _passed(campaign, [_row(rms_m=0.0015) for _ in range(500)], "holds identified-model floats: median")
    assert not _passed(campaign, good + [_row(steady_m=-0.0051)], "holds: steady offset")
    assert not _passed(campaign, good + [_row(status="aborted")], "fault-free")
    assert not _passed(campaign, good + [_row(drop=True)], "fault-free")
    table = campaign.markdown({"command": "c", "commit": "0" * 40, "runs": 501, "wall_s": 1.0, "workers": 1,
                               "reference_loop_s": None, "summary": campaign.summarise(good),
                               "criteria": {"tracking": campaign.criteria(good, "tracking")}, "rows": good})
    assert "| nominal | tracking | 500 |" in table and "FAIL" not in table


@pytest.fixture(scope="module")
def safety():
    return _load("safety")


def test_safety_invariant_logic(safety):
    deadline = safety.RESCUE_DEADLINE_S
    assert safety.invariant(surfaced=True, first_sign_t_s=None, drop_t_s=None)
    assert not safety.invariant(surfaced=False, first_sign_t_s=None, drop_t_s=None)  # stayed down
    assert safety.invariant(surfaced=False, first_sign_t_s=100.0, drop_t_s=100.0 + deadline)
    assert not safety.invariant(surfaced=True, first_sign_t_s=100.0, drop_t_s=100.1 + deadline)  # late
    assert not safety.invariant(surfaced=False, first_sign_t_s=100.0, drop_t_s=None)
    assert len(safety.combinations()) == 11 + 55 and len(safety.combinations(quick=True)) == 11


SAFETY_SHORT = "name: s\nlimits: {max_depth_m: 40, max_duration_s: 240}\nsegments:\n" \
               "  - dive: {depth_m: 2.0, timeout_s: 120}\n  - hold: {duration_s: 10}\n  - surface: {timeout_s: 120}\n"


def test_safety_short_runs(safety, monkeypatch):
    monkeypatch.setattr(safety, "MISSION", SAFETY_SHORT)
    clean = {"float": "deep nominal", "phase": "diving", "faults_injected": [], "seed": 0,
             "plant": {"water": {"bottom_m": 60.0}, "faults": []}}
    heavy = {**clean, "faults_injected": ["density_layer"],
             "plant": {"water": {"bottom_m": 60.0},
                       "faults": [{"kind": "density_layer", "at_s": 5.0, "neutral_step_mm": 30.0}]}}
    rows = safety.run_cases([clean, heavy], workers=1, progress=False)
    ok, sinking = rows
    assert ok["exit_status"] == 0 and ok["surfaced"] and ok["first_sign_t_s"] is None and ok["invariant_held"]
    assert sinking["first_sign_t_s"] is not None and sinking["first_sign_t_s"] >= 5.0
    assert sinking["invariant_held"] == safety.invariant(sinking["surfaced"], sinking["first_sign_t_s"],
                                                         sinking["drop_weight_t_s"])
    summary = safety.summarise(rows)
    assert summary["all"]["runs"] == 2 and summary["by_fault"]["density_layer"]["runs"] == 1
    assert "runs" in safety.markdown({"command": "c", "commit": "0" * 40, "workers": 1, "wall_s": 1.0,
                                      "summary": summary, "rows": rows})
