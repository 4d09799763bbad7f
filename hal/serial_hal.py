"""SerialHal: the Hal protocol over the serial link to the Arduino I/O board (pyserial).

The HAL is the clock (docs/design.md, The tick): `read()` returns the next telemetry frame,
stamped with the firmware's clock, and when none arrives within `missing_after_periods`
sample periods of the previous one it returns a Sample marked missing instead, one per
period, so silence is seen by the brain and `read()` never blocks much longer than a period.

What it does at the edges (SI inside): hal.serial_params (pressure to depth, ADC counts to
mm, voltage to PWM duty). Bytes to frames and back: hal.wire.

Link faults are counted and survived, never raised into the loop: corrupted frames, lost
frames (sequence gaps), late frames, write failures, firmware restarts (re-configured at
once), a port that goes away (reopened every `reconnect_interval_s`). The sequence number
and the board's clock decide what is a sample (hal.link_book): a duplicate, a replayed or
stale frame and a frame of the host's own types are dropped (`frames_rejected`), a frame
that arrives behind a newer one fills its gap (not lost, not a restart), and a clock that
jumps ahead is a fault (`clock_jumps`), followed only once the next frame confirms it. Each
Sample carries a LinkStatus so that the executive can decide when the link cannot be
trusted. Only when nothing valid has arrived for `link_lost_s` does `read()` raise LinkLost:
the firmware's own watchdog has then long since driven the float to full buoyancy.

Imports nothing of ours but hal; pyserial is the transport.
"""
from __future__ import annotations

import math
import select
import statistics
import time
from collections import deque
from typing import Callable

import serial

from hal.errors import LinkError, LinkLost
from hal.link_book import LinkBook, Unwrap
from hal.serial_params import (
    SerialParams,
    counts_from_piston_mm,
    depth_from_pressure,
    duty_from_voltage,
    piston_mm_from_counts,
)
from hal.types import LinkStatus, Sample, Truth
from hal.wire import DUTY_FULL_SCALE, Config, Decoder, Info, Motor, Release, Status, Telemetry, encode

# SerialParams and the conversions are hal.serial_params' (no pyserial there).
__all__ = ["SerialHal", "open_serial"]


def open_serial(port: str, params: SerialParams) -> serial.Serial:
    """The default transport: a device path or a pyserial URL (loop://, socket://, spy://),
    non-blocking reads, exclusive access where the platform supports it."""
    kwargs = dict(baudrate=params.baud_rate, timeout=0, write_timeout=params.write_timeout_s)
    if "://" in port:
        return serial.serial_for_url(port, **kwargs)
    return serial.Serial(port, exclusive=True, **kwargs)


