"""The ascent detector (profiler.brain.supervisor.ascent): at full buoyancy, a float not rising, or
whose surfacing is never confirmed, lets the drop weight go; a rising float keeps it."""
from __future__ import annotations

import numpy as np

from profiler.brain.config import FloatConfig
from profiler.brain.supervisor.ascent import Ascent
from tests.helpers import DT


def _ascent(config: FloatConfig, depths, full=True):
    a = Ascent(config)
    faults = []
    for k, z in enumerate(depths):
        a.reading(k * DT, z, True)
        f = a.check(k * DT, full)
        if f is not None:
            faults.append((k * DT, f))
    return faults


def test_a_float_sinking_at_full_buoyancy_is_let_go_from_its_readings():
    config = FloatConfig()
    t = np.arange(0, 60, DT)
    faults = _ascent(config, list(10.0 + 0.05 * t))
    assert faults and faults[0][1].kind == "not_rising" and faults[0][0] < 31.0


def test_a_rising_float_and_a_float_at_the_surface_keep_the_weight():
    config = FloatConfig()
    t = np.arange(0, 400, DT)
    assert _ascent(config, list(np.maximum(10.0 - 0.1 * t, 0.0))) == []


def test_readings_that_cannot_tell_let_the_weight_go_at_the_ascent_time_out():
    config = FloatConfig()
    a = Ascent(config)
    a.reading(0.0, 20.0, True)
    kinds = []
    for k in range(int(400 / DT)):
        f = a.check(k * DT, True)   # no readings at all
        if f is not None:
            kinds.append((round(k * DT), f.kind))
            break
    assert kinds and kinds[0][1] == "ascent_timeout"
    assert abs(kinds[0][0] - config.safety.ascent_timeout_s) <= 1


def test_a_float_rising_slowly_but_rising_is_not_not_rising():
    # 1.5 cm/s upward, just over the 1 cm/s the detector asks for, from 10 m
    config = FloatConfig()
    t = np.arange(0, 300, DT)
    assert _ascent(config, list(np.maximum(10.0 - 0.015 * t, 0.0))) == []
