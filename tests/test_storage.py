"""Flight survives its own storage: a log that cannot be written mid-run is a fault that
aborts and surfaces the float (supervision goes on, the cause in the summary, exit 3), never
a traceback; a --log that cannot be used is refused (exit 2) before anything moves."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers import tick_record
from profiler.cli import main
from profiler.brain.records import MissionEvent

ROOT = Path(__file__).resolve().parents[1]
MISSION = "name: storage\nsegments:\n  - dive: {depth_m: 2.0, timeout_s: 300}\n  - hold: {duration_s: 60}\n" \
          "  - surface: {timeout_s: 300}\n"
FLOAT = "surface_duration_s: 2.0\nsettle: {duration_s: 2.0}\n"


def files(tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text(MISSION)
    f = tmp_path / "f.yaml"
    f.write_text(FLOAT)
    return m, f


def unusable(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    return {"/dev/full": "/dev/full", "a directory": str(tmp_path), "a fifo": str(fifo)}


@pytest.mark.parametrize("what", ["/dev/full", "a directory", "a fifo"])
@pytest.mark.parametrize("command", ["simulate", "run", "calibrate"])
def test_an_unusable_log_is_refused_before_anything_moves(tmp_path, capsys, command, what):
    m, f = files(tmp_path)
    log = unusable(tmp_path)[what]
    args = {"simulate": ["simulate", str(m)],
            "run": ["run", str(m), "--hal", "sim", "--config", str(f)],
            "calibrate": ["calibrate", "--hal", "sim", "--out", str(tmp_path / "cal.yaml")]}[command]
    assert main(args + ["--log", log]) == 2
    err = capsys.readouterr().err
    assert log in err and "log" in err and "Traceback" not in err
    assert not (tmp_path / "cal.yaml").exists()


def test_replay_refuses_an_unusable_log(tmp_path, capsys):
    m, _ = files(tmp_path)
    src = tmp_path / "src.mcap"
    assert main(["simulate", str(m), "--log", str(src), "--quiet"]) == 0
    for log in unusable(tmp_path).values():
        assert main(["replay", str(src), "--log", log]) == 2
        err = capsys.readouterr().err
        assert log in err and "Traceback" not in err


LIMITED = """\
import resource, signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)   # a write past the limit fails with EFBIG
limit = int(sys.argv[1])
resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
from profiler.cli import main
sys.exit(main(sys.argv[2:]))
"""


def test_a_log_that_fills_up_mid_simulation_aborts_and_surfaces(tmp_path):
    """The background writer hits a file-size limit (EFBIG): the loop notices at the next
    hand-over, aborts and surfaces."""
    m, f = files(tmp_path)
    log = tmp_path / "run.mcap"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-c", LIMITED, "60000", "simulate", str(m), "--config", str(f),
                        "--log", str(log)], capture_output=True, text=True, env=env, timeout=600)
    out = r.stdout + r.stderr
    assert r.returncode == 3, out
    assert "Traceback" not in out
    assert "ABORTED (surfaced after abort: log: " in out and "File too large" in out
    assert log.stat().st_size <= 60000


def test_a_log_that_fills_up_mid_calibration_aborts_and_leaves_the_old_file(tmp_path):
    out = tmp_path / "cal.yaml"
    log = tmp_path / "cal.mcap"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-c", LIMITED, "60000", "calibrate", "--hal", "sim", "--out", str(out),
                        "--log", str(log)], capture_output=True, text=True, env=env, timeout=600)
    out_text = r.stdout + r.stderr
    assert r.returncode == 3, out_text
    assert "Traceback" not in out_text and "log: cannot write the log" in out_text
    assert not out.exists()


class _Full:
    """A file that takes `room` bytes, then fails as a full disk does."""

    def __init__(self, file, room):
        self._file, self._room = file, room

    def write(self, data):
        if len(data) > self._room:
            raise OSError(28, "No space left on device")
        self._room -= len(data)
        return self._file.write(data)

    def flush(self):
        self._file.flush()

    def close(self):
        self._file.close()


def test_an_in_process_log_that_fills_up_aborts_and_surfaces(tmp_path):
    from profiler.brain.config import FloatConfig
    from profiler.log import RunLog
    from profiler.brain.mission import parse_mission
    from profiler.flight.runner import fly
    from common import yamlfile
    from profiler.cli import build_brain
    from sim.plant import PlantConfig
    from sim.simhal import SimHal

    config = FloatConfig()
    brain = build_brain(parse_mission(yamlfile.parse(MISSION, "m.yaml"), config), config)
    with SimHal(PlantConfig(), seed=0) as hal, RunLog(tmp_path / "x.mcap", simulated=True) as log:
        log._writer._file = _Full(log._writer._file, 40_000)
        outcome = fly(hal, brain, log)
    assert outcome.state.name == "ABORTED" and "No space left on device" in outcome.log_error
    assert "surfaced after abort: log: cannot write the log" in outcome.reason
    assert outcome.segments  # the metrics went on in this process
    assert hal.truth().depth_m < 0.3  # supervision went on: the float surfaced


@pytest.mark.parametrize("background", [False, True])
def test_an_abandoned_log_takes_every_call_and_raises_nothing(tmp_path, background):
    """Others holding the log (the calibrator writes events) go on once it is abandoned."""
    from profiler.log import open_log
    log = open_log(tmp_path / "x.mcap", simulated=True, background=background)
    log.event(MissionEvent(0.0, "transition", "idle", "dive", "start", 0))
    log.abandon()
    log.event(MissionEvent(0.02, "fault", "dive", "abort", "x", 0))
    log.tick(tick_record(t_s=0.04, state="dive"))
    log.metadata("run", {})
    log.close()
    log.abandon()
