"""Files that cannot hurt: YAML limits (size, aliases, nesting), YAML 1.2 numbers, tags,
short quotes of values, and numbers the validators must bound. Every case is exit 2 with
the place, never a traceback, a hang or gigabytes."""
import pytest

from common.errors import InputError
from common import yamlfile
from profiler.cli import main

BOMB = """\
a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]
b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]
c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]
d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]
e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]
f: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]
g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]
h: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]
i: &i [*h,*h,*h,*h,*h,*h,*h,*h,*h]
"""
MERGE_BOMB = "a: &a {x: 1}\n" + "".join(
    f"m{k}: &m{k} {{<<: [*{'a' if k == 0 else f'm{k - 1}'}, *{'a' if k == 0 else f'm{k - 1}'}]}}\n"
    for k in range(40))


def problems(text):
    with pytest.raises(InputError) as e:
        yamlfile.parse(text, "f.yaml")
    return str(e.value)


def test_an_alias_bomb_is_refused_at_once():
    msg = problems(BOMB)
    assert msg.startswith("f.yaml:") and "alias" in msg


def test_a_merge_key_bomb_is_refused():
    assert "alias" in problems(MERGE_BOMB)


def test_a_node_that_contains_itself_is_refused():
    msg = problems("segments: &a [*a]\n")
    assert msg.startswith("f.yaml:1:") and "contains itself" in msg
    assert "contains itself" in problems("a: &a {b: *a}\n")


@pytest.mark.parametrize("text", ["[" * 500 + "]" * 500, "a:\n" + "".join("  " * k + f"k{k}:\n" for k in range(1, 500)),
                                  "- " * 500 + "1"])
def test_deep_nesting_is_refused(text):
    assert "nested" in problems(text)


def test_deep_nesting_through_chained_aliases_is_refused():
    lines = ["a0: &a0 " + "[" * 30 + "1" + "]" * 30]
    lines += [f"a{k}: &a{k} " + "[" * 30 + f"*a{k - 1}" + "]" * 30 for k in range(1, 10)]
    assert "nested" in problems("\n".join(lines) + "\n")


def test_a_file_too_big_is_refused_before_parsing(tmp_path):
    p = tmp_path / "big.yaml"
    p.write_text("name: x\nsegments: []\n" + "# padding\n" * 200_000)
    with pytest.raises(InputError) as e:
        yamlfile.load(p)
    assert "bytes" in str(e.value) and str(p) in str(e.value)
    with pytest.raises(InputError):
        yamlfile.parse(p.read_text(), "big.yaml")


def test_yaml_1_2_numbers():
    d = yamlfile.parse("a: 1e-8\nb: 1E+3\nc: .5\nd: 010\ne: 0o17\nf: 0x1F\ng: yes\nh: 1_000\ni: 1:30\nj: true\n"
                       "k: 2024-01-01\nl: null\nm: ~\nn: -0.0\n").data
    assert d["a"] == 1e-8 and isinstance(d["a"], float) and d["b"] == 1000.0 and d["c"] == 0.5
    assert d["d"] == 10 and d["e"] == 15 and d["f"] == 31
    assert d["g"] == "yes" and d["h"] == "1_000" and d["i"] == "1:30" and d["j"] is True
    assert d["k"] == "2024-01-01" and d["l"] is None and d["m"] is None and d["n"] == 0.0


@pytest.mark.parametrize("text", ["a: !!python/object:os.system {}\n", "a: !!python/name:os.system\n",
                                  "!!python/object/apply:os.system [ls]\n", "a: !!set {x}\n", "a: !!binary aGk=\n",
                                  "a: !custom 1\n", "a: !!omap [{x: 1}]\n", "a: !!python/tuple [1]\n",
                                  "!!python/object:os.system {a: 1}\n"])
def test_tags_are_refused_everywhere(text):
    msg = problems(text)
    assert "tag" in msg


def test_plain_explicit_core_tags_are_fine():
    assert yamlfile.parse("a: !!str 5\nb: !!float 1\nc: !!map {x: 1}\n").data == {"a": "5", "b": 1.0, "c": {"x": 1}}


def test_errors_quote_at_most_a_short_prefix_of_a_value(tmp_path, capsys):
    m = tmp_path / "m.yaml"
    m.write_text("name: x\ncontroller: " + "p" * 500_000 + "\nsegments: [{surface: {}}]\n")
    assert main(["validate", str(m)]) == 2
    err = capsys.readouterr().err
    assert f"{m}:2:" in err and len(err) < 2000
    msg = problems("a: *" + "x" * 100_000 + "\n")
    assert len(msg) < 500
    msg = problems("? " + "k" * 100_000 + "\n: 1\n? " + "k" * 100_000 + "\n: 2\n")
    assert "duplicate" in msg and len(msg) < 500


