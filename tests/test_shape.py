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


# -- tests that line up with modules (tests/README.md) ------------------------------------------

MIRRORED = ("profiler", "hal", "sim", "common")  # the packages whose modules tests/ mirrors
# Modules with nothing to test on their own, and the test file that covers them.
COVERED_ELSEWHERE: dict[str, str] = {
    "common/errors.py": "tests/common/test_yamlfile.py: the exceptions and their places, raised by every loader",
    "hal/errors.py": "tests/hal/test_wire.py: FrameError; tests/hal/test_serial_hal.py: LinkError",
    "profiler/log/errors.py": "tests/log/test_background.py, tests/test_storage.py: the LogError a failed log raises",
    "profiler/brain/supervisor/fault.py": "tests/brain/supervisor/test_reports.py: the Fault record detectors return",
    "sim/state.py": "tests/sim/test_plant.py: the PlantState record and its contact names",
}


def _code_modules() -> list[str]:
    return sorted(str(p.relative_to(ROOT)) for top in MIRRORED for p in (ROOT / top).rglob("*.py")
                  if "__pycache__" not in p.parts and p.name not in ("__init__.py", "__main__.py"))


def _test_file(module: str) -> Path:
    path = Path(module)
    return ROOT / "tests" / path.parent.relative_to(path.parts[0]) / f"test_{path.name}" \
        if path.parts[0] == "profiler" else ROOT / "tests" / path.parent / f"test_{path.name}"


def _imports(test_file: Path, module: str) -> bool:
    """Whether test_file imports `module` (a/b/c.py) itself: `import a.b.c`, `from a.b.c import
    ...` or `from a.b import c`."""
    import ast

    dotted = module[:-3].replace("/", ".")
    package, _, name = dotted.rpartition(".")
    for node in ast.walk(ast.parse(test_file.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import) and any(a.name == dotted for a in node.names):
            return True
        if isinstance(node, ast.ImportFrom) and node.level == 0 and (
                node.module == dotted or (node.module == package and any(a.name == name for a in node.names))):
            return True
    return False


def test_every_module_has_its_test_file():
    missing, not_importing = [], []
    for module in _code_modules():
        if module in COVERED_ELSEWHERE:
            continue
        test_file = _test_file(module)
        if not test_file.is_file():
            missing.append(f"{module}: {test_file.relative_to(ROOT)}")
        elif not _imports(test_file, module):
            not_importing.append(f"{test_file.relative_to(ROOT)} does not import {module}")
    modules = set(_code_modules())
    stale = sorted(set(COVERED_ELSEWHERE) - modules)
    problems = [*missing, *not_importing]
    if stale:
        problems.append(f"listed here but no longer modules: {stale}")
    assert not problems, "every module has tests/<its package path>/test_<module>.py (tests/README.md):\n" + \
        "\n".join(problems)


def test_every_test_file_in_a_package_folder_is_named_after_a_module():
    modules = {str(_test_file(m).relative_to(ROOT)) for m in _code_modules()}
    orphans = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "tests").rglob("test_*.py")
                     if p.parent != ROOT / "tests" and str(p.relative_to(ROOT)) not in modules)
    assert not orphans, ("test files under tests/<package>/ are named after a module that exists "
                         f"(a module renamed or removed leaves them behind): {orphans}")
