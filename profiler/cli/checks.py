"""The checks `run`, `calibrate`, `simulate`, `validate` and `preflight` make before anything
moves: the inputs against each other, the confirmation on the float, the hardware."""
from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING, TextIO

from common.errors import InputError
from profiler.tools import preflight
from profiler.cli.common import LoadedCalibration, print_lines
from profiler.brain.config import FloatConfig

if TYPE_CHECKING:
    from profiler.brain.mission import Mission


def add_water_depth(p: argparse.ArgumentParser) -> None:
    p.add_argument("--water-depth", type=float, metavar="M",
                   help="depth of the water where the float flies, m: every target must be off the bottom "
                        "(in simulation: the plant's water.bottom_m)")


def _water(args: argparse.Namespace, plant: object | None) -> tuple[float | None, str]:
    given = getattr(args, "water_depth", None)
    if given is not None:
        if not math.isfinite(given) or given <= 0:
            raise InputError(f"--water-depth {given:g}: must be a depth > 0 m")
        return given, "--water-depth"
    if plant is not None:
        bottom = plant.water.bottom_m  # type: ignore[attr-defined]
        name = getattr(args, "plant", None)
        return bottom, f"water.bottom_m of {name}" if name else "the default plant's water.bottom_m"
    return None, ""


def plan(args: argparse.Namespace, config: FloatConfig, config_text: str,
         calibration: "LoadedCalibration | None", mission: "Mission",
         plant: object | None = None) -> preflight.FlightPlan:
    """The checks of the inputs against each other (InputError, exit 2)."""
    water, source = _water(args, plant)
    cfg_file = getattr(args, "config", None)
    return preflight.check(preflight.Inputs(
        mission, config, str(cfg_file) if cfg_file else None, config_text,
        calibration.file if calibration else None, calibration.source if calibration else None,
        calibration.text if calibration else "", water, source))


def require_confirmation(args: argparse.Namespace) -> None:
    """Before a run on the float: --yes, or a terminal to ask on (CI never hangs)."""
    if getattr(args, "yes", False):
        return
    if not sys.stdin.isatty():
        raise InputError("run --hal serial drives the float's motor: confirm with --yes "
                         "(standard input is not a terminal to ask on)")


def confirm(args: argparse.Namespace, stops: list[str]) -> None:
    """Ask on the terminal (after the checks were shown); anything but y is a refusal."""
    if getattr(args, "yes", False):
        return
    try:
        answer = input("fly this mission? the piston moves next [y/N] ")
    except EOFError:
        answer = ""
    if stops or answer.strip().lower() not in ("y", "yes"):
        raise InputError("not confirmed: nothing flown")


def hardware(hal: object, config: FloatConfig, where: str, out: TextIO | None) -> None:
    """The board, the readings, a bench move (profiler.tools.bench); BenchError refuses."""
    from profiler.tools import bench

    lines = bench.check_board(hal, config, where)  # type: ignore[arg-type]
    moved, _ = bench.check_moves(hal, config, where)  # type: ignore[arg-type]
    if out is not None:
        print_lines(lines + moved, out)
