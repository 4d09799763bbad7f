"""The serial wire protocol between the companion computer and the Arduino (docs/protocol.md).

Pure: bytes in, frames out. No I/O, no clock; the transport (hal.serial_hal) is separate.

A frame on the wire is ``COBS(payload) + b"\\x00"``, with

    payload = version (u8) | type (u8) | seq (u8) | body | crc (u16, little-endian)

where crc is CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor) over
version, type, seq and body. Every multi-byte field is little-endian. The firmware's C code
(firmware/profiler_io/proto.c) implements the same framing and is tested against the same
golden vectors (firmware/test/wire_vectors.txt).
"""
from __future__ import annotations

import struct
from dataclasses import dataclass, fields
from enum import IntEnum, IntFlag
from typing import ClassVar, Union

from hal.errors import FrameError

PROTOCOL_VERSION = 1
MAX_PAYLOAD_BYTES = 64          # header + body + crc; both ends reject longer frames
HEADER_BYTES = 3
CRC_BYTES = 2
DELIMITER = 0x00
#: COBS adds one byte per 254 (here at most one), plus the delimiter.
MAX_FRAME_BYTES = MAX_PAYLOAD_BYTES + 2
DUTY_FULL_SCALE = 10000         # duty_bp: basis points of full PWM, ±10000 = ±100 %


class FrameType(IntEnum):
    TELEMETRY = 0x01   # device -> host, every 20 ms: a sample and the firmware's state
    INFO = 0x02        # device -> host, once a second and after each CONFIG
    MOTOR = 0x10       # host -> device, every tick: the duty, and the heartbeat
    CONFIG = 0x11      # host -> device, at connection and whenever the device is not CONFIGURED
    RELEASE = 0x12     # host -> device: release the drop weight (the last resort)


class Status(IntFlag):
    """Telemetry status and fault flags (u16)."""

    CONFIGURED = 1 << 0       # a valid CONFIG was received since boot
    FAILSAFE = 1 << 1         # the watchdog took over: no valid MOTOR for watchdog_ms
    LIMIT_LOW = 1 << 2        # at or below the low travel limit: inward drive blocked
    LIMIT_HIGH = 1 << 3       # at or above the high travel limit: outward drive blocked
    PRESSURE_FAULT = 1 << 4   # the MS5837 did not answer, bad PROM CRC or empty conversion:
    # pressure_pa and temperature_centi_c are 0 and meaningless
    PISTON_FAULT = 1 << 5     # the position ADC is outside 20..1003 counts (an open or shorted
    # transmitter): the travel limits cannot be enforced
    CONFIG_REJECTED = 1 << 6  # the last CONFIG had impossible values and was ignored
    RELEASED = 1 << 7         # a RELEASE was received: the burn wire was driven (until a restart)


# --------------------------------------------------------------------------- CRC and COBS

def _crc_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return tuple(table)


_CRC_TABLE = _crc_table()


def crc16_ccitt_false(data: bytes | bytearray | memoryview) -> int:
    """CRC-16/CCITT-FALSE of data; crc16_ccitt_false(b"123456789") == 0x29B1."""
    crc = 0xFFFF
    table = _CRC_TABLE
    for b in data:
        crc = ((crc << 8) & 0xFFFF) ^ table[(crc >> 8) ^ b]
    return crc


def cobs_encode(data: bytes | bytearray) -> bytes:
    """Consistent Overhead Byte Stuffing: the result has no zero byte (no delimiter added)."""
    out = bytearray()
    block = bytearray()
    full = False  # the last block was a full 254-byte one, ended by its length, not a zero
    for b in data:
        if b == 0:
            out.append(len(block) + 1)
            out += block
            block.clear()
            full = False
        else:
            block.append(b)
            full = False
            if len(block) == 254:
                out.append(255)
                out += block
                block.clear()
                full = True
    if not full or not data:
        out.append(len(block) + 1)
        out += block
    return bytes(out)


def cobs_decode(data: bytes | bytearray) -> bytes:
    """Inverse of cobs_encode; raises FrameError("cobs") on a malformed block."""
    out = bytearray()
    i, n = 0, len(data)
    while i < n:
        code = data[i]
        if code == 0:
            raise FrameError("cobs", bytes(data), "zero byte inside a COBS block")
        end = i + code
        if end > n:
            raise FrameError("cobs", bytes(data), f"block of {code - 1} bytes overruns the frame")
        out += data[i + 1:end]
        i = end
        if code != 255 and i < n:
            out.append(0)
    return bytes(out)


