"""A small chunked MCAP writer (https://mcap.dev/spec) for the log's per-message path.

mcap's own Writer does more Python work per message than the log needs (docs/speed.md); here
a message costs one struct.pack, and every other record is written with mcap's own record
classes.
"""
from __future__ import annotations

import struct
import zlib
from itertools import chain
from typing import IO, Any

import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from profiler.log.errors import LogError, os_cause

__all__ = ["MAGIC", "McapFile"]

MAGIC = b"\x89MCAP0\r\n"
_LIBRARY = "profiler.log"  # no version: a simulated file must not change with our version
# Flushing bounds a chunk long before this; the cap only matters for a huge flush period.
_CHUNK_SIZE_BYTES = 256 * 1024
_ZSTD_LEVEL = 3
_MESSAGE_HEAD = struct.Struct("<BQHIQQ").pack  # opcode, length, channel, sequence, 2 times
_MESSAGE = int(Opcode.MESSAGE)  # a plain int: an IntEnum member costs a lookup per message
_MESSAGE_INDEX_HEAD = struct.Struct("<BQHI").pack  # opcode, length, channel, entries' bytes
# A chunk record up to its data: opcode, length, start and end times, uncompressed size and
# CRC, the compression as a prefixed string, the data's length (mcap.records.Chunk.write's
# fields, packed at once; the tests compare the bytes with mcap's).
_ZSTD_CHUNK_HEAD = struct.Struct("<BQQQQII4sQ").pack


class McapFile:
    """A minimal chunked MCAP writer (https://mcap.dev/spec) tuned for the per-message path.

    mcap's Writer does more Python work per message than the log needs (a dataclass,
    statistics, index bookkeeping, six struct calls), and a simulated tick writes two topics'
    messages (docs/speed.md). Here a message costs one struct.pack and two list appends;
    every other record is written with mcap's own record classes, and the tests read the
    files back with mcap's readers.
    Schemas and channels go in the data section at registration, before any message uses
    them, so a stream reader of a cut file always has them.
    """

    def __init__(self, file: IO[bytes], profile: str, name: str = ""):
        self._file = file
        self._name = name
        self._offset = 0  # bytes handed to `file` so far
        self._builder = RecordBuilder()
        # reused: making a compressor costs more than compressing a small chunk
        self._zstd = zstandard.ZstdCompressor(level=_ZSTD_LEVEL)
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
        self._write(MAGIC)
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
            raise LogError(self._name, os_cause(e)) from None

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
        self._write(MAGIC)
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
            raise LogError(self._name, os_cause(e)) from None
        self._offset += len(data)
