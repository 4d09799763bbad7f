"""Replay (profiler.tools.replay): today's brain over a log's samples reproduces every tick, the command
writes the same outputs, shows what a change does, and needs the embedded mission."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from common.yamlfile import parse
from profiler.brain import Brain
from profiler.brain.config import FloatConfig
from profiler.brain.mission import parse_mission
from profiler.brain.records import Tick
from profiler.cli import build_brain, compose, main
from profiler.flight.runner import fly
from profiler.log import FLOAT_STATE, MISSION_EVENT, SIM_TRUTH, RunLog, read_log
from profiler.log.sink import NullSink
from profiler.tools.replay import LogHal
from profiler.tools.report import embedded_config, embedded_mission
from sim.plant import PlantConfig
from sim.simhal import SimHal
from tests.helpers import table, tick_record
from tests.tools.conftest import MISSION, PLANT


def simulate_in_process(path: Path, stop_at_tick: int | None = None) -> list[Tick]:
    """As `profiler simulate` does, keeping every Tick in memory at full precision."""
    config = FloatConfig()
    mission = parse_mission(parse(MISSION), config)
    brain = build_brain(mission, config)
    ticks: list[Tick] = []
    calls = [0]

    def stop() -> str | None:
        calls[0] += 1
        return "stopped by SIGTERM" if stop_at_tick is not None and calls[0] > stop_at_tick else None

    plant = PlantConfig.model_validate(parse(PLANT).data)
    with SimHal(plant, seed=9) as hal, RunLog(path, simulated=True) as log:
        log.attach("mission.yaml", MISSION)
        log.attach("plant.yaml", PLANT)
        fly(hal, brain, log, stop_requested=stop, on_tick=ticks.append)
    return ticks


def replay_in_process(path: Path) -> tuple[list[Tick], LogHal]:
    contents = read_log(path)
    config, _ = embedded_config(contents)
    brain = build_brain(embedded_mission(contents, config), config)
    ticks: list[Tick] = []
    with LogHal(contents) as hal:
        fly(hal, brain, NullSink(), stop_requested=hal.stop_request, on_tick=ticks.append)
    return ticks, hal


@pytest.mark.parametrize("stop_at_tick", [None, 2000])
def test_replay_reproduces_every_tick_exactly(tmp_path, stop_at_tick):
    original = simulate_in_process(tmp_path / "a.mcap", stop_at_tick)
    replayed, hal = replay_in_process(tmp_path / "a.mcap")
    assert len(replayed) == len(original) > 2000
    # every field bit for bit: voltage, piston reference, integrator, state, events, estimates
    assert replayed == original
    assert hal.differences() == (0, None, 0.0)
    kinds = [e.kind for t in original for e in t.events]
    assert ("abort" in kinds) == (stop_at_tick is not None)


def test_replay_command_writes_the_same_outputs(run, tmp_path, capsys):
    log, _ = run
    out = tmp_path / "replay.mcap"
    code = main(["replay", str(log), "--log", str(out)])
    text = capsys.readouterr().out
    assert code in (0, 3) and "the voltage is the recorded one at every tick" in text
    a, b = read_log(log), read_log(out)
    assert b.topic(FLOAT_STATE) == a.topic(FLOAT_STATE)
    assert b.topic(MISSION_EVENT) == a.topic(MISSION_EVENT)
    assert b.topic(SIM_TRUTH) == a.topic(SIM_TRUTH)
    assert b.attachments == a.attachments and b.metadata["run"]["command"] == "replay"
    # and its report is the original's
    assert main(["report", str(out)]) == 0
    assert table(capsys.readouterr().out) == table(text)


def test_replay_shows_what_a_change_does(run, tmp_path, monkeypatch, capsys):
    log, _ = run

    def other_brain(mission, config, *args, **kwargs):
        other = "pi" if mission.controller != "pi" else "pid"
        return Brain(dataclasses.replace(mission, controller=other), config)

    monkeypatch.setattr(compose, "build_brain", other_brain)
    main(["replay", str(log), "--log", str(tmp_path / "r.mcap")])
    assert "the voltage differs from the recording at" in capsys.readouterr().out


def test_replay_needs_the_embedded_mission(tmp_path, capsys):
    path = tmp_path / "bare.mcap"
    with RunLog(path, simulated=True) as log:
        log.tick(tick_record())
    assert main(["replay", str(path)]) == 2
    assert capsys.readouterr().err.startswith(f"{path}: no mission.yaml attachment")
    assert main(["report", str(path)]) == 0  # a report goes on, naming segments by state
    assert "hold (segment 0)" in capsys.readouterr().out
