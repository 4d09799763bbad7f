"""Hardware in the loop without the hardware: the real firmware (firmware/profiler_io), built
with avr-gcc, runs in simavr (firmware/hil/profiler_hil.c) against the simulated plant
(sim.hil), and `profiler run --hal serial` flies it over a pseudo-terminal.

The emulator runs free, unpaced; the host's timeouts are wall-clock
ones, so the float configuration below gives them room (a loaded machine slows the AVR
down). Needs gcc-avr, avr-libc, arduino-core-avr, simavr and libsimavr-dev (Debian); without
them these tests are skipped with that message. Marked `hil`: `python -m pytest -m hil`.
"""
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import serial

from hal.wire import Decoder, Status, Telemetry
from profiler.cli import main
from profiler.log import read_log
from sim import hil
from tests.helpers import CHECK_LOG, ROOT

pytestmark = pytest.mark.hil

NEEDED = {"avr-gcc": shutil.which("avr-gcc"), "make": shutil.which("make"), "gcc": shutil.which("gcc"),
          "simavr headers": Path("/usr/include/simavr/sim_avr.h").exists() or None,
          "Arduino core": Path("/usr/share/arduino/hardware/arduino/avr/cores/arduino/Arduino.h").exists() or None}

# room for a machine that slows the emulator down: missing only after 5 periods, and a
# firmware watchdog of 1 s of AVR time (a quarter of that in wall time at 4x)
# link_timeout_s 1 s, not the float's 0.2 s: the emulator runs the firmware in real time, and on
# a busy shared machine it misses runs of samples (a full suite once saw 18 missing and a 0.22 s
# gap abort the dive); what these tests check is the firmware, not this machine's scheduler
FLOAT = """\
link_timeout_s: 1.0
surface_duration_s: 1.0
settle: {duration_s: 2.0}
serial: {missing_after_periods: 5, watchdog_s: 1.0, link_lost_s: 3.0, connect_timeout_s: 5.0}
"""
HOLD = "name: hold\ncontroller: pid\nsegments:\n  - hold: {depth_m: 0.5, duration_s: %g}\n  - surface: {}\n"


@pytest.fixture(scope="session")
def built():
    missing = [name for name, found in NEEDED.items() if not found]
    if missing:
        pytest.skip("the emulated hardware-in-the-loop tests need " + ", ".join(missing) + ": apt-get install "
                    "gcc-avr avr-libc arduino-core-avr simavr libsimavr-dev")
    hil.build()


@pytest.fixture
def rig(built, tmp_path):
    with hil.HilRig(seed=3, speed=0, link=tmp_path / "ttyUNO", stderr_path=tmp_path / "hil.err") as r:
        yield r
    assert r.error is None, r.error


def files(tmp_path, mission):
    m, f = tmp_path / "m.yaml", tmp_path / "f.yaml"
    m.write_text(mission)
    f.write_text(FLOAT)
    return m, f


def run(tmp_path, rig, mission):
    m, f = files(tmp_path, mission)
    log = tmp_path / "run.mcap"
    return main(["run", str(m), "--port", rig.port, "--config", str(f), "--log", str(log), "--yes"]), log


def when(rig, predicate, action, timeout_s=60.0):
    def go():
        if rig.wait_until(predicate, timeout_s):
            action()
    threading.Thread(target=go, daemon=True).start()


def board_status(port: str, frames: int = 10) -> list[Telemetry]:
    """Listen to the board without commanding it (no MOTOR: its watchdog stays in charge)."""
    out: list[Telemetry] = []
    d = Decoder()
    with serial.Serial(port, 115200, timeout=0.2) as ser:
        deadline = time.monotonic() + 10
        while len(out) < frames and time.monotonic() < deadline:
            out += [f for f in d.feed(ser.read(256)) if isinstance(f, Telemetry)]
    return out


