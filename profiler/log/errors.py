"""The log's one error: a log that cannot be written (a full disk, a file-size limit).

A write that fails raises LogError; the caller decides what a lost log means
(profiler.flight.runner: abort and surface) and `abandon()`s the log.
"""
from __future__ import annotations

from common.errors import ProfilerError

__all__ = ["LogError", "os_cause"]


class LogError(ProfilerError):
    """The log cannot be written; `path` is the log, `cause` what went wrong there."""

    def __init__(self, path: str, cause: str):
        self.path = path
        self.cause = cause
        super().__init__(f"{path}: the log writer failed: {cause}")

    def __reduce__(self) -> tuple:  # it may cross from a writer process to the loop's
        return (LogError, (self.path, self.cause))


def os_cause(e: OSError) -> str:
    """An OSError in a few words, for a LogError's cause."""
    return f"OSError: [Errno {e.errno}] {e.strerror}" if e.errno else f"OSError: {e}"
