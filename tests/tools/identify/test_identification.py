"""Model identification: the experiment segments (actuator_step, piston_step), the ready experiment
missions, and `profiler identify` on simulated logs: accuracy on the identified plant and on
plants the brain is not told, the model file, bad input. The missions run in the simulator
through the CLI; the default-plant logs are shared by the tests of this module."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from common.errors import InputError
from profiler.tools import identify as ident
from profiler.cli import main
from profiler.brain.config import FloatConfig, load_config
from profiler.brain.executive import TRANSITIONS, Executive, ExecutiveInput, State
from profiler.log import LogContents, RunLog, read_log
from profiler.brain.mission import load_mission, parse_mission
from profiler.tools.report import embedded_config
from common.yamlfile import parse
from sim.plant import PlantConfig

from tests.helpers import ROOT, check_log, tick_record, write

MISSIONS = ROOT / "missions"
ACTUATOR_MISSION = MISSIONS / "experiment-actuator.yaml"
BODY_MISSION = MISSIONS / "experiment-body.yaml"
K_X, TAU_X, K_B, TAU_B = 0.444, 0.09, 0.0156, 10.1


def simulate(mission: Path, log: Path, plant: Path | None = None, seed: int = 0) -> int:
    args = ["simulate", str(mission), "--log", str(log), "--seed", str(seed), "--quiet"]
    if plant is not None:
        args += ["--plant", str(plant)]
    return main(args)


def fit(*logs: Path, output: str = "position") -> ident.Identification:
    pairs = []
    for p in logs:
        contents = read_log(p)
        pairs.append((contents, embedded_config(contents)[0]))
    return ident.identify(pairs, output=output)


@pytest.fixture(scope="module")
def default_logs(tmp_path_factory) -> tuple[Path, Path]:
    """The two ready missions on the paper's identified plant, default noise, seed 0."""
    tmp = tmp_path_factory.mktemp("experiments")
    a, b = tmp / "actuator.mcap", tmp / "body.mcap"
    assert simulate(ACTUATOR_MISSION, a) == 0
    assert simulate(BODY_MISSION, b) == 0
    return a, b


@pytest.fixture(scope="module")
def default_fit(default_logs) -> ident.Identification:
    return fit(*default_logs)


# --------------------------------------------------------------------------- missions

def test_ready_missions_validate_and_reproduce_the_papers_trials():
    config = FloatConfig()
    act = load_mission(ACTUATOR_MISSION, config)
    body = load_mission(BODY_MISSION, config)
    steps = [s.spec for s in act.segments if s.kind == "actuator_step"]
    assert sorted({s.voltage_v for s in steps}) == [-10.0, -7.5, -5.0, -2.5, 2.5, 5.0, 7.5, 10.0]
    assert all(s.start_position_mm == -math.copysign(20.0, s.voltage_v) and s.travel_mm == 40.0 for s in steps)
    trials = [s.spec for s in body.segments if s.kind == "piston_step"]
    assert sorted(s.step_mm for s in trials) == [-21, -17, -13, -9, 9, 13, 17, 21]
    assert all(s.stop_depth_m < body.limits.max_depth_m for s in trials)
    assert main(["validate", str(ACTUATOR_MISSION)]) == 0 and main(["validate", str(BODY_MISSION)]) == 0


def test_experiment_states_are_in_the_transition_table():
    for state in (State.ACTUATOR_STEP, State.PISTON_STEP):
        assert set(TRANSITIONS[state]) == {"segment_done", "abort"}


