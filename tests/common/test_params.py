"""The base of the file models (common.params): frozen, strict, no unknown key, no NaN or
infinity, no magnitude beyond MAX_MAGNITUDE nor under MIN_MAGNITUDE but 0."""
from __future__ import annotations

import math

import pytest
from pydantic import ValidationError

from common.params import MAX_MAGNITUDE, MIN_MAGNITUDE, Params


class Example(Params):
    depth_m: float = 1.0
    count: int = 0
    span_mm: tuple[float, float] = (0.0, 1.0)
    on: bool = False


def test_good_values_are_kept_and_the_model_is_frozen():
    e = Example.model_validate({"depth_m": 2.5, "count": 3, "span_mm": (1.0, 2.0), "on": True})
    assert (e.depth_m, e.count, e.span_mm, e.on) == (2.5, 3, (1.0, 2.0), True)
    assert Example.model_validate({"depth_m": 0.0}).depth_m == 0.0
    with pytest.raises(ValidationError):
        e.depth_m = 3.0


@pytest.mark.parametrize("data, said", [
    ({"colour": 1}, "extra_forbidden"),
    ({"count": "3"}, "int_type"),                      # strict: no string for a number
    ({"depth_m": math.nan}, "finite_number"),
    ({"depth_m": math.inf}, "finite_number"),
    ({"depth_m": 2 * MAX_MAGNITUDE}, "beyond"),
    ({"count": -2 * int(MAX_MAGNITUDE)}, "beyond"),
    ({"depth_m": MIN_MAGNITUDE / 10}, "not 0 but smaller"),
    ({"span_mm": (0.0, 2 * MAX_MAGNITUDE)}, "beyond"),
])
def test_bad_values_are_refused(data, said):
    with pytest.raises(ValidationError) as e:
        Example.model_validate(data)
    assert said in str(e.value)
