"""The status line (profiler.flight.status): what a tick shows of the float, estimates marked as such
when the readings are lost."""
from __future__ import annotations

from profiler.brain.records import Tick
from profiler.flight.status import status_line


def tick(**kw) -> Tick:
    base = dict(t_s=12.0, depth_m=1.49, depth_est_m=1.5021, velocity_est_m_s=0.0, piston_mm=2.3,
                piston_est_mm=2.314, piston_ref_mm=2.0, voltage_v=0.0, target_depth_m=1.5,
                reference_depth_m=1.5, integrator_mm=2.0, state="hold", segment=2, p_mm=0.0,
                d_mm=0.0, saturated=False, events=())
    return Tick(**{**base, **kw})


def test_status_line():
    assert status_line(tick(), 9, 312.2) == "hold 3/9  depth 1.502 m -> 1.500 m  piston +2.31 mm  left 05:13"
    assert status_line(tick(state="surface", target_depth_m=None, segment=8), 9) == \
        "surface 9/9  depth 1.502 m  piston +2.31 mm"
    assert status_line(tick(depth_est_m=None, piston_est_mm=None, segment=None, state="idle",
                            target_depth_m=None),
                       time_left_s=3725) == "idle  depth -  piston -  left 1:02:05"


def _tick(**kw):
    from profiler.brain.records import Tick

    base = dict(t_s=42.0, depth_m=None, depth_est_m=0.0, velocity_est_m_s=0.0, piston_mm=None,
                piston_est_mm=25.0, piston_ref_mm=25.0, voltage_v=0.0, target_depth_m=None,
                reference_depth_m=None, integrator_mm=0.0, state="abort", segment=1, p_mm=0.0,
                d_mm=0.0, saturated=False, events=())
    base.update(kw)
    return Tick(**base)


def test_a_link_loss_shows_estimates_not_a_surfacing():
    from profiler.flight.status import reading_ages, status_line

    tick = _tick()
    assert "depth ~0.000 m" in status_line(tick, 3) and "piston ~+25.00 mm" in status_line(tick, 3)
    assert reading_ages(tick, 30.0, 31.5) == "ESTIMATES, no reading: depth 12.0 s, piston 10.5 s"
    fresh = _tick(depth_m=1.0, piston_mm=2.0)
    assert "~" not in status_line(fresh, 3) and reading_ages(fresh, 42.0, 42.0) == ""