@pytest.mark.parametrize("segment, key, message", [
    ("actuator_step: {voltage_v: 15}", "voltage_v", "beyond max_voltage_v 14 V"),
    ("actuator_step: {voltage_v: 0}", "voltage_v", "must not be 0"),
    ("actuator_step: {voltage_v: 5, start_mm: 30}", "start_mm", "outside the travel"),
    ("actuator_step: {voltage_v: 5, travel_mm: 50}", "travel_mm", "beyond the end stop"),
    ("actuator_step: {voltage_v: 5, rest_s: -1}", "rest_s", "greater than 0"),
    ("piston_step: {step_mm: 9}", "piston_step", "missing key 'stop_depth_m'"),
    ("piston_step: {step_mm: 9, stop_depth_m: 7}", "stop_depth_m", "beyond max_depth_m 6 m"),
    ("piston_step: {step_mm: 9, stop_depth_m: 0.2}", "piston_step", "must be shallower"),
    ("piston_step: {step_mm: 0, stop_depth_m: 4}", "step_mm", "must not be 0"),
    ("piston_step: {step_mm: 60, stop_depth_m: 4}", "step_mm", "more than the whole travel"),
    ("piston_step: {step_mm: 9, from_mm: 20, stop_depth_m: 4}", "step_mm", "outside the travel"),
    ("piston_step: {step_mm: 9, stop_depth_m: 4, speed: 1}", "speed", "unknown key"),
])
def test_bad_experiment_segments_name_the_place(segment, key, message):
    text = f"name: x\nlimits: {{max_depth_m: 6}}\nsegments:\n  - dive: {{depth_m: 1}}\n  - {segment}\n"
    with pytest.raises(InputError) as e:
        parse_mission(parse(text, "m.yaml"), FloatConfig())
    problem = e.value.problems[0]
    assert message in problem.message
    assert problem.line == 5    # at the offending key (the segment's kind for a missing one)
    assert text.splitlines()[4][problem.column - 1:].startswith(key)


def test_an_abort_during_a_trial_ends_it_with_a_mark():
    mission = parse_mission(parse("name: a\nlimits: {max_depth_m: 6}\nsegments:\n"
                                  "  - piston_step: {step_mm: -9, stop_depth_m: 4}\n", "m.yaml"), FloatConfig())
    ex = Executive(mission, FloatConfig())
    d = ex.step(ExecutiveInput(0.0, 1.0, 0.0, True, piston_mm=0.0, piston_velocity_mm_s=0.0, neutral_mm=0.5))
    kinds = [e.kind for e in ex.events]
    assert kinds == ["start", "trial_start"] and d.piston_ref_mm == 0.5 and d.voltage_v is None
    assert "from_mm=+0.5 to_mm=-8.5" in ex.events[1].reason
    d = ex.step(ExecutiveInput(3.0, 1.1, 0.0, True, piston_mm=0.5, piston_velocity_mm_s=0.0, neutral_mm=0.5))
    assert d.piston_ref_mm == -8.5                      # after rest_s (2 s): the step
    ex.request_abort("stopped by SIGINT")
    ex.step(ExecutiveInput(3.02, 1.1, 0.0, True, piston_mm=-8.0, piston_velocity_mm_s=0.0, neutral_mm=0.5))
    assert [e.kind for e in ex.events] == ["trial_end", "abort"]
    assert "outcome=aborted" in ex.events[0].reason and ex.state == State.ABORT
    assert ex.events[0].trial == {"number": 0, "outcome": "aborted"}


def test_a_trial_event_round_trips_its_parameters_by_name(tmp_path):
    """The executive's marks carry the trial's parameters in the event's `trial` field; the
    log writes it and identify reads it back by name, unrounded (the reason has 4 digits)."""
    mission = parse_mission(parse("name: a\nlimits: {max_depth_m: 6}\nsegments:\n"
                                  "  - piston_step: {step_mm: -9, stop_depth_m: 4}\n", "m.yaml"), FloatConfig())
    ex = Executive(mission, FloatConfig())
    neutral = 0.123456789
    ex.step(ExecutiveInput(0.0, 1.0, 0.0, True, piston_mm=0.0, piston_velocity_mm_s=0.0, neutral_mm=neutral))
    start = ex.events[1]
    assert start.trial == {"number": 0, "step_mm": -9.0, "from_mm": neutral, "to_mm": neutral - 9.0,
                           "stop_depth_m": 4.0, "surface_stop_m": 0.3, "rest_s": 2.0}
    ex.step(ExecutiveInput(3.0, 4.5, 0.0, True, piston_mm=-8.0, piston_velocity_mm_s=0.0, neutral_mm=neutral))
    end = next(e for e in ex.events if e.kind == "trial_end")
    assert end.trial == {"number": 0, "outcome": "stop_depth"}
    path = tmp_path / "trial.mcap"
    with RunLog(path, simulated=True) as log:
        log.event(start)
        for k in range(151):
            log.tick(tick_record(t_s=k * 0.02, state="piston_step"))
        log.event(end)
    contents = read_log(path)
    assert [e["trial"] for e in contents.topic("/mission/event")] == [start.trial, end.trial]
    trial, = ident.find_trials(contents).trials
    assert trial.number == 0 and trial.experiment == ident.BODY
    assert trial.params == {k: v for k, v in start.trial.items() if k != "number"}
    assert trial.params["from_mm"] == neutral   # by name, not the reason's "+0.1235"