# --------------------------------------------------------------------------- frames

@dataclass(frozen=True, slots=True)
class Telemetry:
    """Device -> host every 20 ms: one sample of the sensors and the state of the firmware."""

    TYPE: ClassVar[FrameType] = FrameType.TELEMETRY
    FORMAT: ClassVar[str] = "<IihHhHHHBHB"
    seq: int
    t_ms: int                  # device clock at the sample (10 ms slots from boot; wraps after 49.7 days), ms
    pressure_pa: int           # absolute pressure, the MS5837-30BA's second-order compensated output
    # (0.1 mbar steps), Pa
    temperature_centi_c: int   # the sensor's temperature, second-order compensated, 0.01 °C
    piston_counts: int         # the position transmitter on A0, 10-bit ADC counts (0..1023)
    duty_bp: int               # duty applied to the motor driver, basis points (±10000 = ±100 %);
    # + drives the piston out
    status: int                # Status flags
    rx_bad: int                # bad frames the device received since boot (wraps)
    rx_ok: int                 # valid frames the device received since boot (wraps)
    ack_seq: int               # seq of the last valid frame the device received
    latency_us: int            # device-measured loop latency: from sending the TELEMETRY the last
    # MOTOR answered (its ref_seq) to receiving that MOTOR, µs; 0xFFFF unknown, 65534 or more saturated
    watchdog_trips: int        # times the watchdog took over since boot (wraps)


@dataclass(frozen=True, slots=True)
class Info:
    """Device -> host once a second and after each CONFIG: what the firmware is running with."""

    TYPE: ClassVar[FrameType] = FrameType.INFO
    FORMAT: ClassVar[str] = "<HHHHhHB"
    seq: int
    firmware_version: int      # major << 8 | minor (1.0 = 0x0100)
    limit_low_counts: int      # the low travel limit in force, ADC counts
    limit_high_counts: int     # the high travel limit in force, ADC counts
    watchdog_ms: int           # the watchdog time in force, ms
    failsafe_duty_bp: int      # the failsafe's duty, basis points
    full_travel_ms: int        # the failsafe's open-loop drive time without a position sensor, ms
    reset_cause: int           # MCUSR at boot: 1 power-on, 2 external (reset pin, DTR), 4 brown-out,
    # 8 watchdog (optiboot may clear it)


@dataclass(frozen=True, slots=True)
class Motor:
    """Host -> device every tick: the duty to apply. Each valid MOTOR feeds the watchdog."""

    TYPE: ClassVar[FrameType] = FrameType.MOTOR
    FORMAT: ClassVar[str] = "<hB"
    seq: int
    duty_bp: int               # the duty to apply, basis points, ±10000 (clamped); + drives the piston
    # out (more volume, the float rises)
    ref_seq: int               # seq of the TELEMETRY this command answers (for latency_us)


@dataclass(frozen=True, slots=True)
class Config:
    """Host -> device: limits the firmware enforces by itself. Does not feed the watchdog."""

    TYPE: ClassVar[FrameType] = FrameType.CONFIG
    FORMAT: ClassVar[str] = "<HHHhH"
    seq: int
    limit_low_counts: int      # no inward drive at or below this ADC reading
    limit_high_counts: int     # no outward drive at or above this ADC reading; low < high <= 1023
    watchdog_ms: int           # no valid MOTOR for this long and the failsafe takes over (100..10000), ms
    failsafe_duty_bp: int      # duty of the failsafe, basis points (+10000: full speed out, full buoyancy)
    full_travel_ms: int        # with PISTON_FAULT, the failsafe drives for this long and then stops, ms


#: A RELEASE must carry this key, so that no other byte pattern that passes the CRC releases.
RELEASE_KEY = 0xA5


@dataclass(frozen=True, slots=True)
class Release:
    """Host -> device: release the drop weight (the firmware drives its burn-wire output for
    RELEASE_BURN_MS and reports RELEASED in every telemetry after). Does not feed the watchdog."""

    TYPE: ClassVar[FrameType] = FrameType.RELEASE
    FORMAT: ClassVar[str] = "<B"
    seq: int
    key: int = RELEASE_KEY     # RELEASE_KEY; any other value is ignored


