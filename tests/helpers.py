"""What the test modules share: plain functions that any test file, in any folder of tests/,
imports (`from tests.helpers import write`); they take the test's own tmp_path or capsys, as the
copies they replace did. Shared fixtures are in tests/conftest.py.
"""
from __future__ import annotations

import string
import struct
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

if TYPE_CHECKING:
    from profiler.brain.config import FloatConfig

ROOT = Path(__file__).resolve().parents[1]
# The log checker of the design notes, beside the repository when it is there.
CHECK_LOG = ROOT.parent / "shared" / "tools" / "check_log.py"
DT = 0.02  # the plant's sample period at 50 Hz, s


def write(folder: Path, name: str, text: str) -> Path:
    """folder/name with text (its folder created), for a test's input files."""
    p = folder / name
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text)
    return p


def cli(capsys, *args) -> tuple[int, str, str]:
    """`profiler ARGS...` in this process: the exit status, stdout and stderr."""
    from profiler.cli import main

    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def check_log(path: Path, *flags: str, null_readings_ok: bool = False) -> None:
    """The log checker passes the log (skipped when the checker is not beside the repository).
    null_readings_ok: a real-time run may miss a sample on a busy machine; its readings are
    null, as docs/log.md prescribes and the checker does not accept yet."""
    if not CHECK_LOG.exists():
        pytest.skip(f"{CHECK_LOG} not found (shared/ is beside the repository)")
    r = subprocess.run([sys.executable, str(CHECK_LOG), str(path), *flags], capture_output=True, text=True)
    if not null_readings_ok:
        assert r.returncode == 0, r.stdout + r.stderr
        return
    problems = [line for line in r.stdout.splitlines()[:-1]
                if not (" depth_m=None has the wrong type" in line or " piston_mm=None has the wrong type" in line)]
    assert not problems, r.stdout + r.stderr


def tick_record(**fields):
    """A profiler.brain.records.Tick of plain values (t_s 0, at 1 m, holding in segment 0), with
    `fields` instead, for a test that writes a log by hand."""
    from profiler.brain.records import Tick

    values = dict(t_s=0.0, depth_m=1.0, piston_mm=0.0, depth_est_m=1.0, velocity_est_m_s=0.0,
                  piston_est_mm=0.0, piston_ref_mm=0.0, voltage_v=0.0, target_depth_m=1.0,
                  reference_depth_m=1.0, integrator_mm=0.0, p_mm=0.0, d_mm=0.0, state="hold",
                  segment=0, saturated=False)
    return Tick(**{**values, **fields})


def run_plant(p, s, voltage_v: float, n: int, dt_s: float = DT) -> list:
    """n steps of a plant model from state s at a held voltage: the states after each."""
    out = []
    for _ in range(n):
        s = p.step(s, voltage_v, dt_s)
        out.append(s)
    return out


def plant_errors(data) -> list[dict]:
    """pydantic's errors for plant-file data that must not validate."""
    from pydantic import ValidationError

    from sim import PlantConfig

    with pytest.raises(ValidationError) as e:
        PlantConfig.model_validate(data)
    return e.value.errors()


class Flight(NamedTuple):
    """A simulated mission flown through the runner: its outcome, the brain, and every tick
    with the simulator's truth at the same instant."""

    outcome: Any
    brain: Any
    ticks: list
    truths: list


def fly_simulated(mission_text: str, plant: dict | None = None, *, config=None, seed: int = 0) -> Flight:
    """Fly a mission (YAML text) on the simulator with the brain of `config` (default: the
    default float), built by the composition as `profiler simulate` builds them and flown by
    profiler.flight.runner.fly, with no log."""
    from common.yamlfile import parse
    from profiler.brain.config import FloatConfig
    from profiler.brain.mission import parse_mission
    from profiler.cli import compose
    from profiler.flight.runner import fly
    from profiler.log.sink import NullSink

    config = config or FloatConfig()
    brain = compose.build_brain(parse_mission(parse(mission_text), config), config)
    ticks, truths = [], []
    with compose.sim_hal(compose.plant_from_data(plant or {}), seed) as hal:
        def record(tick) -> None:
            ticks.append(tick)
            truths.append(hal.truth())
        outcome = fly(hal, brain, NullSink(), on_tick=record)
    return Flight(outcome, brain, ticks, truths)


