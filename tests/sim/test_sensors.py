"""The simulated sensors (sim.sensors): what they draw from the generator they are given."""
from __future__ import annotations

import numpy as np
import pytest

from sim.plant_file import PlantConfig
from sim.sensors import Sensors


def test_sensors_draw_from_the_given_generator():
    config = PlantConfig()
    a = Sensors(config.sensors, (), np.random.default_rng(3))
    n = np.random.default_rng(3).standard_normal(4)
    s0, s1 = a.measure(0.0, 1.0, 0.0), a.measure(0.02, 1.0, 0.0)
    assert s0.piston_mm == pytest.approx(0.3 * n[1]) and s1.piston_mm == pytest.approx(0.3 * n[3])
    assert s0.depth_m == pytest.approx(round((1.0 + 0.002 * n[0]) / 0.002) * 0.002)
