"""The run log: one MCAP file per run, JSON messages with jsonschema schemas.

As mcap's own package, in small modules:

- `topics`     the topics, their records' field tables and the JSON schemas built from them
- `writer`     `RunLog`, which writes a log (`check_log_path` first, before anything moves)
- `mcap_file`  the small MCAP writer under RunLog
- `reader`     `read_log` and `LogContents`, also for a truncated file
- `background` `BackgroundLog`: a RunLog's calls carried out by a child process
- `errors`     `LogError`: a log that cannot be written
- `sink`       the `Sink` protocol every taker of a flight's records keeps, `NullSink`, `Tee`

Everything a caller needs is importable from `profiler.log` itself.
"""
from __future__ import annotations

import sys
import types
from typing import Any

from mcap.opcode import Opcode as Opcode  # tests compare our chunk head with mcap's

from profiler.log import writer as _writer
from profiler.log.background import BackgroundLog, open_log
from profiler.log.errors import LogError
from profiler.log.mcap_file import _ZSTD_CHUNK_HEAD as _ZSTD_CHUNK_HEAD
from profiler.log.reader import LogContents, read_log
from profiler.log.topics import (
    EVENT_FIELDS,
    FLOAT_LINK,
    FLOAT_STATE,
    FLOAT_TIMING,
    LINK_FIELDS,
    MISSION_EVENT,
    SIM_TRUTH,
    STATE_FIELDS,
    TIMING_FIELDS,
    TRUTH_FIELDS,
    schema,
)
from profiler.log.writer import WRITING_CALLS, RunLog, check_log_path, disable

__all__ = ["FLOAT_LINK", "FLOAT_STATE", "FLOAT_TIMING", "MISSION_EVENT", "SIM_TRUTH",
           "BackgroundLog", "LogContents", "LogError", "RunLog", "WRITING_CALLS",
           "check_log_path", "open_log", "read_log"]

# The names profiler.log had as one module, for the code and tests that use them.
_disable = disable
_schema = schema
_STATE_FIELDS, _TRUTH_FIELDS, _EVENT_FIELDS = STATE_FIELDS, TRUTH_FIELDS, EVENT_FIELDS
_TIMING_FIELDS, _LINK_FIELDS = TIMING_FIELDS, LINK_FIELDS
_CLOCKS = ("_wall_ns", "_monotonic_ns")
_wall_ns = _writer._wall_ns
_monotonic_ns = _writer._monotonic_ns


class _Package(types.ModuleType):
    """profiler.log, whose clocks are the writer's: a test that substitutes
    `profiler.log._wall_ns` or `_monotonic_ns` substitutes the clock RunLog reads."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _CLOCKS:
            setattr(_writer, name, value)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
