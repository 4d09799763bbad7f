"""The run log: one MCAP file per run, JSON messages with jsonschema schemas (DESIGN.md §4).

`RunLog` writes it, `read_log` reads it back (also a truncated one). Topics:

- `/float/state`  every tick: what the brain measured, believed and commanded
- `/sim/truth`    every tick in simulation: what the simulated plant really did
- `/mission/event` each transition or fault
- `/float/timing` every tick of a real-time run (`profiler run`): the loop's latency and jitter
- `/float/link`   a serial run: the link's counters, once a second and when one changes

A float that is NaN or infinite is written as null, so every message is valid JSON. The
schemas mark the fields that are null by contract (a missing reading, no target); a null
anywhere else means a non-finite value was logged, which checkers are meant to flag.

Time: in simulation MCAP log_time = publish_time = round(t_s * 1e9) and nothing in the file
comes from the wall clock, so equal runs give byte-identical files. On the float both are
UTC nanoseconds at the write: the UTC time at open plus the monotonic clock since, so that an
NTP step of the system clock mid-run cannot make log_time go backwards.

A write that fails (a full disk, a file-size limit) raises LogError; the caller decides
what a lost log means (profiler.runner: abort and surface) and `abandon()`s the log.

Crash safety: the file is chunked (zstd) and every chunk is handed to the OS once
`flush_period_s` of log time has passed since the last flush, and at every event, attachment
and metadata record, so a SIGKILL loses at most about `flush_period_s` of log.

Speed: the file is written by `_McapFile`, a small MCAP writer whose per-message cost is one
struct.pack (mcap's Writer costs ~3 µs of Python per message), and the JSON text comes from
precompiled format strings, not dicts and json.dumps; `ticks()` is the per-tick path in one call.
`profiler simulate` runs all of it in a second process (profiler.background_log), same bytes.
"""
from __future__ import annotations

import json
import math
import os
import stat
import struct
import time
import zlib
from dataclasses import dataclass, field
from itertools import chain
from pathlib import Path
from types import TracebackType
from typing import IO, Any, NamedTuple

import zstandard
from mcap.data_stream import RecordBuilder
from mcap.exceptions import InvalidMagic
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Message,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.stream_reader import StreamReader

from hal.errors import InputError, Problem, ProfilerError

__all__ = ["FLOAT_LINK", "FLOAT_STATE", "FLOAT_TIMING", "MISSION_EVENT", "SIM_TRUTH", "LogContents",
           "LogError", "RunLog", "check_log_path", "read_log"]

FLOAT_STATE = "/float/state"
SIM_TRUTH = "/sim/truth"
MISSION_EVENT = "/mission/event"
FLOAT_TIMING = "/float/timing"   # real-time runs only (profiler run): the loop's timing
FLOAT_LINK = "/float/link"       # serial runs only: the link's counters, once a second and on change

_MAGIC = b"\x89MCAP0\r\n"
_LIBRARY = "profiler.log"  # no version: a simulated file must not change with our version
# Flushing bounds a chunk long before this; the cap only matters for a huge flush period.
_CHUNK_SIZE_BYTES = 256 * 1024
_ZSTD_LEVEL = 3
# State and kind names are few; a bound keeps odd callers from growing the cache forever.
_STRING_CACHE_SIZE = 4096
# module-level so that tests can substitute the clocks
_wall_ns = time.time_ns
_monotonic_ns = time.monotonic_ns


class _Field(NamedTuple):
    name: str
    kind: str  # number | nullable | string | segment | bool
    description: str
    exact: bool = False  # a replay input: always written so that it round-trips


_JSON_TYPES = {"number": "number", "nullable": ["number", "null"], "string": "string",
               "segment": ["integer", "null"], "bool": "boolean"}
_T_S = _Field("t_s", "number", "HAL sample time since the first sample, s", exact=True)