def test_a_huge_integer_is_an_error_with_its_place():
    msg = problems("a: 1\nb: " + "9" * 5000 + "\n")
    assert msg.startswith("f.yaml:2:4:") and len(msg) < 500


@pytest.mark.parametrize("kind", ["mission", "config", "plant", "calibration", "sweep"])
def test_every_file_kind_refuses_the_bomb_with_exit_2(tmp_path, capsys, kind):
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(BOMB)
    mission = tmp_path / "m.yaml"
    mission.write_text("name: x\nsegments: [{surface: {timeout_s: 5}}]\n")
    args = {"mission": ["validate", str(bomb)],
            "config": ["validate", str(mission), "--config", str(bomb)],
            "plant": ["simulate", str(mission), "--plant", str(bomb), "--log", str(tmp_path / "l.mcap")],
            "calibration": ["simulate", str(mission), "--calibration", str(bomb), "--log", str(tmp_path / "l.mcap")],
            "sweep": ["sweep", str(mission), "--plants", str(bomb), "--out", str(tmp_path / "out")]}[kind]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert str(bomb) in err and "alias" in err and "Traceback" not in err
    assert not (tmp_path / "l.mcap").exists()


# -- numbers the validators must bound ---------------------------------------------------------

MISSION = "name: x\nsegments:\n  - dive: {depth_m: 2.0, timeout_s: 300}\n  - surface: {timeout_s: 300}\n"


@pytest.mark.parametrize("config, key", [
    ("actuator: {time_constant_s: 1.0e-6}", "actuator.time_constant_s"),
    ("sensors: {rate_hz: 1.0e-6}", "sensors.rate_hz"),
    ("body: {gain_m_per_s_per_mm: 1.0e-300}", "body.gain_m_per_s_per_mm"),
    ("tracking: {plan_step_s: 1.0e6}", "tracking.plan_step_s"),
    ("body: {time_constant_s: 1.0e6}", "body.time_constant_s"),
    ("link_timeout_s: 1.0e300", "link_timeout_s"),
    ("safety: {not_rising_after_s: 1.0e300}", "safety.not_rising_after_s"),
    ("surface_timeout_s: 1.0e300", "surface_timeout_s"),
    ("safety: {not_rising_after_s: 1.0e5}", "safety.not_rising_after_s"),
    ("link_timeout_s: 3600.0", "link_timeout_s"),
    ("serial: {link_lost_s: 1.0e300}", "serial.link_lost_s"),
])
def test_numbers_that_crash_hang_or_disable_safety_are_refused(tmp_path, capsys, config, key):
    m, f = tmp_path / "m.yaml", tmp_path / "f.yaml"
    m.write_text(MISSION)
    f.write_text(config + "\n")
    assert main(["validate", str(m), "--config", str(f)]) == 2
    err = capsys.readouterr().err
    assert f"{f}:1:" in err and key in err, err


@pytest.mark.parametrize("plant, key", [
    ("actuator: {time_constant_s: 1.0e-6}", "actuator.time_constant_s"),
    ("sensors: {rate_hz: 1.0e-6}", "sensors.rate_hz"),
    ("body: {gain_m_per_s_per_mm: 1.0e-300}", "body.gain_m_per_s_per_mm"),
    ("water: {bottom_m: 1.0e300}", "water.bottom_m"),
    ("faults: [{kind: depth_spike, at_s: 1.0e300, magnitude_m: 1.0}]", "at_s"),
])
def test_plant_numbers_are_bounded(tmp_path, capsys, plant, key):
    m, p = tmp_path / "m.yaml", tmp_path / "p.yaml"
    m.write_text(MISSION)
    p.write_text(plant + "\n")
    assert main(["simulate", str(m), "--plant", str(p), "--log", str(tmp_path / "l.mcap")]) == 2
    err = capsys.readouterr().err
    assert f"{p}:1:" in err and key in err, err


def _numeric_leaves(model, prefix=()):
    from typing import get_args
    from pydantic import BaseModel
    for name, f in model.model_fields.items():
        ann = f.annotation
        kinds = get_args(ann) or (ann,)
        sub = [k for k in kinds if isinstance(k, type) and issubclass(k, BaseModel)]
        if sub:
            yield from _numeric_leaves(sub[0], prefix + (name,))
        elif float in kinds or (int in kinds and bool not in kinds):
            yield prefix + (name,), int if float not in kinds else float


