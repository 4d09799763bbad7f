"""Screening the trials (profiler.tools.identify.screening): too short, saturated, clipped and aborted
trials are left out, by name."""
from __future__ import annotations

import numpy as np

from profiler.tools import identify as ident
from profiler.tools.identify.screening import screen
from profiler.tools.identify.trials import ACTUATOR, IdentifyLimits, Trial
from tests.cli.test_identify import identify_cli
from tests.helpers import write
from tests.tools.identify.test_identification import simulate


def test_too_short_saturated_and_clipped_trials_are_left_out_by_name(tmp_path, capsys):
    # A plant whose piston stops at +22 mm while the brain believes +25 mm: the +44 mm trial
    # runs into the stop (the trial ends on the stall, or the safety supervisor aborts); the
    # 3 mm trial is too short; the first is kept.
    plant = write(tmp_path, "plant.yaml", "actuator: {travel_mm: [-25.0, 22.0]}\n")
    mission = write(tmp_path, "a.yaml", """\
name: bad-actuator
limits: {max_depth_m: 6.0}
segments:
  - actuator_step: {voltage_v: -10, start_mm: 20}
  - actuator_step: {voltage_v: -5, start_mm: 10, travel_mm: 3}
  - actuator_step: {voltage_v: 10, start_mm: -20, travel_mm: 44}
""")
    log = tmp_path / "a.mcap"
    assert simulate(mission, log, plant) in (0, 3)
    status, out, err = identify_cli(capsys, log)
    assert status == 0, err
    lines = err.splitlines()
    assert any(f"{log}: trial 2 (u = +10 V from -20 mm, segment 2)" in line and
               ("saturated" in line or "aborted: piston_stall" in line) for line in lines), err
    assert any(f"{log}: trial 1 (u = -5 V from +10 mm, segment 1)" in line and "too short" in line
               for line in lines), err
    assert "1 trials" in out and "the body is not identified" in err
    # A body trial that reaches the surface a few seconds after its step: left out; it was the
    # only one, so there is nothing to fit: exit 2.
    mission = write(tmp_path, "b.yaml", """\
name: bad-body
limits: {max_depth_m: 6.0}
segments:
  - dive: {depth_m: 0.8}
  - hold: {duration_s: 10}
  - piston_step: {step_mm: 21, stop_depth_m: 4.5, surface_stop_m: 0.05}
""")
    log = tmp_path / "b.mcap"
    assert simulate(mission, log) == 0
    status, out, err = identify_cli(capsys, log)
    assert status == 2 and out == ""
    assert f"{log}: trial 0 (x: " in err and "at the surface" in err and "free motion" in err, err
    assert "every trial was left out" in err


def test_a_piston_stopped_with_the_voltage_on_is_saturated():
    h, n = 0.02, 800
    t = h * np.arange(n)
    u = np.where((t > 1.0) & (t < 14.0), 10.0, 0.0)
    y, _ = ident.held_response(u, h, 0.09)
    x = np.minimum(-20.0 + 0.444 * y, 22.0)          # an end stop at 22 mm
    tr = ident.Trial("log", 0, 0, ident.ACTUATOR, "u", {}, t, u, x, np.zeros(n))
    kept, why = ident.screen(tr, ident.IdentifyLimits())
    assert kept is None and why.startswith("saturated: the piston stopped with the voltage on")
    free = ident.Trial("log", 0, 0, ident.ACTUATOR, "u", {}, t, u, -20.0 + 0.444 * y, np.zeros(n))
    assert ident.screen(free, ident.IdentifyLimits()) == (free, None)


def test_an_aborted_trial_is_left_out(tmp_path, capsys):
    mission = write(tmp_path, "m.yaml", """\
name: aborted
limits: {max_depth_m: 6.0}
segments:
  - actuator_step: {voltage_v: 10}
  - actuator_step: {voltage_v: -2.5}
""")
    # the depth readings stop during the second trial: the mission aborts
    plant = write(tmp_path, "p.yaml", "faults:\n  - {kind: depth_dropout, at_s: 28, duration_s: 5}\n")
    log = tmp_path / "m.mcap"
    assert simulate(mission, log, plant) == 3
    status, out, err = identify_cli(capsys, log)
    assert status == 0 and "trial 1 (u = -2.5 V from +20 mm, segment 1)" in err and "aborted" in err


def test_a_trial_sampled_unevenly_is_left_out():
    t = np.array([0.0, 0.02, 0.04, 0.10, 0.12])
    trial = Trial("a.mcap", 1, 0, ACTUATOR, "u = +2 V", {}, t, np.full(5, 2.0), t * 0.9, np.ones(5))
    kept, why = screen(trial, IdentifyLimits())
    assert kept is None and why.startswith("the samples are not evenly spaced (period 0.02 s")