# Order is JSON order: exact numbers, other numbers, then the rest (see _Topic).
_STATE_FIELDS = (
    _T_S,
    _Field("depth_m", "nullable", "measured depth (positive down), m; null when missing or "
           "invalid", exact=True),
    _Field("piston_mm", "nullable", "measured piston position, mm; null when missing or invalid",
           exact=True),
    _Field("depth_est_m", "number", "estimated depth, m"),
    _Field("velocity_est_m_s", "number", "estimated vertical velocity (positive down), m/s"),
    _Field("piston_est_mm", "number", "estimated piston position, mm"),
    _Field("piston_ref_mm", "number", "piston position the depth controller asks for, mm"),
    _Field("voltage_v", "number", "voltage commanded to the piston motor, V"),
    _Field("target_depth_m", "nullable", "the segment's goal depth, m; null when none"),
    _Field("reference_depth_m", "nullable",
           "the moving reference depth the controller tracks, m; null when none"),
    _Field("integrator_mm", "number", "depth controller integrator (neutral piston estimate), mm"),
    _Field("p_mm", "number", "depth controller proportional term, mm"),
    _Field("i_mm", "number", "depth controller integral term, mm"),
    _Field("d_mm", "number", "depth controller derivative term, mm"),
    _Field("state", "string", "executive state"),
    _Field("segment", "segment", "index of the mission segment (0-based); null when none"),
    _Field("saturated", "bool", "the controller output was clipped to its limits"),
)
_TRUTH_FIELDS = (
    _T_S,
    _Field("depth_m", "number", "true depth (positive down), m"),
    _Field("velocity_m_s", "number", "true vertical velocity (positive down), m/s"),
    _Field("piston_mm", "number", "true piston position, mm"),
    _Field("neutral_piston_mm", "number",
           "piston position of neutral buoyancy at the true depth (drift and leak included), mm"),
)
_TIMING_FIELDS = (
    _T_S,
    _Field("period_s", "nullable", "host time between this sample and the previous one, s"),
    _Field("jitter_s", "nullable", "period_s minus the sample period, s"),
    _Field("compute_s", "number", "host time from read() returning to command() returning, s"),
    _Field("latency_s", "number", "host time from the sample's arrival to its command leaving, s"),
    _Field("missed", "bool", "latency_s was over the deadline (one sample period)"),
    _Field("missing", "bool", "the sample did not arrive in its period"),
)
_LINK_FIELDS = (
    _T_S,
    _Field("frames_ok", "number", "valid frames received (telemetry and info)"),
    _Field("frames_bad", "number", "corrupted frames received (CRC, COBS, length, version)"),
    _Field("frames_lost", "number", "frames the board sent that never arrived intact (sequence gaps)"),
    _Field("frames_late", "number", "telemetry that came after its sample was declared missing"),
    _Field("samples_missing", "number", "samples returned as missing"),
    _Field("remote_bad", "number", "bad frames the board received"),
    _Field("remote_ok", "number", "valid frames the board received"),
    _Field("commands_sent", "number", "MOTOR frames written"),
    _Field("write_errors", "number", "writes that failed or timed out"),
    _Field("device_resets", "number", "firmware restarts seen"),
    _Field("reconnects", "number", "times the port was opened again"),
    _Field("watchdog_trips", "number", "times the firmware's watchdog took over"),
    _Field("device_status", "number", "status flags of the last telemetry (docs/protocol.md)"),
    _Field("loop_latency_s", "nullable",
           "board-measured: telemetry sent to the command answering it received, s; null unknown"),
    _Field("temperature_c", "nullable", "pressure sensor temperature, degC; null unknown"),
    _Field("frames_rejected", "number", "valid frames dropped: duplicates, stale or replayed, the host's own types"),
    _Field("clock_jumps", "number", "telemetry whose clock leapt ahead of the host's (a fault)"),
    _Field("connected", "bool", "the port is open"),
    _Field("failsafe", "bool", "the firmware's watchdog has the motor"),
)
_EVENT_FIELDS = (
    _T_S,
    _Field("kind", "string", "what happened (transition, fault, abort, ...)"),
    _Field("from_state", "string", "executive state before the event"),
    _Field("to_state", "string", "executive state after the event"),
    _Field("reason", "string", "why, in words"),
    _Field("segment", "segment", "index of the mission segment (0-based); null when none"),
)


def _schema(title: str, description: str, fields: tuple[_Field, ...]) -> bytes:
    doc = {"title": title, "description": description, "type": "object",
           "properties": {f.name: {"type": _JSON_TYPES[f.kind], "description": f.description}
                          for f in fields},
           "required": [f.name for f in fields]}
    return json.dumps(doc, indent=1).encode()


class _Topic:
    """One topic's schema and its precompiled JSON templates.

    The numbers open the object and are formatted in one `%` operation: exact fields with
    `%.17g` (always enough to round-trip a double), the others with `%.<digits>g`. `%g`
    takes anything float() takes, so no input can print as e.g. "True" or "np.float64(..)".
    `tail` holds the strings, segment and flags: `fast` is the whole object in one `%`
    when every number is finite, `slow` + `tail` the same with numbers formatted one by one.
    """

    def __init__(self, topic: str, title: str, description: str, fields: tuple[_Field, ...],
                 float_digits: int | None):
        self.topic = topic
        self.schema_name = title
        self.schema = _schema(title, description, fields)
        numbers = [f for f in fields if f.kind in ("number", "nullable")]
        others = fields[len(numbers):]
        if any(f.kind in ("number", "nullable") for f in others):
            raise AssertionError(f"{topic}: numbers must come first")
        self.number_names = tuple(f.name for f in numbers)
        self.specs = tuple("%.17g" if f.exact or float_digits is None else f"%.{float_digits}g"
                           for f in numbers)
        self.slow = "{" + ",".join(f"{json.dumps(f.name)}:%s" for f in numbers)
        self.tail = "".join(f",{json.dumps(f.name)}:%s" for f in others) + "}"
        self.fast = "{" + ",".join(f"{json.dumps(f.name)}:{spec}"
                                   for f, spec in zip(numbers, self.specs)) + self.tail
        self.channel_id = 0


