"""The tick loop (profiler.flight.runner.fly) on a scripted HAL: time rebased to the first sample, the
failsafe on an exception in the loop, a stop request that aborts to the surface."""
import numpy as np
import pytest

from common.yamlfile import parse
from hal.types import Sample
from profiler.brain import Brain
from profiler.brain.config import FloatConfig
from profiler.brain.mission import parse_mission
from profiler.flight.runner import fly
from profiler.log.sink import NullSink


class FakeHal:
    """Samples at a fixed depth, the piston where the voltages drove it (eq. 9 without its lag);
    raises on a chosen tick."""

    sample_period_s = 0.02

    def __init__(self, fail_at: int | None = None):
        self.k, self.fail_at, self.failsafe_called, self.voltages = 0, fail_at, False, []
        self.rng = np.random.default_rng(0)
        self.dropped = False
        self.piston_mm = 0.0

    def read(self):
        if self.k == self.fail_at:
            raise RuntimeError("boom")
        # HAL time need not start at 0; readings as noisy as the configuration says.
        s = Sample(10.0 + self.k * 0.02, 1.0 + self.rng.normal(0, 0.002), self.piston_mm + self.rng.normal(0, 0.3))
        self.k += 1
        return s

    def command(self, voltage_v):
        self.voltages.append(voltage_v)
        self.piston_mm += 0.444 * voltage_v * self.sample_period_s

    def drop_weight(self):
        self.dropped = True

    def failsafe(self):
        self.failsafe_called = True

    def truth(self):
        return None


class ListLog(NullSink):
    def __init__(self):
        self.states, self.events = [], []

    def tick(self, tick, truth=None):
        assert truth is None, "no truth on hardware"
        self.states.append(tick)

    def event(self, event):
        self.events.append(event)


def brain(text="name: a\nsegments:\n  - hold: {depth_m: 1.0, duration_s: 5}\n"):
    return Brain(parse_mission(parse(text), FloatConfig()), FloatConfig())


def test_fly_rebases_time_and_completes():
    hal, log = FakeHal(), ListLog()
    outcome = fly(hal, brain(), log)
    assert outcome.completed and log.states[0].t_s == 0.0
    assert outcome.duration_s == pytest.approx(5.0)
    assert not hal.failsafe_called and len(hal.voltages) == len(log.states)
    assert not hal.dropped  # never on a healthy float


def test_an_exception_in_the_loop_commands_the_failsafe():
    hal = FakeHal(fail_at=100)
    with pytest.raises(RuntimeError):
        fly(hal, brain(), ListLog())
    assert hal.failsafe_called


def test_a_stop_request_aborts_to_the_surface():
    hal, log = FakeHal(), ListLog()
    calls = iter([None] * 10 + ["stopped by SIGINT"] * 100000)
    b = brain("name: a\nsegments:\n  - hold: {depth_m: 1.0, duration_s: 500}\n")
    b.config  # noqa: B018
    outcome = fly(hal, b, log, stop_requested=lambda: next(calls))
    # The fake float never rises, so the abort ends when surfacing is not confirmed.
    assert not outcome.completed
    assert log.events[1].kind == "abort" and log.events[1].reason == "stopped by SIGINT"
    assert log.events[-1].kind == "surfaced"
    # ... and since it does not rise at full buoyancy, the supervisor lets the weight go.
    assert hal.dropped and any(e.kind == "drop_weight" for e in log.events)
