"""The readings the brain did not use: impossible ones (taken as missing) and the ones the
Kalman filters rejected as outliers. Both ride through: the filters carry on without them;
each is said at most every REPORT_EVERY_S, so that a noisy sensor does not flood the log."""
from __future__ import annotations

from profiler.brain.supervisor.fault import Fault

#: A detector that rides through says so at most this often, s.
REPORT_EVERY_S = 10.0


class OutOfRange:
    """`reading_out_of_range`: what the brain found impossible in a tick's readings (a depth
    above the surface, a piston past its travel). Rides through."""

    def __init__(self) -> None:
        self._last_t_s = -1e9

    def check(self, t_s: float, what: str) -> Fault | None:
        """The fault when `what` (empty: nothing impossible) is said this tick."""
        if what and t_s - self._last_t_s >= REPORT_EVERY_S:
            self._last_t_s = t_s
            return Fault("reading_out_of_range", what + " (taken as missing)", False)
        return None


class Outliers:
    """`depth_outlier`, `piston_outlier`: a filter rejected a reading far off its prediction
    (its count went up). Rides through; the count is followed even while nothing is said."""

    def __init__(self) -> None:
        self._depth = 0
        self._piston = 0
        self._last_t_s = -1e9

    def check(self, t_s: float, depth_rejected: int, piston_rejected: int) -> Fault | None:
        """The fault when a count changed this tick and one may be said."""
        if depth_rejected == self._depth and piston_rejected == self._piston:
            return None
        fault = None
        if t_s - self._last_t_s >= REPORT_EVERY_S:
            which = "depth" if depth_rejected != self._depth else "piston"
            fault = Fault(f"{which}_outlier", f"{which} reading rejected: far off the prediction "
                          f"(rejected so far: depth {depth_rejected}, piston {piston_rejected})", False)
            self._last_t_s = t_s
        self._depth, self._piston = depth_rejected, piston_rejected
        return fault
