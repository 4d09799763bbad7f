"""The run log (profiler.log): MCAP structure, JSON content, determinism and crash safety."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import NonSeekingReader, make_reader

import profiler.log as log_module
from hal.types import Truth
from profiler.log.reader import read_log
from profiler.log.topics import FLOAT_STATE, MISSION_EVENT, SIM_TRUTH
from profiler.log.writer import RunLog
from profiler.brain.records import MissionEvent, Tick
from tests.helpers import CHECK_LOG
from tests.helpers import ROOT as REPO

TICK_S = 0.02  # 50 Hz

STATE_FIELDS = ["t_s", "depth_m", "depth_est_m", "velocity_est_m_s", "piston_mm",
                "piston_est_mm", "piston_ref_mm", "voltage_v", "target_depth_m",
                "reference_depth_m", "integrator_mm", "state", "segment", "p_mm", "i_mm",
                "d_mm", "saturated"]
TRUTH_FIELDS = ["t_s", "depth_m", "velocity_m_s", "piston_mm", "neutral_piston_mm"]
EVENT_FIELDS = ["t_s", "kind", "from_state", "to_state", "reason", "segment", "trial"]
MISSION_YAML = "name: pool-step\nsegments:\n  - {hold: 1.0, duration_s: 60}\n"


def state_args(k: int) -> dict:
    """Deterministic full-precision values for tick k (sin/cos: no random module)."""
    t_s = k * TICK_S
    return dict(t_s=t_s, depth_m=1.0 + 0.3 * math.sin(0.1 * k) + 1e-3 * math.sin(7.3 * k),
                depth_est_m=1.0 + 0.3 * math.sin(0.1 * k), velocity_est_m_s=0.03 * math.cos(0.1 * k),
                piston_mm=1.83 + math.sin(0.05 * k), piston_est_mm=1.83 + math.sin(0.05 * k) / 3,
                piston_ref_mm=2.0 + math.cos(0.05 * k) / 7, voltage_v=12.0 * math.sin(0.2 * k),
                target_depth_m=1.5, reference_depth_m=1.0 + k / 300,
                integrator_mm=1.8 + k / 7000, state="hold", segment=0,
                p_mm=math.sin(k) / 3, d_mm=-math.sin(k) / 11, saturated=k % 10 == 0)


def tick(k: int, **changes) -> Tick:
    """Tick k's record (state_args), with `changes`."""
    return Tick(**{**state_args(k), **changes})


def logged_state(k: int) -> dict:
    """What /float/state logs of tick k: its fields, and i_mm (its integrator)."""
    args = state_args(k)
    return {**args, "i_mm": args["integrator_mm"]}


def truth_args(k: int) -> dict:
    return dict(t_s=k * TICK_S, depth_m=1.0 + 0.3 * math.sin(0.1 * k),
                velocity_m_s=0.03 * math.cos(0.1 * k), piston_mm=1.83 + math.sin(0.05 * k) / 3,
                neutral_piston_mm=1.83 + k / 1e5)


def truth(k: int) -> Truth:
    return Truth(**truth_args(k))


def event(*fields) -> MissionEvent:
    return MissionEvent(*fields)


def write_sim(path: Path, ticks: int = 200, **kwargs) -> None:
    """A short simulated run: attachments, metadata, two topics every tick, two events."""
    with RunLog(path, simulated=True, **kwargs) as log:
        log.metadata("run", {"seed": "7", "command": "profiler simulate m.yaml", "profiler": "0.1.0"})
        log.attach("mission.yaml", MISSION_YAML)
        log.attach("plant.yaml", "body: {}\n")
        log.event(event(0.0, "start", "", "descend", "mission started", None))
        for k in range(ticks):
            log.tick(tick(k), truth(k))
            if k == ticks // 2:
                log.event(event(k * TICK_S, "transition", "descend", "hold", "reached 1.5 m", 0))


def strict_json(data: bytes) -> dict:
    """json.loads that refuses NaN/Infinity, which Python's json would otherwise accept."""
    def refuse(name: str) -> None:
        raise ValueError(f"not JSON: {name}")
    return json.loads(data, parse_constant=refuse)


# -- structure, read back with mcap's own readers ------------------------------------------

