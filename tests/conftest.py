"""The fixtures the test files share (plain helper functions are in tests/helpers.py)."""
from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers import SHORT_MISSION, write


@pytest.fixture(scope="session")
def short_log(tmp_path_factory) -> Path:
    """The log of SHORT_MISSION flown by `profiler simulate` at seed 1, for the tests of the
    commands and tools that read a log (read it, never write beside it)."""
    from profiler.cli import main

    folder = tmp_path_factory.mktemp("short")
    log = folder / "short.mcap"
    assert main(["simulate", str(write(folder, "short.yaml", SHORT_MISSION)), "--seed", "1", "--log", str(log),
                 "--quiet"]) == 0
    return log