_MESSAGE_HEAD = struct.Struct("<BQHIQQ").pack  # opcode, length, channel, sequence, 2 times
_MESSAGE = int(Opcode.MESSAGE)  # a plain int: an IntEnum member costs a lookup per message
_MESSAGE_INDEX_HEAD = struct.Struct("<BQHI").pack  # opcode, length, channel, entries' bytes
# A chunk record up to its data: opcode, length, start and end times, uncompressed size and
# CRC, the compression as a prefixed string, the data's length (mcap.records.Chunk.write's
# fields, packed at once; the tests compare the bytes with mcap's).
_ZSTD_CHUNK_HEAD = struct.Struct("<BQQQQII4sQ").pack


class LogError(ProfilerError):
    """The log cannot be written; `path` is the log, `cause` what went wrong there."""

    def __init__(self, path: str, cause: str):
        self.path = path
        self.cause = cause
        super().__init__(f"{path}: the log writer failed: {cause}")

    def __reduce__(self) -> tuple:  # it may cross from a writer process to the loop's
        return (LogError, (self.path, self.cause))


def _os_cause(e: OSError) -> str:
    return f"OSError: [Errno {e.errno}] {e.strerror}" if e.errno else f"OSError: {e}"


def check_log_path(path: str | os.PathLike[str], create_folder: bool = True) -> None:
    """InputError unless a log can be written at `path`: its folder is created (or must
    exist); a directory, a device (/dev/full), a FIFO or a socket is refused, as is a file or
    folder that cannot be written. Called before anything moves."""
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        st = None
    except OSError as e:
        raise InputError(Problem(f"cannot use the log: {e.strerror or e}", str(path))) from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise InputError(Problem("the log is a directory", str(path)))
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise InputError(Problem("the log must be a regular file (this is a device, a FIFO or a "
                                 "socket)", str(path)))
    if not create_folder and not path.parent.is_dir():
        raise InputError(Problem("cannot write the log: no such folder", str(path)))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(Problem(f"cannot create the log's folder: {e.strerror or e}", str(path))) from None
    if not os.access(path.parent, os.W_OK) or (st is not None and not os.access(path, os.W_OK)):
        raise InputError(Problem("cannot write the log (permission denied)", str(path)))


