"""The composition (profiler.cli.compose), the one place that builds the brain, the HALs and the
logs: a calibration starts the brain at its neutral, the calibration is the one given, else the
configuration's (relative to it), never picked up silently; the files load in order, checked."""
from __future__ import annotations

import argparse

import pytest
from pydantic import ValidationError

from common.errors import InputError
from common.yamlfile import parse
from hal.types import Hal
from profiler.brain.config import FloatConfig
from profiler.brain.mission import parse_mission
from profiler.cli import compose
from profiler.tools.calibration.file import CalibrationFile
from tests.helpers import SHORT_MISSION, write

CAL = "depth_m: 2.0\nneutral_piston_mm: 3.5\nuncertainty_mm: 0.05\n"


def test_a_calibration_starts_the_brain_at_its_neutral():
    config = FloatConfig()
    mission = parse_mission(parse(SHORT_MISSION), config)
    plain = compose.build_brain(mission, config)
    assert plain.controller == "tracking" and plain.config is config
    calibration = CalibrationFile(depth_m=0.0, neutral_piston_mm=3.5, uncertainty_mm=0.05)
    calibrated = compose.build_brain(mission, config, calibration)
    assert calibrated.config.neutral_offset_mm == pytest.approx(3.5) and config.neutral_offset_mm == 0.0


def test_the_calibration_is_the_one_given_else_the_configurations_else_none(tmp_path):
    cal = write(tmp_path, "floats/cal.yaml", CAL)
    given = compose.load_calibration(str(cal), FloatConfig(), "", None)
    assert given.how == "--calibration" and given.source == str(cal)
    assert compose.load_calibration(None, FloatConfig(), "", None) is None
    text = "calibration: cal.yaml\n"
    config_file = write(tmp_path, "floats/f.yaml", text)
    named = compose.load_calibration(None, FloatConfig(calibration="cal.yaml"), text, str(config_file))
    assert named.how == "the float configuration" and named.source == str(tmp_path / "floats" / "cal.yaml")
    with pytest.raises(InputError, match=r"f\.yaml:1:1: calibration: .*gone\.yaml: no such file"):
        compose.load_calibration(None, FloatConfig(calibration="gone.yaml"), "calibration: gone.yaml\n",
                                 str(config_file))


def test_the_inputs_load_in_order_and_the_simulator_is_a_hal(tmp_path):
    args = argparse.Namespace(config=str(write(tmp_path, "f.yaml", "surface_duration_s: 0.5\n")),
                              mission=str(write(tmp_path, "m.yaml", SHORT_MISSION)), calibration=None)
    inputs = compose.load_inputs(args)
    assert inputs.config.surface_duration_s == 0.5 and inputs.mission.name == "short" and inputs.calibration is None
    plant = compose.plant_from_data({"initial": {"depth_m": 1.0}})
    with compose.sim_hal(plant, 4) as hal:
        assert isinstance(hal, Hal)
        assert hal.read().t_s == 0.0 and hal.truth().depth_m == 1.0
    with pytest.raises(ValidationError):
        compose.plant_from_data({"initial": {"depth_m": -1.0}})
