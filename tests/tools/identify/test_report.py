"""What `profiler identify` writes (profiler.tools.identify.report): the model file is a plant file
and a float configuration with the identified numbers, the JSON numbers are the fit's, and the
summary names both experiments."""
from __future__ import annotations

import json

import pytest

from common.yamlfile import parse
from profiler.brain.config import parse_config
from profiler.tools.identify import report
from sim.plant_file import PlantConfig


def test_the_model_file_holds_the_identified_numbers(default_fit):
    text = report.model_yaml(default_fit, command="profiler identify a.mcap b.mcap")
    assert "profiler identify a.mcap b.mcap" in text
    doc = parse(text, "model.yaml")
    plant = PlantConfig.model_validate(doc.data)
    config = parse_config(doc)[0]
    for model in (plant, config):
        assert model.actuator.gain_mm_per_s_per_v == pytest.approx(default_fit.actuator.gain.value, rel=1e-3)
        assert model.body.time_constant_s == pytest.approx(default_fit.body.time_constant.value, rel=1e-3)


def test_the_numbers_and_the_summary(default_fit):
    numbers = json.loads(json.dumps(report.as_dict(default_fit)))
    assert numbers["actuator"]["gain"]["value"] == pytest.approx(default_fit.actuator.gain.value)
    summary = report.summary(default_fit)
    assert "actuator" in summary and "body" in summary
    assert isinstance(report.cautions(default_fit), list)
