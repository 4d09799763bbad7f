"""The paper's cascade reproduces its step responses on the identified plant without noise
(docs/design.md#measuring-a-step: PI 1 m step about 34 % / 45 s, PID about 17 % / 52 s, PI 3.7 -> 1.5 m about 100 s)."""
import numpy as np
import pytest

from tests.helpers import fly_simulated
from profiler.brain.config import FloatConfig
from profiler.brain.control import PidState, pid_step
from profiler.flight.metrics import MissionMetrics, step_metrics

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


def test_streaming_metrics_agree_with_the_array_version():
    t, z, _ = fly_step("pid", 0.5, 1.5, hold_s=120)
    mm = MissionMetrics()
    for ti, zi in zip(t, z):
        mm.update(ti, 0, "dive", "dive", 1.5, 1.5, zi, 0.0, 0.0)
    a, b = mm.segments[0].step, step_metrics(t, z, 0.5, 1.5)
    assert a.overshoot_pct == pytest.approx(b.overshoot_pct) and a.settling_s == b.settling_s


def test_integrator_settles_on_an_untold_neutral_offset():
    flight = fly_simulated("name: h\ncontroller: pi\nsegments:\n  - hold: {depth_m: 1.5, duration_s: 900}\n",
                           {"sensors": QUIET, "initial": {"depth_m": 1.5, "piston_mm": 3.0},
                            "neutral_offset_mm": 3.0},
                           config=FloatConfig.model_validate({"sensors": QUIET}))
    tick = flight.ticks[-1]
    # The P inner loop's offset is zero here (no pressure load): integrator = x_n.
    assert tick.integrator_mm == pytest.approx(3.0, abs=0.05)


def test_pid_terms_signs_and_anti_windup():
    gains = FloatConfig().paper
    state = PidState(0.0, None)
    # Float 1 m above its target: piston in (negative), integral going negative.
    state, terms = pid_step(state, 1.0, gains, False, (-25.0, 25.0), 0.02)
    assert terms.p_mm == pytest.approx(-9.71) and terms.i_mm == 0.0 and not terms.saturated
    state, terms = pid_step(state, 1.0, gains, False, (-25.0, 25.0), 0.02)
    assert terms.i_mm == pytest.approx(-0.06475 * 0.02)   # trapezoid of two equal errors
    # A huge error saturates the output; the integrator stops growing into the limit.
    for _ in range(1000):
        state, terms = pid_step(state, 10.0, gains, False, (-25.0, 25.0), 0.02)
    assert terms.saturated and terms.piston_ref_mm == -25.0
    frozen = terms.i_mm
    state, terms = pid_step(state, 10.0, gains, False, (-25.0, 25.0), 0.02)
    assert terms.i_mm == frozen
    # Derivative by backward difference.
    _, terms = pid_step(PidState(0.0, 0.5), 0.6, gains, True, (-25.0, 25.0), 0.02)
    assert terms.d_mm == pytest.approx(-32.27 * 0.1 / 0.02)
