"""`profiler plot` (profiler.cli.plot): the figure of a log, and a time window that is empty refused."""
from __future__ import annotations

import pytest

from common.errors import InputError
from profiler.cli import plot
from profiler.cli.common import EXIT_OK
from tests.helpers import command_args


def test_the_command_writes_the_figure_and_refuses_an_empty_window(short_log, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out = tmp_path / "fig.png"
    args = command_args(plot, short_log, "-o", out)
    assert args.command_fn is plot.command
    assert plot.command(args) == EXIT_OK
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert capsys.readouterr().out == f"wrote {out}\n"
    with pytest.raises(InputError, match="--start 5 must be before --end 2"):
        plot.command(command_args(plot, short_log, "--start", 5, "--end", 2, "-o", tmp_path / "no.png"))
    assert not (tmp_path / "no.png").exists()
