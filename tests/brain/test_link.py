"""The link monitor (profiler.brain.link): what of the link's status is an abort, and what is not."""
from hal.types import LinkStatus
from profiler.brain.link import LinkLimits, LinkMonitor


def link(**kw) -> LinkStatus:
    base = dict(connected=True, frames_ok=0, frames_bad=0, frames_lost=0, frames_late=0,
                samples_missing=0, remote_bad=0, remote_ok=0, commands_sent=0, write_errors=0,
                device_resets=0, reconnects=0, failsafe=False, watchdog_trips=0,
                device_status=1, loop_latency_s=0.001, temperature_c=20.0)
    return LinkStatus(**(base | kw))


def test_link_monitor():
    mon = LinkMonitor(LinkLimits(), 0.02)
    # a watchdog that tripped before our first command is cleared by it: not an abort
    assert mon.check(0.0, link(failsafe=True, watchdog_trips=1)) is None
    assert mon.check(0.02, link(watchdog_trips=1)) is None
    # a few bad frames are counted, not an abort; most of a second's are
    assert mon.check(0.5, link(frames_bad=3, watchdog_trips=1)) is None
    assert "of the last 50 telemetry frames" in mon.check(0.9, link(frames_bad=20, frames_lost=10, watchdog_trips=1))
    mon = LinkMonitor(LinkLimits(), 0.02)
    mon.check(0.0, link())
    assert "watchdog took over" in mon.check(1.0, link(failsafe=True, watchdog_trips=1))
    assert "firmware restarted" in mon.check(1.0, link(device_resets=1))
    assert "went away" in mon.check(1.0, link(connected=False))
    assert "rejected 40 of our last 45" in mon.check(1.0, link(commands_sent=45, remote_bad=40))
    assert LinkMonitor(LinkLimits(abort_on_device_reset=False), 0.02).check(0, link(device_resets=1)) is None
