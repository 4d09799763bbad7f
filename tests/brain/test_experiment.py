"""The identification experiments (profiler.brain.experiment): the ready missions reproduce the paper's
trials, the experiment states are in the transition table, bad experiment segments are placed, an
abort ends a trial with a mark, the trial events carry their parameters, the logs mark every trial."""
from __future__ import annotations

import math

import pytest

from common.errors import InputError
from common.yamlfile import parse
from profiler.brain.config import FloatConfig
from profiler.brain.executive import TRANSITIONS, Executive, ExecutiveInput, State
from profiler.brain.experiment import TRIAL_START, ActuatorTrial, BodyTrial, TrialCommand, aborted_marks, aborted_reason
from profiler.brain.mission import load_mission, parse_mission
from profiler.cli import main
from profiler.log import RunLog, read_log
from profiler.tools import identify as ident
from tests.helpers import check_log, tick_record
from tests.tools.identify.test_identification import ACTUATOR_MISSION, BODY_MISSION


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


def test_an_actuator_trial_first_moves_the_piston_to_its_start():
    config = FloatConfig()
    spec = load_mission(ACTUATOR_MISSION, config).segments[0].spec  # -2.5 V down from +20 mm
    trial = ActuatorTrial(spec, config, 1)
    assert trial.step(0.0, 0.0, 0.0, 0.0) == TrialCommand(piston_ref_mm=spec.start_position_mm)
    assert trial.phase == "move" and trial.done is None
    assert trial.expected_duration_s(config, 0.0) > spec.rest_s + spec.tail_s + spec.travel_mm / (0.444 * 2.5)
    assert aborted_reason(trial, "too deep") == "actuator_step trial 1: aborted: too deep; outcome=aborted"
    assert aborted_marks(trial) == {"number": 1, "outcome": "aborted"}


def test_a_piston_step_starts_from_the_neutral_and_marks_its_start():
    config = FloatConfig()
    spec = next(s.spec for s in load_mission(BODY_MISSION, config).segments if s.kind == "piston_step")
    trial = BodyTrial(spec, config, 2)
    assert trial.step(0.0, 2.0, 0.0, 1.0) == TrialCommand(piston_ref_mm=1.0)  # the neutral, from_mm unset
    ((kind, reason, marks),) = trial.events
    assert kind == TRIAL_START and reason.startswith("piston_step trial 2: step_mm=+9 from_mm=+1 to_mm=+10")
    assert marks["to_mm"] == 1.0 + spec.step_mm