class _McapFile:
    """A minimal chunked MCAP writer (https://mcap.dev/spec) tuned for the per-message path.

    mcap's Writer spends about 3 µs of Python per message (a dataclass, statistics, index
    bookkeeping, six struct calls): a third of the simulated tick's budget for two topics.
    Here a message costs one struct.pack and two list appends; every other record is written
    with mcap's own record classes, and the tests read the files back with mcap's readers.
    Schemas and channels go in the data section at registration, before any message uses
    them, so a stream reader of a cut file always has them.
    """

    def __init__(self, file: IO[bytes], profile: str, name: str = ""):
        self._file = file
        self._name = name
        self._offset = 0  # bytes handed to `file` so far
        self._builder = RecordBuilder()
        self._zstd = zstandard.ZstdCompressor(level=_ZSTD_LEVEL)  # reused: saves ~15 µs/chunk
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._indexes: list[list[tuple[int, int]]] = [[]]  # per channel id (from 1) in the chunk
        self._parts: list[bytes] = []  # the open chunk's records, uncompressed
        self._chunk_size = 0
        self._chunk_indexes: list[ChunkIndex] = []
        self._attachment_indexes: list[AttachmentIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._message_counts: dict[int, int] = {}
        self._first_ns: int | None = None
        self._last_ns = 0
        self._write(_MAGIC)
        self._write_record(Header(profile=profile, library=_LIBRARY))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._write_record(schema)
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        channel = Channel(id=len(self._channels) + 1, topic=topic,
                          message_encoding=message_encoding, schema_id=schema_id, metadata={})
        self._channels.append(channel)
        self._indexes.append([])
        self._write_record(channel)
        return channel.id

    def add_message(self, channel_id: int, log_ns: int, data: bytes) -> None:
        """Add a message to the open chunk, publish time = log time."""
        size = self._chunk_size
        self._indexes[channel_id].append((log_ns, size))
        n = len(data)
        parts = self._parts
        parts.append(_MESSAGE_HEAD(_MESSAGE, 22 + n, channel_id, 0, log_ns, log_ns))
        parts.append(data)
        self._chunk_size = size = size + 31 + n
        if size > _CHUNK_SIZE_BYTES:
            self._finish_chunk()

    def add_attachment(self, name: str, media_type: str, data: bytes, time_ns: int) -> None:
        length = self._write_record(Attachment(create_time=time_ns, log_time=time_ns, name=name,
                                               media_type=media_type, data=data))
        self._attachment_indexes.append(AttachmentIndex(
            offset=self._offset - length, length=length, create_time=time_ns, log_time=time_ns,
            data_size=len(data), name=name, media_type=media_type))

    def add_metadata(self, name: str, values: dict[str, str]) -> None:
        length = self._write_record(Metadata(name=name, metadata=values))
        self._metadata_indexes.append(MetadataIndex(offset=self._offset - length, length=length,
                                                    name=name))

    def flush(self) -> None:
        """Close the open chunk and hand everything to the OS."""
        self._finish_chunk()
        try:
            self._file.flush()
        except OSError as e:
            raise LogError(self._name, _os_cause(e)) from None

    def finish(self) -> None:
        """Close the data section, write the summary and footer (the file stays open)."""
        self._finish_chunk()
        self._write_record(DataEnd(data_section_crc=0))
        summary_start = self._offset
        b = RecordBuilder()
        offsets: list[SummaryOffset] = []

        def group(opcode: Opcode, records: list) -> None:
            start = b.count
            for r in records:
                r.write(b)
            if records:
                offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + start,
                                             group_length=b.count - start))

        counts = {cid: self._message_counts[cid] for cid in sorted(self._message_counts)}
        group(Opcode.SCHEMA, self._schemas)
        group(Opcode.CHANNEL, self._channels)
        group(Opcode.STATISTICS, [Statistics(
            message_count=sum(counts.values()), schema_count=len(self._schemas),
            channel_count=len(self._channels), attachment_count=len(self._attachment_indexes),
            metadata_count=len(self._metadata_indexes), chunk_count=len(self._chunk_indexes),
            message_start_time=self._first_ns or 0, message_end_time=self._last_ns,
            channel_message_counts=counts)])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.ATTACHMENT_INDEX, self._attachment_indexes)
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        summary_offset_start = summary_start + b.count
        for o in offsets:
            o.write(b)
        summary = b.end()
        # the footer's CRC covers the summary and the footer up to this field (spec)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start,
                                     summary_offset_start), zlib.crc32(summary))
        self._write(summary)
        self._write_record(Footer(summary_start=summary_start,
                                  summary_offset_start=summary_offset_start, summary_crc=crc))
        self._write(_MAGIC)
        self._file.flush()

    def _finish_chunk(self) -> None:
        if not self._parts:
            return
        raw = b"".join(self._parts)
        # (time, offset) pairs: the smallest and largest pairs have the extreme times
        indexes = [index for index in self._indexes if index]
        start_ns = min(min(index) for index in indexes)[0]
        end_ns = max(max(index) for index in indexes)[0]
        compressed = self._zstd.compress(raw)
        chunk_record = _ZSTD_CHUNK_HEAD(Opcode.CHUNK, 44 + len(compressed), start_ns, end_ns, len(raw),
                                        zlib.crc32(raw), 4, b"zstd", len(compressed)) + compressed
        chunk_offset = self._offset
        index_offsets: dict[int, int] = {}
        index_parts: list[bytes] = []
        at = chunk_offset + len(chunk_record)
        for channel_id, index in enumerate(self._indexes):
            if index:
                # packed at once: MessageIndex.write costs two struct calls per message
                entries = struct.pack(f"<{2 * len(index)}Q", *chain.from_iterable(index))
                index_offsets[channel_id] = at
                part = _MESSAGE_INDEX_HEAD(Opcode.MESSAGE_INDEX, 6 + len(entries), channel_id,
                                           len(entries)) + entries
                index_parts.append(part)
                at += len(part)
                self._message_counts[channel_id] = self._message_counts.get(channel_id, 0) + len(index)
        index_records = b"".join(index_parts)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=start_ns, message_end_time=end_ns, chunk_start_offset=chunk_offset,
            chunk_length=len(chunk_record), message_index_offsets=index_offsets,
            message_index_length=len(index_records), compression="zstd",
            compressed_size=len(compressed), uncompressed_size=len(raw)))
        self._write(chunk_record + index_records)
        self._first_ns = start_ns if self._first_ns is None else min(self._first_ns, start_ns)
        self._last_ns = max(self._last_ns, end_ns)
        self._parts = []
        self._chunk_size = 0
        self._indexes = [[] for _ in self._indexes]

    def _write_record(self, record: Any) -> int:
        record.write(self._builder)
        data = self._builder.end()
        self._write(data)
        return len(data)

    def _write(self, data: bytes) -> None:
        try:
            self._file.write(data)
        except OSError as e:
            raise LogError(self._name, _os_cause(e)) from None
        self._offset += len(data)


