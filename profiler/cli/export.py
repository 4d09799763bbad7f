"""`profiler export`: one CSV file per topic of a run log."""
from __future__ import annotations

import argparse

from common.errors import InputError, Problem
from profiler.cli.common import EXIT_OK, read_run_log


def add_parser(sub: "argparse._SubParsersAction") -> None:
    e = sub.add_parser("export", help="write one CSV file per topic of a run log")
    e.add_argument("source", metavar="LOG.mcap", help="the run log")
    e.add_argument("--csv", required=True, metavar="DIR", help="folder for the CSV files (created)")
    e.set_defaults(command_fn=command)


def command(args: argparse.Namespace) -> int:
    from profiler.tools.export import write_csv

    contents = read_run_log(args.source)
    if not contents.messages:
        raise InputError(Problem("no messages to export", contents.path))
    for topic, path, rows in write_csv(contents, args.csv):
        print(f"wrote {path}: {rows} rows of {topic}")
    return EXIT_OK
