"""The paper's cascade reproduces its step responses on the identified plant without noise
(docs/design.md#measuring-a-step: PI 1 m step about 34 % / 45 s, PID about 17 % / 52 s, PI 3.7 -> 1.5 m about 100 s)."""
import numpy as np
import pytest

from tests.helpers import fly_simulated
from profiler.brain.config import FloatConfig
from profiler.flight.metrics import step_metrics

QUIET = {"depth_noise_m": 0.0, "depth_resolution_m": 0.0, "piston_noise_mm": 0.0}


def fly_step(controller: str, start_m: float, target_m: float, hold_s: float = 300.0):
    """From rest at start_m (piston at neutral, integrator 0), hold target_m."""
    flight = fly_simulated(f"name: step\ncontroller: {controller}\nsegments:\n"
                           f"  - hold: {{depth_m: {target_m}, duration_s: {hold_s}}}\n",
                           {"sensors": QUIET, "initial": {"depth_m": start_m}},
                           config=FloatConfig.model_validate({"sensors": QUIET}))
    t = np.array([truth.t_s for truth in flight.truths])
    z = np.array([truth.depth_m for truth in flight.truths])
    return t, z, flight.ticks[-1]


@pytest.mark.parametrize("controller, overshoot_pct, settling_s", [
    ("pi", 34.0, 45.0),
    ("pid", 17.0, 52.0),
])
def test_one_metre_step_matches_the_paper(controller, overshoot_pct, settling_s):
    t, z, last = fly_step(controller, 0.5, 1.5, hold_s=900)
    m = step_metrics(t, z, 0.5, 1.5)
    assert m.overshoot_pct == pytest.approx(overshoot_pct, abs=1.5)
    assert m.settling_s == pytest.approx(settling_s, abs=2.0)
    # Zero steady-state error, reached slowly: the integral action is weak.
    assert abs(z[int(300 / 0.02)] - 1.5) < 0.015
    assert abs(m.final_error_m) < 0.001
    assert abs(last.integrator_mm) < 0.01                 # the integrator finds x_n = 0 (§4.2)


def test_figure_11_trial_settles_in_about_100_s():
    t, z, _ = fly_step("pi", 3.7, 1.5, hold_s=400)
    m = step_metrics(t, z, 3.7, 1.5)
    assert m.settling_s == pytest.approx(100.0, abs=5.0)
    assert abs(m.final_error_m) < 0.02                    # the paper's ±0.02 m


def test_integrator_settles_on_an_untold_neutral_offset():
    flight = fly_simulated("name: h\ncontroller: pi\nsegments:\n  - hold: {depth_m: 1.5, duration_s: 900}\n",
                           {"sensors": QUIET, "initial": {"depth_m": 1.5, "piston_mm": 3.0},
                            "neutral_offset_mm": 3.0},
                           config=FloatConfig.model_validate({"sensors": QUIET}))
    tick = flight.ticks[-1]
    # The P inner loop's offset is zero here (no pressure load): integrator = x_n.
    assert tick.integrator_mm == pytest.approx(3.0, abs=0.05)
