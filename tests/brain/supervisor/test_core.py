"""The supervisor (profiler.brain.supervisor.core), which runs every detector on one tick's input:
what it reports, in order, and what it decides, on healthy floats and on faults; the detectors
each alone are in the test files beside this one."""
from __future__ import annotations

import numpy as np

from profiler.brain.config import FloatConfig
from profiler.brain.executive import State
from profiler.brain.supervisor.core import Supervisor, SupervisorInput
from tests.helpers import DT, quantised


def tick(t_s: float, **fields) -> SupervisorInput:
    """One tick's input: a healthy float holding at 2 m unless `fields` say otherwise."""
    held = dict(depth_m=2.0, piston_mm=0.0, voltage_v=0.0, state=State.HOLD, holding=False,
                depth_rejected=0, piston_rejected=0, neutral_mm=0.0, piston_est_mm=0.0, out_of_range="")
    return SupervisorInput(t_s=t_s, **{**held, **fields})


def test_one_wild_reading_does_not_switch_the_rescue_off():
    # a single impossible reading is missing, not a reason to stop judging the ascent
    config = FloatConfig()
    sup = Supervisor(config)
    drop_at = None
    for k in range(int(120 / DT)):
        t = k * DT
        depth = None if k == 100 else 3.0 + 0.02 * t   # sinking, at full buoyancy
        sup.check(tick(t, depth_m=depth, piston_mm=25.0, state=State.ABORT, piston_est_mm=25.0,
                       out_of_range="depth reading -2.000 m is out of range" if k == 100 else ""))
        if sup.drop_weight and drop_at is None:
            drop_at = t
    assert drop_at is not None and drop_at < 35.0


def test_a_float_whose_surfacing_is_never_confirmed_exits_5_and_says_where_it_was(tmp_path, capsys):
    # the depth sensor goes silent for good at 20 s: abort, the weight at the ascent time-out,
    # and no surfacing ever seen: exit 5, not 3 (a script must tell a lost float from a
    # recovered one)
    from profiler.cli import main

    mission = tmp_path / "m.yaml"
    mission.write_text("name: lost\nsegments:\n  - dive: {depth_m: 3}\n  - hold: {duration_s: 60}\n  - surface: {}\n")
    plant = tmp_path / "p.yaml"
    plant.write_text("faults: [{kind: depth_dropout, at_s: 20, duration_s: 100000}]\n")
    config = tmp_path / "f.yaml"
    config.write_text("surface_timeout_s: 120\n")
    code = main(["simulate", str(mission), "--plant", str(plant), "--config", str(config),
                 "--log", str(tmp_path / "m.mcap")])
    out = capsys.readouterr().out
    assert code == 5, out
    assert "SURFACING NOT CONFIRMED" in out and "last believable depth reading" in out
    assert "drop weight: RELEASED" in out


def test_a_depth_reading_frozen_near_the_surface_does_not_confirm_a_surfacing(tmp_path, capsys):
    # the reading freezes at a few cm just after the dive starts: the abort that follows must
    # not take the frozen reading, above the surface threshold, for a surfacing (the float is
    # a metre down by then): the surfacing is not confirmed, exit 5
    from profiler.cli import main

    mission = tmp_path / "m.yaml"
    mission.write_text("name: frozen\nsegments:\n  - dive: {depth_m: 2}\n  - hold: {duration_s: 60}\n")
    plant = tmp_path / "p.yaml"
    plant.write_text("faults: [{kind: depth_frozen, at_s: 4}]\n")
    code = main(["simulate", str(mission), "--plant", str(plant), "--log", str(tmp_path / "m.mcap")])
    out = capsys.readouterr().out
    assert "surfaced after abort" not in out
    assert code == 5, out



# -- readings the brain did not use: ride through, said at most every REPORT_EVERY_S


# -- frozen readings


# -- the stall, the neutral position


# -- the ascent, and the two decisions


# -- the supervisor: every detector on one record a tick


def test_the_supervisor_reports_in_order_and_decides_open_loop_on_a_frozen_piston():
    config = FloatConfig()
    sup = Supervisor(config)
    rng = np.random.default_rng(12)
    depths = quantised(np.full(2000, 2.0), rng, 0.002)
    found = []
    for k, z in enumerate(depths):
        piston = float(rng.normal(0, 0.3)) if k < 1000 else 0.25
        found += sup.check(tick(k * DT, depth_m=float(z), piston_mm=piston,
                                out_of_range="piston reading 29.00 mm is outside the travel" if k == 1010 else ""))
    assert [f.kind for f in found] == ["reading_out_of_range", "piston_frozen"]
    assert sup.open_loop and not sup.drop_weight and sup.faults == found


def test_a_healthy_float_holding_for_ten_minutes_has_no_fault():
    config = FloatConfig()
    sup = Supervisor(config)
    rng = np.random.default_rng(13)
    n = int(600 / DT)
    depths = quantised(np.full(n, 2.0), rng, 0.002)
    pistons = rng.normal(1.0, 0.3, n)
    for k in range(n):
        assert sup.check(tick(k * DT, depth_m=float(depths[k]), piston_mm=float(pistons[k]), neutral_mm=1.0,
                              piston_est_mm=1.0, holding=k * DT > 60.0)) == []
    assert not sup.open_loop and not sup.drop_weight


def test_the_brain_gives_the_supervisor_its_readings_by_name():
    from common.yamlfile import parse
    from hal.types import Sample
    from profiler.brain import Brain
    from profiler.brain.mission import parse_mission

    config = FloatConfig()
    brain = Brain(parse_mission(parse("name: m\nsegments:\n  - dive: {depth_m: 2.0}\n"), config), config)
    seen: list[SupervisorInput] = []
    check = brain.supervisor.check
    brain.supervisor.check = lambda t: seen.append(t) or check(t)   # type: ignore[method-assign]
    voltage_after_first = brain.tick(Sample(0.0, 0.25, -3.5)).voltage_v
    brain.tick(Sample(0.02, 0.26, 30.0))   # the piston reading is impossible
    first, second = seen
    assert (first.t_s, first.depth_m, first.piston_mm, first.out_of_range) == (0.0, 0.25, -3.5, "")
    assert isinstance(first.state, State) and isinstance(first.holding, bool)
    assert first.depth_rejected == brain.depth_filter.rejected and first.piston_rejected == brain.piston_filter.rejected
    assert first.piston_est_mm is not None and abs(first.piston_est_mm + 3.5) < 1.0
    assert second.piston_mm is None and "piston reading 30.00 mm" in second.out_of_range
    assert second.voltage_v == voltage_after_first
    # the depth filter's speed, by which the depth sensor's change rate is learnt only still
    assert second.speed_m_s is not None and second.speed_m_s == brain.depth_filter.x[1]
