"""Behaviour unchanged: the reference simulation's log, decoded, is the committed reference.

tests/reference/update.py flies tests/reference/mission.yaml at seed 0 on the default plant
through `profiler simulate`, decodes every record of the MCAP log it writes and compares it
with tests/reference/simulation.jsonl.gz: strings and integers exactly, floats within 1e-9.
When this fails, either the change was not meant (fix the code) or it was: then rerun
`python tests/reference/update.py` and commit the new reference with a message that says why.
"""
import importlib.util
from pathlib import Path

from profiler.brain.config import FloatConfig
from profiler.brain.mission import KINDS, load_mission

_SPEC = importlib.util.spec_from_file_location(
    "reference_update", Path(__file__).resolve().parent / "reference" / "update.py")
reference = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(reference)


def test_the_reference_mission_uses_every_segment_kind():
    mission = load_mission(reference.MISSION, FloatConfig())
    assert {s.kind for s in mission.segments} == set(KINDS)


def test_the_reference_simulation_is_unchanged(tmp_path):
    log = tmp_path / "reference.mcap"
    assert reference.simulate(log) == 0
    actual = reference.decode(log)
    expected = reference.load()
    assert sum(r["record"] == "message" for r in expected) > 1000
    problems = reference.differences(expected, actual)
    assert not problems, ("the reference simulation changed (tests/reference/update.py rewrites the "
                          "reference, in a commit that says why):\n" + "\n".join(problems))
