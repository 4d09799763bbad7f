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


@pytest.fixture(scope="session")
def default_logs(tmp_path_factory) -> tuple[Path, Path]:
    """The two ready missions on the paper's identified plant, default noise, seed 0 (the
    logs of the identification's, the experiments' and `profiler identify`'s tests)."""
    from tests.tools.identify.test_identification import ACTUATOR_MISSION, BODY_MISSION, simulate

    tmp = tmp_path_factory.mktemp("experiments")
    a, b = tmp / "actuator.mcap", tmp / "body.mcap"
    assert simulate(ACTUATOR_MISSION, a) == 0
    assert simulate(BODY_MISSION, b) == 0
    return a, b


@pytest.fixture(scope="session")
def default_fit(default_logs):
    """The identification of default_logs."""
    from tests.tools.identify.test_identification import fit

    return fit(*default_logs)
