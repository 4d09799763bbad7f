"""Records read by name only (common.records.by_name): no indexing, slicing, iterating or
unpacking; attributes, equality, hashing and pickling as any named tuple."""
from __future__ import annotations

import pickle
from typing import NamedTuple

import pytest

from common.records import by_name


@by_name
class Point(NamedTuple):
    t_s: float
    depth_m: float


def test_a_record_is_read_by_name_only():
    p = Point(1.0, 2.0)
    assert (p.t_s, p.depth_m) == (1.0, 2.0) and p == Point(1.0, 2.0) and hash(p) == hash(Point(1.0, 2.0))
    for by_position in (lambda: p[0], lambda: p[:1], lambda: list(p), lambda: tuple(iter(p))):
        with pytest.raises(TypeError, match=r"a Point is read by name \(its fields: t_s, depth_m\)"):
            by_position()
    with pytest.raises(TypeError):
        t, d = p


def test_a_record_pickles_back_to_itself():
    p = Point(0.5, 4.0)
    assert pickle.loads(pickle.dumps(p)) == p


def test_only_named_tuples_can_be_made_so():
    with pytest.raises(TypeError, match="by_name is for named tuples"):
        by_name(type("Plain", (), {}))
