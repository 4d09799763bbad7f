"""The float's model parameters (common.model_params): the paper's values by default, the
piston's travel ordered and bounded, and the quantities derived from them."""
from __future__ import annotations

import pytest
from pydantic import ValidationError

from common.model_params import ActuatorParams, BodyParams, SensorParams


def test_the_defaults_are_the_papers_float():
    a, b, s = ActuatorParams(), BodyParams(), SensorParams()
    assert (a.gain_mm_per_s_per_v, a.time_constant_s, a.max_voltage_v) == (0.444, 0.09, 14.0)
    assert a.travel_mm == (-25.0, 25.0)
    assert (b.gain_m_per_s_per_mm, b.time_constant_s) == (0.0156, 10.1)
    assert s.rate_hz == 50.0


def test_the_derived_quantities():
    assert ActuatorParams().max_speed_mm_s == pytest.approx(0.444 * 14.0)
    assert ActuatorParams(gain_mm_per_s_per_v=1.0, max_voltage_v=12.0).max_speed_mm_s == 12.0
    assert SensorParams().dt_s == 0.02 and SensorParams(rate_hz=10.0).dt_s == 0.1


@pytest.mark.parametrize("travel_mm, said", [
    ((10.0, -10.0), "low < high"),
    ((5.0, 5.0), "low < high"),
    ((-600.0, 0.0), "within ±500 mm"),
    ((0.0, 0.5), "span at least 1 mm"),
])
def test_the_travel_is_ordered_and_bounded(travel_mm, said):
    with pytest.raises(ValidationError, match=said):
        ActuatorParams(travel_mm=travel_mm)
    assert ActuatorParams(travel_mm=(-1.0, 0.0)).travel_mm == (-1.0, 0.0)
