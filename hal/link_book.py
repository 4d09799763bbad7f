"""The serial link's bookkeeping of what the board sent: which frames are new samples, and when.

The sequence number and the board's clock decide what is a sample: a duplicate, a replayed or
stale frame is dropped (`rejected`), a frame that arrives behind a newer one fills its gap (not
lost, not a restart), and a clock that jumps ahead is a fault (`clock_jumps`), followed only
once the next frame confirms it. The board's clock (u32 ms) is unwrapped and kept going across
firmware restarts, so sample times never go back.

Pure: frames and host times in, decisions and counts out; no port (hal.serial_hal is the driver).
"""
from __future__ import annotations

from collections import deque

from hal.wire import Status, Telemetry

__all__ = ["LinkBook", "Unwrap"]

#: skipped sequence numbers remembered, so that a frame arriving late fills its gap
_GAP_MEMORY = 64


class LinkBook:
    """What the board sent so far, as far as the samples are concerned: the newest sequence
    number, the gaps before it, the board's clock; and the counts of frames lost, late,
    rejected, clock jumps and firmware restarts."""

    def __init__(self, period_s: float, clock_slack_s: float, max_clock_rate: float):
        self._period_s = period_s
        self._clock_slack_s = clock_slack_s
        self._max_clock_rate = max_clock_rate
        self.lost = self.late = self.rejected = self.clock_jumps = self.resets = 0
        self._dev_seq: int | None = None     # the newest sequence number taken
        self._gaps: deque[int] = deque(maxlen=_GAP_MEMORY)  # skipped sequence numbers
        self._t_ms_raw: int | None = None   # last raw device clock
        self._t_ms_offset = 0               # unwrapping and restarts
        self._t_ms_host: float = 0.0        # host time the last accepted telemetry arrived
        self._jump: tuple[int, int] | None = None  # (seq, t_ms) of a frame whose clock jumped

    def admit_seq(self, seq: int) -> bool:
        """Sequence bookkeeping for a frame without a clock (INFO): False to drop it."""
        last = self._dev_seq
        if last is None:
            self._dev_seq = seq
            return True
        step = (seq - last) & 0xFF
        if step == 0:
            self.rejected += 1  # a duplicate
            return False
        if step >= 0x80:  # behind the newest: a late arrival fills its gap, else it is stale
            if seq in self._gaps:
                self._gaps.remove(seq)
                self.lost -= 1
                return True
            self.rejected += 1
            return False
        self._skip(last, step)
        self._dev_seq = seq
        return True

    def admit_telemetry(self, f: Telemetry, now: float, last_t_s: float | None) -> float | None:
        """The sample time of a telemetry frame that arrived at host time `now`, s, or None
        when it is not a new sample: a duplicate, stale or replayed frame, one that arrived
        behind a newer one, or one whose clock jumped ahead. `last_t_s`: the last sample time
        handed out (a restarted board's clock continues one period after it)."""
        raw, last = f.t_ms, self._t_ms_raw
        if last is None:
            self._dev_seq = f.seq
            return self._accept(f, now)
        if raw == last:
            self.rejected += 1  # a duplicate (the clock never stands still between samples)
            return None
        wrapped = raw < last and last - raw > 0x80000000
        if raw < last and not wrapped:
            return self._behind(f, now, last, last_t_s)
        step = (f.seq - self._dev_seq) & 0xFF if self._dev_seq is not None else 1
        if step == 0:
            self.rejected += 1  # a sequence number already taken, with another clock
            return None
        dt_ms = raw - last + ((1 << 32) if wrapped else 0)
        if dt_ms > self._allowed_ms(step, now - self._t_ms_host):
            return self._jumped(f, now, last, step)
        self._jump = None
        if wrapped:
            self._t_ms_offset += 1 << 32  # wrapped after 49.7 days
        self._skip(self._dev_seq, step)
        self._dev_seq = f.seq
        return self._accept(f, now)

    def _behind(self, f: Telemetry, now: float, last: int, last_t_s: float | None) -> float | None:
        """A frame whose clock is behind the last one's: a restarted board, or a frame that
        came late (it fills its gap) or is stale or replayed."""
        if not f.status & Status.CONFIGURED:
            # restarted: continue one period after the last sample, a new sequence
            self.resets += 1
            prev_s = last_t_s if last_t_s is not None else (last + self._t_ms_offset) / 1000
            self._t_ms_offset = round((prev_s + self._period_s) * 1000) - f.t_ms
            self._gaps.clear()
            self._jump = None
            self._dev_seq = f.seq
            return self._accept(f, now)
        if f.seq in self._gaps:  # it came behind a newer frame: not lost, not a sample
            self._gaps.remove(f.seq)
            self.lost -= 1
            self.late += 1
        else:
            self.rejected += 1  # stale or replayed: its instant is past
        return None

    def _jumped(self, f: Telemetry, now: float, last: int, step: int) -> float | None:
        """A frame whose clock is further ahead than the host's clock allows: followed when it
        confirms the frame before it that jumped too, else remembered and counted."""
        raw = f.t_ms
        jump = self._jump
        if jump is not None and 0 < (f.seq - jump[0]) & 0xFF <= 4 \
                and 0 < raw - jump[1] <= self._allowed_ms((f.seq - jump[0]) & 0xFF, 0.0):
            # the next frame confirms the new clock: follow it, time goes on continuously
            self._jump = None
            self._t_ms_offset = last + self._t_ms_offset + round(step * self._period_s * 1000) - raw
            self._skip(self._dev_seq, step)
            self._dev_seq = f.seq
            return self._accept(f, now)
        self._jump = (f.seq, raw)
        self.clock_jumps += 1
        return None

    def _skip(self, last: int, step: int) -> None:
        self.lost += step - 1
        for k in range(1, min(step, _GAP_MEMORY + 1)):
            self._gaps.append((last + k) & 0xFF)

    def _allowed_ms(self, step: int, host_dt_s: float) -> float:
        return 1000.0 * (self._clock_slack_s + self._max_clock_rate * max(0.0, host_dt_s)
                         + 2 * step * self._period_s)

    def _accept(self, f: Telemetry, now: float) -> float:
        self._t_ms_raw = f.t_ms
        self._t_ms_host = now
        return (f.t_ms + self._t_ms_offset) / 1000.0


class Unwrap:
    """Totals of a device counter that wraps at 2**bits (and restarts when the device does)."""

    def __init__(self, bits: int):
        self._mod = 1 << bits
        self._last: int | None = None
        self.total = 0

    def update(self, value: int) -> None:
        if self._last is not None:
            step = (value - self._last) % self._mod
            # a big jump backwards is a device restart, not a wrap: count from its new value
            self.total += value if step > self._mod // 2 else step
        else:
            self.total = 0
        self._last = value