class SerialHal:
    """The I/O board behind the Hal protocol. Use as a context manager: the port is opened,
    the firmware configured and the surface pressure measured on entry, and the port is
    released on every path out."""

    def __init__(self, port: str, params: SerialParams = SerialParams(), *,
                 water_density_kg_m3: float = 997.0, sample_period_s: float = 0.02,
                 travel_mm: tuple[float, float] = (-25.0, 25.0), max_voltage_v: float = 14.0,
                 open_port: Callable[[str, SerialParams], serial.Serial] = open_serial,
                 clock: Callable[[], float] = time.monotonic):
        self.port = port
        self.params = params
        self._density_kg_m3 = water_density_kg_m3
        self._period_s = sample_period_s
        self._travel_mm = travel_mm
        self._max_voltage_v = min(max_voltage_v, params.supply_voltage_v)
        self._open_port = open_port
        self._clock = clock
        p = params
        lo = counts_from_piston_mm(travel_mm[0], p.piston_zero_counts, p.piston_counts_per_mm)
        hi = counts_from_piston_mm(travel_mm[1], p.piston_zero_counts, p.piston_counts_per_mm)
        self._config = Config(0, min(lo, hi), max(lo, hi), round(p.watchdog_s * 1000),
                              DUTY_FULL_SCALE, round(p.full_travel_s * 1000))
        self._ser: serial.Serial | None = None
        self._decoder = Decoder()
        self._queue: deque[tuple[Telemetry, float, float]] = deque()  # frame, t_s, arrival
        self._tx_seq = 0
        self._surface_pa: float | None = p.surface_pressure_pa
        self._failsafe_cmd = False
        self.drop_weight_requested = False
        self._closed = False
        self._opened = False
        # time: which frames are samples, and when (sequence numbers, the board's clock)
        self._book = LinkBook(sample_period_s, p.clock_slack_s, p.max_clock_rate)
        self._last_t_s: float | None = None  # last t_s returned by read()
        self._deadline: float | None = None  # when the next sample is declared missing
        self._last_valid_s = 0.0             # host time of the last valid telemetry
        self._last_attempt_s = 0.0
        self.received_s: float | None = None  # host time the last returned sample arrived
        # what the device told us
        self._telemetry_seq = 0
        self._last: Telemetry | None = None
        self._info: Info | None = None
        self._pending_info: Info | None = None  # an INFO not yet seen by _wait_for
        self._remote_bad = Unwrap(16)
        self._remote_ok = Unwrap(16)
        self._trips = Unwrap(8)
        # counters (the frames' own are the book's)
        self._missing = self._sent = self._write_errors = self._reconnects = 0
        self._ok_base = self._bad_base = 0  # decoder counts of decoders before a reconnect

    # -- the Hal protocol ------------------------------------------------------------------

    @property
    def sample_period_s(self) -> float:
        return self._period_s

    @property
    def surface_pressure_pa(self) -> float | None:
        """The absolute pressure taken as depth 0, Pa (measured at open unless set)."""
        return self._surface_pa

    @property
    def info(self) -> Info | None:
        """The firmware's last INFO frame: its version and the limits it enforces."""
        return self._info

    def __enter__(self) -> "SerialHal":
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self) -> None:
        """Open the port, wait for the firmware, configure it and measure the surface pressure.
        Raises LinkError (nothing started) when any of that fails; the port is then closed."""
        if self._opened:
            return
        try:
            self._connect(initial=True)
        except BaseException:
            self._drop_port()
            self._closed = True
            raise
        self._opened = True

    def read(self) -> Sample:
        """The next sample; blocks at most about missing_after_periods sample periods."""
        if self._closed or not self._opened:
            raise LinkError(self.port, "read() on a SerialHal that is not open")
        now = self._clock()
        if self._deadline is None:
            self._deadline = now + self.params.missing_after_periods * self._period_s
        while True:
            while self._queue:
                frame, t_s, arrived = self._queue.popleft()
                if self._last_t_s is not None and t_s <= self._last_t_s + 1e-9:
                    self._book.late += 1  # its instant was already reported missing
                    continue
                self._deadline = arrived + self.params.missing_after_periods * self._period_s
                return self._sample(frame, t_s, arrived)
            now = self._clock()
            if now >= self._deadline:
                return self._missing_sample(now)
            if self._ser is None:
                self._try_reconnect(now)
                if self._ser is None:
                    self._sleep_until(min(self._deadline, self._last_attempt_s + self.params.reconnect_interval_s))
                    continue
            self._pump(self._deadline - now)

    def command(self, voltage_v: float) -> None:
        """Motor voltage, V (clamped to the supply and max_voltage_v), sent as a MOTOR frame
        answering the last telemetry. After failsafe() it is full buoyancy whatever asked."""
        if self._closed:
            raise LinkError(self.port, "command() on a closed SerialHal")
        if not math.isfinite(voltage_v):
            raise ValueError(f"voltage_v must be finite, got {voltage_v!r}")
        if self._failsafe_cmd:
            voltage_v = self._max_voltage_v
        voltage_v = min(max(voltage_v, -self._max_voltage_v), self._max_voltage_v)
        self._send_motor(duty_from_voltage(voltage_v, self.params.supply_voltage_v))

    def drop_weight(self) -> None:
        """Release the drop weight: a RELEASE frame (with its key) to the board, which drives
        its burn-wire output and reports RELEASED in its status (`link_status().device_status`). A second call
        sends it again (a frame lost on the wire); the board acts once. Never raises."""
        self.drop_weight_requested = True
        try:
            if self._ser is not None:
                self._write(encode(Release(self._next_seq())))
        except Exception:  # noqa: BLE001 - the last resort must not fail on the way
            pass

    def failsafe(self) -> None:
        """Full buoyancy now and from then on. Never raises (it runs in error paths); if the
        link is gone the firmware's watchdog does the same within watchdog_s."""
        self._failsafe_cmd = True
        try:
            if self._ser is not None:
                self._send_motor(DUTY_FULL_SCALE)
        except Exception:  # noqa: BLE001 - a failsafe must not fail
            pass

    def truth(self) -> Truth | None:
        return None

    def close(self) -> None:
        """Release the port (idempotent). The firmware's watchdog then takes the piston to
        full buoyancy within watchdog_s: the safe state of a float nobody commands."""
        self._closed = True
        self._drop_port()

    def link_status(self) -> LinkStatus:
        t = self._last
        status = t.status if t is not None else 0
        book = self._book
        return LinkStatus(
            connected=self._ser is not None,
            frames_ok=self._ok_base + self._decoder.good,
            frames_bad=self._bad_base + self._decoder.bad,
            frames_lost=book.lost,
            frames_late=book.late,
            samples_missing=self._missing,
            remote_bad=self._remote_bad.total,
            remote_ok=self._remote_ok.total,
            commands_sent=self._sent,
            write_errors=self._write_errors,
            device_resets=book.resets,
            reconnects=self._reconnects,
            failsafe=bool(status & Status.FAILSAFE),
            watchdog_trips=self._trips.total,
            device_status=status,
            loop_latency_s=None if t is None or t.latency_us == 0xFFFF else t.latency_us * 1e-6,
            temperature_c=None if t is None or status & Status.PRESSURE_FAULT else t.temperature_centi_c / 100.0,
            frames_rejected=book.rejected,
            clock_jumps=book.clock_jumps,
        )

    # -- connecting ------------------------------------------------------------------------

    def _connect(self, initial: bool) -> None:
        p = self.params
        try:
            self._ser = self._open_port(self.port, p)
        except (serial.SerialException, OSError, ValueError) as e:
            self._ser = None
            raise LinkError(self.port, f"cannot open the port: {e}") from None
        # Nothing is sent before the firmware speaks: the Uno resets when its port opens, and
        # bytes that reach its bootloader only delay the start.
        if not initial:
            return  # the rest happens as telemetry comes (read() re-configures)
        start = self._clock()
        deadline = start + p.connect_timeout_s
        first = self._wait_for(lambda f: isinstance(f, Telemetry), deadline)
        if first is None:
            raise LinkError(self.port, self._silence_report(p.connect_timeout_s))
        # configure, and wait for the INFO frame that echoes the configuration
        sent_s = -math.inf
        while True:
            now = self._clock()
            if now >= deadline:
                raise LinkError(self.port, "the firmware did not confirm its configuration within "
                                           f"{p.connect_timeout_s:g} s")
            if now - sent_s > 0.2:
                self._send_config()
                sent_s = now
            info = self._wait_for(lambda f: isinstance(f, Info), min(deadline, now + 0.2))
            if info is not None and self._config_applied(info):
                break
            if self._last is not None and self._last.status & Status.CONFIG_REJECTED:
                raise LinkError(self.port, f"the firmware rejected the configuration {self._config}")
        # the surface pressure, before the dive; the motor is held at 0 meanwhile
        pressures: list[int] = []
        while self._surface_pa is None:
            now = self._clock()
            if now >= deadline + p.surface_samples * self._period_s:
                raise LinkError(self.port, "no valid pressure reading at start (status "
                                           f"{Status(self._last.status if self._last else 0)!r}): "
                                           "is the Bar30 connected?")
            f = self._wait_for(lambda f: isinstance(f, Telemetry), now + 0.1)
            if f is not None and not f.status & Status.PRESSURE_FAULT:
                pressures.append(f.pressure_pa)
                if len(pressures) >= p.surface_samples:
                    self._surface_pa = float(statistics.median(pressures))
        self._queue.clear()  # the brain starts with the next frame
        self._deadline = None

    def _wait_for(self, want: Callable[[object], bool], deadline: float):
        """Pump until a frame for which want() is true arrives (answering telemetry with
        MOTOR 0 meanwhile, so the firmware's watchdog stays quiet); None at the deadline."""
        while True:
            while self._queue:
                frame, _, _ = self._queue.popleft()
                self._send_motor(0)
                if want(frame):
                    return frame
            if self._pending_info is not None:
                info, self._pending_info = self._pending_info, None
                if want(info):
                    return info
            now = self._clock()
            if now >= deadline or self._ser is None:
                return None
            self._pump(deadline - now)

    def _config_applied(self, info: Info) -> bool:
        c = self._config
        return (info.limit_low_counts, info.limit_high_counts, info.watchdog_ms,
                info.failsafe_duty_bp, info.full_travel_ms) == (
            c.limit_low_counts, c.limit_high_counts, c.watchdog_ms, c.failsafe_duty_bp, c.full_travel_ms)

    def _silence_report(self, waited_s: float) -> str:
        d = self._decoder
        if d.bad:
            reasons = ", ".join(f"{k} {v}" for k, v in sorted(d.errors.items()))
            return (f"no valid telemetry within {waited_s:g} s, {d.bad} bad frames ({reasons}): "
                    f"wrong baud rate ({self.params.baud_rate}) or protocol version?")
        if d.skipped_bytes:
            return f"no valid telemetry within {waited_s:g} s ({d.skipped_bytes} bytes without a frame)"
        return f"no telemetry within {waited_s:g} s: is the firmware flashed and the board powered?"

    def _try_reconnect(self, now: float) -> None:
        if now - self._last_attempt_s < self.params.reconnect_interval_s:
            return
        self._last_attempt_s = now
        try:
            self._connect(initial=False)
        except LinkError:
            return
        self._reconnects += 1

    def _drop_port(self) -> None:
        ser, self._ser = self._ser, None
        if ser is not None:
            try:
                ser.close()
            except Exception:  # noqa: BLE001 - closing a dead port may fail; it is gone either way
                pass
        # a new port means a new byte stream: start a fresh decoder, keep the totals
        self._ok_base += self._decoder.good
        self._bad_base += self._decoder.bad
        self._decoder = Decoder()

    def _lost_link(self) -> None:
        self._drop_port()
        self._last_attempt_s = self._clock()

    # -- bytes -----------------------------------------------------------------------------

    def _pump(self, timeout_s: float) -> None:
        """Wait up to timeout_s for bytes, decode them, queue the telemetry."""
        ser = self._ser
        if ser is None:
            return
        try:
            fd = ser.fileno()
        except (AttributeError, NotImplementedError, serial.SerialException, OSError):
            fd = None
        try:
            if fd is not None:
                ready, _, _ = select.select([fd], [], [], max(0.0, timeout_s))
                if not ready:
                    return
                data = ser.read(4096)
            else:
                data = ser.read(max(1, ser.in_waiting))
                if not data:
                    time.sleep(min(0.001, max(0.0, timeout_s)))
                    return
        except (serial.SerialException, OSError):
            self._lost_link()
            return
        now = self._clock()
        for frame in self._decoder.feed(data):
            self._receive(frame, now)

    def _receive(self, frame, now: float) -> None:
        if not isinstance(frame, (Telemetry, Info)):
            self._book.rejected += 1  # the host's own types: an echo, a loop-back or a forgery
            return
        if isinstance(frame, Info):
            if not self._book.admit_seq(frame.seq):
                return
            self._last_valid_s = now
            self._info = frame
            self._pending_info = frame
            return
        t_s = self._book.admit_telemetry(frame, now, self._last_t_s)
        if t_s is None:
            return
        self._last_valid_s = now
        self._last = frame
        self._telemetry_seq = frame.seq
        self._remote_bad.update(frame.rx_bad)
        self._remote_ok.update(frame.rx_ok)
        self._trips.update(frame.watchdog_trips)
        if self._opened and not frame.status & Status.CONFIGURED:
            self._send_config()  # the firmware restarted (or was replugged): configure again
        self._queue.append((frame, t_s, now))
        while len(self._queue) > self.params.max_backlog_frames:
            self._queue.popleft()
            self._book.late += 1

    def _send_config(self) -> None:
        # after a lone delimiter, so that a firmware decoder that starts (or restarted) in the
        # middle of a frame of ours takes this one whole
        c = self._config
        self._write(b"\x00" + encode(Config(self._next_seq(), c.limit_low_counts, c.limit_high_counts,
                                             c.watchdog_ms, c.failsafe_duty_bp, c.full_travel_ms)))

    def _send_motor(self, duty_bp: int) -> None:
        if self._write(encode(Motor(self._next_seq(), duty_bp, self._telemetry_seq))):
            self._sent += 1

    def _next_seq(self) -> int:
        s = self._tx_seq
        self._tx_seq = (s + 1) & 0xFF
        return s

    def _write(self, data: bytes) -> bool:
        ser = self._ser
        if ser is None:
            return False
        try:
            ser.write(data)
            return True
        except serial.SerialTimeoutException:
            self._write_errors += 1
            return False
        except (serial.SerialException, OSError):
            self._write_errors += 1
            self._lost_link()
            return False

    # -- samples ---------------------------------------------------------------------------

    def _sample(self, f: Telemetry, t_s: float, arrived: float) -> Sample:
        p = self.params
        self._last_t_s = t_s
        self.received_s = arrived
        depth = None
        if not f.status & Status.PRESSURE_FAULT and self._surface_pa is not None:
            depth = depth_from_pressure(f.pressure_pa, self._surface_pa, self._density_kg_m3, p.gravity_m_s2)
        piston = None
        if not f.status & Status.PISTON_FAULT:
            piston = piston_mm_from_counts(f.piston_counts, p.piston_zero_counts, p.piston_counts_per_mm)
        return Sample(t_s, depth, piston, False, self.link_status())

    def _missing_sample(self, now: float) -> Sample:
        silent_s = now - self._last_valid_s
        if silent_s > self.params.link_lost_s:
            raise LinkLost(self.port, f"no valid telemetry for {silent_s:.1f} s "
                                      f"({'port open' if self._ser is not None else 'port gone'})", silent_s)
        self._missing += 1
        t_s = (self._last_t_s if self._last_t_s is not None else 0.0) + self._period_s
        self._last_t_s = t_s
        self.received_s = None
        self._deadline = (self._deadline or now) + self._period_s
        return Sample(t_s, None, None, True, self.link_status())

    def _sleep_until(self, t: float) -> None:
        dt = t - self._clock()
        if dt > 0:
            time.sleep(dt)
