"""The log's MCAP writer (profiler.log.mcap_file), read back with mcap's own readers: schemas,
channels, messages in order with their times, attachments, metadata, chunks and a summary; a
flushed file read as a stream has every message before the flush."""
from __future__ import annotations

import io

from mcap.reader import NonSeekingReader, make_reader

from profiler.log.mcap_file import MAGIC, McapFile


def _file(n: int) -> tuple[io.BytesIO, McapFile]:
    out = io.BytesIO()
    mcap = McapFile(out, "test-profile")
    a = mcap.register_channel("/a", "json", mcap.register_schema("A", "jsonschema", b"{}"))
    b = mcap.register_channel("/b", "json", mcap.register_schema("B", "jsonschema", b"{}"))
    for k in range(n):
        mcap.add_message(a if k % 3 else b, 1000 * k, b'{"k": %d}' % k)
    return out, mcap


def test_what_is_written_is_what_mcap_reads():
    out, mcap = _file(30_000)  # more than one chunk
    mcap.add_attachment("m.yaml", "application/yaml", b"name: m\n", 5)
    mcap.add_metadata("run", {"seed": "3"})
    mcap.finish()
    data = out.getvalue()
    assert data.startswith(MAGIC) and data.endswith(MAGIC)
    reader = make_reader(io.BytesIO(data))
    assert reader.get_header().profile == "test-profile"
    summary = reader.get_summary()
    assert len(summary.chunk_indexes) > 1
    assert summary.statistics.message_count == 30_000
    assert summary.statistics.channel_message_counts == {1: 20_000, 2: 10_000}
    messages = [(c.topic, m.log_time, m.publish_time, m.data) for _, c, m in reader.iter_messages(log_time_order=False)]
    assert messages[:3] == [("/b", 0, 0, b'{"k": 0}'), ("/a", 1000, 1000, b'{"k": 1}'), ("/a", 2000, 2000, b'{"k": 2}')]
    assert [t for t, *_ in messages].count("/b") == 10_000
    (attachment,) = reader.iter_attachments()
    assert (attachment.name, attachment.data, attachment.log_time) == ("m.yaml", b"name: m\n", 5)
    (metadata,) = reader.iter_metadata()
    assert (metadata.name, metadata.metadata) == ("run", {"seed": "3"})


def test_a_flushed_file_streams_every_message_before_the_flush():
    out, mcap = _file(10)
    mcap.flush()
    cut = out.getvalue()  # no footer yet: as a writer killed after its flush leaves it
    seen = []
    try:
        for _, channel, message in NonSeekingReader(io.BytesIO(cut)).iter_messages(log_time_order=False):
            seen.append((channel.topic, message.log_time))
    except Exception:  # noqa: BLE001 - the stream ends without its footer
        pass
    assert seen == [("/b" if k % 3 == 0 else "/a", 1000 * k) for k in range(10)]
