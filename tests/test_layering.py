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
