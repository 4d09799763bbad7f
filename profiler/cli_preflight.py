"""The CLI side of the pre-flight checks and the bench: `profiler preflight`, `profiler bench`,
and the checks `run`, `calibrate`, `simulate` and `validate` make before anything moves."""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from hal.errors import InputError, Problem
from profiler import preflight
from profiler.config import FloatConfig

if TYPE_CHECKING:
    from profiler.cli import LoadedCalibration
    from profiler.mission import Mission


def add_parsers(sub: "argparse._SubParsersAction", calibration_help: str, default_port: str) -> None:
    p = sub.add_parser("preflight", help="check a mission, the float configuration, the calibration (and on the "
                                         "float the board, its readings and a short bench move) before flying")
    p.add_argument("mission", metavar="MISSION.yaml")
    p.add_argument("--hal", choices=("serial", "sim"),
                   help="serial: also check the float's board (default); sim: the simulator (--plant implies it)")
    p.add_argument("--port", metavar="DEVICE", help=f"the board's serial port (default {default_port})")
    p.add_argument("--plant", metavar="PLANT.yaml", help="the simulated float, with --hal sim (default: the paper's)")
    p.add_argument("--config", metavar="FLOAT.yaml", help="what the brain believes (default: the paper's float)")
    p.add_argument("--calibration", metavar="CAL.yaml", help=calibration_help)
    add_water_depth(p)

    b = sub.add_parser("bench", help="the float on the bench: the board, raw readings, a motor jog with a "
                                     "direction check, and the piston transmitter's calibration")
    b.add_argument("--port", metavar="DEVICE",
                   help=f"the board's serial port (default {default_port}) or a pyserial URL")
    b.add_argument("--config", metavar="FLOAT.yaml",
                   help="the float configuration (default: the paper's float); --calibrate-piston writes into it")
    b.add_argument("--calibrate-piston", action="store_true",
                   help="drive the piston to both end stops (actuator.travel_mm) and write serial.piston_zero_counts "
                        "and serial.piston_counts_per_mm into --config (else print them)")
    b.add_argument("--no-jog", action="store_true", help="read only: do not move the motor")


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


def show(lines: list[str], out: TextIO) -> None:
    for line in lines:
        print(line, file=out)
    out.flush()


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
    """The board, the readings, a bench move (profiler.bench); BenchError refuses."""
    from profiler import bench

    lines = bench.check_board(hal, config, where)  # type: ignore[arg-type]
    moved, _ = bench.check_moves(hal, config, where)  # type: ignore[arg-type]
    if out is not None:
        show(lines + moved, out)


def _preflight(args: argparse.Namespace) -> int:
    from profiler import cli
    from profiler.config import load_config
    from profiler.mission import load_mission

    kind = cli._hal_kind(args)
    config, config_text = load_config(args.config)
    calibration = cli._load_calibration(args, config, config_text)
    mission = load_mission(args.mission, config)
    plant = cli._load_plant(args.plant)[0] if kind == "sim" else None
    flight = plan(args, config, config_text, calibration, mission, plant)
    show(preflight.describe(flight, config), sys.stdout)
    if kind == "serial":
        hal = cli._serial_hal(args, config)
        with cli._opened(hal):
            hardware(hal, config, hal.port, sys.stdout)
        where = f"the float on {hal.port}"
    else:
        where = f"the simulator ({args.plant or 'the default plant'})"
    print(f"preflight passed: mission {mission.name} is ready to fly on {where}")
    return cli.EXIT_OK


def _bench(args: argparse.Namespace) -> int:
    from profiler import bench, cli
    from profiler.config import load_config

    config, config_text = load_config(args.config)
    port = args.port or cli.DEFAULT_PORT
    hal_config = config
    if args.calibrate_piston:
        # the board stops the motor at the limits it is given: open them up to the ADC's range
        hal_config = config.model_copy(update={"actuator": config.actuator.model_copy(
            update={"travel_mm": bench.wide_limits_mm(config)})})
    hal = cli._serial_hal(argparse.Namespace(port=port), hal_config)
    status = cli.EXIT_OK
    with cli._opened(hal):
        show(bench.check_board(hal, config, port), sys.stdout)
        if not args.no_jog:
            try:
                lines, _ = bench.check_moves(hal, config, port)
                show(lines, sys.stdout)
            except bench.BenchError as e:
                if not args.calibrate_piston:
                    raise
                print(f"profiler bench: {e} (calibrating the transmitter anyway)", file=sys.stderr)
        if args.calibrate_piston:
            cal = bench.calibrate_transmitter(hal, config, port)
            print(f"piston transmitter: {cal.low_counts:.0f} counts driven in ({config.actuator.travel_mm[0]:g} mm), "
                  f"{cal.high_counts:.0f} counts driven out ({config.actuator.travel_mm[1]:g} mm): "
                  f"piston_zero_counts {cal.zero_counts:.2f}, piston_counts_per_mm {cal.counts_per_mm:.4f}")
            keys = {"piston_zero_counts": cal.zero_counts, "piston_counts_per_mm": cal.counts_per_mm}
            if args.config:
                path = Path(args.config)
                text = bench.with_serial_keys(config_text, str(path), keys)
                _write_keeping_mode(path, text)
                print(f"wrote serial.piston_zero_counts and serial.piston_counts_per_mm into {path}")
            else:
                print("serial:\n" + "".join(f"  {k}: {v:.4f}\n" for k, v in keys.items())
                      + "(add these to your float configuration, or give --config FLOAT.yaml to write them)")
    return status


def _write_keeping_mode(path: Path, text: str) -> None:
    """Replace path's text atomically with its mode kept."""
    tmp = path.with_name(f".{path.name}.bench.tmp")
    try:
        mode = path.stat().st_mode & 0o7777
        tmp.write_text(text, encoding="utf-8")
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except OSError as e:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise InputError(Problem(f"cannot write the float configuration: {e.strerror or e}", str(path))) from None


COMMANDS = {"preflight": _preflight, "bench": _bench}
