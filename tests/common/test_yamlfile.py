"""YAML files (common.yamlfile): parsed with the place of every key and value, validated with
the places of the errors, read with a missing file or a folder said plainly, values quoted short.
The limits against hostile files are in tests/test_hostile_files.py."""
from __future__ import annotations

import pytest

from common.errors import InputError, Problem
from common.model_params import ActuatorParams
from common.yamlfile import MAX_FILE_BYTES, QUOTE_CHARS, load, parse, quote, validate

TEXT = "name: x\nactuator:\n  gain_mm_per_s_per_v: 0.5\n  travel_mm: [-20, 20]\n"


def test_a_document_knows_where_each_key_and_value_is():
    doc = parse(TEXT, "f.yaml")
    assert doc.data == {"name": "x", "actuator": {"gain_mm_per_s_per_v": 0.5, "travel_mm": (-20, 20)}}
    assert doc.place(("actuator", "gain_mm_per_s_per_v")) == (3, 3)
    assert doc.place(("actuator", "travel_mm", 1)) == (4, 20)
    # a place not written is that of its nearest written ancestor
    assert doc.place(("actuator", "time_constant_s")) == (2, 1)
    assert parse("[]\n", "l.yaml").place(("x",)) == (1, 1)
    assert str(doc.problem(("name",), "bad name")) == "f.yaml:1:1: bad name"
    assert parse("", "e.yaml").data == {}


def test_validation_errors_are_placed_and_said_in_words():
    doc = parse("gain_mm_per_s_per_v: -1\nspeed: 3\n", "a.yaml")
    with pytest.raises(InputError) as e:
        validate(ActuatorParams, doc)
    said = sorted(str(p) for p in e.value.problems)
    assert said == ["a.yaml:1:1: gain_mm_per_s_per_v: input should be greater than or equal to 0.001 (got -1)",
                    "a.yaml:2:1: unknown key 'speed'"]
    assert validate(ActuatorParams, parse("max_voltage_v: 12.0\n")).max_voltage_v == 12.0


def test_a_syntax_error_is_placed():
    with pytest.raises(InputError) as e:
        parse("a: [1, 2\nb: 3\n", "s.yaml")
    (problem,) = e.value.problems
    assert problem.file == "s.yaml" and problem.line is not None and problem.message.startswith("YAML syntax error")


def test_load_says_what_is_wrong_with_the_path(tmp_path):
    (tmp_path / "f.yaml").write_text(TEXT)
    assert load(tmp_path / "f.yaml").data["name"] == "x"
    with pytest.raises(InputError, match="no such file"):
        load(tmp_path / "missing.yaml")
    with pytest.raises(InputError, match="is a directory, not a file"):
        load(tmp_path)
    (tmp_path / "big.yaml").write_text("#" * (MAX_FILE_BYTES + 1))
    with pytest.raises(InputError, match="more than the"):
        load(tmp_path / "big.yaml")


def test_a_long_value_is_quoted_short():
    assert quote("abc") == "'abc'"
    long = quote("x" * 1000)
    assert long.startswith("'" + "x" * (QUOTE_CHARS - 1)) and long.endswith("... (1002 characters)")


def test_a_problem_says_its_place_as_far_as_it_is_known():
    assert str(Problem("m", "f", 2, 3)) == "f:2:3: m" and str(Problem("m", "f")) == "f: m"
    assert str(Problem("m")) == "m"
    assert [str(p) for p in InputError("plain").problems] == ["plain"]
    assert str(InputError([Problem("a", "f", 1), Problem("b")])) == "f:1: a\nb"
