"""The import rule of docs/design.md#architecture, checked by import-linter's contracts in pyproject.toml."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_import_contracts_are_kept():
    exe = shutil.which("lint-imports")
    if exe is None:
        pytest.skip("import-linter is not installed (pip install -e '.[test]')")
    r = subprocess.run([exe, "--config", str(ROOT / "pyproject.toml")], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "0 broken" in r.stdout


def test_the_brain_loads_without_the_simulator():
    code = ("import sys, profiler.cli, profiler.flight.runner, profiler.brain, profiler.log; "
            "assert not any(m == 'sim' or m.startswith('sim.') for m in sys.modules), "
            "[m for m in sys.modules if m.startswith('sim')]")
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)


# Where things lived before they moved to common (yamlfile, params, model_params, errors) and
# to hal.serial_params. The old modules are gone; hal.errors and hal.serial_hal still import
# some of the moved names for their own use, which must not be imported from there.
MOVED: dict[str, frozenset[str] | None] = {  # the old module, the names that moved (None: all of it)
    "profiler.yamlfile": None,
    "hal.params": None,
    "hal.errors": frozenset({"InputError", "Problem", "ProfilerError"}),
    "hal.serial_hal": frozenset({"SerialParams", "STANDARD_GRAVITY_M_S2", "counts_from_piston_mm",
                                 "depth_from_pressure", "duty_from_voltage", "piston_mm_from_counts",
                                 "voltage_from_duty"}),
}
# The flat modules and packages of profiler before it was split into its layers
# (docs/design.md#architecture), and where each went; a package's submodules went with it.
LAYOUT: dict[str, str] = {
    **{f"profiler.{m}": f"profiler.brain.{m}" for m in (
        "config", "control", "estimation", "executive", "experiment", "learning", "link", "mission",
        "model", "records", "supervisor", "tracking", "trajectory")},
    **{f"profiler.{m}": f"profiler.flight.{m}" for m in ("live", "metrics", "runner", "status", "timing")},
    **{f"profiler.{m}": f"profiler.tools.{m}" for m in (
        "bench", "calibration", "export", "identify", "plot", "preflight", "replay", "report", "sweep")},
    "profiler.identify_plot": "profiler.tools.identify.plot",
    "profiler.sink": "profiler.log.sink",
    "profiler.outfile": "common.outfile",
}
MOVED |= dict.fromkeys(LAYOUT)


def _old_place(module: str) -> str | None:
    """The entry of MOVED that `module` is, or is a submodule of."""
    while module:
        if module in MOVED:
            return module
        module = module.rpartition(".")[0]
    return None


def _old_place_users() -> dict[str, set[str]]:
    import ast

    users: dict[str, set[str]] = {old: set() for old in MOVED}
    for top in ("profiler", "hal", "sim", "common", "tests", "benchmarks", "docs"):
        for path in sorted((ROOT / top).rglob("*.py")):
            name = str(path.relative_to(ROOT))
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.ImportFrom) and node.module:
                    imported = {(node.module, a.name) for a in node.names}
                    imported |= {(f"{node.module}.{a.name}", "*") for a in node.names}  # from profiler import yamlfile
                elif isinstance(node, ast.Import):
                    imported = {(a.name, "*") for a in node.names}
                else:
                    continue
                for module, what in imported:
                    old = _old_place(module)
                    if old is None:
                        continue
                    names = MOVED[old]
                    if names is None or (old == module and what in names):
                        users[old].add(name)
    return users


def test_nothing_imports_from_where_things_used_to_live():
    users = {f"{old} (now {LAYOUT.get(old, 'common, hal.serial_params')})": sorted(u)
             for old, u in _old_place_users().items() if u}
    assert not users, f"import these from where they live now, not from: {users}"
    back = [old for old, names in MOVED.items() if names is None
            and any((ROOT / (old.replace(".", "/") + tail)).exists() for tail in (".py", "/__init__.py"))]
    assert not back, f"the old modules are back: {back}"


def test_no_module_imports_itself_through_others():
    """No cycle in the import graph of the four packages (a module's imports, direct or not,
    never lead back to it), counting the imports made for type checking and inside functions."""
    import grimp

    graph = grimp.build_graph("profiler", "hal", "sim", "common")
    cycles = {}
    for module in sorted(graph.modules):
        for imported in graph.find_modules_directly_imported_by(module):
            back = graph.find_shortest_chain(importer=imported, imported=module)
            if back:
                cycles.setdefault(frozenset(back), (module,) + back)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles.values())
