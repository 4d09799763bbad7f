"""What every benchmark's results carry and how its table is written: the commit the code was
at, the machine's speed at the time, and benchmarks/results/<name>.md beside <name>.json.

A run records `stamp()` in its JSON; its Markdown (`document`) is rendered from the JSON alone,
so `python benchmarks/<name>.py --table` writes the same page again from the committed results
without running anything. Results written before the stamp existed say so instead of a commit.
"""
from __future__ import annotations

import json
import math
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the code a benchmark measures; a change here (not in benchmarks/results/, which the
#: benchmarks themselves rewrite) marks the commit "+dirty"
CODE = ("profiler", "hal", "sim", "common", "benchmarks")
NOT_RECORDED = "not recorded (the results predate the stamp)"
REFERENCE_LOOP = "10 million Python additions; about 0.3-0.5 s on this machine"


def commit() -> str:
    """`git rev-parse --short HEAD`, with "+dirty" when tracked files of CODE have uncommitted
    changes; "unknown" outside a git checkout."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True,
                              check=True).stdout.strip()
    try:
        head = git("rev-parse", "--short", "HEAD")
        changed = git("status", "--porcelain", "--untracked-files=no", "--", *CODE,
                      ":(exclude)benchmarks/results")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if changed else "")


def reference_loop_s() -> float:
    """The machine's speed at the time: 10 million additions in a Python loop, fastest of 3, s
    (about 0.5 s on a quiet core of this machine; twice that when its host is busy)."""
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        total = 0
        for i in range(10_000_000):
            total += i
        best = min(best, time.perf_counter() - t0)
    return round(best, 3)


def stamp() -> dict:
    """{"commit", "reference_loop_s"}: what a run records in its JSON, taken before it starts."""
    return {"commit": commit(), "reference_loop_s": reference_loop_s()}


def _short(commit_id: str) -> str:
    """A full 40-digit hash (as the first stamped results recorded) to 10 digits."""
    head, plus, rest = commit_id.partition("+")
    return (head[:10] if len(head) == 40 else head) + plus + rest


def stamp_line(results: dict) -> str:
    """"commit X, reference loop Y s (...)" from the results, honest about what they lack."""
    c = results.get("commit")
    ref = results.get("reference_loop_s")
    if isinstance(ref, list):  # before and after the runs (benchmarks/speed.py)
        loop = f"reference loop {ref[0]} s before the runs, {ref[-1]} s after"
    elif ref is not None:
        loop = f"reference loop {ref} s"
    else:
        loop = "reference loop not recorded"
    return f"commit {_short(c) if c else NOT_RECORDED}, {loop} ({REFERENCE_LOOP})."


def document(title: str, results: dict, *parts: str) -> str:
    """<name>.md: the title, the command, the stamp line, then the parts (Markdown, in order)."""
    lines = [f"# {title}", "", f"`{results['command']}`", "", stamp_line(results)]
    for part in parts:
        lines += ["", part.rstrip("\n")]
    return "\n".join(lines) + "\n"


def write_table(json_path: Path, text: str) -> Path:
    """Write the Markdown beside the JSON (<name>.json -> <name>.md); returns its path."""
    md = json_path.with_suffix(".md")
    md.write_text(text, encoding="utf-8")
    return md


def read_results(json_path: Path) -> dict:
    """The committed results, to render their table again (`--table`)."""
    return json.loads(json_path.read_text(encoding="utf-8"))
