"""The float always comes back: every fault of the plant file, while diving and while
holding, detected as documented (docs/faults.md), and the float at the surface at the end
with its log readable. The scenarios are benchmarks/faults.py's, which fills docs/faults.md's table."""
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


@pytest.mark.parametrize("kind, params", matrix.FAULTS, ids=[f"{k}-{'-'.join(map(str, p.values()))}"
                                                             for k, p in matrix.FAULTS])
@pytest.mark.parametrize("scenario", matrix.SCENARIOS, ids=[s[0] for s in matrix.SCENARIOS])
def test_fault(tmp_path, kind, params, scenario):
    _, at_s, depth_m = scenario
    r = matrix.run(tmp_path, kind, params, at_s, depth_m)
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
