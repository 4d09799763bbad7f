"""SerialHal and `profiler run` over the wire protocol, against the virtual Arduino on a
pseudo-terminal (sim.virtual_arduino): fast, no emulator. The same scenarios run against the
real firmware in simavr in tests/sim/test_hil.py.

The board runs in lock step with the host (a step ends as soon as the host's answer came),
so a mission flies as fast as the host loop goes; without answers (a killed host, an
unplugged cable) it runs on at `speed` times real time. Waits are on conditions with
timeouts, never fixed sleeps.
"""
import os
import subprocess
import sys
import threading
import time

import pytest

from hal.errors import LinkError
from hal.serial_hal import SerialHal
from hal.serial_params import (SerialParams)
from hal.wire import Status
from profiler.cli import main
from profiler.log import read_log
from sim.virtual_arduino import VirtualArduino

from tests.helpers import ROOT, check_log, signalling_run


FLOAT = """\
surface_duration_s: 2.0
settle: {duration_s: 2.0}
serial: {link_lost_s: 1.5, connect_timeout_s: 2.0}
"""
MISSION = """\
name: pool
controller: pid
segments:
  - dive: {depth_m: 1.0, timeout_s: 200}
  - hold: {duration_s: 10}
  - surface: {}
"""


@pytest.fixture
def board(tmp_path):
    with VirtualArduino(seed=2, speed=5, link=tmp_path / "ttyFLOAT") as dev:
        yield dev
    assert dev.error is None, dev.error


def files(tmp_path, mission=MISSION, config=FLOAT):
    m, f = tmp_path / "m.yaml", tmp_path / "f.yaml"
    m.write_text(mission)
    f.write_text(config)
    return m, f


def run(tmp_path, port, *extra, mission=MISSION, config=FLOAT):
    m, f = files(tmp_path, mission, config)
    log = tmp_path / "run.mcap"
    code = main(["run", str(m), "--port", str(port), "--config", str(f), "--log", str(log), "--yes", *extra])
    return code, log


def at_device_time(dev, t_s, action, timeout_s=30.0):
    """Run action() once the board's clock has passed t_s (in a thread)."""
    def go():
        if dev.wait_until(lambda d: d.t_s >= t_s, timeout_s):
            action()
    th = threading.Thread(target=go, daemon=True)
    th.start()
    return th


# -- conversions at the edge ---------------------------------------------------------------


# -- SerialHal against the virtual board -----------------------------------------------------

def test_open_configures_the_board_measures_the_surface_and_reads(board):
    params = SerialParams(watchdog_s=0.4)
    with SerialHal(board.port, params, travel_mm=(-20.0, 20.0)) as hal:
        info = hal.info
        assert (info.limit_low_counts, info.limit_high_counts, info.watchdog_ms) == (184, 840, 400)
        assert hal.surface_pressure_pa == pytest.approx(101325, abs=30)
        samples = [hal.read() for _ in range(20)]
        for s in samples:
            hal.command(0.0)
        assert all(not s.missing and s.link.connected for s in samples)
        dts = {round(b.t_s - a.t_s, 6) for a, b in zip(samples, samples[1:])}
        assert dts == {0.02}
        assert all(abs(s.depth_m) < 0.02 and abs(s.piston_mm) < 1.5 for s in samples)
        link = hal.link_status()
        assert link.frames_bad == link.frames_lost == 0 and not link.failsafe
        assert link.device_status & Status.CONFIGURED and link.temperature_c == 20.0
    assert board.firmware.configured and board.firmware.config.watchdog_ms == 400


def test_read_reports_silence_within_about_a_period(board):
    with SerialHal(board.port) as hal:
        hal.read()
        board.silence(3.0)
        first = hal.read()
        t_prev, missing, worst_s = first.t_s, int(first.missing), 0.0
        for _ in range(40):
            w0 = time.monotonic()
            s = hal.read()
            worst_s = max(worst_s, time.monotonic() - w0)
            hal.command(0.0)
            if s.missing:  # the HAL is the clock: one period each
                assert s.t_s == pytest.approx(t_prev + 0.02)
            else:  # the board's clock again (it ran on faster than real time)
                assert s.t_s > t_prev
            t_prev = s.t_s
            missing += s.missing
        assert missing >= 10
        assert worst_s < 0.5  # never much longer than 2 periods (generous: a busy machine)
        assert hal.link_status().samples_missing == missing


def test_failsafe_drives_full_buoyancy_whatever_is_commanded(board):
    with SerialHal(board.port) as hal:
        for _ in range(5):
            hal.read()
            hal.command(-7.0)
        hal.failsafe()
        for _ in range(5):
            hal.read()
            hal.command(-7.0)
        assert board.wait_until(lambda d: d.firmware.cmd_duty_bp == 10000, 5)


