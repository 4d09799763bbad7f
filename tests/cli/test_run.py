"""`profiler run` (profiler.cli.run): its option errors, and the live status line on a terminal."""
import sys

import pytest

from profiler.cli import main, run
from profiler.cli.common import EXIT_OK
from profiler.log.reader import read_log
from tests.hal.test_serial_hal import files
from tests.helpers import command_args


@pytest.mark.parametrize("args, message", [
    (["--hal", "serial", "--plant", "p.yaml"], "--plant is the simulated float"),
    (["--hal", "sim", "--port", "/dev/ttyACM0"], "--port is the board's serial port"),
])
def test_run_option_errors(tmp_path, monkeypatch, capsys, args, message):
    m, _ = files(tmp_path)
    (tmp_path / "p.yaml").write_text("{}\n")
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(m), *args]) == 2
    assert message in capsys.readouterr().err


def test_run_shows_a_live_status_line_on_a_terminal(tmp_path, monkeypatch, capsys):
    import io

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    m, f = files(tmp_path, mission="name: short\nsegments:\n  - hold: {depth_m: 0.2, duration_s: 1}\n"
                                   "  - surface: {}\n", config="surface_duration_s: 0.5\n")
    assert main(["run", str(m), "--hal", "sim", "--config", str(f), "--log", str(tmp_path / "r.mcap")]) == 0
    shown = term.getvalue()
    assert "\rt " in shown and "hold 1/2" in shown and "late " in shown
    assert shown.endswith("\r")  # the line is cleared before the summary
    assert "mission short completed" in capsys.readouterr().out


def test_the_command_flies_the_mission_paced_on_the_simulator(tmp_path):
    m, f = files(tmp_path, mission="name: short\nsegments:\n  - hold: {depth_m: 0.2, duration_s: 1}\n"
                                   "  - surface: {}\n", config="surface_duration_s: 0.5\n")
    args = command_args(run, m, "--hal", "sim", "--config", f, "--log", tmp_path / "r.mcap", "--quiet")
    assert args.command_fn is run.command and args.foxglove is None and args.foxglove_host == "127.0.0.1"
    assert run.command(args) == EXIT_OK
    contents = read_log(tmp_path / "r.mcap")
    states, timing = contents.topic("/float/state"), contents.topic("/float/timing")
    assert states and len(timing) == len(states)  # a real-time run logs its loop's timing
    assert contents.metadata["run"]["command"].startswith("run")
