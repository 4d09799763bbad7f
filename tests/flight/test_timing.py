"""The tick timer (profiler.flight.timing): latency, jitter and missed deadlines."""
import pytest

from profiler.flight.timing import TickTimer


def test_tick_timer_latency_jitter_and_deadlines():
    now = [0.0]
    timer = TickTimer(0.02, clock=lambda: now[0])
    for k, (arrive, late) in enumerate([(0.0, 0.001), (0.02, 0.001), (0.041, 0.025), (0.06, 0.002)]):
        now[0] = arrive + 0.0002
        timer.read_returned()
        now[0] = arrive + late
        t = timer.commanded(k * 0.02, received_s=arrive)
        assert t.latency_s == pytest.approx(late) and t.missed == (late > 0.02)
    s = timer.summary()
    assert s.ticks == 4 and s.missed == 1 and s.latency_max_s == pytest.approx(0.025)
    assert s.jitter_max_s == pytest.approx(0.001)
    assert "1 missed deadlines" in s.describe()
