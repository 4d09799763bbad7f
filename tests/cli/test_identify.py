"""`profiler identify` (profiler.cli.identify): the model file it writes is a plant and a float
configuration, and a log without experiments or topics is bad input."""
from __future__ import annotations

import json

import pytest

from common.yamlfile import parse
from profiler.brain.config import load_config
from profiler.cli import identify, main
from profiler.cli.common import EXIT_OK
from profiler.log import RunLog
from sim.plant import PlantConfig
from tests.helpers import command_args, tick_record, write
from tests.tools.identify.test_identification import K_X, TAU_B, simulate


def identify_cli(capsys, *args) -> tuple[int, str, str]:
    status = main(["identify", *map(str, args)])
    out = capsys.readouterr()
    return status, out.out, out.err


def test_a_log_without_experiments_or_topics_is_bad_input(tmp_path, capsys):
    plain = write(tmp_path, "plain.yaml", "name: plain\nsegments:\n  - dive: {depth_m: 1}\n")
    log = tmp_path / "plain.mcap"
    assert simulate(plain, log) == 0
    status, out, err = identify_cli(capsys, log)
    assert status == 2 and f"{log}: no experiment trials" in err and out == ""
    empty = tmp_path / "empty.mcap"
    with RunLog(empty, simulated=True) as w:
        w.tick(tick_record(target_depth_m=None, reference_depth_m=None))
    status, _, err = identify_cli(capsys, empty)
    assert status == 2 and f"{empty}: no /mission/event messages" in err
    junk = write(tmp_path, "junk.mcap", "not a log")
    status, _, err = identify_cli(capsys, junk)
    assert status == 2 and f"{junk}: not an MCAP file" in err and "Traceback" not in err


def test_the_model_file_is_a_plant_and_a_float_configuration(default_logs, tmp_path, capsys):
    out = tmp_path / "model.yaml"
    assert main(["identify", *map(str, default_logs), "--out", str(out), "--json"]) == 0
    printed = capsys.readouterr().out
    assert '"time_constant_s"' in printed and out.exists()
    doc = parse(out.read_text(), str(out))
    plant = PlantConfig.model_validate(doc.data)
    config, _ = load_config(out)
    assert plant.actuator.gain_mm_per_s_per_v == config.actuator.gain_mm_per_s_per_v == pytest.approx(K_X, rel=0.03)
    assert plant.body.time_constant_s == config.body.time_constant_s == pytest.approx(TAU_B, rel=0.03)
    assert config.sensors.piston_noise_mm == pytest.approx(0.3, rel=0.05)
    # ... and flies: the identified float, with the controller derived from it.
    mission = write(tmp_path, "m.yaml", "name: m\nsegments:\n  - dive: {depth_m: 1.0}\n"
                                        "  - hold: {duration_s: 10}\n")
    assert main(["simulate", str(mission), "--plant", str(out), "--config", str(out),
                 "--log", str(tmp_path / "m.mcap"), "--quiet"]) == 0


def test_the_command_prints_the_numbers_as_json_and_writes_the_model(default_logs, tmp_path, capsys):
    out = tmp_path / "model.yaml"
    args = command_args(identify, default_logs[0], "--out", out, "--json")  # the actuator's trials alone
    assert args.command_fn is identify.command and args.output == "position"
    assert identify.command(args) == EXIT_OK
    numbers = json.loads(capsys.readouterr().out)  # --json: nothing else on stdout
    assert numbers["actuator"]["gain"]["value"] == pytest.approx(K_X, rel=0.03) and numbers["body"] is None
    assert PlantConfig.model_validate(parse(out.read_text(), str(out)).data).actuator.gain_mm_per_s_per_v == \
        pytest.approx(K_X, rel=0.03)