def test_a_log_written_before_the_trial_field_still_identifies(tmp_path):
    """Without the `trial` field (older logs), the marks' reasons say the same."""
    states = [{"t_s": k * 0.02, "voltage_v": 0.0, "piston_mm": 0.0, "depth_m": 1.0} for k in range(151)]
    start = {"t_s": 0.0, "kind": "trial_start", "from_state": "piston_step", "to_state": "piston_step",
             "segment": 0, "reason": "piston_step trial 3: step_mm=-9 from_mm=+0.5 to_mm=-8.5 "
                                     "stop_depth_m=4 surface_stop_m=0.5 rest_s=2"}
    end = {**start, "t_s": 3.0, "kind": "trial_end",
           "reason": "piston_step trial 3: deeper than 4 m after 3.00 s; outcome=stop_depth"}
    for marks in ({}, {"trial": None}):   # absent, or null
        contents = LogContents(str(tmp_path / "old.mcap"), messages={
            "/float/state": states, "/mission/event": [{**start, **marks}, {**end, **marks}]})
        trial, = ident.find_trials(contents).trials
        assert trial.number == 3 and trial.params["from_mm"] == 0.5 and trial.params["to_mm"] == -8.5
        aborted = {**end, "reason": "piston_step trial 3: aborted: x; outcome=aborted", **marks}
        contents.messages["/mission/event"] = [{**start, **marks}, aborted]
        found = ident.find_trials(contents)
        assert not found.trials and "aborted" in found.left_out[0].message


# --------------------------------------------------------------------------- the runs

def test_logs_mark_every_trial_and_stay_inside_the_limits(default_logs):
    for log in default_logs:
        check_log(log, "--sim")
    a, b = (read_log(p) for p in default_logs)
    for contents, n in ((a, 24), (b, 8)):
        _check_trials_marked(contents, n)
    # Body trials end normally: deeper than the stop depth or at the surface, inside the limits.
    outcomes = [e["reason"].rsplit("outcome=", 1)[1] for e in b.topic("/mission/event")
                if e["kind"] == "trial_end"]
    assert outcomes == ["surface", "stop_depth"] * 4
    assert max(t["depth_m"] for t in b.topic("/sim/truth")) <= 5.0
    # Actuator trials: about 40 mm of travel each.
    for e in a.topic("/mission/event"):
        if e["kind"] == "trial_end":
            assert "outcome=travelled" in e["reason"]
            travelled = float(e["reason"].split("travelled ")[1].split(" mm")[0])
            assert 40.0 <= travelled < 40.5


def _check_trials_marked(contents, n: int) -> None:
    """n trials, each a start and an end in one segment, never at an end stop; the mission done."""
    events = contents.topic("/mission/event")
    starts = [e for e in events if e["kind"] == "trial_start"]
    ends = [e for e in events if e["kind"] == "trial_end"]
    assert len(starts) == len(ends) == n
    assert all(s["t_s"] < e["t_s"] and s["segment"] == e["segment"] for s, e in zip(starts, ends))
    assert events[-1]["to_state"] == "done"
    truth = contents.topic("/sim/truth")
    for s, e in zip(starts, ends):   # never at an end stop during a trial
        assert max(abs(t["piston_mm"]) for t in truth if s["t_s"] <= t["t_s"] <= e["t_s"]) < 24.5


