"""`profiler bench`: the float on the bench: the board, raw readings, a motor jog with a
direction check, and the piston transmitter's calibration."""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from common.errors import InputError, Problem
from profiler.cli import compose
from profiler.cli.common import DEFAULT_PORT, EXIT_OK, PORT_HELP, opened, print_lines


def add_parser(sub: "argparse._SubParsersAction") -> None:
    b = sub.add_parser("bench", help="the float on the bench: the board, raw readings, a motor jog with a "
                                     "direction check, and the piston transmitter's calibration")
    b.add_argument("--port", metavar="DEVICE", help=PORT_HELP)
    b.add_argument("--config", metavar="FLOAT.yaml",
                   help="the float configuration (default: the paper's float); --calibrate-piston writes into it")
    b.add_argument("--calibrate-piston", action="store_true",
                   help="drive the piston to both end stops (actuator.travel_mm) and write serial.piston_zero_counts "
                        "and serial.piston_counts_per_mm into --config (else print them)")
    b.add_argument("--no-jog", action="store_true", help="read only: do not move the motor")
    b.set_defaults(command_fn=command)


def command(args: argparse.Namespace) -> int:
    from profiler.tools import bench
    from profiler.brain.config import load_config

    config, config_text = load_config(args.config)
    port = args.port or DEFAULT_PORT
    hal_config = config
    if args.calibrate_piston:
        # the board stops the motor at the limits it is given: open them up to the ADC's range
        hal_config = config.model_copy(update={"actuator": config.actuator.model_copy(
            update={"travel_mm": bench.wide_limits_mm(config)})})
    hal = compose.serial_hal(port, hal_config)
    with opened(hal):
        print_lines(bench.check_board(hal, config, port), sys.stdout)
        if not args.no_jog:
            try:
                lines, _ = bench.check_moves(hal, config, port)
                print_lines(lines, sys.stdout)
            except bench.BenchError as e:
                if not args.calibrate_piston:
                    raise
                print(f"profiler bench: {e} (calibrating the transmitter anyway)", file=sys.stderr)
        if args.calibrate_piston:
            _calibrate_transmitter(hal, config, config_text, port, args.config)
    return EXIT_OK


def _calibrate_transmitter(hal, config, config_text: str, port: str, config_file: str | None) -> None:
    from profiler.tools import bench

    cal = bench.calibrate_transmitter(hal, config, port)
    print(f"piston transmitter: {cal.low_counts:.0f} counts driven in ({config.actuator.travel_mm[0]:g} mm), "
          f"{cal.high_counts:.0f} counts driven out ({config.actuator.travel_mm[1]:g} mm): "
          f"piston_zero_counts {cal.zero_counts:.2f}, piston_counts_per_mm {cal.counts_per_mm:.4f}")
    keys = {"piston_zero_counts": cal.zero_counts, "piston_counts_per_mm": cal.counts_per_mm}
    if config_file:
        path = Path(config_file)
        text = bench.with_serial_keys(config_text, str(path), keys)
        _write_keeping_mode(path, text)
        print(f"wrote serial.piston_zero_counts and serial.piston_counts_per_mm into {path}")
    else:
        print("serial:\n" + "".join(f"  {k}: {v:.4f}\n" for k, v in keys.items())
              + "(add these to your float configuration, or give --config FLOAT.yaml to write them)")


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