class RunLog:
    """Writes one run's MCAP log; use as a context manager so it is closed on every path.

    Floats a replay needs (t_s, measured depth and piston) are written with 17 significant
    digits, so they round-trip exactly; the others with `float_digits` (12: a relative 1e-12,
    far below any sensor), about half the cost for full-precision doubles; None writes every
    float exactly. Readers see the same values a repr would give (0.1 reads back as 0.1),
    though the text may be longer, and an integral value is written without a point, so it
    may read back as an int.
    """

    def __init__(self, path: str | os.PathLike[str], *, simulated: bool, profile: str = "",
                 flush_period_s: float = 0.5, float_digits: int | None = 12):
        if not flush_period_s > 0:
            raise ValueError(f"flush_period_s must be > 0, got {flush_period_s!r}")
        if float_digits is not None and not 1 <= float_digits <= 17:
            raise ValueError(f"float_digits must be 1..17 or None, got {float_digits!r}")
        self.path = Path(path)
        self.simulated = simulated
        self._flush_period_ns = round(flush_period_s * 1e9)
        self._strings: dict[object, str] = {}
        self._state_topic = _Topic(FLOAT_STATE, "profiler.FloatState",
                                   "One tick of the float's brain.", _STATE_FIELDS, float_digits)
        self._truth_topic = _Topic(SIM_TRUTH, "profiler.SimTruth",
                                   "The simulated plant's true state, same instant as /float/state.",
                                   _TRUTH_FIELDS, float_digits)
        self._event_topic = _Topic(MISSION_EVENT, "profiler.MissionEvent",
                                   "A state transition or fault.", _EVENT_FIELDS, float_digits)
        self._timing_topic = _Topic(FLOAT_TIMING, "profiler.LoopTiming",
                                    "Real-time timing of one tick, on the host's monotonic clock.",
                                    _TIMING_FIELDS, float_digits)
        self._link_topic = _Topic(FLOAT_LINK, "profiler.LinkStatus",
                                  "The serial link's counters (hal.types.LinkStatus).",
                                  _LINK_FIELDS, float_digits)
        self._closed = False
        check_log_path(self.path, create_folder=False)
        try:
            # Buffered: a flush hands the buffer to the OS, where it survives SIGKILL, and no
            # syscall is made per record in between.
            self._file = open(self.path, "wb")
        except OSError as e:
            raise InputError(Problem(f"cannot write the log: {e.strerror or e}",
                                     str(self.path))) from None
        try:
            self._writer = _McapFile(self._file, profile, str(self.path))
            self._register(self._state_topic)
            self._register(self._event_topic)
            if simulated:
                self._register(self._truth_topic)
            self._writer.add_metadata("profiler.log", {
                "time": "sim: log_time = t_s * 1e9 ns" if simulated else
                        "utc: log_time = UTC ns at open + monotonic ns since",
                "format": "1"})
            self._writer.flush()
        except LogError as e:
            self._close_quietly()
            raise InputError(Problem(f"cannot write the log: {e.cause}", str(self.path))) from None
        except BaseException:
            self._close_quietly()
            raise
        self._add = self._writer.add_message
        self._utc_minus_monotonic_ns = 0 if simulated else _wall_ns() - _monotonic_ns()
        self._last_flush_ns = self._now_ns()

    def __enter__(self) -> RunLog:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def close(self) -> None:
        """Write the summary and close the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._add = _closed_add
        try:
            self._writer.finish()
        except BaseException:
            self._close_quietly()
            raise
        try:
            self._file.close()
        except OSError as e:
            raise LogError(str(self.path), _os_cause(e)) from None

    def abandon(self) -> None:
        """Give up a log that cannot be written: close it without the summary, raising
        nothing (what reached the disk reads as a truncated log); from then on every call
        is taken and nothing written, so that whoever else holds the log goes on. Idempotent."""
        self._closed = True
        self._add = _closed_add
        self._close_quietly()
        _disable(self)

    def _close_quietly(self) -> None:
        try:
            self._file.close()
        except OSError:  # the buffer could not be written either: it is lost
            pass

    def hand_over(self) -> None:
        """Give the file up to another process that now writes it (profiler.background_log):
        hand everything to the OS, then close this process's handle without writing the
        summary. The log is closed here."""
        try:
            self._writer.flush()
        finally:
            self._closed = True
            self._add = _closed_add
            self._close_quietly()

    def hand_to_os(self) -> None:
        """Hand everything written so far to the OS and close, without the summary: the file
        reads as truncated, as after a SIGKILL (the process that fed it has died)."""
        if self._closed:
            return
        self.hand_over()

    def state(self, t_s: float, depth_m: float | None, depth_est_m: float,
              velocity_est_m_s: float, piston_mm: float | None, piston_est_mm: float,
              piston_ref_mm: float, voltage_v: float, target_depth_m: float | None,
              reference_depth_m: float | None, integrator_mm: float, state: str,
              segment: int | None, p_mm: float, i_mm: float, d_mm: float,
              saturated: bool) -> None:
        """Log one tick on /float/state (None or a non-finite float is written as null)."""
        self.ticks(((t_s, depth_m, depth_est_m, velocity_est_m_s, piston_mm, piston_est_mm,
                     piston_ref_mm, voltage_v, target_depth_m, reference_depth_m, integrator_mm,
                     state, segment, p_mm, i_mm, d_mm, saturated), None),)

    def truth(self, t_s: float, depth_m: float, velocity_m_s: float, piston_mm: float,
              neutral_piston_mm: float) -> None:
        """Log the simulated plant's true state on /sim/truth."""
        self.ticks((None, (t_s, depth_m, velocity_m_s, piston_mm, neutral_piston_mm)),)

    def ticks(self, *ticks: tuple[tuple | None, tuple | None]) -> None:
        """For each (state, truth): `state(*state)`, then `truth(*truth)`; either may be None.
        The per-tick path of a simulation in one call (profiler.background_log)."""
        st, tt = self._state_topic, self._truth_topic
        strings, text, put = self._strings, self._text, self._put
        for fields, truth in ticks:
            if fields is not None:
                (t_s, depth_m, depth_est_m, velocity_est_m_s, piston_mm, piston_est_mm,
                 piston_ref_mm, voltage_v, target_depth_m, reference_depth_m, integrator_mm, state,
                 segment, p_mm, i_mm, d_mm, saturated) = fields
                put(st.channel_id, t_s, text(
                    st, (t_s, depth_m, piston_mm, depth_est_m, velocity_est_m_s, piston_est_mm,
                         piston_ref_mm, voltage_v, target_depth_m, reference_depth_m,
                         integrator_mm, p_mm, i_mm, d_mm),
                    (strings.get(state) or self._string(state),
                     "null" if segment is None else "%d" % segment,
                     "true" if saturated else "false")).encode())
            if truth is not None:
                if not tt.channel_id:  # a float-time run on a simulated plant (run --hal sim)
                    self._register(tt)
                put(tt.channel_id, truth[0], text(tt, tuple(truth), ()).encode())

    def timing(self, t_s: float, period_s: float | None, jitter_s: float | None,
               compute_s: float, latency_s: float, missed: bool, missing: bool) -> None:
        """Log one tick's real-time timing on /float/timing (registered on first use)."""
        topic = self._timing_topic
        if not topic.channel_id:
            self._register(topic)
        text = self._text(topic, (t_s, period_s, jitter_s, compute_s, latency_s),
                          ("true" if missed else "false", "true" if missing else "false"))
        self._put(topic.channel_id, t_s, text.encode())

    def link(self, t_s: float, status: Any) -> None:
        """Log a hal.types.LinkStatus on /float/link (registered on first use)."""
        topic = self._link_topic
        if not topic.channel_id:
            self._register(topic)
        st = status
        text = self._text(topic, (t_s, st.frames_ok, st.frames_bad, st.frames_lost, st.frames_late,
                                  st.samples_missing, st.remote_bad, st.remote_ok, st.commands_sent,
                                  st.write_errors, st.device_resets, st.reconnects,
                                  st.watchdog_trips, st.device_status, st.loop_latency_s,
                                  st.temperature_c, st.frames_rejected, st.clock_jumps),
                          ("true" if st.connected else "false", "true" if st.failsafe else "false"))
        self._put(topic.channel_id, t_s, text.encode())

    def event(self, t_s: float, kind: str, from_state: str, to_state: str, reason: str,
              segment: int | None) -> None:
        """Log a transition or fault on /mission/event and hand it to the OS at once."""
        topic = self._event_topic
        text = self._text(topic, (t_s,), (self._string(kind), self._string(from_state),
                                          self._string(to_state), json.dumps(_as_text(reason)),
                                          "null" if segment is None else "%d" % segment))
        ns = self._put(topic.channel_id, t_s, text.encode())
        self._flush(ns)

    def attach(self, name: str, text: str | bytes, media_type: str = "application/yaml") -> None:
        """Embed a file (mission, configuration, calibration, plant) as an MCAP attachment."""
        self._check_open()
        data = text.encode() if isinstance(text, str) else bytes(text)
        # no wall clock in a simulated file, so that equal runs give equal bytes
        ns = self._now_ns()
        self._writer.add_attachment(name, media_type, data, ns)
        self._flush(self._last_flush_ns)

    def metadata(self, name: str, values: dict[str, str]) -> None:
        """Embed key-value metadata (e.g. name "run": seed, command line, version)."""
        self._check_open()
        self._writer.add_metadata(name, {str(k): str(v) for k, v in values.items()})
        self._flush(self._last_flush_ns)

    # -- the per-message path --------------------------------------------------------------

    def _text(self, topic: _Topic, numbers: tuple, rest: tuple) -> str:
        """The whole JSON object: the numbers, then the rest (texts for the tail's %s)."""
        try:
            # One C-level sum screens the whole tuple: None or a string raises TypeError, and
            # a NaN or infinity anywhere makes the sum non-finite (an overflowing sum of
            # finite values also lands here, harmlessly: the slow path is only slower).
            total = sum(numbers)
            if total - total == 0.0:
                return topic.fast % (numbers + rest)
        except (TypeError, OverflowError):
            pass
        return topic.slow % self._number_texts(topic, numbers) + topic.tail % rest

    @staticmethod
    def _number_texts(topic: _Topic, values: tuple) -> tuple[str, ...]:
        out = []
        for name, spec, x in zip(topic.number_names, topic.specs, values):
            if x is None:
                out.append("null")
                continue
            if isinstance(x, (str, bytes, bytearray)):
                raise TypeError(f"{topic.topic} {name}: expected a number or None, got {x!r}")
            try:
                v = float(x)
            except OverflowError:
                out.append("null")
                continue
            out.append(spec % v if v - v == 0.0 else "null")
        return tuple(out)

    def _string(self, s: object) -> str:
        text = self._strings.get(s)
        if text is None:
            text = json.dumps(_as_text(s))
            if len(self._strings) < _STRING_CACHE_SIZE:
                self._strings[s] = text
        return text

    def _put(self, channel_id: int, t_s: float, data: bytes) -> int:
        if self.simulated:
            ns = round(t_s * 1e9)
            if ns < 0:
                raise ValueError(f"t_s must be >= 0 in a simulated log, got {t_s!r}")
        else:
            ns = self._utc_minus_monotonic_ns + _monotonic_ns()
        # Flushing before the add keeps messages of one instant (a tick's state and truth)
        # in one chunk; what is in memory still spans less than a flush period.
        if ns - self._last_flush_ns >= self._flush_period_ns:
            self._flush(ns)
        self._add(channel_id, ns, data)
        return ns

    def _now_ns(self) -> int:
        """Log time now: 0 in simulation (no wall clock in the file), else UTC ns."""
        return 0 if self.simulated else self._utc_minus_monotonic_ns + _monotonic_ns()

    def _flush(self, ns: int) -> None:
        self._writer.flush()
        self._last_flush_ns = ns

    def _register(self, topic: _Topic) -> None:
        self._check_open()
        schema_id = self._writer.register_schema(topic.schema_name, "jsonschema", topic.schema)
        topic.channel_id = self._writer.register_channel(topic.topic, "json", schema_id)

    def _check_open(self) -> None:
        if self._closed:
            raise ValueError(f"{self.path}: the log is closed")


