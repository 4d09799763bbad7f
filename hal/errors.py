"""The project's exceptions: one root, subclasses that carry their data.

They live in `hal`, the bottom layer, so that `profiler` and `sim` raise the same types.
"""
from __future__ import annotations

from dataclasses import dataclass


class ProfilerError(Exception):
    """Root of every error the project raises on purpose."""


@dataclass(frozen=True)
class Problem:
    """One thing wrong with an input file, where it is known (1-based line and column)."""

    message: str
    file: str | None = None
    line: int | None = None
    column: int | None = None

    def __str__(self) -> str:
        where = [str(p) for p in (self.file, self.line, self.column) if p is not None]
        return ":".join(where) + ": " + self.message if where else self.message


class InputError(ProfilerError):
    """Bad input from a user: a file, an option, a value. Exit status 2, no traceback."""

    def __init__(self, problems: list[Problem] | Problem | str):
        if isinstance(problems, str):
            problems = [Problem(problems)]
        elif isinstance(problems, Problem):
            problems = [problems]
        self.problems: list[Problem] = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


class HalError(ProfilerError):
    """The hardware boundary failed: a link that cannot be opened or is lost."""


class FrameError(HalError):
    """A frame on the serial link that is not valid: reason is one of cobs, short, crc,
    version, type, length, overlong. Decoders count these; they never reach the brain."""

    def __init__(self, reason: str, payload: bytes = b"", detail: str = ""):
        self.reason = reason
        self.payload = payload
        self.detail = detail
        super().__init__(f"bad frame ({reason}{': ' + detail if detail else ''})")


class LinkError(HalError):
    """The serial link to the Arduino cannot be opened or set up: nothing was started."""

    def __init__(self, port: str, message: str):
        self.port = port
        super().__init__(f"{port}: {message}")


class LinkLost(LinkError):
    """The link went away mid-run and did not come back within reconnect_timeout_s. The
    firmware's own watchdog drives the float to full buoyancy; surfacing is not confirmed."""

    def __init__(self, port: str, message: str, silent_s: float):
        self.silent_s = silent_s
        super().__init__(port, message)
