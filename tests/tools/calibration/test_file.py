"""The calibration file (profiler.tools.calibration.file): round trips, refers the neutral to the
surface, a failed write leaves the old file, errors are placed."""
import os

import pytest

from common.errors import InputError
from common.yamlfile import parse
from profiler.brain.config import FloatConfig
from profiler.tools.calibration.file import (
    CalibrationFile,
    apply_calibration,
    calibration_text,
    load_calibration,
    parse_calibration,
    write_atomically,
)
from tests.helpers import write


def test_a_calibration_file_round_trips_and_refers_the_neutral_to_the_surface(tmp_path):
    cal = CalibrationFile(depth_m=2.0, neutral_piston_mm=1.83, neutral_drift_mm_per_m=0.25, uncertainty_mm=0.05)
    path = tmp_path / "cal.yaml"
    write_atomically(path, calibration_text(cal, ["a comment"]))
    back, text = load_calibration(path)
    assert back == cal and text.startswith("# a comment\n")
    assert back.neutral_at(4.0) == pytest.approx(2.33) and back.surface_neutral_mm == pytest.approx(1.33)
    cfg = apply_calibration(FloatConfig(), back)
    assert (cfg.neutral_offset_mm, cfg.neutral_drift_mm_per_m) == (pytest.approx(1.33), 0.25)
    # the depth filter starts knowing the neutral position as well as the calibration did
    assert cfg.estimation.neutral_prior_mm == 0.05
    assert os.listdir(tmp_path) == ["cal.yaml"]   # no temporary file left


def test_a_failed_write_leaves_the_old_file(tmp_path, monkeypatch):
    path = write(tmp_path, "cal.yaml", "old\n")

    def boom(*_):
        raise OSError("disk full")
    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        write_atomically(path, "new\n")
    assert path.read_text() == "old\n" and os.listdir(tmp_path) == ["cal.yaml"]


@pytest.mark.parametrize("text, where", [
    ("depth_m: 2\nneutral_piston_mm: 1.0\nuncertainty_mm: -0.1\n", "3:1: uncertainty_mm"),
    ("depth_m: 2\nneutral_piston_mm: 1.0\nuncertainty_mm: 0.1\ndrift: 3\n", "4:1: unknown key 'drift'"),
    ("depth_m: 2\nneutral_piston_mm: [1]\nuncertainty_mm: 0.1\n", "2:1: neutral_piston_mm"),
    ("depth_m: 2\nneutral_piston_mm: 1\n  uncertainty_mm: 0.1\n", "YAML syntax error"),
    ("- 1\n", "1:1: a calibration file must be a mapping"),
])
def test_calibration_file_errors_are_placed(text, where):
    with pytest.raises(InputError) as e:
        parse_calibration(parse(text, "cal.yaml"))
    assert any(where in str(p) for p in e.value.problems), e.value