def test_the_papers_model_is_recovered_from_the_identified_plant(default_fit):
    r = default_fit
    act, body = r.actuator, r.body
    assert not r.left_out and len(act.trials) == 24 and len(body.trials) == 8
    assert act.gain.value == pytest.approx(K_X, rel=0.03)
    assert act.time_constant.value == pytest.approx(TAU_X, rel=0.10)
    assert body.gain.value == pytest.approx(K_B, rel=0.03)
    assert body.time_constant.value == pytest.approx(TAU_B, rel=0.03)
    assert abs(body.neutral.value) < 0.1
    # The intervals say how well: tau_x to about 3.5 %, the rest far better; the truth is inside.
    assert act.time_constant.relative_ci95 < 0.05
    for e, true in ((act.gain, K_X), (act.time_constant, TAU_X), (body.gain, K_B),
                    (body.time_constant, TAU_B), (body.neutral, 0.0)):
        assert abs(e.value - true) < e.ci95_max, (e, true)
    assert abs(act.pressure.value) < act.pressure.ci95_max        # no pressure load in eq. 9
    assert act.fit_true_velocity_pct > 99.5 and body.fit_true_velocity_pct > 99.5
    assert body.fit_pct > 99.5
    assert r.piston_noise_mm == pytest.approx(0.3, rel=0.05)
    assert r.depth_noise_m == pytest.approx(0.002, rel=0.05)
    assert ident.cautions(r) == []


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


OTHER_PLANT = """\
actuator: {gain_mm_per_s_per_v: 0.55, time_constant_s: 0.13}
body: {gain_m_per_s_per_mm: 0.019, time_constant_s: 7.5}
neutral_offset_mm: -2.0
"""
SHORT_ACTUATOR = """\
name: actuator-short
limits: {max_depth_m: 6.0}
segments:
  - actuator_step: {voltage_v: -5, rest_s: 3, tail_s: 3}
  - actuator_step: {voltage_v: 5, rest_s: 3, tail_s: 3}
  - repeat: 3
    segments:
      - actuator_step: {voltage_v: -10, rest_s: 3, tail_s: 3}
      - actuator_step: {voltage_v: 10, rest_s: 3, tail_s: 3}
  - surface: {}
"""
SHORT_BODY = """\
name: body-short
limits: {max_depth_m: 6.0}
segments:
  - dive: {depth_m: 4.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: 13, stop_depth_m: 4.5}
  - surface: {}
  - dive: {depth_m: 1.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: -13, stop_depth_m: 4.5}
  - surface: {}
  - dive: {depth_m: 4.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: 21, stop_depth_m: 4.5}
"""


def test_a_plant_the_brain_is_not_told_is_recovered(tmp_path, capsys):
    plant = write(tmp_path, "plant.yaml", OTHER_PLANT)
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    assert simulate(write(tmp_path, "a.yaml", SHORT_ACTUATOR), a, plant, seed=5) == 0
    assert simulate(write(tmp_path, "b.yaml", SHORT_BODY), b, plant, seed=5) == 0
    # the report and the figures, as a user sees them
    assert main(["identify", str(a), str(b), "--plot", str(tmp_path / "fit.png")]) == 0
    printed = capsys.readouterr().out
    assert "K_x" in printed and "tau_b" in printed and "x_n" in printed
    assert (tmp_path / "fit-actuator.png").stat().st_size > 10_000
    assert (tmp_path / "fit-body.png").stat().st_size > 10_000
    r = fit(a, b)
    assert not r.left_out
    assert r.actuator.gain.value == pytest.approx(0.55, rel=0.05)
    assert r.actuator.time_constant.value == pytest.approx(0.13, rel=0.10)
    assert r.body.gain.value == pytest.approx(0.019, rel=0.05)
    assert r.body.time_constant.value == pytest.approx(7.5, rel=0.05)
    assert r.body.neutral.value == pytest.approx(-2.0, abs=0.1)
    assert abs(r.actuator.time_constant.value - 0.13) < r.actuator.time_constant.ci95_max


# --------------------------------------------------------------------------- bad input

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


