"""The project's exceptions: one root, and the error of a bad input with its places.

They live in `common`, which every package may import, so that `profiler`, `hal` and `sim`
raise the same types; the boundary's own errors (a frame, a link) are hal.errors'.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["InputError", "Problem", "ProfilerError"]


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
