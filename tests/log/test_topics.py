"""The log's topics (profiler.log.topics): each topic's JSON schema is its field table, the
nullable fields may be null, the required fields are fields of the table, and the replay's
inputs come first."""
from __future__ import annotations

import json

import jsonschema
import pytest

from profiler.log.topics import FLOAT_STATE, REQUIRED, STATE, T_S, TOPICS, Field, json_type, schema


def test_a_fields_json_type_is_its_kinds_or_null_when_nullable():
    assert json_type(Field("n", "segment", "", False, "a segment")) == "integer"
    assert json_type(Field("d", "number", "m", True, "a depth")) == ["number", "null"]


@pytest.mark.parametrize("spec", TOPICS, ids=lambda s: s.topic)
def test_every_topics_schema_is_its_field_table(spec):
    doc = json.loads(schema(spec.title, spec.description, spec.fields))
    assert doc["title"] == spec.title and doc["required"] == [f.name for f in spec.fields]
    assert list(doc["properties"]) == [f.name for f in spec.fields]
    assert len(set(doc["required"])) == len(spec.fields)       # no field twice
    assert spec.fields[0] == T_S                                  # every record has its time first
    assert REQUIRED[spec.topic] <= set(doc["required"])
    jsonschema.Draft202012Validator.check_schema(doc)


def test_a_state_record_validates_and_a_null_is_only_where_the_table_allows_it():
    validator = jsonschema.Draft202012Validator(json.loads(schema(STATE.title, STATE.description, STATE.fields)))
    record = {f.name: {"number": 0.0, "segment": 0, "string": "hold", "bool": False, "object": {}}[f.kind]
              for f in STATE.fields}
    validator.validate(record)
    nullable = [f.name for f in STATE.fields if f.nullable]
    assert "depth_m" in nullable and "t_s" not in nullable
    validator.validate({**record, **{name: None for name in nullable}})
    with pytest.raises(jsonschema.ValidationError):
        validator.validate({**record, "t_s": None})
    exact = [f.exact for f in STATE.fields]
    assert exact == sorted(exact, reverse=True) and STATE.topic == FLOAT_STATE  # the writer's order
