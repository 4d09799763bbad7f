"""The state machine: transitions, segment semantics and aborts, fed estimates directly."""
import pytest

from profiler.brain.config import FloatConfig
from profiler.brain.executive import NEXT, TRANSITIONS, Executive, ExecutiveInput, State
from profiler.brain.mission import parse_mission
from common.yamlfile import parse
from tests.helpers import DT



def mission(text: str, config: FloatConfig = FloatConfig()):
    return parse_mission(parse(text, "m.yaml"), config)


def run(ex: Executive, depth_of_t, until_s: float, velocity=0.0, valid=lambda t: True):
    """Tick the executive; return every event and the decisions."""
    events, decisions = [], []
    k = 0
    while not ex.finished and k * DT <= until_s:
        t = k * DT
        d = ex.step(ExecutiveInput(t, depth_of_t(t), velocity, valid(t)))
        events += ex.events
        decisions.append(d)
        k += 1
    return events, decisions


def test_table_is_closed_and_final_states_have_no_exit():
    for state, moves in TRANSITIONS.items():
        for target in moves.values():
            assert target == NEXT or target in TRANSITIONS
    assert TRANSITIONS[State.DONE] == {} and TRANSITIONS[State.ABORTED] == {}
    assert set(TRANSITIONS) == set(State)


def test_dive_settles_after_ten_seconds_in_band_then_hold_then_surface():
    m = mission("name: a\nsegments:\n  - dive: {depth_m: 2.0}\n  - hold: {duration_s: 30}\n"
                "  - surface: {}\n")
    ex = Executive(m, FloatConfig())
    # Reaches 2.0 m (inside ±0.1 m) at t = 20 s, surfaces when the reference goes.
    def depth(t):
        return min(2.0, 0.1 * t) if ex.state != State.SURFACE else 0.1

    events, decisions = run(ex, depth, 200)
    kinds = [(e.kind, e.from_state, e.to_state, e.segment) for e in events]
    assert kinds == [("start", "idle", "dive", 0), ("segment_done", "dive", "hold", 0),
                     ("segment_done", "hold", "surface", 1), ("segment_done", "surface", "done", 2)]
    # In band from t = 19 s (1.9 m), settled 10 s later.
    assert events[1].t_s == pytest.approx(29.0, abs=DT)
    assert events[2].t_s == pytest.approx(59.0, abs=DT)        # hold 30 s from its start
    assert events[3].t_s - events[2].t_s == pytest.approx(10.0, abs=2.5 * DT)  # 10 s under 0.2 m
    assert ex.state == State.DONE and ex.finished
    hold = [d for d in decisions if d.state == State.HOLD]
    assert all(d.target_depth_m == 2.0 == d.reference_depth_m for d in hold)  # keeps the dive's target
    surf = [d for d in decisions if d.state == State.SURFACE]
    assert all(d.target_depth_m is None and d.reference_depth_m is None for d in surf)


def test_settling_needs_a_slow_float():
    m = mission("name: a\nsegments:\n  - dive: {depth_m: 2.0, timeout_s: 60}\n")
    ex = Executive(m, FloatConfig())
    events, _ = run(ex, lambda t: 2.0, 100, velocity=0.02)  # in band but moving at 2 cm/s
    assert events[-1].kind == "abort" and "timed out after 60 s" in events[-1].reason
    assert ex.state == State.ABORT


def test_hold_without_depth_keeps_where_it_is_when_first():
    m = mission("name: a\nsegments:\n  - hold: {duration_s: 5}\n")
    ex = Executive(m, FloatConfig())
    _, decisions = run(ex, lambda t: 1.234, 10)
    assert decisions[0].target_depth_m == 1.234 and ex.state == State.DONE


def test_profile_moves_the_reference_at_its_speed_then_settles():
    m = mission("name: a\nsegments:\n  - dive: {depth_m: 1.0}\n"
                "  - profile: {to_depth_m: 2.0, speed_m_s: 0.05}\n")
    ex = Executive(m, FloatConfig())
    track = {}

    def depth(t):  # a perfect float: on the reference
        return track.get("ref") or 1.0

    events, decisions = [], []
    k = 0
    while not ex.finished and k < 100000:
        d = ex.step(ExecutiveInput(k * DT, depth(k * DT), 0.0, True))
        track["ref"] = d.reference_depth_m
        events += ex.events
        decisions.append(d)
        k += 1
    prof = [d for d in decisions if d.state == State.PROFILE]
    assert prof[0].reference_depth_m == pytest.approx(1.0)
    assert all(d.target_depth_m == 2.0 for d in prof)
    start = events[1].t_s
    moving = [(i, d) for i, d in enumerate(prof) if d.reference_depth_m < 2.0]
    assert len(moving) * DT == pytest.approx(20.0, abs=2 * DT)   # 1 m at 5 cm/s
    assert events[-1].kind == "segment_done" and events[-1].t_s - start == pytest.approx(30.0, abs=3 * DT)


