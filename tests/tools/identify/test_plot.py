"""The identification's figures (profiler.tools.identify.plot): without matplotlib, a message saying
how to install it."""
from __future__ import annotations
import pytest
import sys
from tests.cli.test_identify import identify_cli
from profiler.tools.identify import plot
from tests.helpers import png_size


def test_plot_without_matplotlib_says_how_to_install_it(default_logs, capsys, monkeypatch, tmp_path):
    import profiler.tools.identify

    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")] + ["matplotlib"]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.delitem(sys.modules, "profiler.tools.identify.plot", raising=False)
    monkeypatch.delattr(profiler.tools.identify, "plot", raising=False)
    status, out, err = identify_cli(capsys, default_logs[0], "--plot", tmp_path / "f.png")
    assert status == 2 and "pip install 'profiler[plot]'" in err and out == ""


def test_the_figures_of_an_identification_are_written(default_fit, tmp_path):
    pytest.importorskip("matplotlib")
    paths = plot.save(default_fit, tmp_path / "ident.png")
    assert paths and all(png_size(p)[0] > 100 for p in paths)
