"""The reading reports (profiler.brain.supervisor.reports): impossible and rejected readings are said,
at most every REPORT_EVERY_S, and ride through; nothing new says nothing."""
from __future__ import annotations

from profiler.brain.supervisor.fault import Fault
from profiler.brain.supervisor.reports import REPORT_EVERY_S, Outliers, OutOfRange
from tests.helpers import DT


def test_an_impossible_reading_is_said_and_rides_through_at_most_every_10_s():
    detector = OutOfRange()
    said = [k * DT for k in range(int(25 / DT))
            if detector.check(k * DT, "depth reading -2.000 m is out of range") is not None]
    assert said == [0.0, REPORT_EVERY_S, 2 * REPORT_EVERY_S]
    fault = OutOfRange().check(0.0, "piston reading 29.00 mm is outside the travel")
    assert fault == Fault("reading_out_of_range",
                          "piston reading 29.00 mm is outside the travel (taken as missing)", False)


def test_possible_readings_say_nothing():
    detector = OutOfRange()
    assert not any(detector.check(k * DT, "") for k in range(1000))


def test_a_rejected_reading_is_said_with_its_sensor_and_rides_through():
    detector = Outliers()
    assert detector.check(0.0, 0, 0) is None
    depth = detector.check(1.0, 1, 0)
    assert depth is not None and depth.kind == "depth_outlier" and not depth.abort
    assert "rejected so far: depth 1, piston 0" in depth.reason
    assert detector.check(5.0, 1, 1) is None              # within 10 s of the last: counted, not said
    piston = detector.check(11.0, 1, 2)
    assert piston is not None and piston.kind == "piston_outlier"


def test_outlier_counts_that_do_not_change_say_nothing():
    detector = Outliers()
    detector.check(0.0, 3, 1)
    assert not any(detector.check(k * DT, 3, 1) for k in range(1, int(60 / DT)))