@pytest.mark.parametrize("depth, reason", [
    (lambda t: 0.5 * t, "beyond max_depth_m 4.5 m"),
])
def test_abort_on_max_depth_then_surface(depth, reason):
    m = mission("name: a\nlimits: {max_depth_m: 4.5}\nsegments:\n  - dive: {depth_m: 4.0}\n")
    ex = Executive(m, FloatConfig())
    events, decisions = run(ex, lambda t: depth(t) if t < 20 else 0.05, 100)
    assert events[1].kind == "abort" and reason in events[1].reason
    assert events[1].t_s == pytest.approx(9.02, abs=DT)
    assert events[1].from_state == "dive" and events[1].to_state == "abort"
    assert [d.reference_depth_m for d in decisions if d.state == State.ABORT] and all(
        d.reference_depth_m is None for d in decisions if d.state == State.ABORT)
    assert events[-1].kind == "surfaced" and events[-1].to_state == "aborted"
    assert events[-1].t_s == pytest.approx(30.0, abs=DT)  # 10 s under the surface threshold


def test_abort_on_mission_duration():
    m = mission("name: a\nlimits: {max_duration_s: 50}\nsegments:\n  - hold: {depth_m: 1, duration_s: 100}\n")
    ex = Executive(m, FloatConfig())
    events, _ = run(ex, lambda t: 1.0 if t < 50.01 else 0.0, 200)
    assert events[1].kind == "abort" and "max_duration_s 50 s" in events[1].reason
    assert ex.state == State.ABORTED


def test_abort_on_silence_and_give_up_surfacing_without_readings():
    cfg = FloatConfig(surface_timeout_s=30)
    m = mission("name: a\nsegments:\n  - hold: {depth_m: 1, duration_s: 100}\n", cfg)
    ex = Executive(m, cfg)
    events, _ = run(ex, lambda t: 1.0, 200, valid=lambda t: t < 10)
    assert events[1].kind == "abort" and "no depth reading for 0.22 s" in events[1].reason
    assert events[1].t_s == pytest.approx(10.2, abs=2 * DT)
    assert events[2].kind == "surfaced" and "not confirmed after 30 s" in events[2].reason


def test_stop_request_aborts_at_next_tick():
    m = mission("name: a\nsegments:\n  - hold: {depth_m: 1, duration_s: 100}\n")
    ex = Executive(m, FloatConfig())
    ex.step(ExecutiveInput(0.0, 1.0, 0.0, True))
    ex.request_abort("stopped by SIGINT")
    ex.step(ExecutiveInput(DT, 1.0, 0.0, True))
    assert [(e.kind, e.reason) for e in ex.events] == [("abort", "stopped by SIGINT")]


def test_surface_segment_timeout_aborts():
    m = mission("name: a\nsegments:\n  - surface: {timeout_s: 20}\n")
    ex = Executive(m, FloatConfig())
    events, _ = run(ex, lambda t: 2.0, 25)
    assert events[-1].kind == "abort" and "timed out after 20 s" in events[-1].reason


def test_the_input_record_is_read_by_name():
    now = ExecutiveInput(t_s=1.0, depth_m=2.0, velocity_m_s=0.0, depth_valid=True, neutral_mm=3.0)
    assert now.piston_mm is None and now.neutral_mm == 3.0
    with pytest.raises(AttributeError):
        now.depth_m = 1.0
    with pytest.raises(TypeError, match="read by name"):
        now[0]


def test_the_executive_ends_a_segment_on_request():
    cfg = FloatConfig()
    m = parse_mission(parse("name: h\nsegments:\n  - hold: {depth_m: 1, duration_s: 100}\n  - surface: {}\n"), cfg)
    ex = Executive(m, cfg)
    ex.step(ExecutiveInput(0.0, 1.0, 0.0, True))
    assert ex.state == State.HOLD
    ex.request_segment_done("calibrated")
    d = ex.step(ExecutiveInput(0.02, 1.0, 0.0, True))
    assert d.state == State.SURFACE
    assert [(e.kind, e.reason, e.segment) for e in ex.events] == [("segment_done", "calibrated", 0)]
    assert ex.step(ExecutiveInput(0.04, 1.0, 0.0, True)).state == State.SURFACE   # used once
