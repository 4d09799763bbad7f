"""The paced HAL (hal.paced): samples handed out at their time, with no wait when the loop is behind."""
import pytest

from hal.paced import PacedHal
from hal.types import Sample


def test_paced_hal_hands_samples_out_at_their_time():
    class Inner:
        sample_period_s = 0.02

        def __init__(self):
            self.k = 0

        def read(self):
            self.k += 1
            return Sample(5.0 + self.k * 0.02, 0.0, 0.0)

    now = [100.0]
    slept = []

    def sleep(dt):
        slept.append(dt)
        now[0] += dt

    hal = PacedHal(Inner(), clock=lambda: now[0], sleep=sleep)
    hal.read()
    assert slept == []
    hal.read()
    assert slept == [pytest.approx(0.02)] and hal.received_s == pytest.approx(100.02)
    now[0] += 0.05  # the loop fell behind: no wait, the sample is already due
    hal.read()
    assert len(slept) == 1
