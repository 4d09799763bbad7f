"""profiler bench and the pre-flight checks of the hardware, on the virtual board (the serial
path rehearsed without hardware: sim.virtual_arduino)."""
from __future__ import annotations

import re

import pytest

from sim.plant import PlantConfig
from sim.virtual_arduino import BoardParams, VirtualArduino

from tests.helpers import cli

FLOAT = "# my float\nserial: {link_lost_s: 1.5, connect_timeout_s: 2.0}\n"


def board(tmp_path, plant=PlantConfig(), speed=5.0, **board_params):
    return VirtualArduino(plant, BoardParams(**board_params), seed=3, speed=speed, link=tmp_path / "ttyFLOAT")


def test_bench_reads_the_board_and_jogs_the_motor(tmp_path, capsys):
    cfg = tmp_path / "f.yaml"
    cfg.write_text(FLOAT)
    with board(tmp_path) as dev:
        code, out, err = cli(capsys, "bench", "--port", dev.port, "--config", cfg)
    assert dev.error is None, dev.error
    assert code == 0, out + err
    assert "board: firmware 1.0" in out and "surface pressure: 1013" in out
    assert re.search(r"readings: depth [+-]0\.00\d m .* counts\), 25 of 25 samples", out), out
    # away from the nearer end stop (the board's watchdog drove the piston out before the
    # host came), about the model's 1.3 mm, and back
    assert re.search(r"bench move: (?P<s>[+-])6 V for 0.5 s moved the piston (?P=s)[01]\.\d\d mm "
                     r"\(model (?P=s)1\.33 mm\)", out), out


def test_a_reversed_motor_is_caught_by_the_direction_check(tmp_path, capsys):
    cfg = tmp_path / "f.yaml"
    cfg.write_text(FLOAT)
    # the transmitter wired the other way round: out reads as in
    with board(tmp_path, piston_counts_per_mm=-16.4) as dev:
        code, out, err = cli(capsys, "bench", "--port", dev.port, "--config", cfg)
    assert code == 2 and re.search(rf"{dev.port}: bench move: ([+-])6 V moved the piston (?!\1)[+-]", err), err
    assert "against the command" in err


def test_with_serial_keys_keeps_the_file_and_refuses_flow_style(tmp_path):
    from common.errors import InputError
    from profiler.tools.bench import with_serial_keys

    block = "# c\nserial:\n    baud_rate: 115200  # the UART\nlimits: {max_depth_m: 4}\n"
    out = with_serial_keys(block, "f.yaml", {"piston_zero_counts": 500.0})
    assert out == ("# c\nserial:\n    piston_zero_counts: 500.00\n    baud_rate: 115200  # the UART\n"
                   "limits: {max_depth_m: 4}\n")
    out = with_serial_keys(out, "f.yaml", {"piston_zero_counts": 501.5})
    assert "piston_zero_counts: 501.50\n" in out and out.count("piston_zero_counts") == 1
    assert with_serial_keys("", "f.yaml", {"piston_counts_per_mm": 16.0}) == \
        "serial:\n  piston_counts_per_mm: 16.0000\n"
    assert with_serial_keys("serial: {baud_rate: 9600}  # x\n", "f.yaml", {"piston_zero_counts": 500.0}) == \
        "serial: {baud_rate: 9600, piston_zero_counts: 500.00}  # x\n"
    assert with_serial_keys("serial: {}\n", "f.yaml", {"piston_zero_counts": 5.0}) == \
        "serial: {piston_zero_counts: 5.00}\n"
    with pytest.raises(InputError, match="f.yaml:1:1: serial: must be a mapping"):
        with_serial_keys("serial: 3\n", "f.yaml", {"piston_zero_counts": 500.0})