#: the calls an abandoned log takes without writing
WRITING_CALLS = ("state", "truth", "ticks", "timing", "link", "event", "attach", "metadata", "close")


def _ignore(*_: Any, **__: Any) -> None:
    return None


def _disable(log: Any) -> None:
    for name in WRITING_CALLS:
        setattr(log, name, _ignore)


def _closed_add(*_: Any) -> None:
    raise ValueError("the log is closed")


def _as_text(s: object) -> str:
    """A caller's string; None is "" and anything else its str(), so logging never fails."""
    if isinstance(s, str):
        return s
    return "" if s is None else str(s)


# -- reading ---------------------------------------------------------------------------------

@dataclass
class LogContents:
    """Everything `read_log` found in a log, per topic in file order."""

    path: str
    profile: str = ""
    messages: dict[str, list[dict]] = field(default_factory=dict)
    log_times_ns: dict[str, list[int]] = field(default_factory=dict)
    publish_times_ns: dict[str, list[int]] = field(default_factory=dict)
    schemas: dict[str, dict] = field(default_factory=dict)  # topic -> parsed jsonschema
    attachments: dict[str, str] = field(default_factory=dict)
    attachment_media_types: dict[str, str] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    message_count: int = 0  # complete messages read (before the cut, if truncated)
    truncated: bool = False  # the file ends before its footer (e.g. the writer was killed)
    error: str | None = None  # why reading stopped early

    def topic(self, name: str) -> list[dict]:
        """The decoded messages of one topic ([] if it has none)."""
        return self.messages.get(name, [])


