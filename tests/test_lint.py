"""Lint as tests: ruff (pyflakes and pycodestyle over the code, the tests and the benchmarks,
with the rules and the line length of pyproject.toml's [tool.ruff]), and the comments' rule:
a comment or docstring says what a thing is or why, not which issue asked for it nor how fast
the code ran (measured figures go in docs/speed.md, with the command that measures them)."""
import ast
import io
import re
import shutil
import subprocess
import sys
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHECKED = ("profiler", "hal", "sim", "tests", "benchmarks")
WORDED = ("profiler", "hal", "sim", "common", "benchmarks", "tests")  # and docs/generate.py

# "issue" and a number, anywhere in a file: the tracker's numbers mean nothing to a reader.
ISSUE = re.compile(r"\bissues?\s*#?\s*\d", re.IGNORECASE)
# A measured speed of the code in a comment or docstring. Units alone ("µs", "UTC ns") and the
# protocol's and the physics' durations ("every 20 ms", "10 ms slots", "u32 ms", "(5 ms) of AVR
# time", a frame's time at a baud rate) are not timings of the code; a figure in µs or ns is,
# as is a cost, a saving or a duration of something the code does in ms.
_FIGURE = r"(?:~\s*|about\s+|around\s+|only\s+|under\s+|over\s+)?\d+(?:\.\d+)?"
TIMING = re.compile(
    r"\d(?:\.\d+)?\s*(?:µs|μs|us|ns)\b"
    r"|\b(?:\d+|tens|hundreds|a\s+few)\s+(?:of\s+)?(?:micro|nano)seconds\b"
    rf"|\b(?:costs?|spends?|saves?|takes?)\s+{_FIGURE}\s*ms\b(?!\s+at\s+[\d,]+\s*baud)"
    r"|\d(?:\.\d+)?\s*ms\s+(?:per|a|each|of)\s+(?:the\s+|a\s+)?(?:tick|message|chunk|call|record|run|python|cpu)"
    r"|\d(?:\.\d+)?\s*(?:x|times|%)\s+(?:faster|slower)\b",
    re.IGNORECASE)


def test_ruff_finds_nothing():
    if shutil.which("ruff") is None and subprocess.run([sys.executable, "-m", "ruff", "--version"],
                                                       capture_output=True).returncode != 0:
        pytest.skip("ruff is not installed (pip install -e '.[test]')")
    r = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", *CHECKED], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def _worded() -> list[Path]:
    return [p for top in WORDED for p in sorted((ROOT / top).rglob("*.py")) if "__pycache__" not in p.parts
            ] + [ROOT / "docs" / "generate.py"]


def _prose(source: str) -> list[tuple[int, str]]:
    """(line, text) of every comment and docstring (a string that is a statement of its own)."""
    out = [(t.start[0], t.string) for t in tokenize.generate_tokens(io.StringIO(source).readline)
           if t.type == tokenize.COMMENT]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            out += [(node.lineno + i, line) for i, line in enumerate(node.value.value.splitlines())]
    return out


def findings(path: Path) -> list[str]:
    """What the comments' rule finds in one file: "path:line: text" each."""
    source = path.read_text(encoding="utf-8")
    found = [(n, line) for n, line in enumerate(source.splitlines(), 1) if ISSUE.search(line)]
    found += [(n, text) for n, text in _prose(source) if TIMING.search(text)]
    return [f"{path}:{n}: {text.strip()}" for n, text in sorted(set(found))]


def test_comments_cite_no_issue_and_no_timing():
    found = [f for p in _worded() for f in findings(p)]
    assert not found, ("say what or why instead: no issue numbers; measured speeds go in docs/speed.md\n"
                       + "\n".join(found))


ISSUE_WORD = "issue"  # spelt apart, so that this file has none of what it looks for


@pytest.mark.parametrize("text", [
    f"# {ISSUE_WORD} 13's targets", f'"""The campaign ({ISSUE_WORD.title()} #14, scope 6)."""',
    "# reused: saves ~15 µs/chunk", '"""mcap\'s Writer spends about 3 µs of Python per message."""',
    "x = 1  # about 0.6 µs of the 11 µs a simulated tick takes", "# 500 ns a call",
    "# its predict costs tens of microseconds", "# the LP takes about 30 ms", "# costs 2 ms",
    "# 1.5 ms per tick in the writer", "# 3x faster than mcap's", "# 18 % slower",
])
def test_the_rule_finds(tmp_path, text):
    path = tmp_path / "bad.py"
    path.write_text(f'"""A module."""\n{text}\n', encoding="utf-8")
    assert findings(path)


@pytest.mark.parametrize("text", [
    "# device -> host, every 20 ms: a sample", "# the device clock (10 ms slots from boot), ms",
    "# the board's clock (u32 ms) is unwrapped", '"""one line each way per `step_s` (5 ms) of AVR time"""',
    '"""UART both ways (a 32-byte frame takes 2.8 ms at 115200 baud)"""',
    "# MOTOR answered to receiving that MOTOR, µs; 0xFFFF unknown", '"""else UTC ns."""',
    '"""Best-of-repeats mean time of one 20 ms plant step, µs."""', "# log_time is t_s in nanoseconds",
    "# the watchdog time in force, ms", "# it ran on faster than real time",
    "x = 'about 3 µs per message'  # in a string the code uses, not a comment",
])
def test_the_rule_passes(tmp_path, text):
    path = tmp_path / "good.py"
    path.write_text(f'"""A module."""\n{text}\n', encoding="utf-8")
    assert not findings(path)
