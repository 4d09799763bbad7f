"""SerialHal: the Hal protocol over the serial link to the Arduino I/O board (pyserial).

The HAL is the clock (DESIGN.md §3): `read()` returns the next telemetry frame, stamped with
the firmware's clock, and when none arrives within `missing_after_periods` sample periods of
the previous one it returns a Sample marked missing instead, one per period, so silence is
seen by the brain and `read()` never blocks much longer than a period.

What it does at the edges (SI inside):
- pressure -> depth: (p - p_surface) / (rho g), rho the water density of the float
  configuration (fresh water in the pool, sea water at sea), p_surface measured at start,
  before the dive, as the median of the first `surface_samples` readings (or a setting);
- piston ADC counts -> mm: (counts - piston_zero_counts) / piston_counts_per_mm;
- voltage -> PWM duty: u / supply_voltage_v, in basis points.

Link faults are counted and survived, never raised into the loop: corrupted frames, lost
frames (sequence gaps), late frames, write failures, firmware restarts (re-configured at
once), a port that goes away (reopened every `reconnect_interval_s`). The sequence number
and the board's clock decide what is a sample: a duplicate, a replayed or stale frame and a
frame of the host's own types are dropped (`frames_rejected`), a frame that arrives behind a
newer one fills its gap (not lost, not a restart), and a clock that jumps ahead is a fault
(`clock_jumps`), followed only once the next frame confirms it. Each Sample carries a
LinkStatus so that the executive can decide when the link cannot be trusted. Only when
nothing valid has arrived for `link_lost_s` does `read()` raise LinkLost: the firmware's
own watchdog has then long since driven the float to full buoyancy.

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
from pydantic import Field

from hal.errors import LinkError, LinkLost
from hal.params import Params
from hal.types import LinkStatus, Sample, Truth
from hal.wire import DUTY_FULL_SCALE, Config, Decoder, Info, Motor, Release, Status, Telemetry, encode

#: skipped sequence numbers remembered, so that a frame arriving late fills its gap
_GAP_MEMORY = 64

STANDARD_GRAVITY_M_S2 = 9.80665


class SerialParams(Params):
    """The serial link and the I/O board's calibration: float configuration key `serial:`."""

    baud_rate: int = Field(115200, gt=0, description="UART speed, baud (firmware/profiler_io/board.h)")
    connect_timeout_s: float = Field(
        5.0, gt=0, le=120, description="wait this long for the firmware at open, s: the Uno resets when its port "
                               "opens and its bootloader takes 1-2 s")
    missing_after_periods: float = Field(
        2.0, gt=1, le=10, description="a sample is missing when no telemetry came this many periods after the "
                                      "last (2: one period overdue; USB serial bridges deliver in bursts)")
    surface_samples: int = Field(25, ge=1, le=1000, description="readings averaged (median) at start for the surface pressure")
    surface_pressure_pa: float | None = Field(
        None, gt=30000, lt=300000, description="absolute pressure at the surface, Pa; null: measured at start")
    gravity_m_s2: float = Field(STANDARD_GRAVITY_M_S2, gt=9.7, lt=9.9, description="g, m/s² (standard gravity)")
    piston_zero_counts: float = Field(512.0, ge=0, le=1023, description="ADC counts at piston 0 mm (nominal: 0.5-4.5 V over the travel)")
    piston_counts_per_mm: float = Field(16.4, gt=0, description="ADC counts per mm, + = out (nominal: 820 counts over 50 mm)")
    supply_voltage_v: float = Field(14.0, gt=0, description="motor supply, V: duty = voltage / supply (DESIGN §1: 14 V)")
    watchdog_s: float = Field(0.5, ge=0.1, le=10, description="the firmware's watchdog, s (DESIGN §5: 0.5 s)")
    full_travel_s: float = Field(12.0, gt=0, le=60, description="open-loop failsafe drive time when the position sensor fails, s")
    reconnect_interval_s: float = Field(0.5, gt=0, le=60, description="try to reopen a lost port this often, s")
    link_lost_s: float = Field(30.0, gt=0, le=600, description="raise LinkLost after no valid telemetry for this long, s")
    write_timeout_s: float = Field(0.05, gt=0, le=10, description="give up a write after this long, s (counted, not raised)")
    max_backlog_frames: int = Field(25, ge=1, description="queued telemetry beyond this is dropped as late (the loop fell behind)")
    clock_slack_s: float = Field(
        1.0, gt=0, le=60, description="the board's clock may run this far ahead of what the host's clock and the "
                                      "sequence numbers explain before a frame is a clock jump (a fault), s")
    max_clock_rate: float = Field(
        10.0, ge=1, le=100, description="the board's clock may run at most this many times faster than the host's "
                                        "(a board that runs on alone while the host is stalled)")


