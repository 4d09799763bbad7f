"""Signals from the first instant: SIGTERM or SIGINT while the program is still importing or
loading its files ends it with a message and exit 3, and a stopped simulation leaves no log
writer process behind. Each case runs in its own process; signals are sent at exact points
of the program (no timing)."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MISSION = "name: sig\nsegments:\n  - dive: {depth_m: 2.0, timeout_s: 300}\n  - hold: {duration_s: 60}\n" \
          "  - surface: {timeout_s: 300}\n"


def python(tmp_path, script, *args):
    m = tmp_path / "m.yaml"
    m.write_text(MISSION)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-c", script, str(m), str(tmp_path / "run.mcap"), *args],
                          capture_output=True, text=True, env=env, timeout=300)


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
def test_a_signal_while_importing_gives_a_message_and_exit_3(tmp_path, sig):
    r = python(tmp_path, f"""
import os, signal, sys
sys.argv[0] = "/usr/bin/profiler"   # as the console script runs it
import profiler.cli as cli          # the handlers are in place once this module starts
os.kill(os.getpid(), signal.{sig})
sys.exit(cli.main(["simulate", sys.argv[1], "--log", sys.argv[2]]))
""")
    assert r.returncode == 3, r.stderr
    assert f"stopped by {sig} before anything started" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "run.mcap").exists()


def test_a_module_that_only_imports_the_cli_keeps_its_signal_handling(tmp_path):
    """A sweep worker imports profiler.cli: its SIGTERM (a pool's terminate) still ends it."""
    r = python(tmp_path, """
import os, signal
import profiler.cli
assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
os.kill(os.getpid(), signal.SIGTERM)
print("still alive")
""")
    assert r.returncode == -15 and "still alive" not in r.stdout


def test_a_signal_while_loading_the_files_gives_a_message_and_exit_3(tmp_path):
    r = python(tmp_path, """
import os, signal, sys
import profiler.cli as cli
import profiler.cli.compose as compose
real = compose.load_mission
def load(*a, **k):
    os.kill(os.getpid(), signal.SIGTERM)
    return real(*a, **k)
compose.load_mission = load
sys.exit(cli.main(["simulate", sys.argv[1], "--log", sys.argv[2]]))
""")
    assert r.returncode == 3, r.stderr
    assert "interrupted (stopped by SIGTERM)" in r.stderr and "Traceback" not in r.stderr


def test_a_stopped_simulation_closes_its_log_and_leaves_no_child(tmp_path):
    r = python(tmp_path, """
import os, signal, sys
import profiler.cli as cli
from sim.simhal import SimHal
real, n = SimHal.read, [0]
def read(self):
    n[0] += 1
    if n[0] == 1000:
        os.kill(os.getpid(), signal.SIGTERM)
    return real(self)
SimHal.read = read
code = cli.main(["simulate", sys.argv[1], "--log", sys.argv[2]])
try:
    os.waitpid(-1, os.WNOHANG)
    print("a child is left")
except ChildProcessError:
    print("no child left")
sys.exit(code)
""")
    assert r.returncode == 3, r.stderr
    assert "no child left" in r.stdout and "stopped by SIGTERM" in r.stdout
    from profiler.log import read_log
    events = read_log(tmp_path / "run.mcap").topic("/mission/event")
    assert events[-1]["kind"] == "surfaced"


def test_a_killed_simulation_leaves_no_log_writer_running(tmp_path):
    """SIGKILL cannot be handled: the writer sees its pipe close, keeps what it has and ends.
    A subreaper (this script) collects every descendant, so none can linger."""
    r = python(tmp_path, """
import ctypes, os, signal, subprocess, sys, time
ctypes.CDLL(None).prctl(36, 1, 0, 0, 0)   # PR_SET_CHILD_SUBREAPER: orphans come to us
mission = sys.argv[1].replace("m.yaml", "long.yaml")
open(mission, "w").write("name: long\\nsegments:\\n  - dive: {depth_m: 2.0, timeout_s: 300}\\n"
                         "  - hold: {duration_s: 3000}\\n  - surface: {timeout_s: 300}\\n")
p = subprocess.Popen([sys.executable, "-m", "profiler.cli", "simulate", mission, "--log", sys.argv[2], "--quiet"])
deadline = time.monotonic() + 60
while time.monotonic() < deadline and not (os.path.exists(sys.argv[2]) and os.path.getsize(sys.argv[2]) > 20000):
    time.sleep(0.01)   # a wait on a condition, with a timeout
os.kill(p.pid, signal.SIGKILL)
reaped, deadline = 0, time.monotonic() + 30
while time.monotonic() < deadline:
    try:
        pid, _ = os.waitpid(-1, os.WNOHANG)
    except ChildProcessError:
        print(f"all {reaped} gone"); break
    if pid:
        reaped += 1
    else:
        time.sleep(0.01)
else:
    print("a process lingers")
""")
    assert "all 2 gone" in r.stdout, r.stdout + r.stderr
    from profiler.log import read_log
    assert read_log(tmp_path / "run.mcap").topic("/float/state")  # what it had is kept
