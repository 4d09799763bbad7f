"""The mission's figures (profiler.flight.metrics): the streaming recorder agrees with the
array version."""
import pytest

from profiler.flight.metrics import MissionMetrics, step_metrics
from tests.test_paper import fly_step


def test_streaming_metrics_agree_with_the_array_version():
    t, z, _ = fly_step("pid", 0.5, 1.5, hold_s=120)
    mm = MissionMetrics()
    for ti, zi in zip(t, z):
        mm.update(ti, 0, "dive", "dive", 1.5, 1.5, zi, 0.0, 0.0)
    a, b = mm.segments[0].step, step_metrics(t, z, 0.5, 1.5)
    assert a.overshoot_pct == pytest.approx(b.overshoot_pct) and a.settling_s == b.settling_s
