"""Logs from another program: report, plot, export and replay check every record against
its schema before use. A record that breaks it is exit 2 naming the topic, the record and
the field; no log, however made, gives a traceback (exit 1)."""
import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.writer import Writer

from profiler.cli import main

MISSION = "name: logs\nsegments:\n  - dive: {depth_m: 1.0, timeout_s: 200}\n  - hold: {duration_s: 5}\n" \
          "  - surface: {timeout_s: 200}\n"
FLOAT = "surface_duration_s: 2.0\nsettle: {duration_s: 2.0}\n"


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    d = tmp_path_factory.mktemp("src")
    (d / "m.yaml").write_text(MISSION)
    (d / "f.yaml").write_text(FLOAT)
    log = d / "src.mcap"
    assert main(["simulate", str(d / "m.yaml"), "--config", str(d / "f.yaml"), "--log", str(log), "--quiet"]) == 0
    with open(log, "rb") as f:
        r = make_reader(f)
        summary = r.get_summary()
        messages = [(ch.topic, json.loads(m.data)) for _, ch, m in r.iter_messages()]
        attachments = [(a.name, a.media_type, a.data) for a in r.iter_attachments()]
        metadata = [(m.name, dict(m.metadata)) for m in r.iter_metadata()]
    schemas = {ch.topic: summary.schemas[ch.schema_id] for ch in summary.channels.values()}
    return schemas, messages, attachments, metadata


def write(path, source, messages=None, attachments=None, raw=None):
    """A log with the source's schemas and the given messages (raw: topic -> bytes instead)."""
    schemas, src_messages, src_attachments, metadata = source
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        channels = {}
        for topic, schema in schemas.items():
            sid = w.register_schema(schema.name, schema.encoding, schema.data)
            channels[topic] = w.register_channel(topic, "json", sid)
        for name, media, data in (src_attachments if attachments is None else attachments):
            w.add_attachment(0, 0, name, media, data)
        for name, values in metadata:
            w.add_metadata(name, values)
        for i, (topic, msg) in enumerate(src_messages if messages is None else messages):
            data = msg if isinstance(msg, bytes) else json.dumps(msg).encode()
            w.add_message(channels[topic], i, data, i)
        w.finish()


def run_tools(tmp_path, log):
    codes = {}
    for args in (["report", str(log)], ["report", str(log), "--json"],
                 ["export", str(log), "--csv", str(tmp_path / "csv")],
                 ["replay", str(log), "--log", str(tmp_path / "replay.mcap"), "--quiet"],
                 ["plot", str(log), "--out", str(tmp_path / "p.png")]):
        codes[args[0] + ("-json" if "--json" in args else "")] = main(args)
    return codes


def mutated(source, index, field, value):
    messages = [(t, dict(m)) for t, m in source[1]]
    states = [i for i, (t, _) in enumerate(messages) if t == "/float/state"]
    i = states[index % len(states)]
    if value is _DELETE:
        del messages[i][1][field]
    else:
        messages[i][1][field] = value
    return messages, i


_DELETE = object()


@pytest.mark.parametrize("field, value, says", [
    ("voltage_v", None, "voltage_v = None is null"),
    ("t_s", "0.0", "t_s = '0.0' is not a number"),
    ("state", 3, "state = 3 is not a string"),
    ("segment", -1, "segment = -1 is not a segment index"),
    ("segment", 1.5, "segment = 1.5 is not a segment index"),
    ("voltage_v", 1e300, "is not a finite number of a sensible size"),
    ("voltage_v", 10 ** 30, "is not a finite number of a sensible size"),
    ("piston_mm", [1, 2], "is not a number"),
    ("depth_m", True, "is not a number"),
    ("integrator_mm", _DELETE, "integrator_mm: no such field"),
])
def test_a_state_record_that_breaks_its_schema_is_exit_2_with_topic_record_and_field(
        tmp_path, capsys, source, field, value, says):
    messages, i = mutated(source, 100, field, value)
    log = tmp_path / "bad.mcap"
    write(log, source, messages)
    record = sum(1 for t, _ in messages[:i + 1] if t == "/float/state")
    for tool, code in run_tools(tmp_path, log).items():
        assert code == 2, tool
    err = capsys.readouterr().err
    assert f"/float/state: record {record}: {field}" in err and says in err and "Traceback" not in err


def test_a_record_that_is_not_an_object_and_time_going_back_are_refused(tmp_path, capsys, source):
    messages = list(source[1])
    k = next(i for i, (t, _) in enumerate(messages) if t == "/sim/truth")
    log = tmp_path / "bad.mcap"
    write(log, source, messages[:k] + [("/sim/truth", [1, 2, 3])] + messages[k + 1:])
    assert main(["report", str(log)]) == 2
    assert "/sim/truth: record 1 is not a JSON object" in capsys.readouterr().err
    states = [m for m in messages if m[0] == "/float/state"]
    write(log, source, [states[5], states[3]])
    assert main(["report", str(log)]) == 2
    assert "goes back in time" in capsys.readouterr().err
    write(log, source, [(t, b'{"t_s": NaN}') if t == "/mission/event" else (t, m) for t, m in messages])
    assert main(["report", str(log)]) == 2
    assert "/mission/event: record 1: t_s = nan" in capsys.readouterr().err


BOMB = ("a: &a [x,x,x,x,x,x,x,x,x]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]\nc: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]\n"
        "d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]\ne: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]\nf: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]\n"
        "g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]\nh: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]\n")


@pytest.mark.parametrize("name", ["mission.yaml", "float.yaml", "plant.yaml"])
@pytest.mark.parametrize("text", [BOMB, "segments: &a [*a]\n", "!!python/object:os.system {a: 1}\n",
                                  "[" * 400 + "]" * 400])
def test_hostile_yaml_embedded_in_a_log_is_refused(tmp_path, capsys, source, name, text):
    attachments = [(n, media, text.encode() if n == name else data) for n, media, data in source[2]]
    log = tmp_path / "bad.mcap"
    write(log, source, attachments=attachments)
    codes = run_tools(tmp_path, log)
    assert codes["replay"] == 2 or name == "plant.yaml"
    assert all(code in (0, 2, 3) for code in codes.values()), codes
    assert "Traceback" not in capsys.readouterr().err


_json = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(-(2**70), 2**70),
                               st.floats(allow_nan=False), st.text(max_size=20)),
                     lambda inner: (st.lists(inner, max_size=3)
                                    | st.dictionaries(st.text(max_size=5), inner, max_size=3)),
                     max_leaves=5)
_FIELDS = ["t_s", "depth_m", "depth_est_m", "velocity_est_m_s", "piston_mm", "voltage_v", "target_depth_m",
           "reference_depth_m", "integrator_mm", "state", "segment", "saturated", "kind", "reason"]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                 HealthCheck.too_slow])
@given(edits=st.lists(st.tuples(st.integers(0, 10_000), st.sampled_from(_FIELDS), _json), min_size=1, max_size=4),
       cut=st.integers(0, 10_000))
def test_no_mutated_log_gives_a_traceback(tmp_path, source, edits, cut):
    messages = [(t, dict(m)) for t, m in source[1]]
    for index, field, value in edits:
        t, m = messages[index % len(messages)]
        m[field] = value
    messages = messages[:max(1, cut % (len(messages) + 1))]
    log = tmp_path / "fuzz.mcap"
    write(log, source, messages)
    for args in (["report", str(log), "--json"], ["export", str(log), "--csv", str(tmp_path / "csv")],
                 ["replay", str(log), "--log", str(tmp_path / "replay.mcap"), "--quiet"]):
        assert main(args) in (0, 2, 3, 4), args
