"""The command line: one subcommand per module of this package, in the order --help lists them."""
from __future__ import annotations

import argparse

from profiler.cli import (
    bench,
    calibrate,
    export,
    identify,
    plot,
    preflight,
    replay,
    report,
    run,
    simulate,
    sweep,
    validate,
)
from profiler.cli.common import package_version

COMMANDS = (simulate, run, validate, preflight, bench, calibrate, plot, report, export, replay, sweep, identify)


def build() -> argparse.ArgumentParser:
    """The parser: each command module adds its subcommand and sets `command_fn`, the
    function that carries it out."""
    p = argparse.ArgumentParser(prog="profiler", description="Run and simulate profiling float missions.")
    p.add_argument("--version", action="version", version=f"profiler {package_version()}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMANDS:
        module.add_parser(sub)
    return p
