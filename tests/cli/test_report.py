"""`profiler report` (profiler.cli.report): the report of a log as text and as JSON."""
from __future__ import annotations

import json

from profiler.cli import report
from profiler.cli.common import EXIT_OK
from tests.helpers import command_args


def test_the_command_prints_the_report_as_text_and_as_json(short_log, capsys):
    args = command_args(report, short_log)
    assert args.command_fn is report.command and not args.json
    assert report.command(args) == EXIT_OK
    text = capsys.readouterr().out
    assert text.startswith(f"{short_log}: mission short, controller ") and ", simulated, seed 1, " in text
    assert report.command(command_args(report, short_log, "--json")) == EXIT_OK
    data = json.loads(capsys.readouterr().out)
    assert data["mission"] == "short" and data["simulated"] and data["completed"]
    assert [s["kind"] for s in data["segments"]] == ["dive", "hold", "surface"]
    assert f", {data['ticks']} ticks" in text.splitlines()[0]