#: the fields each record of our topics must have (the rest are checked when present):
#: what the contract names, so that logs written before a field was added still read
_REQUIRED = {
    FLOAT_STATE: {"t_s", "depth_m", "depth_est_m", "velocity_est_m_s", "piston_mm", "piston_est_mm",
                  "piston_ref_mm", "voltage_v", "target_depth_m", "reference_depth_m", "integrator_mm",
                  "state", "segment"},
    SIM_TRUTH: {"t_s", "depth_m", "velocity_m_s", "piston_mm", "neutral_piston_mm"},
    MISSION_EVENT: {"t_s", "kind"},
    FLOAT_TIMING: {"t_s"},
    FLOAT_LINK: {"t_s"},
}
#: numbers in a log beyond this magnitude are not values we write (a time, a depth, a count)
_MAX_LOGGED = 1e15


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:60] + "..."


def _kind_problem(kind: str, value: Any) -> str | None:
    """What is wrong with a logged value of this field kind, or None."""
    if value is None:
        return None if kind in ("nullable", "segment") else "null"
    if kind == "string":
        return None if isinstance(value, str) else "not a string"
    if kind == "bool":
        return None if isinstance(value, bool) else "not true or false"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return "not a number"
    if kind == "segment" and (not isinstance(value, int) or not 0 <= value < 1_000_000):
        return "not a segment index"
    if not (-_MAX_LOGGED <= value <= _MAX_LOGGED):  # also NaN, which compares false
        return "not a finite number of a sensible size"
    return None


