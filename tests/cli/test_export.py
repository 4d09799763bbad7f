"""`profiler export` (profiler.cli.export): one CSV file per topic of a log, and a log with no
messages refused."""
from __future__ import annotations

import csv

import pytest

from common.errors import InputError
from profiler.cli import export
from profiler.cli.common import EXIT_OK
from profiler.log.reader import read_log
from profiler.log.writer import RunLog
from profiler.tools.export import csv_name
from tests.helpers import command_args


def test_the_command_writes_one_csv_per_topic(short_log, tmp_path, capsys):
    args = command_args(export, short_log, "--csv", tmp_path / "csv")
    assert args.command_fn is export.command
    assert export.command(args) == EXIT_OK
    out = capsys.readouterr().out
    contents = read_log(short_log)
    for topic in ("/float/state", "/mission/event"):
        path = tmp_path / "csv" / csv_name(topic)
        with path.open(newline="") as f:
            rows = list(csv.DictReader(f))
        assert len(rows) == len(contents.topic(topic)) > 0
        assert f"wrote {path}: {len(rows)} rows of {topic}" in out


def test_a_log_with_no_messages_is_bad_input(tmp_path):
    empty = tmp_path / "empty.mcap"
    RunLog(empty, simulated=True).close()
    with pytest.raises(InputError, match="no messages to export"):
        export.command(command_args(export, empty, "--csv", tmp_path / "csv"))
    assert not (tmp_path / "csv").exists()
