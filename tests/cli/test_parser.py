"""The command line's parser (profiler.cli.parser): one subcommand per command module, each
running that module's command, and a command required."""
from __future__ import annotations

import argparse

import pytest

from profiler.cli import parser


def _subcommands(p: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    (action,) = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
    return action.choices


def test_every_command_module_is_a_subcommand_that_runs_its_command():
    commands = _subcommands(parser.build())
    assert list(commands) == [m.__name__.rpartition(".")[2] for m in parser.COMMANDS]
    for module in parser.COMMANDS:
        assert commands[module.__name__.rpartition(".")[2]].get_default("command_fn") is module.command


def test_a_command_is_required(capsys):
    with pytest.raises(SystemExit) as e:
        parser.build().parse_args([])
    assert e.value.code == 2 and "the following arguments are required: COMMAND" in capsys.readouterr().err
