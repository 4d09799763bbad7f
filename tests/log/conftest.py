"""The fixtures of the log's tests."""
from __future__ import annotations

from pathlib import Path

import pytest

from tests.log.test_writer import write_sim


@pytest.fixture
def sim_log(tmp_path: Path) -> Path:
    path = tmp_path / "run.mcap"
    write_sim(path)
    return path