def fly_mission(mission_text: str, plant: dict, seed: int = 0, config: FloatConfig | None = None):
    """(outcome, brain, truth depths by segment) of one simulated mission."""
    flight = fly_simulated(mission_text, plant, config=config, seed=seed)
    depths: dict[int, list[float]] = {}
    for tick, truth in zip(flight.ticks, flight.truths):
        if tick.segment is not None:
            depths.setdefault(tick.segment, []).append(truth.depth_m)
    return flight.outcome, flight.brain, {k: np.array(v) for k, v in depths.items()}


def quantised(z_m: np.ndarray, rng, noise_m: float, resolution_m: float = 0.002) -> np.ndarray:
    """Readings of depths z_m with noise of noise_m, quantised to resolution_m (a sensor's counts)."""
    return np.round((z_m + rng.normal(0.0, noise_m, z_m.shape)) / resolution_m) * resolution_m


# Hypothesis's YAML trees for the property tests of the file parsers (mission, float
# configuration, plant file): any tree of the files' own keys and odd scalars.
FAST = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(string.printable, max_size=8))
keys = st.sampled_from(["name", "controller", "limits", "segments", "dive", "hold", "profile", "surface",
                        "repeat", "depth_m", "duration_s", "timeout_s", "to_depth_m", "speed_m_s",
                        "max_depth_m", "actuator", "body", "sensors", "faults", "kind", "at_s",
                        "gain_mm_per_s_per_v", "travel_mm", "water", "bottom_m", "x"])
trees = st.recursive(scalars, lambda kids: st.one_of(st.lists(kids, max_size=4),
                                                     st.dictionaries(keys, kids, max_size=5)),
                     max_leaves=20)


def yaml_text(tree) -> str:
    """A hypothesis tree as YAML text."""
    import yaml
    return yaml.safe_dump(tree, default_flow_style=None, allow_unicode=True)


def command_args(module, *argv):
    """The arguments of one `profiler` command, parsed by that command module's own add_parser
    alone (its options and defaults, command_fn among them), for a test that calls its command."""
    import argparse

    parser = argparse.ArgumentParser(prog="profiler")
    module.add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args([module.__name__.rpartition(".")[2], *(str(a) for a in argv)])


# A mission of a few simulated seconds, for the tests of the commands that read a log.
SHORT_MISSION = """name: short
segments:
  - dive: {depth_m: 0.5, timeout_s: 120}
  - hold: {duration_s: 5}
  - surface: {timeout_s: 120}
"""


def table(text: str) -> list[str]:
    """print_summary's lines: the header and one per segment."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("seg  segment"))
    end = start + 1
    while end < len(lines) and lines[end][:3].strip().isdigit():
        end += 1
    return lines[start:end]


def png_size(path: Path) -> tuple[int, int]:
    """A PNG file's width and height (it fails on a file that is not a PNG)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return struct.unpack(">II", data[16:24])


def signalling_run(signal_name: str, at_tick: int, argv: list[str]) -> str:
    """A script for `python -c` that runs `profiler` with `argv` and sends itself
    `signal_name` (e.g. "SIGINT") at tick `at_tick` of the flight: a real signal at a fixed
    tick, no sleeps."""
    return f"""
import os, signal, sys
import profiler.flight.runner as r
from profiler.cli import main
fly = r.fly
def fly_and_signal(hal, brain, log, **kw):
    ticks = [0]
    def on_tick(tick):
        ticks[0] += 1
        if ticks[0] == {at_tick}:
            os.kill(os.getpid(), signal.{signal_name})
    return fly(hal, brain, log, on_tick=on_tick, **{{k: v for k, v in kw.items() if k != "on_tick"}})
r.fly = fly_and_signal
sys.exit(main({argv!r}))
"""
