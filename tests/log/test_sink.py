"""The sink protocol (profiler.log.sink): every sink takes the same calls; the tee forwards each
to all its sinks, in order, and closes them all."""
from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers import tick_record
from hal.types import LinkStatus, Truth
from profiler.log import RunLog, open_log
from profiler.flight.metrics import MetricsRecorder, MissionMetrics
from profiler.brain.records import LoopTiming, MissionEvent
from profiler.log.sink import NullSink, Sink, Tee

CALLS = ("tick", "event", "timing", "link", "close")


class Recording:
    """A sink that remembers its calls, into a list it may share with others."""

    def __init__(self, name: str, calls: list, fail_on_close: bool = False):
        self.name, self.calls, self.fail_on_close = name, calls, fail_on_close

    def tick(self, tick, truth=None):
        self.calls.append((self.name, "tick", tick, truth))

    def event(self, event):
        self.calls.append((self.name, "event", event))

    def timing(self, timing):
        self.calls.append((self.name, "timing", timing))

    def link(self, t_s, status):
        self.calls.append((self.name, "link", t_s, status))

    def close(self):
        self.calls.append((self.name, "close"))
        if self.fail_on_close:
            raise OSError(f"{self.name} cannot close")


def _link() -> LinkStatus:
    return LinkStatus(True, 1, 0, 0, 0, 0, 0, 1, 1, 0, 0, 0, False, 0, 0, None, 20.5)


def test_the_tee_forwards_every_call_to_all_its_sinks_in_order():
    calls: list = []
    a, b = Recording("a", calls), Recording("b", calls)
    tee = Tee(a, b)
    tick, truth = tick_record(t_s=0.5), Truth(0.5, 1.0, 0.0, 0.0, 0.0)
    event = MissionEvent(0.5, "fault", "hold", "hold", "x", 0)
    timing = LoopTiming(0.5, 0.02, 0.0, 0.001, 0.002, False, False)
    status = _link()
    tee.timing(timing)
    tee.link(0.5, status)
    tee.tick(tick, truth)
    tee.tick(tick)
    tee.event(event)
    tee.close()
    expected = [("timing", timing), ("link", 0.5, status), ("tick", tick, truth), ("tick", tick, None),
                ("event", event), ("close",)]
    assert calls == [(name, *call) for call in expected for name in ("a", "b")]


def test_the_tee_closes_every_sink_when_one_fails():
    calls: list = []
    tee = Tee(Recording("a", calls, fail_on_close=True), Recording("b", calls))
    with pytest.raises(OSError, match="a cannot close"):
        tee.close()
    assert calls == [("a", "close"), ("b", "close")]


def test_every_sink_takes_the_protocols_calls(tmp_path: Path):
    sinks = [NullSink(), Tee(), MetricsRecorder(MissionMetrics()), RunLog(tmp_path / "a.mcap", simulated=True),
             open_log(tmp_path / "b.mcap", simulated=True, background=True)]
    for sink in sinks:
        assert isinstance(sink, Sink), sink
        sink.tick(tick_record(), Truth(0.0, 1.0, 0.0, 0.0, 0.0))
        sink.event(MissionEvent(0.0, "start", "idle", "hold", "", 0))
        sink.timing(LoopTiming(0.0, None, None, 0.001, 0.002, False, False))
        sink.link(0.0, _link())
        sink.close()
        sink.close()  # idempotent
