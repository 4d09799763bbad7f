"""Float configuration files (profiler.brain.config): errors with their places, the paper's float file
the default with every key, and any YAML tree loaded or refused cleanly."""
import pytest
from hypothesis import given

from common.errors import InputError
from common.yamlfile import parse
from profiler.brain.config import parse_config
from profiler.cli import main
from tests.brain.test_mission import GOOD
from tests.helpers import FAST, ROOT, trees, yaml_text


def test_config_errors_have_places_too(tmp_path, capsys):
    cfg = tmp_path / "float.yaml"
    cfg.write_text("actuator:\n  gain_mm_per_s_per_v: 0\n")
    good = tmp_path / "good.yaml"
    good.write_text(GOOD)
    assert main(["validate", str(good), "--config", str(cfg)]) == 2
    assert capsys.readouterr().err == (f"{cfg}:2:3: actuator.gain_mm_per_s_per_v: input should be "
                                       "greater than or equal to 0.001 (got 0)\n")


@FAST
@given(trees)
def test_any_yaml_tree_as_a_float_configuration(tree):
    try:
        parse_config(parse(yaml_text(tree), "f.yaml"))
    except InputError as e:
        assert e.problems


def test_the_paper_float_file_is_the_default_with_every_key():
    from profiler.brain.config import FloatConfig, load_config

    config, text = load_config(ROOT / "floats/paper.yaml")
    assert config.model_dump().items() <= FloatConfig().model_dump().items()
    assert set(config.model_fields_set) == set(FloatConfig.model_fields), "floats/paper.yaml lacks a key"
    sea, _ = load_config(ROOT / "floats/sea.yaml")
    assert sea.water_density_kg_m3 > 1020 and sea.limits.max_depth_m > config.limits.max_depth_m / 2


def test_a_hold_loop_that_would_hunt_on_a_float_without_drag_is_refused():
    from profiler.brain.config import MIN_HOLD_LOOP_DAMPING, FloatConfig, Tracking, hold_loop_damping

    # one stage of 3 s (the default before) left the loop 0.18 of damping there: it hunted on
    # the physical plant; two stages of 1.1 s leave 0.26
    assert hold_loop_damping(Tracking(hold_smoothing_s=3.0, hold_smoothing_poles=1)) == pytest.approx(0.18, abs=0.01)
    assert hold_loop_damping(Tracking()) > 0.25
    assert hold_loop_damping(Tracking(hold_smoothing_s=0.0)) == pytest.approx(0.7)  # the gains' own
    with pytest.raises(ValueError, match="would have a damping of -0.16"):
        FloatConfig.model_validate({"tracking": {"hold_smoothing_s": 3.0}})  # two stages of 3 s
    assert MIN_HOLD_LOOP_DAMPING <= hold_loop_damping(Tracking(hold_smoothing_s=2.0, hold_smoothing_poles=1))
