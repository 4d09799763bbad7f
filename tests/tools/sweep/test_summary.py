"""The sweep's summary (profiler.tools.sweep.summary): aborts grouped by cause."""
from profiler.tools import sweep
from profiler.tools.sweep.summary import reason_group


def test_aborts_are_grouped_by_cause():
    assert sweep.reason_group("depth 4.612 m beyond max_depth_m 4.5 m") == \
        sweep.reason_group("depth 4.530 m beyond max_depth_m 4.5 m") == "depth # m beyond max_depth_m # m"
    assert sweep.reason_group("segment 3 over its timeout 300 s") == "segment # over its timeout # s"


def test_a_surfacing_after_an_abort_is_grouped_with_the_abort():
    assert reason_group("surfaced after abort: depth 4.6 m beyond max_depth_m 4.5 m") == \
        "depth # m beyond max_depth_m # m"
    assert reason_group("no number") == "no number" and reason_group("x2 and 3.5e-3") == "x2 and #"