def test_the_drop_weight_is_released_over_the_link(board):
    """The last resort reaches the board: a RELEASE frame, the board's burn-wire output, the
    RELEASED status in its telemetry, and the simulated float loses the weight's buoyancy."""
    from hal.wire import Status
    with SerialHal(board.port) as hal:
        for _ in range(5):
            hal.read()
            hal.command(0.0)
        assert not hal.link_status().device_status & Status.RELEASED
        hal.drop_weight()
        for _ in range(10):
            hal.read()
            hal.command(0.0)
        assert board.wait_until(lambda d: d.firmware.released, 5)
        for _ in range(10):
            hal.read()
            hal.command(0.0)
        assert hal.link_status().device_status & Status.RELEASED
        assert board.wait_until(
            lambda d: abs(d.state.leak_offset_mm + d.plant_config.drop_weight_mm) < 1e-9, 5)


def test_connect_failures_are_bad_input_and_start_nothing(tmp_path, capsys):
    m, f = files(tmp_path)
    log = tmp_path / "x.mcap"
    assert main(["run", str(m), "--port", str(tmp_path / "nothing"), "--config", str(f), "--log", str(log),
                 "--yes"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{tmp_path / 'nothing'}: cannot open the port") and "Traceback" not in err
    assert not log.exists()
    # a port with nothing behind it: no telemetry
    master, slave = os.openpty()
    try:
        f.write_text("serial: {connect_timeout_s: 0.3}\n")
        assert main(["run", str(m), "--port", os.ttyname(slave), "--config", str(f), "--log", str(log),
                     "--yes"]) == 2
        assert "no telemetry within 0.3 s" in capsys.readouterr().err
        with pytest.raises(LinkError, match="no telemetry"):
            SerialHal(os.ttyname(slave), SerialParams(connect_timeout_s=0.2)).open()
    finally:
        os.close(master)
        os.close(slave)
    assert not log.exists()


# -- profiler run over the link ------------------------------------------------------------

@pytest.fixture
def patient_board(tmp_path):
    """The board at real time when the host is silent: its 500 ms watchdog then takes a
    host stall of 500 ms to trip, not 100 ms (a loaded machine's hiccup); in lock step the
    mission flies as fast as with `board`."""
    with VirtualArduino(seed=2, speed=1, link=tmp_path / "ttyFLOAT") as dev:
        yield dev
    assert dev.error is None, dev.error


def test_a_mission_completes_over_the_link(tmp_path, patient_board, capsys):
    board = patient_board
    code, log = run(tmp_path, board.port)
    out = capsys.readouterr().out
    assert code == 0, out
    assert "mission pool completed" in out and "timing:" in out and "link:" in out
    check_log(log, null_readings_ok=True)
    contents = read_log(log)
    assert not contents.truncated
    assert [e["kind"] for e in contents.topic("/mission/event")] == ["start"] + ["segment_done"] * 3
    states, timing = contents.topic("/float/state"), contents.topic("/float/timing")
    assert len(timing) == len(states) > 2000  # (its figures: benchmarks/link_latency.py, not a test)
    assert {"latency_s", "jitter_s", "missed"} <= set(timing[-1])
    links = contents.topic("/float/link")
    assert links and links[-1]["frames_bad"] == 0 and links[-1]["connected"] is True
    run_meta = contents.metadata["run"]
    assert run_meta["hal"] == "serial" and run_meta["firmware"] == "1.0"
    assert float(run_meta["surface_pressure_pa"]) == pytest.approx(101325, abs=30)
    # on the float the log's time is UTC
    assert abs(contents.log_times_ns["/float/state"][-1] / 1e9 - time.time()) < 60
    assert max(h.depth_m for h in list(board.history)) > 0.9
    assert board.state.depth_m < 0.2


def test_corrupted_and_dropped_bytes_are_counted_and_survived(tmp_path, board, capsys):
    def noise():
        for i in range(20):
            board.corrupt("tx", 1)
            board.corrupt("rx", 1)
            board.drop("tx", 3)
            t = board.t_s
            board.wait_until(lambda d: d.t_s > t + 0.5, 10)
    at_device_time(board, 20.0, noise)
    code, log = run(tmp_path, board.port)
    out = capsys.readouterr().out
    assert code == 0, out
    last = read_log(log).topic("/float/link")[-1]
    assert last["frames_bad"] >= 15 and last["frames_lost"] >= 15  # a flipped bit: CRC; dropped: a gap
    assert last["remote_bad"] >= 15                                # the board counted ours
    assert board.firmware.decoder.bad >= 15


@pytest.mark.parametrize("fault, reason", [
    (lambda d: d.corrupt("tx", 3000), "link: "),             # a second of garbage
    (lambda d: d.silence(3.0), "no depth reading for"),       # nothing at all
    (lambda d: d.restart(), "link: the firmware restarted"),  # the board rebooted
])
def test_an_untrustworthy_link_aborts_and_the_float_surfaces(tmp_path, board, capsys, fault, reason):
    at_device_time(board, 30.0, lambda: fault(board))
    code, log = run(tmp_path, board.port)
    out = capsys.readouterr().out
    assert code == 3, out
    assert f"ABORTED (surfaced after abort: {reason}" in out
    events = read_log(log).topic("/mission/event")
    assert [e["kind"] for e in events if e["kind"] != "fault"][-2:] == ["abort", "surfaced"]
    assert board.state.depth_m < 0.2
    assert board.firmware.configured  # configured again after a restart


def test_unplugged_and_plugged_back_in(tmp_path, board, capsys):
    def pull():
        board.unplug()
        time.sleep(0.5)  # the cable stays out for a while (wall time: the host's clock)
        board.replug()
    at_device_time(board, 25.0, pull)
    code, log = run(tmp_path, board.port)
    out = capsys.readouterr().out
    assert code == 3, out
    assert "ABORTED (surfaced after abort: link: the serial port went away)" in out
    links = read_log(log).topic("/float/link")
    assert any(not m["connected"] for m in links) and links[-1]["reconnects"] == 1
    assert board.state.depth_m < 0.2


def test_unplugged_for_good_the_board_surfaces_the_float(tmp_path, board, capsys):
    at_device_time(board, 25.0, board.unplug)
    code, log = run(tmp_path, board.port)
    err = capsys.readouterr().err
    assert code == 3
    assert "no valid telemetry for 1.5 s (port gone)" in err and "surfacing not confirmed" in err
    assert read_log(log).topic("/float/state")  # the log was closed, readable
    # the host gave up; the board's own watchdog brings the float up
    assert board.wait_until(lambda d: d.firmware.failsafe and d.state.depth_m < 0.05, 30)
    assert board.state.piston_mm > 24


def test_host_killed_mid_mission_the_firmware_watchdog_surfaces_the_float(tmp_path, board):
    m, f = files(tmp_path)
    log = tmp_path / "run.mcap"
    host = subprocess.Popen([sys.executable, "-m", "profiler.cli", "run", str(m), "--port", board.port,
                             "--config", str(f), "--log", str(log), "--quiet", "--yes"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        board.wait_until(lambda d: d.state.depth_m > 0.6 or host.poll() is not None, 60)
        assert host.poll() is None, host.stderr.read().decode()
        assert board.state.depth_m > 0.6
        host.kill()  # SIGKILL: no failsafe, no goodbye
        host.wait(10)
        assert board.wait_until(lambda d: d.firmware.failsafe, 10)
        assert board.wait_until(lambda d: d.state.depth_m < 0.05, 60)
        assert board.firmware.watchdog_trips >= 1 and board.firmware.duty_bp in (0, 10000)
    finally:
        if host.poll() is None:
            host.kill()
            host.wait()
    contents = read_log(log)  # the killed host's log reads back up to its last flush
    assert contents.topic("/float/state")


def test_sigterm_on_a_real_time_simulation_surfaces_and_closes_the_log(tmp_path):
    """run --hal sim is paced in real time; SIGTERM (sent by the process to itself at a fixed
    tick, no sleeps) aborts, the float surfaces, the log is closed: exit 3."""
    m, f = files(tmp_path, mission="name: long\nsegments:\n  - hold: {depth_m: 2.0, duration_s: 3000}\n"
                                  "  - surface: {}\n", config="surface_duration_s: 1.0\n")
    log = tmp_path / "run.mcap"
    code = signalling_run("SIGTERM", 50, ["run", str(m), "--hal", "sim", "--config", str(f), "--log", str(log)])
    t0 = time.monotonic()
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert res.returncode == 3, res.stdout + res.stderr
    assert "ABORTED (surfaced after abort: stopped by SIGTERM)" in res.stdout
    contents = read_log(log)
    assert not contents.truncated
    states = contents.topic("/float/state")
    assert time.monotonic() - t0 >= states[-1]["t_s"]  # real time, not faster
    assert len(contents.topic("/float/timing")) == len(states) == len(contents.topic("/sim/truth"))
    check_log(log, "--sim", null_readings_ok=True)


# -- the pieces --------------------------------------------------------------------------------
