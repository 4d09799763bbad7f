"""The checks before a flight (profiler.cli.checks): a run on the float needs --yes without a
terminal, and an answer other than yes is a refusal."""
from __future__ import annotations

import argparse
import io
import sys

import pytest

from common.errors import InputError
from profiler.cli import checks
from tests.helpers import ROOT, cli


def test_run_on_the_float_without_a_terminal_needs_yes(tmp_path, capsys):
    code, _, err = cli(capsys, "run", ROOT / "missions/cycle.yaml", "--port", tmp_path / "tty",
                       "--log", tmp_path / "x.mcap")
    assert code == 2 and "confirm with --yes" in err and not (tmp_path / "x.mcap").exists()


class _Stdin(io.StringIO):
    def __init__(self, text: str, terminal: bool):
        super().__init__(text)
        self._terminal = terminal

    def isatty(self) -> bool:
        return self._terminal


def test_confirmation_is_yes_or_a_terminals_answer(monkeypatch):
    yes, no = argparse.Namespace(yes=True), argparse.Namespace(yes=False)
    checks.require_confirmation(yes)
    checks.confirm(yes, [])
    monkeypatch.setattr(sys, "stdin", _Stdin("", terminal=False))
    with pytest.raises(InputError, match="confirm with --yes"):
        checks.require_confirmation(no)
    monkeypatch.setattr(sys, "stdin", _Stdin("y\n", terminal=True))
    checks.require_confirmation(no)
    checks.confirm(no, [])
    for answer, stops in (("n\n", []), ("", []), ("yes\n", ["stopped by SIGINT"])):
        monkeypatch.setattr(sys, "stdin", _Stdin(answer, terminal=True))
        with pytest.raises(InputError, match="not confirmed: nothing flown"):
            checks.confirm(no, stops)
