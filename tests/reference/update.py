"""The reference simulation: fly it, decode its log, compare; run as a script to rewrite the reference.

    python tests/reference/update.py

flies tests/reference/mission.yaml at seed 0 on the default plant, through `profiler simulate`
itself, and rewrites tests/reference/simulation.jsonl.gz from its log. tests/test_reference.py
flies the same and compares. The reference is what "behaviour unchanged" means: it is updated
only by a commit that changes behaviour on purpose, whose message says why (what changed in
the flight or the log, and that the change was meant), never to make the test pass.

The reference holds the log decoded, not its bytes (zstd, numpy and scipy differ between
machines in the last bits, and chunking is not behaviour): one JSON record per line, in the
file's order: the header, the channels with their schemas, the metadata, the attachments and
every message (topic, log and publish time, sequence, decoded payload). Read it with
`zcat tests/reference/simulation.jsonl.gz | less`; `git diff` shows it as text given
`git config diff.gzip.textconv "gzip -dc"` (.gitattributes names the driver).

Compared exactly: strings, integers, booleans and nulls; floats within 1e-9 (relative, and
absolute near zero), as the libraries' last bits may differ between machines.
"""
from __future__ import annotations

import gzip
import json
import math
import sys
import tempfile
from pathlib import Path
from typing import Any, Iterator

HERE = Path(__file__).resolve().parent
MISSION = HERE / "mission.yaml"
REFERENCE = HERE / "simulation.jsonl.gz"
SEED = 0
TOLERANCE = 1e-9

# Fields that legitimately differ between machines and checkouts, left out of the records:
# (metadata record name, key). The package version is stamped into the run's metadata; it
# changes with a release, not with behaviour. Nothing else in a simulated log depends on the
# machine: its times are simulated (log_time = t_s), it names no host and no path of ours.
IGNORED_METADATA = {("run", "profiler")}


def simulate(log_path: Path) -> int:
    """Fly the reference mission as `profiler simulate MISSION --seed 0 --log LOG --quiet`."""
    from profiler.cli import main

    return main(["simulate", str(MISSION), "--seed", str(SEED), "--log", str(log_path), "--quiet"])


def decode(log_path: Path) -> list[dict[str, Any]]:
    """Every record of an MCAP log as plain JSON-able dicts, in the file's order."""
    from mcap.reader import make_reader

    out: list[dict[str, Any]] = []
    with open(log_path, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        out.append({"record": "header", "profile": header.profile, "library": header.library})
        summary = reader.get_summary()
        assert summary is not None, f"{log_path}: no summary (the log was not closed)"
        for channel in sorted(summary.channels.values(), key=lambda c: c.topic):
            schema = summary.schemas[channel.schema_id]
            out.append({"record": "channel", "topic": channel.topic, "message_encoding": channel.message_encoding,
                        "metadata": dict(channel.metadata), "schema_name": schema.name,
                        "schema_encoding": schema.encoding, "schema": json.loads(schema.data)})
        for meta in reader.iter_metadata():
            values = {k: v for k, v in meta.metadata.items() if (meta.name, k) not in IGNORED_METADATA}
            out.append({"record": "metadata", "name": meta.name, "metadata": values})
        for att in reader.iter_attachments():
            out.append({"record": "attachment", "name": att.name, "media_type": att.media_type,
                        "log_time": att.log_time, "create_time": att.create_time,
                        "text": att.data.decode("utf-8")})
        for _, channel, message in reader.iter_messages(log_time_order=False):
            out.append({"record": "message", "topic": channel.topic, "log_time": message.log_time,
                        "publish_time": message.publish_time, "sequence": message.sequence,
                        "message": json.loads(message.data)})
    return out


def fly_and_decode() -> list[dict[str, Any]]:
    with tempfile.TemporaryDirectory(prefix="profiler-reference-") as tmp:
        log = Path(tmp) / "reference.mcap"
        status = simulate(log)
        if status != 0:
            raise SystemExit(f"the reference simulation exited {status}, not 0")
        return decode(log)


def load(path: Path = REFERENCE) -> list[dict[str, Any]]:
    with gzip.open(path, "rt", encoding="utf-8") as f:
        return [json.loads(line) for line in f]


def write(records: list[dict[str, Any]], path: Path = REFERENCE) -> None:
    text = "".join(json.dumps(r, ensure_ascii=False) + "\n" for r in records)
    # mtime 0 and no file name in the gzip header: the same records give the same file here
    with open(path, "wb") as raw, gzip.GzipFile(fileobj=raw, mode="wb", mtime=0, filename="",
                                                compresslevel=9) as f:
        f.write(text.encode("utf-8"))


def _where(record: dict[str, Any]) -> str:
    if record.get("record") == "message":
        return f"message {record.get('topic')} at log_time {record.get('log_time')}"
    return f"{record.get('record')} {record.get('topic') or record.get('name') or ''}".rstrip()


def _scalar_difference(path: str, expected: Any, actual: Any) -> str | None:
    if isinstance(expected, bool) or isinstance(actual, bool) or expected is None or actual is None:
        return None if expected is actual else f"{path}: expected {expected!r}, got {actual!r}"
    if isinstance(expected, (int, float)) and isinstance(actual, (int, float)):
        # An integral float is written without a point and reads back as an int, so a value
        # is only held to exactness when it is an integer on both sides.
        if isinstance(expected, int) and isinstance(actual, int):
            return None if expected == actual else f"{path}: expected {expected}, got {actual}"
        if math.isclose(expected, actual, rel_tol=TOLERANCE, abs_tol=TOLERANCE):
            return None
        return f"{path}: expected {expected!r}, got {actual!r} (difference {actual - expected:.3g})"
    if type(expected) is not type(actual) or expected != actual:
        return f"{path}: expected {expected!r}, got {actual!r}"
    return None


def _differences(path: str, expected: Any, actual: Any) -> Iterator[str]:
    if isinstance(expected, dict) and isinstance(actual, dict):
        for key in sorted(set(expected) | set(actual)):
            if key not in actual:
                yield f"{path}.{key}: missing (expected {expected[key]!r})"
            elif key not in expected:
                yield f"{path}.{key}: unexpected {actual[key]!r}"
            else:
                yield from _differences(f"{path}.{key}", expected[key], actual[key])
    elif isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            yield f"{path}: {len(actual)} items, expected {len(expected)}"
        for i, (e, a) in enumerate(zip(expected, actual)):
            yield from _differences(f"{path}[{i}]", e, a)
    else:
        line = _scalar_difference(path, expected, actual)
        if line is not None:
            yield line


def differences(expected: list[dict[str, Any]], actual: list[dict[str, Any]], limit: int = 20) -> list[str]:
    """What differs, record by record, at most `limit` lines (and a count of the rest)."""
    out: list[str] = []
    total = 0
    if len(expected) != len(actual):
        out.append(f"{len(actual)} records, the reference has {len(expected)}")
    for i, (e, a) in enumerate(zip(expected, actual)):
        for line in _differences(f"record {i} ({_where(e)})", e, a):
            total += 1
            if len(out) < limit:
                out.append(line)
    if total > limit:
        out.append(f"... {total - limit} more differences")
    return out


def main() -> int:
    records = fly_and_decode()
    write(records)
    messages = sum(1 for r in records if r["record"] == "message")
    print(f"wrote {REFERENCE.relative_to(HERE.parents[1])}: {len(records)} records, {messages} messages; "
          "commit it with a message that says why the behaviour changed")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(HERE.parents[1]))  # the repository, when profiler is not installed
    sys.exit(main())