def test_seeking_reader_sees_topics_schemas_and_times(sim_log: Path):
    with open(sim_log, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(topics) == {FLOAT_STATE, SIM_TRUTH, MISSION_EVENT}
        for channel in topics.values():
            assert channel.message_encoding == "json"
            schema = summary.schemas[channel.schema_id]
            assert schema.encoding == "jsonschema"
            doc = json.loads(schema.data)
            assert doc["type"] == "object"
            for prop in doc["properties"].values():
                assert prop["type"] and prop["description"]
        expected = {FLOAT_STATE: STATE_FIELDS, SIM_TRUTH: TRUTH_FIELDS, MISSION_EVENT: EVENT_FIELDS}
        for topic, fields in expected.items():
            doc = json.loads(summary.schemas[topics[topic].schema_id].data)
            assert set(doc["properties"]) == set(fields) == set(doc["required"])
        assert summary.statistics.message_count == 200 + 200 + 2
        assert summary.statistics.channel_message_counts[topics[FLOAT_STATE].id] == 200

        counts: dict[str, int] = {}
        for _, channel, message in reader.iter_messages(log_time_order=True):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            msg = strict_json(message.data)
            assert message.log_time == round(msg["t_s"] * 1e9)
            assert message.publish_time == message.log_time
        assert counts == {FLOAT_STATE: 200, SIM_TRUTH: 200, MISSION_EVENT: 2}
        assert {a.name for a in reader.iter_attachments()} == {"mission.yaml", "plant.yaml"}
        assert {m.name for m in reader.iter_metadata()} >= {"run"}


def test_non_seeking_reader_reads_every_message_in_order(sim_log: Path):
    with open(sim_log, "rb") as f:
        messages = list(NonSeekingReader(f, validate_crcs=True).iter_messages(log_time_order=False))
    states = [strict_json(m.data) for _, c, m in messages if c.topic == FLOAT_STATE]
    assert [s["t_s"] for s in states] == [k * TICK_S for k in range(200)]
    for topic in (FLOAT_STATE, SIM_TRUTH):
        times = [m.log_time for _, c, m in messages if c.topic == topic]
        assert times == sorted(times)


def test_fields_and_types(sim_log: Path):
    contents = read_log(sim_log)
    assert not contents.truncated and contents.error is None
    state = contents.topic(FLOAT_STATE)[3]
    assert set(state) == set(STATE_FIELDS)
    for key in STATE_FIELDS:
        if key == "state":
            assert state[key] == "hold"
        elif key == "segment":
            assert state[key] == 0 and type(state[key]) is int
        elif key == "saturated":
            assert state[key] is False
        else:
            assert isinstance(state[key], (int, float)) and not isinstance(state[key], bool), key
    truth = contents.topic(SIM_TRUTH)[3]
    assert set(truth) == set(TRUTH_FIELDS)
    assert all(isinstance(v, float) for v in truth.values())
    start, transition = contents.topic(MISSION_EVENT)
    assert set(start) == set(EVENT_FIELDS)
    assert start == {"t_s": 0.0, "kind": "start", "from_state": "", "to_state": "descend",
                     "reason": "mission started", "segment": None, "trial": None}
    assert transition["segment"] == 0 and transition["to_state"] == "hold"
    assert contents.topic(FLOAT_STATE)[0]["saturated"] is True
    assert set(contents.schemas) == {FLOAT_STATE, SIM_TRUTH, MISSION_EVENT}


def test_replay_inputs_round_trip_exactly_and_the_rest_to_12_digits(sim_log: Path):
    states = read_log(sim_log).topic(FLOAT_STATE)
    for k, logged in enumerate(states):
        given = state_args(k)
        for key in ("t_s", "depth_m", "piston_mm"):  # what a replay feeds the brain
            assert logged[key] == given[key], key
        for key in ("depth_est_m", "velocity_est_m_s", "voltage_v", "integrator_mm", "p_mm"):
            assert logged[key] == pytest.approx(given[key], rel=1e-11, abs=1e-300), key


def test_float_digits_none_round_trips_everything(tmp_path: Path):
    path = tmp_path / "exact.mcap"
    write_sim(path, ticks=20, float_digits=None)
    contents = read_log(path)
    for k, logged in enumerate(contents.topic(FLOAT_STATE)):
        assert logged == logged_state(k)
    for k, logged in enumerate(contents.topic(SIM_TRUTH)):
        assert logged == truth_args(k)


def test_none_nan_and_infinity_are_null(tmp_path: Path):
    path = tmp_path / "nulls.mcap"
    with RunLog(path, simulated=True) as log:
        args = state_args(1)
        args.update(depth_m=None, piston_mm=math.nan, target_depth_m=None,
                    reference_depth_m=math.inf, d_mm=-math.inf, segment=None)
        log.tick(Tick(**args), Truth(0.02, math.nan, None, 1.0, math.inf))
        log.event(event(0.02, "fault", "hold", "abort", "depth reading is NaN", None))
    with open(path, "rb") as f:
        raw = [m.data for _, _, m in NonSeekingReader(f).iter_messages(log_time_order=False)]
    state, truth, _ = (strict_json(d) for d in raw)  # strict: NaN/Infinity would raise here
    assert b"NaN" not in raw[0] + raw[1] and b"Infinity" not in raw[0] + raw[1]
    for key in ("depth_m", "piston_mm", "target_depth_m", "reference_depth_m", "d_mm", "segment"):
        assert state[key] is None, key
    assert state["depth_est_m"] == pytest.approx(args["depth_est_m"])
    assert truth == {"t_s": 0.02, "depth_m": None, "velocity_m_s": None, "piston_mm": 1.0,
                     "neutral_piston_mm": None}


def test_a_tick_before_the_first_readings_is_logged_and_read_back(tmp_path: Path):
    # A serial run whose first sample has neither reading (the board not ready, a frame lost):
    # the brain has no estimate yet, the log says null, and its own reader takes the file.
    path = tmp_path / "first.mcap"
    with RunLog(path, simulated=False) as log:
        log.tick(tick(0, depth_m=None, piston_mm=None, depth_est_m=None, velocity_est_m_s=None,
                      piston_est_mm=None))
        log.tick(tick(1))
    state = read_log(path).topic(FLOAT_STATE)
    assert [state[0][key] for key in ("depth_est_m", "velocity_est_m_s", "piston_est_mm")] == [None] * 3
    assert state[1]["depth_est_m"] == pytest.approx(state_args(1)["depth_est_m"])


@pytest.mark.parametrize("float_digits", [None, 12])
def test_odd_inputs_still_give_valid_json(tmp_path: Path, float_digits: int | None):
    np = pytest.importorskip("numpy")
    path = tmp_path / "odd.mcap"
    odd_strings = ['say "hi"', "back\\slash", "new\nline", "ünïcödé ✓", "", "nan", "inf"]
    with RunLog(path, simulated=True, float_digits=float_digits) as log:
        for i, s in enumerate(odd_strings):
            args = state_args(i)
            args.update(depth_m=np.float64(1.25), piston_mm=3, depth_est_m=True,
                        velocity_est_m_s=-0.0, piston_est_mm=1e300, piston_ref_mm=1e-300,
                        voltage_v=np.float32(2.5), target_depth_m=10**400, state=s,
                        segment=np.int64(2), saturated=np.bool_(True), integrator_mm=2 ** 60)
            log.tick(Tick(**args))
            log.event(event(i * TICK_S, s, s, s, s, i))
    contents = read_log(path, check=False)  # the values are odd on purpose: no schema check
    states, events = contents.topic(FLOAT_STATE), contents.topic(MISSION_EVENT)
    assert [s["state"] for s in states] == odd_strings
    assert [e["reason"] for e in events] == odd_strings
    first = states[0]
    assert first["depth_m"] == 1.25 and first["piston_mm"] == 3.0 and first["depth_est_m"] == 1
    assert first["velocity_est_m_s"] == 0.0 and first["piston_est_mm"] == 1e300
    assert first["piston_ref_mm"] == 1e-300 and first["voltage_v"] == 2.5
    assert first["target_depth_m"] is None  # too large for a float: not finite
    assert first["segment"] == 2 and first["saturated"] is True
    assert first["integrator_mm"] == pytest.approx(2.0 ** 60)


def test_a_string_in_a_number_field_is_a_type_error(tmp_path: Path):
    with RunLog(tmp_path / "bad.mcap", simulated=True) as log:
        args = state_args(0)
        args["voltage_v"] = "12"
        with pytest.raises(TypeError, match="voltage_v"):
            log.tick(Tick(**args))


def test_messages_match_their_jsonschema(sim_log: Path):
    jsonschema = pytest.importorskip("jsonschema")
    contents = read_log(sim_log)
    for topic, messages in contents.messages.items():
        for msg in messages[:50]:
            jsonschema.validate(msg, contents.schemas[topic])


def test_check_log_accepts_the_file(sim_log: Path):
    if not CHECK_LOG.is_file():
        pytest.skip(f"the log checker is not at {CHECK_LOG} (shared/ beside the repo)")
    result = subprocess.run([sys.executable, str(CHECK_LOG), str(sim_log), "--sim"],
                            capture_output=True, text=True, timeout=60, check=False)
    assert result.returncode == 0, result.stdout + result.stderr


# -- time, determinism -------------------------------------------------------------------

def test_equal_simulations_give_byte_identical_files_without_the_wall_clock(tmp_path: Path,
                                                                            monkeypatch):
    def no_wall_clock() -> int:
        raise AssertionError("a simulated log read the wall clock")
    monkeypatch.setattr(log_module, "_wall_ns", no_wall_clock)
    monkeypatch.setattr(log_module, "_monotonic_ns", no_wall_clock)
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    write_sim(a)
    write_sim(b)
    assert a.read_bytes() == b.read_bytes()
    with open(a, "rb") as f:
        for attachment in make_reader(f).iter_attachments():
            assert attachment.log_time == 0 and attachment.create_time == 0


UTC_AT_OPEN_NS = 1_700_000_000_000_000_000


def fake_clocks(monkeypatch) -> list[int]:
    """A UTC clock that reads UTC_AT_OPEN_NS once, and a monotonic clock the test advances."""
    monotonic = [5_000_000_000]
    utc = iter([UTC_AT_OPEN_NS])
    monkeypatch.setattr(log_module, "_wall_ns", lambda: next(utc))
    monkeypatch.setattr(log_module, "_monotonic_ns", lambda: monotonic[0])
    return monotonic


def test_float_log_uses_utc_for_log_and_publish_time(tmp_path: Path, monkeypatch):
    monotonic = fake_clocks(monkeypatch)
    path = tmp_path / "float.mcap"
    with RunLog(path, simulated=False) as log:
        log.attach("float.yaml", "gains: {}\n")
        for k in range(10):
            monotonic[0] += 20_000_000
            log.tick(tick(k))
    with open(path, "rb") as f:
        reader = make_reader(f)
        times = [(m.log_time, m.publish_time) for _, _, m in reader.iter_messages()]
        attachment, = reader.iter_attachments()
    assert times == [(UTC_AT_OPEN_NS + 20_000_000 * (k + 1),) * 2 for k in range(10)]
    assert attachment.log_time == attachment.create_time == UTC_AT_OPEN_NS
    assert SIM_TRUTH not in read_log(path).messages


def test_truth_on_a_float_time_log_registers_its_channel(tmp_path: Path):
    path = tmp_path / "hal-sim.mcap"
    with RunLog(path, simulated=False) as log:  # profiler run --hal sim: real time, sim plant
        log.tick(tick(0), truth(0))
    assert read_log(path).topic(SIM_TRUTH) == [truth_args(0)]


# -- crash safety ------------------------------------------------------------------------

def test_flushes_every_flush_period_of_log_time_and_at_events(tmp_path: Path):
    path = tmp_path / "open.mcap"
    with RunLog(path, simulated=True, flush_period_s=0.5) as log:
        log.attach("mission.yaml", MISSION_YAML)
        for k in range(40):  # 0.00 .. 0.78 s: one flush, before the message at 0.5 s
            log.tick(tick(k))
        seen = read_log(path)  # what a kill now would leave
        assert seen.truncated and seen.attachments == {"mission.yaml": MISSION_YAML}
        assert [s["t_s"] for s in seen.topic(FLOAT_STATE)] == [k * TICK_S for k in range(25)]
        log.event(event(0.79, "fault", "hold", "abort", "test", 0))
        seen = read_log(path)
        assert len(seen.topic(FLOAT_STATE)) == 40 and len(seen.topic(MISSION_EVENT)) == 1
    assert not read_log(path).truncated


def test_float_time_log_flushes_on_wall_time(tmp_path: Path, monkeypatch):
    monotonic = fake_clocks(monkeypatch)
    path = tmp_path / "float.mcap"
    with RunLog(path, simulated=False, flush_period_s=0.5) as log:
        for _ in range(24):  # up to 0.48 s after opening: nothing flushed yet
            monotonic[0] += 20_000_000
            log.tick(tick(0))
        assert read_log(path).message_count == 0
        monotonic[0] += 20_000_000  # 0.5 s after opening: the 24 go to the OS
        log.tick(tick(0))
        assert read_log(path).message_count == 24


SIGKILL_SCRIPT = """
import importlib, math, os, signal, sys
module, name = sys.argv[3].split(":")
log = getattr(importlib.import_module(module), name)(sys.argv[1], simulated=True)
log.metadata("run", {"seed": "3"})
log.attach("mission.yaml", "name: killed\\n")
from hal.types import Truth
from profiler.brain.records import Tick
for k in range(int(sys.argv[2])):
    t = k * 0.02
    log.tick(Tick(t_s=t, depth_m=1.0 + math.sin(k), piston_mm=1.8, depth_est_m=1.0, velocity_est_m_s=0.0,
                  piston_est_mm=1.8, piston_ref_mm=2.0, voltage_v=3.0, target_depth_m=1.5,
                  reference_depth_m=1.2, integrator_mm=1.8, p_mm=0.1, d_mm=0.3, state="hold", segment=0,
                  saturated=False),
             Truth(t, 1.0, 0.0, 1.8, 1.83))
os.kill(os.getpid(), signal.SIGKILL)
"""


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs POSIX SIGKILL")
@pytest.mark.parametrize("writer, ticks, lost_s", [
    # to 4.32 s at 50 Hz: the last flush was before 4.0 s; at most a flush period is lost
    ("profiler.log:RunLog", 4 * 50 + 17, 0.5 + TICK_S),
    # to 7.64 s: the loop hands over once a second (profiler.log.background); the writer
    # inherits the script's stdout, so run() returns once it too has finished
    pytest.param("profiler.log:BackgroundLog", 7 * 50 + 33, 1.0,
                 marks=pytest.mark.skipif("fork" not in __import__("multiprocessing").get_all_start_methods(),
                                          reason="needs fork")),
])
def test_sigkill_loses_at_most_the_last_second(tmp_path: Path, writer: str, ticks: int, lost_s: float):
    path = tmp_path / "killed.mcap"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
    result = subprocess.run([sys.executable, "-c", SIGKILL_SCRIPT, str(path), str(ticks), writer],
                            env=env, capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == -signal.SIGKILL, result.stderr
    contents = read_log(path)
    assert contents.truncated and contents.error and "truncated" in contents.error
    last_written_s = (ticks - 1) * TICK_S
    times = [s["t_s"] for s in contents.topic(FLOAT_STATE)]
    assert last_written_s - 1.0 <= times[-1] <= last_written_s  # docs/log.md
    assert times[-1] >= last_written_s - lost_s  # and so is the flush or hand-over period
    assert times == [k * TICK_S for k in range(len(times))]
    assert len(contents.topic(SIM_TRUTH)) == len(times)
    assert contents.message_count == 2 * len(times)
    assert contents.attachments == {"mission.yaml": "name: killed\n"}
    assert contents.metadata["run"] == {"seed": "3"}


def test_log_is_complete_when_the_run_raises(tmp_path: Path):
    path = tmp_path / "raised.mcap"
    with pytest.raises(RuntimeError), RunLog(path, simulated=True) as log:
        log.tick(tick(0))
        raise RuntimeError("a bug in the brain")
    contents = read_log(path)
    assert not contents.truncated and len(contents.topic(FLOAT_STATE)) == 1
    with pytest.raises(ValueError, match="closed"):
        log.tick(tick(1))
    log.close()  # idempotent


# -- embedding and errors -----------------------------------------------------------------

def test_attachments_and_metadata_round_trip(sim_log: Path):
    contents = read_log(sim_log)
    assert contents.attachments == {"mission.yaml": MISSION_YAML, "plant.yaml": "body: {}\n"}
    assert contents.attachment_media_types["mission.yaml"] == "application/yaml"
    assert contents.metadata["run"] == {"seed": "7", "command": "profiler simulate m.yaml",
                                        "profiler": "0.1.0"}


def test_header_profile(tmp_path: Path):
    path = tmp_path / "p.mcap"
    with RunLog(path, simulated=True, profile="profiler"):
        pass
    assert read_log(path).profile == "profiler"
    with open(path, "rb") as f:
        assert make_reader(f).get_header().profile == "profiler"
