"""The plant file (sim.plant_file): the full file validates, bad ones are refused with the place,
and any YAML tree validates or is an InputError with the problems."""
import math

import pytest
from hypothesis import given
from pydantic import ValidationError

from common.errors import InputError
from common.yamlfile import parse, validate
from sim.plant_file import PlantConfig
from tests.helpers import FAST, plant_errors, trees, yaml_text


@FAST
@given(trees)
def test_any_yaml_tree_as_a_plant_file(tree):
    try:
        doc = parse(yaml_text(tree), "p.yaml")
        validate(PlantConfig, doc, {} if doc.data is None else doc.data)
    except InputError as e:
        assert e.problems


def test_full_plant_file_validates():
    c = PlantConfig.model_validate({
        "model": "identified",
        "actuator": {"gain_mm_per_s_per_v": 0.444, "time_constant_s": 0.09, "max_voltage_v": 14.0,
                     "travel_mm": (-25.0, 25.0)},
        "body": {"gain_m_per_s_per_mm": 0.0156, "time_constant_s": 10.1},
        "neutral_offset_mm": 0.0, "neutral_drift_mm_per_m": 0.0,
        "sensors": {"rate_hz": 50, "depth_noise_m": 0.002, "depth_resolution_m": 0.002, "piston_noise_mm": 0.3},
        "water": {"bottom_m": 5.0},
        "initial": {"depth_m": 0.0, "piston_mm": 0.0},
        "faults": ({"kind": "depth_dropout", "at_s": 120, "duration_s": 30},
                   {"kind": "depth_frozen", "at_s": 200},
                   {"kind": "depth_spike", "at_s": 50, "magnitude_m": 1.0},
                   {"kind": "depth_drift", "at_s": 100, "rate_m_per_s": 0.001},
                   {"kind": "piston_frozen", "at_s": 100},
                   {"kind": "piston_stall", "at_s": 100},
                   {"kind": "leak", "at_s": 100, "rate_mm_per_min": 0.5},
                   {"kind": "link_silence", "at_s": 100, "duration_s": 5}),
    })
    assert [f.kind for f in c.faults] == ["depth_dropout", "depth_frozen", "depth_spike", "depth_drift",
                                          "piston_frozen", "piston_stall", "leak", "link_silence"]
    assert c.faults[0].end_s == 150.0 and c.faults[1].end_s is None
    assert c == PlantConfig().model_copy(update={"faults": c.faults})


@pytest.mark.parametrize("data, loc", [
    ({"colour": "red"}, ("colour",)),
    ({"body": {"mass_kg": 33}}, ("body", "mass_kg")),
    ({"water": {"bottom_m": "deep"}}, ("water", "bottom_m")),
    ({"sensors": {"depth_noise_m": -0.1}}, ("sensors", "depth_noise_m")),
    ({"sensors": {"piston_noise_mm": -1.0}}, ("sensors", "piston_noise_mm")),
    ({"actuator": {"travel_mm": (25.0, -25.0)}}, ("actuator",)),
    ({"actuator": {"travel_mm": (1.0, 1.0)}}, ("actuator",)),
    ({"water": {"bottom_m": 0.0}}, ("water", "bottom_m")),
    ({"initial": {"depth_m": 6.0}}, ("initial",)),
    ({"water": {"bottom_m": 3.0}, "initial": {"depth_m": 3.5}}, ("initial",)),
    ({"initial": {"piston_mm": 30.0}}, ("initial",)),
    ({"actuator": {"travel_mm": (5.0, 10.0)}}, ("initial",)),   # the default initial piston 0
    ({"actuator": {"travel_mm": (-25.0, 25.0, 30.0)}}, ("actuator", "travel_mm")),
    ({"actuator": {"travel_mm": [-25.0, 25.0]}}, ("actuator", "travel_mm")),  # the loader gives tuples
    ({"initial": {"depth_m": -1.0}}, ("initial", "depth_m")),
    ({"neutral_offset_mm": math.nan}, ("neutral_offset_mm",)),
    ({"neutral_offset_mm": "1.0"}, ("neutral_offset_mm",)),
    ({"model": "magic"}, ("model",)),
    ({"faults": ({"kind": "gremlin", "at_s": 1.0},)}, ("faults", 0)),
    ({"faults": ({"kind": "leak", "at_s": -1.0, "rate_mm_per_min": 0.5},)}, ("faults", 0, "leak", "at_s")),
    ({"faults": ({"kind": "leak", "at_s": 1.0},)}, ("faults", 0, "leak", "rate_mm_per_min")),
    ({"faults": ({"kind": "depth_dropout", "at_s": 1.0, "duration_s": 0.0},)},
     ("faults", 0, "depth_dropout", "duration_s")),
    ({"faults": ({"kind": "depth_spike", "at_s": 1.0, "magnitude_m": 1.0, "size": 2},)},
     ("faults", 0, "depth_spike", "size")),
])
def test_bad_plant_files_are_rejected_with_the_place(data, loc):
    assert loc in [e["loc"] for e in plant_errors(data)]


def test_unknown_model_names_the_known_ones():
    assert PlantConfig.model_validate({"model": "physical"}).model == "physical"  # tests/sim/test_physical.py
    (e,) = plant_errors({"model": "magic"})
    assert "'identified'" in e["msg"] and "'physical'" in e["msg"] and e["loc"] == ("model",)


def test_initial_depth_message_names_the_bottom():
    (e,) = plant_errors({"initial": {"depth_m": 6.0}})
    assert "bottom" in e["msg"]


def test_config_is_frozen():
    c = PlantConfig()
    with pytest.raises(ValidationError):
        c.neutral_offset_mm = 1.0  # type: ignore[misc]