def _nest(path, value):
    out = value
    for p in reversed(path):
        out = {p: out}
    return out


def test_every_numeric_key_of_every_file_kind_is_bounded():
    from pydantic import ValidationError
    from profiler.tools.calibration import CalibrationFile
    from profiler.brain.config import FloatConfig
    from sim.plant import PlantConfig
    for model in (FloatConfig, PlantConfig):
        leaves = list(_numeric_leaves(model))
        assert len(leaves) > 20
        for path, kind in leaves:
            for value in ((10**15, -(10**15)) if kind is int else (1e300, -1e300, 1e-300)):
                with pytest.raises(ValidationError):
                    model.model_validate(_nest(path, value))
    base = {"depth_m": 2.0, "neutral_piston_mm": 1.0, "neutral_drift_mm_per_m": 0.0, "uncertainty_mm": 0.05}
    for key in base:
        for value in (1e300, -1e300):
            with pytest.raises(ValidationError):
                CalibrationFile.model_validate(base | {key: value})


def test_the_readmes_example_config_is_accepted(tmp_path, capsys):
    """docs/controller.md: `estimation.piston_load_psd_v2_s: 1e-8` (a YAML 1.2 float, a string in 1.1)."""
    f = tmp_path / "f.yaml"
    f.write_text("estimation: {piston_load_psd_v2_s: 1e-8}\n")
    m = tmp_path / "m.yaml"
    m.write_text(MISSION)
    assert main(["validate", str(m), "--config", str(f)]) == 0, capsys.readouterr().err


LONG = "x" * 300_000


@pytest.mark.parametrize("kind, text", [
    ("mission", f"name: a\nsegments: [{LONG}]\n"),
    ("mission", f"name: a\nsegments: [{{{LONG}: {{}}}}]\n"),
    ("mission", f"name: a\nsegments: [{{dive: {LONG}}}]\n"),
    ("mission", f"name: a\nsegments: [{{repeat: {LONG}, segments: []}}]\n"),
    ("mission", f"name: a\nsegments: [{{repeat: 2, {LONG}: 1, segments: []}}]\n"),
    ("plant", f"model: {LONG}\n"),
    ("sweep", f"a..{LONG}: {{uniform: [1, 2]}}\n"),
], ids=lambda v: v if len(v) < 20 else v[:12])
def test_no_message_echoes_a_long_value(tmp_path, capsys, kind, text):
    f = tmp_path / "f.yaml"
    f.write_text(text)
    m = tmp_path / "m.yaml"
    m.write_text(MISSION)
    args = {"mission": ["validate", str(f)],
            "plant": ["simulate", str(m), "--plant", str(f), "--log", str(tmp_path / "l.mcap")],
            "sweep": ["sweep", str(m), "--plants", str(f), "--out", str(tmp_path / "o")]}[kind]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert str(f) in err and len(err) < 3000, err[:300]


@pytest.mark.parametrize("text, key", [
    ("depth_m: 2.0\nneutral_piston_mm: 1.0e6\nuncertainty_mm: 0.05\n", "neutral_piston_mm"),
    ("depth_m: 2.0\nneutral_piston_mm: 1.0\nuncertainty_mm: 1.0e6\n", "uncertainty_mm"),
    ("depth_m: 1.0e6\nneutral_piston_mm: 1.0\nuncertainty_mm: 0.05\n", "depth_m"),
])
def test_calibration_numbers_are_bounded(tmp_path, text, key):
    from profiler.tools.calibration import load_calibration
    p = tmp_path / "cal.yaml"
    p.write_text(text)
    with pytest.raises(InputError, match=key):
        load_calibration(p)


@pytest.mark.parametrize("plant, key", [
    ("neutral_offset_mm: 1.0e6", "neutral_offset_mm"),
    ("model: physical\nphysical: {density_layers: [{depth_m: 1.0, density_kg_per_m3: 1.0e-3}]}", "density_kg_per_m3"),
])
def test_more_plant_numbers_are_bounded(tmp_path, capsys, plant, key):
    m, p = tmp_path / "m.yaml", tmp_path / "p.yaml"
    m.write_text(MISSION)
    p.write_text(plant + "\n")
    assert main(["simulate", str(m), "--plant", str(p), "--log", str(tmp_path / "l.mcap")]) == 2
    assert key in capsys.readouterr().err