Frame = Union[Telemetry, Info, Motor, Config, Release]
_BY_TYPE: dict[int, type] = {cls.TYPE: cls for cls in (Telemetry, Info, Motor, Config, Release)}
_STRUCTS = {t: struct.Struct(cls.FORMAT) for t, cls in _BY_TYPE.items()}
_BODY_FIELDS = {t: tuple(f.name for f in fields(cls))[1:] for t, cls in _BY_TYPE.items()}


def encode_payload(frame: Frame, version: int = PROTOCOL_VERSION) -> bytes:
    """The unstuffed payload: header, body, CRC. Raises struct.error on an out-of-range field."""
    t = frame.TYPE
    body = _STRUCTS[t].pack(*(getattr(frame, name) for name in _BODY_FIELDS[t]))
    head = bytes((version, t, frame.seq & 0xFF)) + body
    return head + struct.pack("<H", crc16_ccitt_false(head))


def encode(frame: Frame, version: int = PROTOCOL_VERSION) -> bytes:
    """The bytes on the wire: COBS(payload) and the 0x00 delimiter."""
    return cobs_encode(encode_payload(frame, version)) + b"\x00"


def decode_payload(payload: bytes) -> Frame:
    """The frame in an unstuffed payload; raises FrameError (reason short, crc, version,
    type or length) when it is not a valid frame of this protocol version."""
    if len(payload) < HEADER_BYTES + CRC_BYTES:
        raise FrameError("short", payload, f"{len(payload)} bytes")
    (crc,) = struct.unpack_from("<H", payload, len(payload) - CRC_BYTES)
    if crc16_ccitt_false(payload[:-CRC_BYTES]) != crc:
        raise FrameError("crc", payload)
    version, t, seq = payload[0], payload[1], payload[2]
    if version != PROTOCOL_VERSION:
        raise FrameError("version", payload, f"protocol version {version}, expected {PROTOCOL_VERSION}")
    s = _STRUCTS.get(t)
    if s is None:
        raise FrameError("type", payload, f"unknown frame type 0x{t:02x}")
    body = payload[HEADER_BYTES:-CRC_BYTES]
    if len(body) != s.size:
        raise FrameError("length", payload, f"type 0x{t:02x} body of {len(body)} bytes, expected {s.size}")
    return _BY_TYPE[t](seq, *s.unpack(body))


class Decoder:
    """Incremental decoder: feed it bytes as they come, it returns the complete valid frames.

    Bad frames never raise: each is counted in `bad` and by reason in `errors` (cobs, short,
    crc, version, type, length, overlong), and decoding resumes at the next delimiter. Bytes
    before the first delimiter (a frame cut by opening the port mid-stream) are not a bad
    frame: they are counted in `skipped_bytes`.
    """

    def __init__(self, max_frame_bytes: int = MAX_FRAME_BYTES, synced: bool = False):
        self._max = max_frame_bytes
        self._buf = bytearray()
        self._synced = synced
        self._overlong = False
        self.good = 0
        self.bad = 0
        self.skipped_bytes = 0
        self.errors: dict[str, int] = {}
        self.last_error: FrameError | None = None

    def feed(self, data: bytes | bytearray | memoryview) -> list[Frame]:
        frames: list[Frame] = []
        buf = self._buf
        start = 0
        data = bytes(data)
        while True:
            end = data.find(b"\x00", start)
            chunk = data[start:] if end < 0 else data[start:end]
            if not self._synced:
                self.skipped_bytes += len(chunk)
            elif not self._overlong:
                buf += chunk
                if len(buf) > self._max:
                    self._overlong = True
                    buf.clear()
            if end < 0:
                return frames
            start = end + 1
            if not self._synced:
                self._synced = True
                continue
            if self._overlong:
                self._overlong = False
                self._count(FrameError("overlong", b"", f"no delimiter within {self._max} bytes"))
                continue
            if not buf:
                continue  # back-to-back delimiters: an empty frame is not an error
            try:
                frames.append(decode_payload(cobs_decode(buf)))
                self.good += 1
            except FrameError as e:
                self._count(e)
            buf.clear()

    def _count(self, e: FrameError) -> None:
        self.bad += 1
        self.errors[e.reason] = self.errors.get(e.reason, 0) + 1
        self.last_error = e
