"""The code's shape, checked as a test: no module of the four packages, the benchmarks or the
tests over 500 lines, no function over cyclomatic complexity 20 (radon's measure), without
exceptions other than the ones listed below, and README.md the front door, not the manual (at
most 20,000 characters)."""
from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHECKED = ("profiler", "hal", "sim", "common", "benchmarks", "tests")  # the four packages, the scripts, the tests
MAX_LINES = 500
MAX_COMPLEXITY = 20
MAX_README_CHARS = 20_000

# Functions still over MAX_COMPLEXITY, with their complexity when this list was last measured:
# all of them in modules being rewritten as this was written, to be split there. The test fails
# when one grows, and when one is at MAX_COMPLEXITY or under (remove it from the list then);
# nothing else may be over.
KNOWN_OVER: dict[str, int] = {
}


def _modules() -> list[Path]:
    return [p for top in CHECKED for p in sorted((ROOT / top).rglob("*.py"))
            if "__pycache__" not in p.parts]


def _dotted(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _complexities() -> Iterator[tuple[str, int]]:
    """(module.qualified.name, complexity) of every function and method, closures included."""
    from radon.complexity import cc_visit
    from radon.visitors import Function

    def walk(blocks, prefix: str) -> Iterator[tuple[str, int]]:
        for block in blocks:
            if isinstance(block, Function):  # radon lists methods as functions, and classes too
                name = f"{prefix}.{block.fullname}"
                yield name, block.complexity
                yield from walk(block.closures, name)

    for path in _modules():
        yield from walk(cc_visit(path.read_text(encoding="utf-8")), _dotted(path))


def test_no_module_is_over_500_lines():
    long = {str(p.relative_to(ROOT)): n for p in _modules()
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines (split them by job): {long}"


def test_no_function_is_over_complexity_20():
    pytest.importorskip("radon", reason="radon is not installed (pip install -e '.[test]')")
    measured = dict(_complexities())
    over = {name: c for name, c in measured.items() if c > MAX_COMPLEXITY}
    new = {name: c for name, c in over.items() if name not in KNOWN_OVER}
    grew = {name: (KNOWN_OVER[name], c) for name, c in over.items() if name in KNOWN_OVER and c > KNOWN_OVER[name]}
    fixed = sorted(name for name in KNOWN_OVER if measured.get(name, 0) <= MAX_COMPLEXITY)
    problems = []
    if new:
        problems.append(f"over complexity {MAX_COMPLEXITY} (split them into named steps): {new}")
    if grew:
        problems.append(f"more complex than KNOWN_OVER says (listed, now): {grew}")
    if fixed:
        problems.append(f"at complexity {MAX_COMPLEXITY} or under, or gone: remove from KNOWN_OVER: {fixed}")
    assert not problems, "\n".join(problems)


def test_readme_is_the_front_door():
    chars = len((ROOT / "README.md").read_text(encoding="utf-8"))
    assert chars <= MAX_README_CHARS, f"README.md has {chars} characters, more than {MAX_README_CHARS}: move to docs/"
