"""Reading a log (profiler.log.reader): any cut reads back the complete chunks before it, a file that
is not MCAP or is missing is an InputError, and records are checked against their topic's fields."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from common.errors import InputError
from profiler.log.mcap_file import McapFile
from profiler.log.reader import read_log
from profiler.log.topics import FLOAT_STATE, MISSION_EVENT, SIM_TRUTH, STATE, schema
from profiler.log.writer import RunLog


def test_any_cut_reads_back_the_complete_chunks_before_it(sim_log: Path, tmp_path: Path):
    data = sim_log.read_bytes()
    full = read_log(sim_log)
    cut_path = tmp_path / "cut.mcap"
    previous = 0
    for cut in range(8, len(data), max(1, len(data) // 97)):
        cut_path.write_bytes(data[:cut])
        contents = read_log(cut_path)
        assert contents.truncated and contents.error
        assert previous <= contents.message_count <= full.message_count
        assert contents.topic(FLOAT_STATE) == full.topic(FLOAT_STATE)[:len(contents.topic(FLOAT_STATE))]
        previous = contents.message_count
    assert previous > full.message_count // 2


@pytest.mark.parametrize("content", [b"", b"name: not a log\n", b"\x89MCAP1\r\n" + b"\0" * 40])
def test_a_file_that_is_not_mcap_is_an_input_error(tmp_path: Path, content: bytes):
    path = tmp_path / "mission.yaml"
    path.write_bytes(content)
    with pytest.raises(InputError, match="mission.yaml.*not an MCAP file"):
        read_log(path)


def test_a_missing_log_is_an_input_error(tmp_path: Path):
    with pytest.raises(InputError, match="missing.mcap"):
        read_log(tmp_path / "missing.mcap")
    with pytest.raises(InputError, match="nowhere"):
        RunLog(tmp_path / "nowhere" / "run.mcap", simulated=True)


def _written(path: Path, state: dict) -> Path:
    """A log of one /float/state record, with the topic's schema, written by hand."""
    with path.open("wb") as f:
        mcap = McapFile(f, "profiler")
        channel = mcap.register_channel(STATE.topic, "json", mcap.register_schema(
            STATE.title, "jsonschema", schema(STATE.title, STATE.description, STATE.fields)))
        mcap.add_message(channel, 0, json.dumps(state).encode())
        mcap.finish()
    return path


def test_a_complete_log_reads_back_whole(sim_log: Path):
    contents = read_log(sim_log)
    assert not contents.truncated and contents.error is None
    states = contents.topic(FLOAT_STATE)
    assert len(states) == 200 and len(contents.log_times_ns[FLOAT_STATE]) == 200
    assert contents.message_count == len(states) + len(contents.topic(SIM_TRUTH)) + len(contents.topic(MISSION_EVENT))
    assert contents.metadata["run"]["seed"] == "7" and "mission.yaml" in contents.attachments
    assert contents.topic("/no/such/topic") == []


def test_a_record_that_breaks_its_topics_fields_is_refused_unless_unchecked(sim_log: Path, tmp_path: Path):
    good = read_log(sim_log).topic(FLOAT_STATE)[0]
    assert read_log(_written(tmp_path / "good.mcap", good)).topic(FLOAT_STATE) == [good]
    bad = _written(tmp_path / "bad.mcap", {**good, "depth_m": "deep"})
    with pytest.raises(InputError, match=r"/float/state.*depth_m"):
        read_log(bad)
    assert read_log(bad, check=False).topic(FLOAT_STATE)[0]["depth_m"] == "deep"
    missing = {k: v for k, v in good.items() if k != "voltage_v"}
    with pytest.raises(InputError, match="voltage_v"):
        read_log(_written(tmp_path / "missing.mcap", missing))
