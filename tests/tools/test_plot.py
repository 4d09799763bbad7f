"""The figures of a log (profiler.tools.plot): the panels and their lines, the PNG files, and without
matplotlib a message saying how to install it."""
from __future__ import annotations

import sys

import profiler.tools
from profiler.cli import main
from profiler.log import read_log
from profiler.tools.report import embedded_config
from tests.helpers import png_size


def test_plot_figure_has_the_panels_and_lines(run):
    from profiler.tools import plot

    log, _ = run
    contents = read_log(log)
    fig = plot.figure(contents, embedded_config(contents)[0])
    axes = {ax.get_label(): ax for ax in fig.axes}
    assert list(axes) == ["depth", "piston", "voltage", "integrator"]
    lines = {name: [line.get_label() for line in ax.get_lines()] for name, ax in axes.items()}
    assert {"measured", "estimated", "true", "target", "reference"} <= set(lines["depth"])
    assert {"measured", "estimated", "reference", "true"} <= set(lines["piston"])
    assert "commanded" in lines["voltage"]
    assert {"integrator", "true neutral"} <= set(lines["integrator"])
    assert axes["depth"].yaxis_inverted()  # depth grows down the page
    names = {t.get_text() for t in axes["depth"].texts}
    assert {"dive 0", "hold 1", "profile 2"} <= names


def test_plot_writes_pngs(run, tmp_path, capsys):
    log, _ = run
    out = tmp_path / "fig.png"
    assert main(["plot", str(log), "-o", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    w, h = png_size(out)
    assert w > 1000 and h > 900 and out.stat().st_size > 50_000
    assert main(["plot", str(log), "-o", str(tmp_path / "p.png"), "--split", "--start", "10", "--end", "60"]) == 0
    for panel in ("depth", "piston", "voltage", "integrator"):
        w, h = png_size(tmp_path / f"p-{panel}.png")
        assert w > 1000 and h > 200


def test_plot_without_matplotlib_says_how_to_install_it(run, monkeypatch, capsys):
    log, _ = run
    for name in [m for m in sys.modules if m.split(".")[0] == "matplotlib"] + ["matplotlib"]:
        monkeypatch.setitem(sys.modules, name, None)  # import matplotlib... -> ImportError
    monkeypatch.delitem(sys.modules, "profiler.tools.plot", raising=False)
    monkeypatch.delattr(profiler.tools, "plot", raising=False)  # `from profiler.tools import plot` looks here first
    assert main(["plot", str(log)]) == 2
    err = capsys.readouterr().err
    assert "pip install 'profiler[plot]'" in err and "Traceback" not in err
