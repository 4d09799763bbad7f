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
    code = ("import sys, profiler.cli, profiler.runner, profiler.brain, profiler.log; "
            "assert not any(m == 'sim' or m.startswith('sim.') for m in sys.modules), "
            "[m for m in sys.modules if m.startswith('sim')]")
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)


# The compatibility re-exports left from the moves (common.yamlfile, common.params and
# common.model_params, common.errors, hal.serial_params), and the files that still import
# them from the old place: the modules being rewritten as this was written. The test fails
# on a new user, and on a listed one that no longer needs them (remove it; once a module has
# no user left, delete it or its re-exports).
SHIMS: dict[str, frozenset[str] | None] = {  # the old module, the names it only re-exports (None: all)
    "profiler.yamlfile": None,
    "hal.params": None,
    "hal.errors": frozenset({"InputError", "Problem", "ProfilerError"}),
    "hal.serial_hal": frozenset({"SerialParams", "STANDARD_GRAVITY_M_S2", "counts_from_piston_mm",
                                 "depth_from_pressure", "duty_from_voltage", "piston_mm_from_counts",
                                 "voltage_from_duty"}),
}
KNOWN_SHIM_USERS: dict[str, set[str]] = {
    "profiler.yamlfile": {"profiler/config.py", "benchmarks/campaign.py", "benchmarks/safety.py"},
    "hal.params": {"profiler/config.py", "profiler/control.py", "profiler/learning.py", "profiler/tracking.py",
                   "benchmarks/campaign.py"},
    "hal.errors": {"profiler/config.py", "profiler/runner.py"},
    "hal.serial_hal": {"profiler/config.py"},
}


def _shim_users() -> dict[str, set[str]]:
    import ast

    users: dict[str, set[str]] = {shim: set() for shim in SHIMS}
    for top in ("profiler", "hal", "sim", "common", "tests", "benchmarks"):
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
                    names = SHIMS.get(module, frozenset())
                    if module in SHIMS and (names is None or what in names or what == "*"):
                        users[module].add(name)
    return users


def test_the_compatibility_re_exports_have_only_their_known_users():
    users = _shim_users()
    new = {shim: sorted(u - KNOWN_SHIM_USERS[shim]) for shim, u in users.items() if u - KNOWN_SHIM_USERS[shim]}
    gone = {shim: sorted(KNOWN_SHIM_USERS[shim] - u) for shim, u in users.items() if KNOWN_SHIM_USERS[shim] - u}
    assert not new, f"import these from where they live now (common, hal.serial_params), not from: {new}"
    assert not gone, f"no longer importing the old place: remove from KNOWN_SHIM_USERS: {gone}"
