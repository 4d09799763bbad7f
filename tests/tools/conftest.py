"""The fixtures of the tools' tests: one simulated run through the command line, its log read by
the report's, the plot's, the export's and the replay's tests."""
from __future__ import annotations

import io
import sys
from pathlib import Path

import pytest

from profiler.cli import main

MISSION = """\
name: looks
limits: {max_depth_m: 4.5}
segments:
  - dive: {depth_m: 1.0, timeout_s: 300}
  - hold: {duration_s: 20}
  - profile: {to_depth_m: 1.5, speed_m_s: 0.05}
  - surface: {timeout_s: 300}
"""


PLANT = """\
faults:
  - {kind: depth_dropout, at_s: 20, duration_s: 0.1}
  - {kind: link_silence, at_s: 30, duration_s: 0.1}
"""


@pytest.fixture(scope="session")
def run(tmp_path_factory) -> tuple[Path, str]:
    """One simulated run through the CLI: its log and what simulate printed."""
    d = tmp_path_factory.mktemp("run")
    (d / "m.yaml").write_text(MISSION)
    (d / "p.yaml").write_text(PLANT)
    log = d / "run.mcap"
    out = io.StringIO()
    old, sys.stdout = sys.stdout, out
    try:
        code = main(["simulate", str(d / "m.yaml"), "--plant", str(d / "p.yaml"),
                     "--seed", "4", "--log", str(log)])
    finally:
        sys.stdout = old
    assert code in (0, 3), out.getvalue()
    return log, out.getvalue()
