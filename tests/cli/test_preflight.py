"""`profiler preflight` (profiler.cli.preflight): on the float it checks the board and moves the
piston, a float not at the surface is refused; on the simulator it checks the files only."""
from __future__ import annotations

from profiler.cli import preflight
from profiler.cli.common import EXIT_OK
from sim.plant import PlantConfig
from tests.helpers import ROOT, cli, command_args
from tests.tools.test_bench import FLOAT, board


def test_preflight_on_the_float_checks_the_board_and_moves_the_piston(tmp_path, capsys):
    cfg = tmp_path / "f.yaml"
    cfg.write_text(FLOAT)
    with board(tmp_path) as dev:
        code, out, err = cli(capsys, "preflight", ROOT / "missions/pool-steps.yaml", "--port", dev.port,
                             "--config", cfg, "--water-depth", "5")
    assert code == 0, out + err
    for want in (f"float configuration: {cfg}", "water depth: 5 m (--water-depth)", "board: firmware 1.0",
                 "bench move:", f"ready to fly on the float on {dev.port}"):
        assert want in out, out


def test_a_float_not_at_the_surface_is_refused(tmp_path, capsys):
    cfg = tmp_path / "f.yaml"
    cfg.write_text(FLOAT)
    plant = PlantConfig.model_validate({"initial": {"depth_m": 3.0}})
    log = tmp_path / "x.mcap"
    with board(tmp_path, plant) as dev:
        code, out, err = cli(capsys, "run", ROOT / "missions/pool-steps.yaml", "--port", dev.port, "--config", cfg,
                             "--yes", "--log", log)
    assert code == 2 and "surface pressure: 130" in err and "not a plausible air pressure" in err
    assert not log.exists()


def test_the_command_on_the_simulator_checks_the_files_and_says_where_it_would_fly(tmp_path, capsys):
    args = command_args(preflight, ROOT / "missions/pool-steps.yaml", "--hal", "sim", "--water-depth", "5")
    assert args.command_fn is preflight.command
    assert preflight.command(args) == EXIT_OK
    out = capsys.readouterr().out
    assert "water depth: 5 m (--water-depth)" in out and "board:" not in out
    assert out.endswith("preflight passed: mission pool-steps is ready to fly on the simulator (the default plant)\n")
