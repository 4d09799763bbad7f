"""The cascade's PID step (profiler.brain.control): the terms' signs and the anti-windup."""
import pytest

from profiler.brain.config import FloatConfig
from profiler.brain.control import PidState, pid_step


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
