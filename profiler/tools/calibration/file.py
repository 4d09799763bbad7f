"""The calibration file (docs/calibrate.md): what `profiler calibrate` writes and
`--calibration` reads, and how a float configuration starts from it."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Sequence

from pydantic import Field

from common import yamlfile
from common.errors import InputError
from common.params import Params
from common import outfile

if TYPE_CHECKING:
    from profiler.brain.config import FloatConfig

__all__ = ["CalibrationFile", "CalibrationPoint", "LearntParams", "apply_calibration", "calibration_text",
           "load_calibration", "parse_calibration", "write_atomically"]


class CalibrationPoint(Params):
    """One depth of a calibration run: what the hold there gave."""

    depth_m: float = Field(ge=0, le=11000, description="the window's mean measured depth, m")
    neutral_piston_mm: float = Field(ge=-500, le=500, description="x_n at depth_m, mm")
    uncertainty_mm: float = Field(ge=0, le=100, description="standard uncertainty of neutral_piston_mm, mm")
    hold_s: float = Field(ge=0, le=1e7, description="time held before the estimate converged, s")
    window_s: float = Field(ge=0, le=1e7, description="length of the window the estimate used, s")


class LearntParams(Params):
    """What the brain learnt of its float in flight during the calibration (profiler.brain.learning):
    eq. 9's actuator gain and eq. 10's body gain and time constant, each with its standard
    uncertainty; a missing key was not learnt. `--calibration` starts the next mission from it."""

    actuator_gain_mm_per_s_per_v: float | None = Field(None, gt=0, le=100, description="K_x, mm/s per V (eq. 9)")
    actuator_gain_uncertainty: float | None = Field(None, ge=0, le=100,
                                                    description="its standard uncertainty, mm/s per V")
    body_gain_m_per_s_per_mm: float | None = Field(None, gt=0, le=1, description="K_b, m/s per mm (eq. 10)")
    body_gain_uncertainty: float | None = Field(None, ge=0, le=1, description="its standard uncertainty, m/s per mm")
    body_time_constant_s: float | None = Field(None, gt=0, le=1000, description="tau_b, s (eq. 10)")
    body_time_constant_uncertainty: float | None = Field(None, ge=0, le=1000, description="its standard uncertainty, s")


class CalibrationFile(Params):
    """The calibration file: x_n(z) = neutral_piston_mm + neutral_drift_mm_per_m (z - depth_m)."""

    depth_m: float = Field(ge=0, le=11000, description="where it was measured (the first depth, if several), m")
    neutral_piston_mm: float = Field(ge=-500, le=500, description="neutral piston position at depth_m, mm")
    neutral_drift_mm_per_m: float = Field(
        0.0, ge=-100, le=100, description="d x_n / dz, mm/m: measured when calibrated at several depths, else the "
                         "float configuration's (0 by default)")
    uncertainty_mm: float = Field(ge=0, le=100, description="standard uncertainty of neutral_piston_mm, mm")
    points: tuple[CalibrationPoint, ...] = Field(
        (), description="optional: the per-depth results the line was fitted to")
    learnt: LearntParams | None = Field(
        None, description="optional: the float's model as the brain learnt it in flight (profiler.brain.learning)")

    def neutral_at(self, depth_m: float) -> float:
        """x_n at depth_m, mm."""
        return self.neutral_piston_mm + self.neutral_drift_mm_per_m * (depth_m - self.depth_m)

    @property
    def surface_neutral_mm(self) -> float:
        """x_n extrapolated to the surface, the brain's reference (FloatConfig.neutral_offset_mm)."""
        return self.neutral_at(0.0)


def parse_calibration(doc: yamlfile.Document) -> CalibrationFile:
    """A calibration file from parsed YAML; InputError with the place of every problem."""
    if not isinstance(doc.data, dict):
        raise InputError(doc.problem((), "a calibration file must be a mapping with depth_m, "
                                         "neutral_piston_mm, neutral_drift_mm_per_m, uncertainty_mm"))
    return yamlfile.validate(CalibrationFile, doc)


def load_calibration(path: str | Path) -> tuple[CalibrationFile, str]:
    """Read and validate a calibration file; returns it and its text (to embed in logs)."""
    doc = yamlfile.load(path)
    return parse_calibration(doc), doc.text


def apply_calibration(config: FloatConfig, calibration: CalibrationFile) -> FloatConfig:
    """The float configuration with the calibrated neutral position: the brain's neutral at
    the surface and its drift (x_n(z) = offset + drift z), known to the calibration's
    uncertainty."""
    update: dict = {"neutral_offset_mm": calibration.surface_neutral_mm,
                    "neutral_drift_mm_per_m": calibration.neutral_drift_mm_per_m,
                    "estimation": config.estimation.model_copy(
                        update={"neutral_prior_mm": calibration.uncertainty_mm})}
    learnt = calibration.learnt
    if learnt is not None:
        # what was learnt in flight replaces what the configuration believed
        if learnt.actuator_gain_mm_per_s_per_v is not None:
            update["actuator"] = config.actuator.model_copy(
                update={"gain_mm_per_s_per_v": learnt.actuator_gain_mm_per_s_per_v})
        if learnt.body_gain_m_per_s_per_mm is not None and learnt.body_time_constant_s is not None:
            update["body"] = config.body.model_copy(
                update={"gain_m_per_s_per_mm": learnt.body_gain_m_per_s_per_mm,
                        "time_constant_s": learnt.body_time_constant_s})
    return config.model_copy(update=update)


def _num(value: float, digits: int = 4) -> str:
    text = f"{value:.{digits}f}"
    return "0.0" if float(text) == 0.0 else text


def calibration_text(calibration: CalibrationFile, header: Sequence[str] = ()) -> str:
    """The file's YAML, `header` lines as comments first."""
    lines = [f"# {h}" for h in header]
    c = calibration
    lines += [f"depth_m: {_num(c.depth_m, 3)}",
              f"neutral_piston_mm: {_num(c.neutral_piston_mm)}",
              f"neutral_drift_mm_per_m: {_num(c.neutral_drift_mm_per_m)}",
              f"uncertainty_mm: {_num(c.uncertainty_mm)}"]
    if c.learnt is not None:
        lines.append("learnt:  # in flight (profiler.brain.learning): eq. 9 and 10 as this run found them")
        for key, value in c.learnt.model_dump().items():
            if value is not None:
                lines.append(f"  {key}: {value:.6g}")
    if c.points:
        lines.append("points:")
        for p in c.points:
            lines.append(f"  - {{depth_m: {_num(p.depth_m, 3)}, neutral_piston_mm: {_num(p.neutral_piston_mm)}, "
                         f"uncertainty_mm: {_num(p.uncertainty_mm)}, hold_s: {_num(p.hold_s, 2)}, "
                         f"window_s: {_num(p.window_s, 2)}}}")
    return "\n".join(lines) + "\n"


def write_atomically(path: str | Path, text: str) -> Path:
    """Write the calibration file atomically, only as a regular file (common.outfile):
    returns the file written, a symlink's target."""
    return outfile.write_atomically(path, text, "calibration file")
