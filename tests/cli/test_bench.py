"""`profiler bench` (profiler.cli.bench) on the virtual board: it calibrates the transmitter into
the float configuration, keeping the file, and reads only with --no-jog."""
from __future__ import annotations

import pytest

from profiler.brain.config import load_config
from profiler.cli import bench
from profiler.cli.common import EXIT_OK
from tests.helpers import cli, command_args
from tests.tools.test_bench import FLOAT, board


def test_bench_calibrates_the_transmitter_into_the_configuration(tmp_path, capsys):
    cfg = tmp_path / "f.yaml"
    cfg.write_text(FLOAT.replace("}", "}  # the link") + "limits: {max_depth_m: 4.5}\n")
    cfg.chmod(0o644)
    with board(tmp_path, speed=5.0, piston_zero_counts=540.0, piston_counts_per_mm=15.0) as dev:
        code, out, err = cli(capsys, "bench", "--port", dev.port, "--config", cfg, "--calibrate-piston")
    assert dev.error is None, dev.error
    assert code == 0, out + err
    config, text = load_config(cfg)
    assert config.serial.piston_zero_counts == pytest.approx(540.0, abs=3.0)
    assert config.serial.piston_counts_per_mm == pytest.approx(15.0, rel=0.02)
    assert text.startswith("# my float\n") and "limits: {max_depth_m: 4.5}" in text
    assert config.serial.link_lost_s == 1.5 and (cfg.stat().st_mode & 0o777) == 0o644
    # a second time the keys are there: replaced on their lines
    with board(tmp_path, speed=5.0, piston_zero_counts=540.0, piston_counts_per_mm=15.0) as dev:
        assert cli(capsys, "bench", "--port", dev.port, "--config", cfg, "--calibrate-piston", "--no-jog")[0] == 0
    again, text2 = load_config(cfg)
    assert again.serial.piston_counts_per_mm == pytest.approx(15.0, rel=0.02)
    assert text2.count("piston_counts_per_mm") == 1


def test_the_command_reads_the_board_without_moving_the_motor(tmp_path, capsys):
    cfg = tmp_path / "f.yaml"
    cfg.write_text(FLOAT)
    with board(tmp_path) as dev:
        args = command_args(bench, "--port", dev.port, "--config", cfg, "--no-jog")
        assert args.command_fn is bench.command and not args.calibrate_piston
        assert bench.command(args) == EXIT_OK
    out = capsys.readouterr().out
    assert "board: firmware 1.0" in out and "bench move" not in out
    assert cfg.read_text() == FLOAT  # read only: the configuration is not written
