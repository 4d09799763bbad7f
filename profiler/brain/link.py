"""When the serial link cannot be trusted: a supervisor over the HAL's LinkStatus counters,
polled by the runner every tick; a reason it gives aborts the mission (docs/design.md#safety).

The executive already aborts after `link_timeout_s` without a depth reading (silence). On
top of that the mission is aborted when the port goes away, when the firmware's own
watchdog has taken the motor (our commands are not getting through), when the firmware
restarted (its state is not ours any more), when the board's clock jumped ahead (its
samples cannot be placed in time), or when over the last `window_s` more than
`max_bad_fraction` of the telemetry frames were corrupted or lost, or the board rejected more
than `max_rejected_fraction` of our commands. Frames the HAL dropped (duplicates, stale or
replayed frames, the host's own types) count as bad. A few bad frames are only counted.
"""
from __future__ import annotations

from collections import deque

from pydantic import Field

from common.params import Params
from hal.types import LinkStatus
from hal.wire import Status

# status flags worth a log message when they change (the limit flags flicker with the noise)
_LOGGED_STATUS = int(Status.CONFIGURED | Status.FAILSAFE | Status.PRESSURE_FAULT | Status.PISTON_FAULT
                     | Status.CONFIG_REJECTED)


class LinkLimits(Params):
    """Float configuration key `link:`."""

    window_s: float = Field(1.0, gt=0, le=60, description="the window the fractions are counted over, s")
    max_bad_fraction: float = Field(
        0.5, gt=0, le=1, description="abort when more of the telemetry frames in the window were bad or lost")
    max_rejected_fraction: float = Field(
        0.5, gt=0, le=1, description="abort when the board rejected more of our commands in the window")
    abort_on_failsafe: bool = Field(True, description="abort when the firmware's watchdog has taken over")
    abort_on_device_reset: bool = Field(True, description="abort when the firmware restarted")


class LinkMonitor:
    def __init__(self, limits: LinkLimits, sample_period_s: float):
        self.limits = limits
        self._expected = max(1.0, limits.window_s / sample_period_s)
        self._window: deque[tuple[float, int, int, int]] = deque()
        self._resets: int | None = None
        self._jumps = 0
        self._trips: int | None = None
        self._failsafe_samples = 0
        self._last_logged: tuple | None = None
        self._last_logged_t = -1e300

    def check(self, t_s: float, link: LinkStatus) -> str | None:
        """The reason to abort at this sample, or None."""
        lim = self.limits
        if self._resets is None:
            self._resets, self._trips, self._jumps = link.device_resets, link.watchdog_trips, link.clock_jumps
        if not link.connected:
            return "link: the serial port went away"
        # A watchdog that tripped before our first command (the board waited for the host)
        # is cleared by that command; one that trips later, or stays, means ours are lost.
        self._failsafe_samples = self._failsafe_samples + 1 if link.failsafe else 0
        if lim.abort_on_failsafe and link.failsafe and (link.watchdog_trips > self._trips
                                                        or self._failsafe_samples > 3):
            return "link: the firmware's watchdog took over (our commands did not arrive)"
        if lim.abort_on_device_reset and link.device_resets > self._resets:
            return "link: the firmware restarted"
        if link.clock_jumps > self._jumps:
            return "link: the board's clock jumped ahead"
        w = self._window
        w.append((t_s, link.frames_bad + link.frames_lost + link.frames_rejected, link.remote_bad, link.commands_sent))
        while w[0][0] < t_s - lim.window_s:
            w.popleft()
        t0, bad0, rejected0, sent0 = w[0]
        bad = link.frames_bad + link.frames_lost + link.frames_rejected - bad0
        if bad > lim.max_bad_fraction * self._expected:
            return f"link: {bad} of the last {self._expected:.0f} telemetry frames were bad or lost"
        sent, rejected = link.commands_sent - sent0, link.remote_bad - rejected0
        if sent >= 0.5 * self._expected and rejected > lim.max_rejected_fraction * sent:
            return f"link: the board rejected {rejected} of our last {sent} commands"
        return None

    def should_log(self, t_s: float, link: LinkStatus) -> bool:
        """Once a second, and at once when a counter or flag other than the ok counts changed."""
        key = (link.connected, link.frames_bad, link.frames_lost, link.frames_late, link.samples_missing,
               link.remote_bad, link.write_errors, link.device_resets, link.reconnects, link.failsafe,
               link.watchdog_trips, link.device_status & _LOGGED_STATUS, link.frames_rejected, link.clock_jumps)
        if key != self._last_logged or t_s - self._last_logged_t >= 1.0:
            self._last_logged, self._last_logged_t = key, t_s
            return True
        return False
