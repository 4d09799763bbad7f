"""Neutral-buoyancy calibration (`profiler calibrate`, docs/calibrate.md, the paper's §4.2):
the float finds its own trim by holding a depth and estimating the piston position of neutral
buoyancy x_n from what it measures, with an uncertainty that says when it is good enough.

By job:

- `file`       the calibration file: its model, reading, writing, and a configuration started from it
- `estimator`  x_n from one hold's readings, exact for any motion in the window, with its uncertainty
- `routine`    the calibration mission and the Calibrator that ends each hold once converged

Everything is importable from `profiler.tools.calibration` itself.
"""
from __future__ import annotations

from profiler.tools.calibration.estimator import (
    HoldEstimator,
    NeutralEstimate,
    fit_line,
    neutral_from_hold,
    window_mean,
)
from profiler.tools.calibration.file import (
    CalibrationFile,
    CalibrationPoint,
    LearntParams,
    apply_calibration,
    calibration_text,
    load_calibration,
    parse_calibration,
    write_atomically,
)
from profiler.tools.calibration.routine import Calibrator, PointResult, Supervised, calibration_mission_text

__all__ = ["CalibrationFile", "CalibrationPoint", "Calibrator", "HoldEstimator", "LearntParams",
           "NeutralEstimate", "PointResult", "Supervised", "apply_calibration", "calibration_mission_text",
           "calibration_text", "fit_line", "load_calibration", "neutral_from_hold", "parse_calibration",
           "window_mean", "write_atomically"]
