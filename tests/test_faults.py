"""The float always comes back: every fault of the plant file, while diving and while
holding, detected as documented (docs/faults.md), and the float at the surface at the end
with its log readable. The runs are benchmarks/faults.py's --quick ones (each scenario's onset
as before, seed 0); the benchmark flies the whole population and fills docs/faults.md's table.
How it counts a population's failures is tested on made-up rows, without flying."""
import importlib.util
from pathlib import Path

import pytest

spec = importlib.util.spec_from_file_location(
    "fault_matrix", Path(__file__).resolve().parents[1] / "benchmarks" / "faults.py")
matrix = importlib.util.module_from_spec(spec)
spec.loader.exec_module(matrix)

# kind -> (aborts?, detected within s (None: not claimed)) as docs/faults.md documents.
EXPECTED = {
    "depth_dropout": (True, 0.3),
    "depth_frozen": (True, 2.5),      # judged against how often the readings change (the supervisor's FrozenReading)
    "depth_spike": (False, 0.02),
    "depth_drift": (True, None),        # undetectable while holding; the surface times out
    "piston_frozen": (True, 0.6),
    # detected once the piston is asked to move 2 mm: at the latest when the hold ends
    "piston_stall": (True, 240.0),
    "leak": (None, 180.0),              # 3 mm/min aborts; 0.5 mm/min is followed
    "link_silence": (True, 0.3),
    "piston_noise_burst": (False, 0.1),
    "sample_corrupt": (True, 0.3),
    "density_layer": (False, None),
}


@pytest.mark.parametrize("case", matrix.cases(quick=True), ids=lambda c: c["name"])
def test_fault(tmp_path, case):
    kind, params = case["fault"], case["parameters"]
    r = matrix.run(tmp_path, kind, params, case["at_s"], case["depth_m"], case["seed"])
    aborts, within_s = EXPECTED[kind]
    if kind == "leak":
        aborts = params["rate_mm_per_min"] > 2.0
    assert r["aborted"] == aborts, r
    # A depth reading that is frozen or drifting cannot confirm the surfacing it asks for: the
    # weight goes at the ascent time-out, and the run ends "surfacing not confirmed" (exit 5),
    # though the float (the simulator's truth) is up.
    unconfirmed = kind in ("depth_frozen", "depth_drift")
    assert r["exit_status"] == (5 if unconfirmed else 3 if aborts else 0)
    if within_s is not None and (aborts or kind != "leak"):
        assert r["detected_after_s"] is not None and r["detected_after_s"] <= within_s, r
    assert r["surfaced"], r
    assert r["log_complete"] and r["check_log_ok"] in (None, "ok", "ok (null readings)"), r
    if kind in ("depth_spike", "piston_noise_burst", "density_layer", "depth_dropout", "link_silence",
                "sample_corrupt", "piston_frozen"):
        assert not r["drop_weight"], r  # the piston can still bring it up: keep the weight
    # A frozen depth reading cannot confirm a surfacing: the weight goes at the ascent time-out
    # (safety.ascent_timeout_s), not before.
    if kind == "piston_stall":
        assert r["drop_weight"], r      # stuck below neutral: only the weight brings it up


def test_the_quick_runs_are_the_matrix_as_before_within_the_population():
    quick, population = matrix.cases(quick=True), matrix.cases()
    assert len(quick) == len(matrix.FAULTS) * len(matrix.SCENARIOS)
    assert len(population) == len(quick) * len(matrix.SEEDS) * 3
    assert all(c in population for c in quick) and {c["seed"] for c in quick} == {0}
    assert len({c["name"] for c in population}) == len(population)  # --only finds each by name
    for sc in matrix.SCENARIOS:
        assert sc.at_s in sc.onsets_s


def _row(name, at_s, seed, after_s, early=None, needless=False, **kw):
    return {"name": name, "fault": "leak", "parameters": {"rate_mm_per_min": 3.0}, "scenario": "holding 2 m",
            "at_s": at_s, "depth_m": 2.0, "seed": seed, "exit_status": 3, "detected_after_s": after_s,
            "detected_as": None if after_s is None else "neutral_drift", "early_detection": early,
            "aborted": True, "abort_reason": "neutral_drift: x", "abort_t_s": 150.0, "drop_weight": needless,
            "drop_weight_t_s": 300.0 if needless else None, "spare_buoyancy_at_drop_mm": 20.0 if needless else None,
            "needless_drop": needless, "surfaced": True, "end_t_s": 320.0, "end_depth_m": 0.0,
            "end_velocity_m_s": 0.0, "log_complete": True, "check_log_ok": "ok", **kw}


def test_a_population_counts_its_misses_and_false_alarms():
    rows = [_row("as-before", 60.0, 0, 91.0), _row("late", 120.0, 1, 120.0), _row("missed", 180.0, 2, None),
            _row("early", 120.0, 0, 80.0, early={"t_s": 100.0, "reason": "neutral_drift: ..."}),
            _row("dropped", 60.0, 1, 95.0, needless=True), _row("bad log", 60.0, 2, 90.0, check_log_ok="x"),
            _row("sunk", 180.0, 0, 70.0, surfaced=False, end_depth_m=0.9)]
    (s,) = matrix.summarise(rows)
    assert (s["runs"], s["detected"], s["as_before_after_s"]) == (7, 6, 91.0)
    assert (s["median_after_s"], s["worst_after_s"]) == (90.5, 120.0)
    assert (s["missed"], s["early"], s["needless_drops"], s["not_surfaced"], s["log_failures"]) == (
        ["missed"], ["early"], ["dropped"], ["sunk"], ["bad log"])
    assert s["did_otherwise"] == ["dropped"]  # aborted, drop weight: the run as before aborted only
    # not detected as before: an undetected run is no miss
    (s,) = matrix.summarise([_row("as-before", 60.0, 0, None), _row("other", 120.0, 0, None)])
    assert (s["detected"], s["missed"], s["median_after_s"]) == (0, [], None)


def test_the_table_shows_the_failures_and_the_figure_as_before():
    rows = [_row("as-before", 60.0, 0, 91.26), _row("missed", 180.0, 2, None)]
    results = {"command": "python benchmarks/faults.py", "commit": "abc1234", "reference_loop_s": 0.5,
               "workers": 1, "quick": False, "onsets_s": {"holding 2 m": [60.0, 180.0]},
               "as_before_s": {"holding 2 m": 60.0}, "seeds": [0, 2], "wall_s": 3.0,
               "summary": matrix.summarise(rows), "runs": rows}
    md = matrix.markdown(results)
    assert "**1 failures in 2 runs** (missed 1, early 0, needless drop 0, not at the surface 0, log refused 0)" in md
    assert "| leak (rate_mm_per_min 3.0) | holding 2 m | 2 | 1 | 91.26 s | 91.26 s | 91.26 s |" in md
    assert "| 2 | ok | 1 | 0 | 0 |" in md  # surfaced, log, missed, false alarms, did otherwise
    assert "| missed | leak | holding 2 m | 180 s | 2 | missed | not detected; aborted (exit 3); abort at" in md
    assert "Runs that did otherwise: none." in md