# --------------------------------------------------------------------------- conversions

def depth_from_pressure(pressure_pa: float, surface_pa: float, density_kg_m3: float,
                        gravity_m_s2: float = STANDARD_GRAVITY_M_S2) -> float:
    """Depth, m (positive down), of an absolute pressure reading."""
    return (pressure_pa - surface_pa) / (density_kg_m3 * gravity_m_s2)


def piston_mm_from_counts(counts: float, zero_counts: float, counts_per_mm: float) -> float:
    return (counts - zero_counts) / counts_per_mm


def counts_from_piston_mm(piston_mm: float, zero_counts: float, counts_per_mm: float) -> int:
    return min(1023, max(0, round(zero_counts + piston_mm * counts_per_mm)))


def duty_from_voltage(voltage_v: float, supply_v: float) -> int:
    """PWM duty in basis points (±10000) for a motor voltage, V."""
    return max(-DUTY_FULL_SCALE, min(DUTY_FULL_SCALE, round(voltage_v / supply_v * DUTY_FULL_SCALE)))


def voltage_from_duty(duty_bp: int, supply_v: float) -> float:
    return duty_bp / DUTY_FULL_SCALE * supply_v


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
        # time
        self._t_ms_raw: int | None = None   # last raw device clock
        self._t_ms_offset = 0               # unwrapping and restarts
        self._t_ms_host: float = 0.0         # host time the last accepted telemetry arrived
        self._jump: tuple[int, int] | None = None  # (seq, t_ms) of a frame whose clock jumped
        self._gaps: deque[int] = deque(maxlen=_GAP_MEMORY)  # skipped sequence numbers
        self._last_t_s: float | None = None  # last t_s returned by read()
        self._deadline: float | None = None  # when the next sample is declared missing
        self._last_valid_s = 0.0             # host time of the last valid telemetry
        self._last_attempt_s = 0.0
        self.received_s: float | None = None  # host time the last returned sample arrived
        # what the device told us
        self._dev_seq: int | None = None
        self._telemetry_seq = 0
        self._last: Telemetry | None = None
        self._info: Info | None = None
        self._pending_info: Info | None = None  # an INFO not yet seen by _wait_for
        self._remote_bad = _Unwrap(16)
        self._remote_ok = _Unwrap(16)
        self._trips = _Unwrap(8)
        # counters
        self._lost = self._late = self._missing = self._sent = self._write_errors = 0
        self._resets = self._reconnects = 0
        self._rejected = self._clock_jumps = 0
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
                    self._late += 1  # its instant was already reported missing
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
        return LinkStatus(
            connected=self._ser is not None,
            frames_ok=self._ok_base + self._decoder.good,
            frames_bad=self._bad_base + self._decoder.bad,
            frames_lost=self._lost,
            frames_late=self._late,
            samples_missing=self._missing,
            remote_bad=self._remote_bad.total,
            remote_ok=self._remote_ok.total,
            commands_sent=self._sent,
            write_errors=self._write_errors,
            device_resets=self._resets,
            reconnects=self._reconnects,
            failsafe=bool(status & Status.FAILSAFE),
            watchdog_trips=self._trips.total,
            device_status=status,
            loop_latency_s=None if t is None or t.latency_us == 0xFFFF else t.latency_us * 1e-6,
            temperature_c=None if t is None or status & Status.PRESSURE_FAULT else t.temperature_centi_c / 100.0,
            frames_rejected=self._rejected,
            clock_jumps=self._clock_jumps,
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
            self._rejected += 1  # the host's own types: an echo, a loop-back or a forgery
            return
        if isinstance(frame, Info):
            if not self._admit_seq(frame.seq):
                return
            self._last_valid_s = now
            self._info = frame
            self._pending_info = frame
            return
        t_s = self._admit_telemetry(frame, now)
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
            self._late += 1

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

    def _admit_seq(self, seq: int) -> bool:
        """Sequence bookkeeping for a frame without a clock (INFO): False to drop it."""
        last = self._dev_seq
        if last is None:
            self._dev_seq = seq
            return True
        step = (seq - last) & 0xFF
        if step == 0:
            self._rejected += 1  # a duplicate
            return False
        if step >= 0x80:  # behind the newest: a late arrival fills its gap, else it is stale
            if seq in self._gaps:
                self._gaps.remove(seq)
                self._lost -= 1
                return True
            self._rejected += 1
            return False
        self._skip(last, step)
        self._dev_seq = seq
        return True

    def _skip(self, last: int, step: int) -> None:
        self._lost += step - 1
        for k in range(1, min(step, _GAP_MEMORY + 1)):
            self._gaps.append((last + k) & 0xFF)

    def _admit_telemetry(self, f: Telemetry, now: float) -> float | None:
        """The sample time of a telemetry frame, s, or None when it is not a new sample:
        a duplicate, stale or replayed frame, one that arrived behind a newer one, or one
        whose clock jumped ahead. The device clock is unwrapped (u32 ms) and kept going
        across firmware restarts."""
        raw, last = f.t_ms, self._t_ms_raw
        if last is None:
            self._dev_seq = f.seq
            return self._accept(f, now)
        if raw == last:
            self._rejected += 1  # a duplicate (the clock never stands still between samples)
            return None
        wrapped = raw < last and last - raw > 0x80000000
        if raw < last and not wrapped:
            if not f.status & Status.CONFIGURED:
                # restarted: continue one period after the last sample, a new sequence
                self._resets += 1
                prev_s = self._last_t_s if self._last_t_s is not None else (last + self._t_ms_offset) / 1000
                self._t_ms_offset = round((prev_s + self._period_s) * 1000) - raw
                self._gaps.clear()
                self._jump = None
                self._dev_seq = f.seq
                return self._accept(f, now)
            if f.seq in self._gaps:  # it came behind a newer frame: not lost, not a sample
                self._gaps.remove(f.seq)
                self._lost -= 1
                self._late += 1
            else:
                self._rejected += 1  # stale or replayed: its instant is past
            return None
        step = (f.seq - self._dev_seq) & 0xFF if self._dev_seq is not None else 1
        if step == 0:
            self._rejected += 1  # a sequence number already taken, with another clock
            return None
        dt_ms = raw - last + ((1 << 32) if wrapped else 0)
        if dt_ms > self._allowed_ms(step, now - self._t_ms_host):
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
            self._clock_jumps += 1
            return None
        self._jump = None
        if wrapped:
            self._t_ms_offset += 1 << 32  # wrapped after 49.7 days
        self._skip(self._dev_seq, step)
        self._dev_seq = f.seq
        return self._accept(f, now)

    def _allowed_ms(self, step: int, host_dt_s: float) -> float:
        p = self.params
        return 1000.0 * (p.clock_slack_s + p.max_clock_rate * max(0.0, host_dt_s) + 2 * step * self._period_s)

    def _accept(self, f: Telemetry, now: float) -> float:
        self._t_ms_raw = f.t_ms
        self._t_ms_host = now
        return (f.t_ms + self._t_ms_offset) / 1000.0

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


class _Unwrap:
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
