"""Reading a run log back: `read_log`, also of a truncated file (every complete chunk before
the cut), with every record of our topics checked against its field table, so that a log from
another program cannot crash the tools that read it.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import IO, Any

from mcap.exceptions import InvalidMagic
from mcap.records import Attachment, Channel, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from common.errors import InputError, Problem
from profiler.log.mcap_file import MAGIC
from profiler.log.topics import FLOAT_STATE, REQUIRED, SIM_TRUTH, TOPICS

__all__ = ["LogContents", "read_log"]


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


#: numbers in a log beyond this magnitude are not values we write (a time, a depth, a count)
_MAX_LOGGED = 1e15


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:60] + "..."


def _kind_problem(kind: str, nullable: bool, value: Any) -> str | None:
    """What is wrong with a logged value of this field kind, or None."""
    if value is None:
        return None if nullable else "null"
    if kind == "string":
        return None if isinstance(value, str) else "not a string"
    if kind == "bool":
        return None if isinstance(value, bool) else "not true or false"
    if kind == "object":
        return None if isinstance(value, dict) else "not a JSON object"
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
    for spec in TOPICS:
        topic = spec.topic
        required = REQUIRED[topic]
        kinds = [(f.name, f.kind, f.nullable) for f in spec.fields]
        last_t = -math.inf
        for i, msg in enumerate(out.messages.get(topic, ())):
            where = f"{topic}: record {i + 1}"
            if not isinstance(msg, dict):
                raise InputError(Problem(f"{where} is not a JSON object", out.path))
            for name, kind, nullable in kinds:
                if name not in msg:
                    if name in required:
                        raise InputError(Problem(f"{where}: {name}: no such field", out.path))
                    continue
                wrong = _kind_problem(kind, nullable, msg[name])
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
        if f.read(len(MAGIC)) != MAGIC:
            raise InputError(Problem("not an MCAP file (it does not start with the MCAP magic)",
                                     name))
        f.seek(0)
        out = LogContents(name)
        complete = False
        try:
            complete = _read_records(f, out)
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


def _read_records(f: IO[bytes], out: LogContents) -> bool:
    """Every record of `f` into `out`, in one pass; True once the footer was read.

    StreamReader is what NonSeekingReader wraps; used directly it yields messages,
    attachments and metadata in one pass (NonSeekingReader allows one query per file).
    """
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    complete = False
    for record in StreamReader(f, validate_crcs=True).records:
        if isinstance(record, Message):
            _add_message(out, channels.get(record.channel_id), record)
        elif isinstance(record, Channel):
            channels[record.id] = record
            schema = schemas.get(record.schema_id)
            if schema is not None and schema.encoding == "jsonschema":
                out.schemas[record.topic] = json.loads(schema.data)
        elif isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Footer):
            complete = True
        else:
            _add_other(out, record)
    return complete


def _add_message(out: LogContents, channel: Channel | None, record: Message) -> None:
    """Count the message; decode it if its channel is JSON."""
    out.message_count += 1
    if channel is None or channel.message_encoding != "json":
        return
    try:
        msg = json.loads(record.data)
    except ValueError as e:
        raise InputError(Problem(f"{channel.topic}: message {out.message_count} "
                                 f"is not valid JSON: {e}", out.path)) from None
    out.messages.setdefault(channel.topic, []).append(msg)
    out.log_times_ns.setdefault(channel.topic, []).append(record.log_time)
    out.publish_times_ns.setdefault(channel.topic, []).append(record.publish_time)


def _add_other(out: LogContents, record: Any) -> None:
    """An attachment, metadata or the header into `out`; any other record is MCAP's own."""
    if isinstance(record, Attachment):
        out.attachments[record.name] = record.data.decode("utf-8", errors="replace")
        out.attachment_media_types[record.name] = record.media_type
    elif isinstance(record, Metadata):
        out.metadata[record.name] = dict(record.metadata)
    elif isinstance(record, Header):
        out.profile = record.profile
