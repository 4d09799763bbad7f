"""What crosses the hardware boundary (hal.types): a sample's defaults, the truth read by name
only, records made in one call, and the Hal and Timed protocols checked at run time."""
from __future__ import annotations

import dataclasses

import pytest

from hal.types import Hal, LinkStatus, Sample, Timed, Truth, make_record


def test_a_sample_is_present_and_without_a_link_unless_said():
    s = Sample(1.0, 2.0, None)
    assert (s.missing, s.link, s.piston_mm) == (False, None, None)
    assert make_record(Sample, (1.0, 2.0, None, False, None)) == s


def test_the_truth_is_read_by_name_only():
    truth = make_record(Truth, (0.0, 1.5, -0.01, 3.0, 2.5))
    assert (truth.depth_m, truth.neutral_piston_mm) == (1.5, 2.5)
    with pytest.raises(TypeError):
        truth[1]


def test_a_link_status_is_frozen_and_new_counters_default_to_zero():
    fields = {f.name: 0 for f in dataclasses.fields(LinkStatus) if f.default is dataclasses.MISSING}
    status = LinkStatus(**{**fields, "connected": True, "failsafe": False})
    assert (status.frames_rejected, status.clock_jumps) == (0, 0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        status.frames_ok = 1


class _Board:
    sample_period_s = 0.02
    received_s = None

    def read(self): ...
    def command(self, voltage_v): ...
    def drop_weight(self): ...
    def failsafe(self): ...
    def truth(self): ...
    def close(self): ...
    def __enter__(self): ...
    def __exit__(self, *exc): ...


def test_the_protocols_are_checked_at_run_time():
    assert isinstance(_Board(), Hal) and isinstance(_Board(), Timed)
    assert not isinstance(object(), Hal) and not isinstance(object(), Timed)

    class NoDropWeight(_Board):
        drop_weight = None

    assert not isinstance(NoDropWeight(), Hal)