def _check_records(out: LogContents) -> None:
    """InputError unless every record of our topics has our schema's fields, of their types,
    and t_s never goes back: a log from another program cannot crash the tools that read it."""
    tables = {FLOAT_STATE: _STATE_FIELDS, SIM_TRUTH: _TRUTH_FIELDS, MISSION_EVENT: _EVENT_FIELDS,
              FLOAT_TIMING: _TIMING_FIELDS, FLOAT_LINK: _LINK_FIELDS}
    for topic, table in tables.items():
        required = _REQUIRED[topic]
        kinds = [(f.name, f.kind) for f in table]
        last_t = -math.inf
        for i, msg in enumerate(out.messages.get(topic, ())):
            where = f"{topic}: record {i + 1}"
            if not isinstance(msg, dict):
                raise InputError(Problem(f"{where} is not a JSON object", out.path))
            for name, kind in kinds:
                if name not in msg:
                    if name in required:
                        raise InputError(Problem(f"{where}: {name}: no such field", out.path))
                    continue
                wrong = _kind_problem(kind, msg[name])
                if wrong:
                    raise InputError(Problem(f"{where}: {name} = {_short(msg[name])} is {wrong}", out.path))
            t = msg["t_s"]
            if t < last_t and topic in (FLOAT_STATE, SIM_TRUTH):
                raise InputError(Problem(f"{where}: t_s = {t!r} goes back in time (after {last_t!r})",
                                         out.path))
            last_t = t


def read_log(path: str | os.PathLike[str], check: bool = True) -> LogContents:
    """Read a log as a stream, so a truncated one gives every complete chunk before the cut.

    Messages on channels that are not JSON are counted but not decoded. Raises InputError
    if the file cannot be read or is not MCAP at all, or (with `check`) when a record of one
    of our topics does not follow its schema (the topic, the record and the field named): a
    null where a number belongs means a non-finite value was logged, which the tools that
    compute with the records cannot use either.
    """
    name = str(path)
    try:
        f = open(path, "rb")
    except OSError as e:
        raise InputError(Problem(f"cannot read the log: {e.strerror or e}", name)) from None
    with f:
        if f.read(len(_MAGIC)) != _MAGIC:
            raise InputError(Problem("not an MCAP file (it does not start with the MCAP magic)",
                                     name))
        f.seek(0)
        out = LogContents(name)
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        # StreamReader is what NonSeekingReader wraps; used directly it yields messages,
        # attachments and metadata in one pass (NonSeekingReader allows one query per file).
        records = StreamReader(f, validate_crcs=True).records
        complete = False
        try:
            for record in records:
                if isinstance(record, Message):
                    channel = channels.get(record.channel_id)
                    out.message_count += 1
                    if channel is None or channel.message_encoding != "json":
                        continue
                    try:
                        msg = json.loads(record.data)
                    except ValueError as e:
                        raise InputError(Problem(f"{channel.topic}: message {out.message_count} "
                                                 f"is not valid JSON: {e}", name)) from None
                    out.messages.setdefault(channel.topic, []).append(msg)
                    out.log_times_ns.setdefault(channel.topic, []).append(record.log_time)
                    out.publish_times_ns.setdefault(channel.topic, []).append(record.publish_time)
                elif isinstance(record, Channel):
                    channels[record.id] = record
                    schema = schemas.get(record.schema_id)
                    if schema is not None and schema.encoding == "jsonschema":
                        out.schemas[record.topic] = json.loads(schema.data)
                elif isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Attachment):
                    out.attachments[record.name] = record.data.decode("utf-8", errors="replace")
                    out.attachment_media_types[record.name] = record.media_type
                elif isinstance(record, Metadata):
                    out.metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Header):
                    out.profile = record.profile
                elif isinstance(record, Footer):
                    complete = True
        except InputError:
            raise
        except InvalidMagic as e:
            out.error = f"damaged after {out.message_count} messages: {e}"
        except Exception as e:  # noqa: BLE001 - a cut can surface as any decoding error
            out.error = (f"truncated after {out.message_count} messages: "
                         f"{type(e).__name__}: {e}")
        # the closing magic follows the footer: without it the file was cut
        out.truncated = not complete or out.error is not None
        if check:
            _check_records(out)
        return out
