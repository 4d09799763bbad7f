"""The piston-invalid timer (profiler.brain.supervisor.piston_invalid): the piston reading alone
missing for the link time-out is a fault, once."""
from __future__ import annotations

from profiler.brain.config import FloatConfig
from profiler.brain.supervisor.piston_invalid import PistonInvalid
from tests.helpers import DT


def test_the_piston_invalid_timer_fires_once_at_the_link_time_out():
    config = FloatConfig()
    detector = PistonInvalid(config)
    found = [k for k in range(100) if detector.check(None, 2.0) is not None]
    assert found == [round(config.link_timeout_s / DT) - 1]


def test_a_piston_reading_missing_now_and_then_or_with_the_depth_is_not_invalid():
    detector = PistonInvalid(FloatConfig())
    # every other reading missing: each valid one starts the count again
    assert not any(detector.check(None if k % 2 else 0.0, 2.0) for k in range(1000))
    # both missing: the link, the executive's to judge
    assert not any(detector.check(None, None) for _ in range(1000))