def test_a_mission_completes_against_the_firmware_in_the_emulator(tmp_path, rig, capsys):
    code, log = run(tmp_path, rig, "name: pool\ncontroller: pid\nsegments:\n"
                                   "  - dive: {depth_m: 0.5, timeout_s: 120}\n  - hold: {duration_s: 2}\n"
                                   "  - surface: {}\n")
    out = capsys.readouterr().out
    assert code == 0, out + (tmp_path / "hil.err").read_text()
    assert "mission pool completed" in out
    if CHECK_LOG.exists():
        r = subprocess.run([sys.executable, str(CHECK_LOG), str(log)], capture_output=True, text=True)
        # a real-time run may miss a sample on a busy machine: its readings are null, as
        # docs/log.md prescribes and check_log does not accept yet
        problems = [line for line in r.stdout.splitlines()[:-1]
                    if not (" depth_m=None has the wrong type" in line or " piston_mm=None has the wrong type" in line)]
        assert not problems, r.stdout
    contents = read_log(log)
    assert contents.metadata["run"]["firmware"] == "1.0"
    states = contents.topic("/float/state")
    # the firmware's conversions: depth from the MS5837's compensated pressure, piston from
    # the ADC, both close to the plant's truth
    assert max(s["depth_m"] for s in states if s["depth_m"] is not None) == pytest.approx(
        max(h.depth_m for h in list(rig.history)), abs=0.03)
    assert rig.state.depth_m < 0.2 and max(h.depth_m for h in list(rig.history)) > 0.45
    last = contents.topic("/float/link")[-1]
    assert last["frames_bad"] == 0 and last["remote_bad"] == 0 and last["loop_latency_s"] < 0.02


def test_corrupted_and_dropped_bytes_on_the_wire(tmp_path, rig, capsys):
    def noise():
        for _ in range(15):
            rig.corrupt("tx", 1)
            rig.corrupt("rx", 1)
            rig.drop("tx", 3)
            t = rig.t_s
            rig.wait_until(lambda r: r.t_s > t + 0.3, 10)
    when(rig, lambda r: r.t_s > 3.0, noise)
    code, log = run(tmp_path, rig, HOLD % 10)
    out = capsys.readouterr().out
    assert code == 0, out
    last = read_log(log).topic("/float/link")[-1]
    assert last["frames_bad"] >= 8 and last["frames_lost"] >= 8  # the host's counts
    assert last["remote_bad"] >= 8                               # the firmware's count of ours
    assert rig.state.depth_m < 0.2


def test_host_killed_mid_mission_the_firmware_watchdog_surfaces_the_float(tmp_path, rig):
    m, f = files(tmp_path, HOLD % 600)
    host = subprocess.Popen([sys.executable, "-m", "profiler.cli", "run", str(m), "--port", rig.port,
                             "--config", str(f), "--log", str(tmp_path / "run.mcap"), "--quiet", "--yes"],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        rig.wait_until(lambda r: r.state.depth_m > 0.25 or host.poll() is not None, 90)
        assert host.poll() is None, host.stderr.read().decode()
        assert rig.state.depth_m > 0.25
        host.kill()  # SIGKILL: the host says nothing more
        host.wait(10)
        killed_at = rig.t_s
        # the firmware notices by itself: full duty out, the float comes up
        assert rig.wait_until(lambda r: r.duty_bp == 10000, 30)
        assert rig.t_s - killed_at < 1.0 + 0.5  # its watchdog: 1 s without a valid command
        assert rig.wait_until(lambda r: r.state.depth_m < 0.05, 60)
        frames = board_status(rig.port)
        assert frames and all(f.status & Status.FAILSAFE for f in frames)
        assert frames[-1].watchdog_trips >= 1
    finally:
        if host.poll() is None:
            host.kill()
            host.wait()


def test_unplugged_mid_mission_and_plugged_back_in(tmp_path, rig, capsys):
    def pull():
        rig.unplug()
        t = rig.t_s
        rig.wait_until(lambda r: r.t_s > t + 2.0, 20)  # out for 2 s of AVR time
        rig.replug()
    when(rig, lambda r: r.state.depth_m > 0.25, pull, timeout_s=90)
    code, log = run(tmp_path, rig, HOLD % 600)
    out = capsys.readouterr().out
    assert code == 3, out
    assert "ABORTED (surfaced after abort: link: the serial port went away)" in out
    links = read_log(log).topic("/float/link")
    assert any(not m["connected"] for m in links)
    assert links[-1]["reconnects"] == 1 and links[-1]["watchdog_trips"] >= 1  # it took over meanwhile
    assert rig.state.depth_m < 0.2
