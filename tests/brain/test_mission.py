"""Mission files: good ones load and unroll, bad ones give every problem with its place."""
import textwrap

import pytest

from common.errors import InputError
from profiler.brain.config import FloatConfig
from profiler.brain.mission import Dive, Hold, load_mission, parse_mission
from common.yamlfile import parse
from hypothesis import given
from hypothesis import strategies as st
from tests.helpers import FAST, cli, trees, write, yaml_text

GOOD = """\
name: example-cycle
controller: pid
limits:
  max_depth_m: 4.5
  max_duration_s: 3600
segments:
  - dive:    {depth_m: 1.5, timeout_s: 300}
  - hold:    {depth_m: 1.5, duration_s: 120}
  - profile: {to_depth_m: 3.0, speed_m_s: 0.05}
  - hold:    {duration_s: 60}
  - surface: {timeout_s: 300}

  - repeat: 3
    segments:
      - dive: {depth_m: 3.0, timeout_s: 300}
      - surface: {timeout_s: 300}
"""


def problems(text: str, config: FloatConfig = FloatConfig()) -> list[str]:
    with pytest.raises(InputError) as e:
        parse_mission(parse(textwrap.dedent(text), "m.yaml"), config)
    return [str(p) for p in e.value.problems]


def test_design_example_loads_and_unrolls():
    m = parse_mission(parse(GOOD, "m.yaml"), FloatConfig())
    assert m.name == "example-cycle" and m.controller == "pid"
    assert m.limits.max_depth_m == 4.5 and m.limits.max_duration_s == 3600
    kinds = [s.kind for s in m.segments]
    assert kinds == ["dive", "hold", "profile", "hold", "surface"] + ["dive", "surface"] * 3
    assert [s.index for s in m.segments] == list(range(11))
    assert isinstance(m.segments[0].spec, Dive) and m.segments[0].spec.depth_m == 1.5
    assert isinstance(m.segments[3].spec, Hold) and m.segments[3].spec.depth_m is None
    assert m.segments[5].line == 15 and m.segments[7].line == 15  # unrolled copies keep their place


def test_limits_default_from_the_float_configuration():
    m = parse_mission(parse("name: a\nsegments:\n  - surface: {}\n", "m.yaml"), FloatConfig())
    assert m.limits == FloatConfig().limits and m.controller is None


@pytest.mark.parametrize("text, expected", [
    ("name: a\nsegments:\n  - dive: {depth_m: -1.5}\n",
     ["m.yaml:3:12: depth_m: input should be greater than 0 (got -1.5)"]),
    ("name: a\nsegments:\n  - dive: {depth_m: 1.5, depth_m: 2}\n",
     ["m.yaml:3:26: duplicate key 'depth_m' (first at line 3)"]),
    ("name: a\nsegments:\n  - swim: {depth_m: 1.5}\n",
     ["m.yaml:3:5: unknown segment 'swim' (one of dive, hold, profile, surface, actuator_step, piston_step, repeat)"]),
    ("name: a\nsegments:\n  - hold: {duration_s: ten}\n",
     ["m.yaml:3:12: duration_s: input should be a valid number (got 'ten')"]),
    ("name: a\nsegments:\n  - hold: {duration_s: true}\n",
     ["m.yaml:3:12: duration_s: input should be a valid number (got True)"]),
    ("name: a\nsegments:\n  - dive: {depth_m: .inf}\n",
     ["m.yaml:3:21: inf is not a finite number"]),
    ("name: a\nlimits: {max_depth_m: 4.5}\nsegments:\n  - dive: {depth_m: 5}\n",
     ["m.yaml:4:12: dive.depth_m: 5 m is beyond max_depth_m 4.5 m"]),
    ("name: a\nsegments:\n  - profile: {to_depth_m: 2}\n",
     ["m.yaml:3:5: missing key 'speed_m_s'"]),
    ("name: a\nsegments:\n  - dive: {depth_m: 1, speed: 3}\n",
     ["m.yaml:3:24: unknown key 'speed': did you mean 'speed_m_s'?"]),
    ("name: a\nsegments:\n  - repeat: 0\n    segments: [{surface: {}}]\n",
     ["m.yaml:3:5: repeat must be a whole number >= 1, got 0"]),
    ("name: a\nsegments:\n  - dive: {depth_m: 1}\n    hold: {duration_s: 3}\n",
     ["m.yaml:3:5: a segment has exactly one kind (dive, hold, profile, surface, actuator_step, piston_step), "
      "got dive, hold"]),
    ("name: a\nsegments: []\n",
     ["m.yaml:2:1: segments must be a non-empty list"]),
    ("segments:\n  - surface: {}\n", ["m.yaml:1:1: missing key 'name'"]),
    ("name: a\nsegments:\n  - [1, 2\n", ["m.yaml:4:1: YAML syntax error: while parsing a flow sequence expected "
                                         "',' or ']', but got '<stream end>'"]),
    ("- 1\n- 2\n", ["m.yaml:1:1: a mission must be a mapping with name and segments"]),
])
def test_bad_missions_name_the_place(text, expected):
    assert problems(text) == expected


def test_every_problem_is_reported_at_once():
    text = """\
    name: a
    controler: pid
    limits: {max_depth_m: 4.5}
    segments:
      - dive: {depth_m: -1}
      - dive: {depth_m: 9}
      - hold: {}
    """
    assert problems(text) == [
        "m.yaml:2:1: unknown key 'controler': did you mean 'controller'?",
        "m.yaml:5:12: depth_m: input should be greater than 0 (got -1)",
        "m.yaml:7:5: missing key 'duration_s'",
        "m.yaml:6:12: dive.depth_m: 9 m is beyond max_depth_m 4.5 m",
    ]


def test_missing_file(tmp_path):
    with pytest.raises(InputError) as e:
        load_mission(tmp_path / "nope.yaml", FloatConfig())
    assert str(e.value) == f"{tmp_path / 'nope.yaml'}: no such file"


def test_example_missions_are_valid():
    from pathlib import Path
    missions = sorted((Path(__file__).parents[2] / "missions").glob("*.yaml"))
    assert len(missions) >= 4
    for path in missions:
        assert load_mission(path, FloatConfig()).segments


@FAST
@given(st.text(max_size=300))
def test_any_text_as_a_mission_is_loaded_or_refused_cleanly(text):
    try:
        parse_mission(parse(text, "m.yaml"), FloatConfig())
    except InputError as e:
        assert e.problems and all(p.file == "m.yaml" for p in e.problems)


@FAST
@given(trees)
def test_any_yaml_tree_as_a_mission(tree):
    try:
        parse_mission(parse(yaml_text(tree), "m.yaml"), FloatConfig())
    except InputError as e:
        assert e.problems


def test_unknown_keys_get_a_did_you_mean(tmp_path, capsys):
    m = write(tmp_path, "m.yaml", "name: x\nsegments:\n  - surface: {hold: 30}\n")
    code, _, err = cli(capsys, "validate", m)
    assert code == 2 and f"{m}:3:15: unknown key 'hold': did you mean 'hold_s'?" in err
