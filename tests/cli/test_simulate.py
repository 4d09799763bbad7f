"""`profiler simulate` end to end: summary, exit statuses, and the log it leaves."""
import subprocess
import sys

import pytest
from mcap.reader import make_reader

from profiler.cli import main, simulate
from profiler.log import read_log

from tests.helpers import ROOT, SHORT_MISSION, check_log, command_args, signalling_run, write
from profiler.cli.common import EXIT_OK


SHORT = """\
name: short
controller: pid
limits: {max_depth_m: 4.5}
segments:
  - dive: {depth_m: 1.0, timeout_s: 300}
  - hold: {duration_s: 20}
  - surface: {timeout_s: 300}
"""


def test_simulate_completes_prints_a_summary_and_logs(tmp_path, capsys):
    mission = write(tmp_path, "m.yaml", SHORT)
    log = tmp_path / "run.mcap"
    assert main(["simulate", str(mission), "--log", str(log), "--seed", "3"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[1].split()[:5] == ["0", "dive", "to", "1", "m"] and "reached" in lines[1]
    assert "surfaced" in lines[3]
    assert "mission short completed" in lines[-1] and "seed 3" in lines[-1]
    check_log(log, "--sim")

    contents = read_log(log)
    assert not contents.truncated
    states = contents.topic("/float/state")
    truth = contents.topic("/sim/truth")
    events = contents.topic("/mission/event")
    assert len(states) == len(truth) > 1000
    assert [s["t_s"] for s in states[:3]] == [0.0, 0.02, 0.04]
    assert [e["kind"] for e in events] == ["start", "segment_done", "segment_done", "segment_done"]
    assert events[-1]["to_state"] == "done"
    assert {s["state"] for s in states} == {"dive", "hold", "surface", "done"}
    assert states[-1]["state"] == "done"
    assert states[-1]["segment"] == 2
    assert all(s["target_depth_m"] is None for s in states if s["state"] == "surface")
    assert contents.attachments["mission.yaml"] == SHORT
    assert contents.metadata["run"]["seed"] == "3"

    # The mcap library's own seeking reader reads it, log_time is t_s in nanoseconds.
    with open(log, "rb") as f:
        reader = make_reader(f)
        topics = {c.topic for c in reader.get_summary().channels.values()}
        assert topics == {"/float/state", "/sim/truth", "/mission/event"}
        first = next(reader.iter_messages(topics=["/float/state"]))
        assert first[2].log_time == 0
        assert [a.name for a in reader.iter_attachments()] == ["mission.yaml", "float.yaml", "plant.yaml"]


def test_same_seed_same_file_other_seed_other_noise(tmp_path):
    mission = write(tmp_path, "m.yaml", SHORT)
    a, b, c = tmp_path / "a.mcap", tmp_path / "b.mcap", tmp_path / "c.mcap"
    for log, seed in ((a, "0"), (b, "0"), (c, "1")):
        assert main(["simulate", str(mission), "--log", str(log), "--seed", seed, "--quiet"]) == 0
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() != c.read_bytes()


def test_default_log_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    mission = write(tmp_path, "m.yaml", SHORT)
    assert main(["simulate", str(mission), "--quiet"]) == 0
    logs = list((tmp_path / "logs").glob("short-*Z.mcap"))
    assert len(logs) == 1


def test_abort_on_max_depth_surfaces_and_exits_3(tmp_path, capsys):
    # The paper's PI overshoots a 2 m dive by about a third: past a 2.3 m limit.
    mission = write(tmp_path, "m.yaml", "name: deep\ncontroller: pi\nlimits: {max_depth_m: 2.3}\n"
                                        "segments:\n  - dive: {depth_m: 2.0}\n  - surface: {}\n")
    log = tmp_path / "run.mcap"
    assert main(["simulate", str(mission), "--log", str(log)]) == 3
    assert "ABORTED (surfaced after abort: depth 2.3" in capsys.readouterr().out
    check_log(log, "--sim")
    contents = read_log(log)
    events = contents.topic("/mission/event")
    assert [(e["kind"], e["to_state"]) for e in events] == [
        ("start", "dive"), ("abort", "abort"), ("surfaced", "aborted")]
    states = contents.topic("/float/state")
    after = [s for s in states if s["t_s"] >= events[1]["t_s"]]
    assert all(s["piston_ref_mm"] == 25.0 for s in after)  # full buoyancy from the abort on
    assert contents.topic("/sim/truth")[-1]["depth_m"] < 0.2


@pytest.mark.parametrize("files, args, message", [
    ({}, ["missing.yaml"], "missing.yaml: no such file"),
    ({"m.yaml": "name: a\nsegments:\n  - dive: {depth_m: 1}\n", "p.yaml": "actuator: {gain: 1}\n"},
     ["m.yaml", "--plant", "p.yaml"], "p.yaml:1:12: unknown key 'gain'"),
    ({"m.yaml": "name: a\nsegments:\n  - dive: {depth_m: 1}\n", "p.yaml": "sensors: {rate_hz: -5}\n"},
     ["m.yaml", "--plant", "p.yaml"],
     "p.yaml:1:11: sensors.rate_hz: input should be greater than or equal to 5 (got -5)"),
    ({"m.yaml": "name: a\nsegments:\n  - dive: {depth_m: 1}\n", "p.yaml": "faults:\n  - {kind: leek, at_s: 3}\n"},
     ["m.yaml", "--plant", "p.yaml"], "p.yaml:2:5:"),
    ({"m.yaml": "name: a\nsegments:\n  - dive: {depth_m: 1}\n", "f.yaml": "limits: {max_depth_m: 0.5}\n"},
     ["m.yaml", "--config", "f.yaml"], "m.yaml:3:12: dive.depth_m: 1 m is beyond max_depth_m 0.5 m"),
    ({"m.yaml": "name: a\nsegments:\n  - dive: {depth_m: 1\n"}, ["m.yaml"], "m.yaml:4:1: YAML syntax error"),
])
def test_bad_input_exits_2_with_the_place_and_starts_nothing(tmp_path, monkeypatch, capsys, files, args, message):
    monkeypatch.chdir(tmp_path)
    for name, text in files.items():
        write(tmp_path, name, text)
    assert main(["simulate", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and "Traceback" not in err
    assert not (tmp_path / "logs").exists()


def test_bad_option_exits_2(capsys):
    with pytest.raises(SystemExit) as e:
        main(["simulate"])
    assert e.value.code == 2


def test_sigint_on_a_running_simulation_surfaces_and_exits_3(tmp_path):
    """A real signal, delivered by the process to itself at a fixed tick (no sleeps)."""
    mission = write(tmp_path, "m.yaml", "name: long\nsegments:\n  - dive: {depth_m: 2.0}\n"
                                        "  - hold: {duration_s: 3000}\n  - surface: {}\n")
    log = tmp_path / "run.mcap"
    code = signalling_run("SIGINT", 5000, ["simulate", str(mission), "--log", str(log)])
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 3, res.stdout + res.stderr
    assert "ABORTED (surfaced after abort: stopped by SIGINT)" in res.stdout
    events = read_log(log).topic("/mission/event")
    assert events[-2]["reason"] == "stopped by SIGINT" and events[-1]["to_state"] == "aborted"


def test_the_command_flies_the_mission_and_logs_it(tmp_path, capsys):
    args = command_args(simulate, write(tmp_path, "short.yaml", SHORT_MISSION), "--log", tmp_path / "s.mcap",
                        "--seed", 2)
    assert args.command_fn is simulate.command and args.seed == 2
    assert simulate.command(args) == EXIT_OK
    assert "mission short completed" in capsys.readouterr().out
    contents = read_log(tmp_path / "s.mcap")
    assert contents.metadata["run"]["seed"] == "2" and contents.topic("/float/state")
