"""A sweep's distributions (profiler.tools.sweep.distributions): each draws within its range from
the generator it is given, its typical value is its centre, and bad parameters are refused."""
from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from profiler.tools.sweep.distributions import Choice, LogUniform, Normal, Uniform


def _draws(d, n: int = 2000) -> np.ndarray:
    rng = np.random.default_rng(5)
    return np.array([d.draw(rng) for _ in range(n)])


def test_uniform_and_loguniform_draw_in_their_range_around_their_typical_value():
    u = Uniform(low=2.0, high=4.0)
    x = _draws(u)
    assert x.min() >= 2.0 and x.max() <= 4.0 and u.typical() == 3.0 and abs(x.mean() - 3.0) < 0.05
    lu = LogUniform(low=0.01, high=1.0)
    y = _draws(lu)
    assert y.min() >= 0.01 and y.max() <= 1.0 and lu.typical() == pytest.approx(0.1)
    assert abs(np.median(np.log10(y)) + 1.0) < 0.05  # uniform in log: the median is the geometric centre


def test_a_truncated_normal_stays_within_its_bounds():
    n = Normal(mean=0.0, std=1.0, min=-0.5, max=2.0)
    x = _draws(n)
    assert x.min() >= -0.5 and x.max() <= 2.0 and n.typical() == 0.0
    free = _draws(Normal(mean=3.0, std=0.5))
    assert abs(free.mean() - 3.0) < 0.05 and abs(free.std() - 0.5) < 0.05
    assert Normal(mean=1.0, std=0.0).draw(np.random.default_rng(0)) == 1.0
    assert Normal(mean=-5.0, std=1.0, min=2.0).typical() == 2.0
    assert Normal(mean=0.0, std=1e-3, min=50.0, max=60.0).draw(np.random.default_rng(0)) == 50.0  # far tail


def test_a_choice_draws_each_option():
    c = Choice(options=(0.001, 0.002, 0.004))
    assert set(_draws(c, 200)) == {0.001, 0.002, 0.004} and c.typical() == 0.001


def test_the_same_generator_draws_the_same_values():
    assert np.array_equal(_draws(Uniform(low=0.0, high=1.0), 10), _draws(Uniform(low=0.0, high=1.0), 10))


@pytest.mark.parametrize("make, said", [
    (lambda: Uniform(low=2.0, high=1.0), "low 2 must not be above high 1"),
    (lambda: LogUniform(low=0.0, high=1.0), "greater than 0"),
    (lambda: Normal(mean=0.0, std=1.0, min=1.0, max=1.0), "min 1 must be below max 1"),
    (lambda: Normal(mean=5.0, std=0.0, max=1.0), "std 0 and mean 5 outside"),
    (lambda: Normal(mean=0.0, std=-1.0), "greater than or equal to 0"),
    (lambda: Choice(options=()), "at least 1"),
])
def test_bad_parameters_are_refused(make, said):
    with pytest.raises(ValidationError, match=said):
        make()
