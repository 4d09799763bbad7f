"""One CSV file per topic of a run log (`profiler export LOG.mcap --csv DIR`).

Columns: `log_time_ns`, then the topic's fields in schema order (any field a message has
beyond its schema follows). A null is an empty cell, a boolean `true`/`false`, a number the
shortest text that reads back as the same double (repr), so a CSV round-trips the log.
"""
from __future__ import annotations

import csv
import os
from pathlib import Path

from common.errors import InputError, Problem
from profiler.log import LogContents

__all__ = ["csv_name", "write_csv"]


def csv_name(topic: str) -> str:
    """/float/state -> float_state.csv"""
    return topic.strip("/").replace("/", "_") + ".csv"


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def write_csv(contents: LogContents, directory: str | os.PathLike[str]) -> list[tuple[str, Path, int]]:
    """Write every topic that has messages; returns (topic, file, rows) for each."""
    directory = Path(directory)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(Problem(f"cannot create the folder: {e.strerror or e}", str(directory))) from None
    written = []
    for topic, messages in contents.messages.items():
        columns = list(contents.schemas.get(topic, {}).get("properties", {}))
        seen = set(columns)
        for m in messages:
            for key in m:
                if key not in seen:
                    seen.add(key)
                    columns.append(key)
        path = directory / csv_name(topic)
        times = contents.log_times_ns.get(topic, [])
        try:
            with open(path, "w", newline="", encoding="utf-8") as f:
                w = csv.writer(f, lineterminator="\n")
                w.writerow(["log_time_ns", *columns])
                for ns, m in zip(times, messages):
                    w.writerow([ns, *(_cell(m.get(c)) for c in columns)])
        except OSError as e:
            raise InputError(Problem(f"cannot write: {e.strerror or e}", str(path))) from None
        written.append((topic, path, len(messages)))
    return written
