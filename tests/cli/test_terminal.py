"""The terminal (profiler.cli.terminal): a progress bar only when wanted, on a terminal, with tqdm
installed, and a line for each event of a run."""
from __future__ import annotations

import io
import sys

import pytest

from profiler.cli import main
from profiler.cli.terminal import terminal_tqdm
from tests.flight.test_status import _tick
from tests.helpers import ROOT
from tests.tools.conftest import MISSION


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_progress_bar_only_on_a_terminal(tmp_path, monkeypatch, capsys):
    pytest.importorskip("tqdm")
    (tmp_path / "m.yaml").write_text(MISSION)
    args = ["simulate", str(tmp_path / "m.yaml"), "--log", str(tmp_path / "r.mcap")]
    assert main(args) in (0, 3)
    assert capsys.readouterr().err == ""  # not a terminal: nothing extra
    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    assert main(args) in (0, 3)
    assert "looks" in term.getvalue() and "segment" in term.getvalue() and "depth" in term.getvalue()
    monkeypatch.setitem(sys.modules, "tqdm", None)  # not installed: no bar, no error
    term2 = Terminal()
    monkeypatch.setattr(sys, "stderr", term2)
    assert main(args) in (0, 3)
    assert term2.getvalue() == ""


def test_no_bar_unless_wanted_on_a_terminal_with_tqdm(monkeypatch):
    tqdm = pytest.importorskip("tqdm")
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert terminal_tqdm(True) is None  # not a terminal
    monkeypatch.setattr(sys, "stderr", Terminal())
    assert terminal_tqdm(False) is None  # not wanted
    assert terminal_tqdm(True) is tqdm.tqdm
    monkeypatch.setitem(sys.modules, "tqdm", None)  # not installed
    assert terminal_tqdm(True) is None


def test_run_prints_a_line_for_each_event(capsys):
    from profiler.brain.config import FloatConfig
    from profiler.brain.mission import load_mission
    from profiler.brain.records import MissionEvent as Event
    from profiler.cli import terminal

    mission = load_mission(ROOT / "missions/cycle.yaml", FloatConfig())
    with terminal.live_status(mission, True, lambda: "") as on_tick:
        on_tick(_tick(events=(Event(42.0, "fault", "dive", "dive", "piston_stall: stuck", 1),
                              Event(42.0, "abort", "dive", "abort", "piston_stall: stuck", 1))))
    err = capsys.readouterr().err
    assert "t    42.0 s  FAULT segment 2/10: piston_stall: stuck\n" in err
    assert "t    42.0 s  ABORT segment 2/10: piston_stall: stuck\n" in err
