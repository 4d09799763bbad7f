"""The identification's figures (profiler.tools.identify.plot): without matplotlib, a message saying
how to install it."""
from __future__ import annotations

import sys

import pytest

from profiler.tools.identify import plot
from tests.cli.test_identify import identify_cli


def test_plot_without_matplotlib_says_how_to_install_it(default_logs, capsys, monkeypatch, tmp_path):
    import profiler.tools.identify

    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")] + ["matplotlib"]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.delitem(sys.modules, "profiler.tools.identify.plot", raising=False)
    monkeypatch.delattr(profiler.tools.identify, "plot", raising=False)
    status, out, err = identify_cli(capsys, default_logs[0], "--plot", tmp_path / "f.png")
    assert status == 2 and "pip install 'profiler[plot]'" in err and out == ""


def test_a_figure_has_two_panels_per_trial_under_the_fits_numbers(default_fit):
    pytest.importorskip("matplotlib")
    for fit, title in ((default_fit.actuator, "Experiment 1 (eq. 9): K_x = "),
                       (default_fit.body, "Experiment 2 (eq. 10): K_b = ")):
        fig = plot.figure(fit)  # not drawn: the files are written in test_identification.py
        assert fig._suptitle.get_text().startswith(title) and f"fit {fit.fit_pct:.1f} %" in fig._suptitle.get_text()
        assert len(fig.axes) == 2 * len(fit.trials)
