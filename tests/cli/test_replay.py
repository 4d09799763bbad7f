"""`profiler replay` (profiler.cli.replay): today's brain over a log's samples gives the recorded
voltages, and a replay that would overwrite its own log is refused."""
from __future__ import annotations

import pytest

from common.errors import InputError
from profiler.cli import replay
from profiler.cli.common import EXIT_OK
from profiler.log.reader import read_log
from tests.helpers import command_args


def test_the_command_replays_a_log_to_the_same_voltages(short_log, tmp_path, capsys):
    out = tmp_path / "replayed.mcap"
    args = command_args(replay, short_log, "--log", out)
    assert args.command_fn is replay.command
    assert replay.command(args) == EXIT_OK
    said = capsys.readouterr().out
    assert "mission short completed" in said and "the voltage is the recorded one at every tick" in said
    replayed = read_log(out)
    assert replayed.metadata["run"]["command"] == "replay" and replayed.metadata["run"]["seed"] == "1"
    assert [s["voltage_v"] for s in replayed.topic("/float/state")] == \
        [s["voltage_v"] for s in read_log(short_log).topic("/float/state")]


def test_a_replay_onto_its_own_log_is_refused(short_log):
    before = short_log.read_bytes()
    with pytest.raises(InputError, match="would overwrite the log it replays"):
        replay.command(command_args(replay, short_log, "--log", short_log))
    assert short_log.read_bytes() == before
