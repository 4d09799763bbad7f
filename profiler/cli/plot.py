"""`profiler plot`: figures of a run log: depth, piston, voltage, integrator, states."""
from __future__ import annotations

import argparse
from pathlib import Path

from common.errors import InputError
from profiler.cli.common import EXIT_INPUT, EXIT_OK, embedded, matplotlib_missing, read_run_log


def add_parser(sub: "argparse._SubParsersAction") -> None:
    pl = sub.add_parser("plot", help="figures of a run log: depth, piston, voltage, integrator, states")
    pl.add_argument("source", metavar="LOG.mcap", help="the run log")
    pl.add_argument("-o", "--out", metavar="FIG.png",
                    help="figure file, format from its suffix (default: LOG.png beside the log)")
    pl.add_argument("--split", action="store_true",
                    help="one file per panel (FIG-depth.png, FIG-piston.png, ...) instead of one page")
    pl.add_argument("--start", type=float, metavar="S", help="from this time (s since the first sample)")
    pl.add_argument("--end", type=float, metavar="S", help="up to this time (s)")
    pl.set_defaults(command_fn=command)


def command(args: argparse.Namespace) -> int:
    try:
        from profiler.tools import plot
    except ModuleNotFoundError as e:
        if not matplotlib_missing(e, "plot"):
            raise
        return EXIT_INPUT
    from profiler.log import FLOAT_STATE

    if args.start is not None and args.end is not None and args.start >= args.end:
        raise InputError(f"--start {args.start:g} must be before --end {args.end:g}")
    contents = read_run_log(args.source, FLOAT_STATE)
    config, _ = embedded(contents, need_mission=False)
    out = Path(args.out) if args.out else Path(args.source).with_suffix(".png")
    for path in plot.save(contents, out, config, split=args.split, start_s=args.start, end_s=args.end):
        print(f"wrote {path}")
    return EXIT_OK
