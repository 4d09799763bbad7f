"""Replay: today's brain over the samples recorded in a log (`profiler replay`).

`LogHal` plays a log's /float/state readings back through the Hal protocol, so a replay is
`runner.fly` itself, with the same tick loop, logging and metrics as a live run: the
controller's outputs change with the code, the recorded samples do not (open loop: what the
float did is what it did). Over a simulated log and unchanged code it reproduces the
original outputs exactly: the measured depth_m, piston_mm and t_s are logged with 17
significant digits, and a stop request (SIGINT, SIGTERM) is replayed at the tick it came.
"""
from __future__ import annotations

import statistics
from types import TracebackType

from hal.types import Sample, Truth
from profiler.log import FLOAT_STATE, MISSION_EVENT, SIM_TRUTH, LogContents
from profiler.log.topics import TRUTH_FIELDS
from profiler.tools.report import require_topics
from profiler.flight.runner import EndOfSamples

__all__ = ["LogHal", "STOP_PREFIX"]

# The reason the CLI gives a stop request (profiler.cli.common.stop_on_signals): such an abort came from
# outside the brain, so it is an input to replay, not something the brain decides.
STOP_PREFIX = "stopped by "


class LogHal:
    """The Hal protocol over a log's recorded samples; `read` raises EndOfSamples at the end.

    A tick whose depth and piston readings are both null is replayed as a missing sample
    (the log does not tell a missing sample from two missing readings). `command` records
    the voltages, for `differences` to compare with the recorded ones.
    """

    def __init__(self, contents: LogContents):
        require_topics(contents, FLOAT_STATE)
        self._states = contents.topic(FLOAT_STATE)
        self._truth = {m["t_s"]: m for m in contents.topic(SIM_TRUTH)}
        self._stops = [(e["t_s"], e["reason"]) for e in contents.topic(MISSION_EVENT)
                       if e.get("kind") == "abort" and str(e.get("reason", "")).startswith(STOP_PREFIX)]
        times = [s["t_s"] for s in self._states[:1000]]
        steps = [b - a for a, b in zip(times, times[1:]) if b > a]
        self._period_s = statistics.median(steps) if steps else 0.02
        self._k = -1
        self.voltages_v: list[float] = []

    @property
    def sample_period_s(self) -> float:
        """The recorded sample period (median of the first ticks), s."""
        return self._period_s

    def read(self) -> Sample:
        self._k += 1
        if self._k >= len(self._states):
            raise EndOfSamples(f"the log's {len(self._states)} samples are replayed")
        s = self._states[self._k]
        depth, piston = s["depth_m"], s["piston_mm"]
        return Sample(float(s["t_s"]), None if depth is None else float(depth),
                      None if piston is None else float(piston),
                      missing=depth is None and piston is None)

    def stop_request(self) -> str | None:
        """The recorded stop request in force at the sample just read (for fly's stop_requested)."""
        t_s = self._states[self._k]["t_s"]
        for at_s, reason in self._stops:
            if at_s <= t_s:
                return reason
        return None

    def command(self, voltage_v: float) -> None:
        self.voltages_v.append(voltage_v)

    def drop_weight(self) -> None:
        """Nothing to release in a replay."""

    def failsafe(self) -> None:
        """Nothing to drive: a replay moves no float."""

    def truth(self) -> Truth | None:
        """The recorded /sim/truth of the sample just read (None for a log from the float)."""
        m = self._truth.get(self._states[self._k]["t_s"])
        if m is None:
            return None
        return Truth(**{f.name: m[f.name] for f in TRUTH_FIELDS})

    def differences(self, tolerance_v: float = 1e-9) -> tuple[int, float | None, float]:
        """Ticks whose commanded voltage differs from the recorded one by more than
        `tolerance_v` (the log keeps 12 digits), the first such t_s, and the largest |Δ| (V)."""
        count, first, largest = 0, None, 0.0
        for s, v in zip(self._states, self.voltages_v):
            recorded = s["voltage_v"]
            d = abs(v - recorded) if recorded is not None else float("inf")
            if d > tolerance_v:
                count += 1
                first = s["t_s"] if first is None else first
                largest = max(largest, d)
        return count, first, largest

    def close(self) -> None:
        """Nothing to release; here for the Hal protocol."""

    def __enter__(self) -> LogHal:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