def test_plot_without_matplotlib_says_how_to_install_it(default_logs, capsys, monkeypatch, tmp_path):
    import profiler.tools.identify

    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")] + ["matplotlib"]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.delitem(sys.modules, "profiler.tools.identify.plot", raising=False)
    monkeypatch.delattr(profiler.tools.identify, "plot", raising=False)
    status, out, err = identify_cli(capsys, default_logs[0], "--plot", tmp_path / "f.png")
    assert status == 2 and "pip install 'profiler[plot]'" in err and out == ""


# --------------------------------------------------------------------------- the fit

def test_responses_are_the_exact_first_order_solutions():
    h, tau, n = 0.02, 0.09, 200
    t = h * np.arange(n)
    u = np.where(t >= 0.5, 2.0, 0.0)   # u held: steps at a sample
    y, v = ident.held_response(u, h, tau)
    s = np.maximum(t - 0.5, 0.0)
    assert np.allclose(v, 2.0 * (1 - np.exp(-s / tau)), atol=1e-12)
    assert np.allclose(y, 2.0 * (s - tau * (1 - np.exp(-s / tau))), atol=1e-12)
    # a ramp input (first-order hold), tau w' + w = r with r = t: w = t - tau (1 - e^(-t/tau))
    tau_b = 10.0
    y, w = ident.ramp_response(t, h, tau_b)
    assert np.allclose(w, t - tau_b * (1 - np.exp(-t / tau_b)), atol=1e-12)
    assert np.allclose(y, t ** 2 / 2 - tau_b * t + tau_b ** 2 * (1 - np.exp(-t / tau_b)), atol=1e-12)
    assert ident.fit_pct(y, y) == 100.0 and ident.fit_pct(y, np.full(n, y.mean())) == pytest.approx(0.0)


def synthetic(experiment: str, noise: float, seed: int = 1) -> list[ident.Trial]:
    """Trials simulated by the model itself: a check of the fit, not of the missions."""
    rng = np.random.default_rng(seed)
    h = 0.02
    trials = []
    for i, amp in enumerate((5.0, -7.0, 10.0, -12.0)):
        n = 1500
        t = h * np.arange(n)
        if experiment == ident.ACTUATOR:
            u = np.where((t > 1.0) & (t < 20.0), amp, 0.0)
            y, _ = ident.held_response(u, h, 0.11)
            x, z = 3.0 + 0.5 * y, np.full(n, 1.0 + i)
            out_x, out_z = x + noise * rng.standard_normal(n), z
            volts = u
        else:
            x = np.where(t > 1.0, amp, 0.0) + 1.5
            y, _ = ident.ramp_response(x - 1.5, h, 8.0)
            z = 2.0 - 0.02 * y
            out_x, out_z, volts = x, z + noise * rng.standard_normal(n), np.zeros(n)
        trials.append(ident.Trial("syn", i, i, experiment, f"syn {i}", {}, t, volts, out_x, out_z))
    return trials


@pytest.mark.parametrize("experiment, truth", [
    (ident.ACTUATOR, (0.5, 0.11, None)), (ident.BODY, (0.02, 8.0, 1.5))])
def test_the_output_error_fit_is_exact_on_noise_free_data_and_honest_on_noisy(experiment, truth):
    m = ident.fit_model(experiment, synthetic(experiment, 0.0))
    assert m.gain.value == pytest.approx(truth[0], rel=1e-6)
    assert m.time_constant.value == pytest.approx(truth[1], rel=1e-5)
    if truth[2] is not None:
        assert m.neutral.value == pytest.approx(truth[2], abs=1e-6)
    noisy = ident.fit_model(experiment, synthetic(experiment, 0.3 if experiment == ident.ACTUATOR else 0.002))
    for e, true in ((noisy.gain, truth[0]), (noisy.time_constant, truth[1])):
        assert abs(e.value - true) < e.ci95_max and e.ci95 > 0


def test_velocity_output_fits_the_same_model_less_precisely(default_fit, default_logs):
    v = fit(*default_logs, output="velocity")
    assert v.body.gain.value == pytest.approx(K_B, rel=0.03)
    assert v.body.time_constant.ci95_max > 3 * default_fit.body.time_constant.ci95_max
    assert v.actuator.time_constant.ci95_max > 3 * default_fit.actuator.time_constant.ci95_max
