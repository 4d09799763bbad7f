"""Looking at logs: plot, report, export, replay, bad input, the progress bar."""
from __future__ import annotations

import json

import numpy as np
import pytest

from common.errors import InputError
from profiler.brain.config import FloatConfig
from profiler.cli import main
from profiler.log import FLOAT_STATE, SIM_TRUTH, RunLog, read_log
from profiler.tools.report import embedded_config, embedded_mission, report
from tests.helpers import ROOT, png_size, table

# No controller named: whatever the project's default brain is today.
# Short gaps: null depth readings and whole missing samples, too short to abort.


# -- report ------------------------------------------------------------------------------------

def test_report_prints_what_simulate_printed(run, capsys):
    log, simulated = run
    assert main(["report", str(log)]) == 0
    out = capsys.readouterr().out
    assert table(out) == table(simulated)
    assert len(table(out)) == 5
    assert out.splitlines()[0].startswith(f"{log}: mission looks")


def test_report_numbers_match_the_truth(run, capsys):
    log, _ = run
    assert main(["report", str(log), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    truth = _truth_arrays(read_log(log))
    seg = truth["seg"]
    segments = {s["segment"]: s for s in rep["segments"]}
    assert sorted(segments) == sorted(set(seg[seg >= 0]))
    _check_the_dive_step(segments[0], truth)
    for i, s in segments.items():
        _check_segment_figures(s, truth, seg == i)
    hold = segments[1]
    assert hold["kind"] == "hold" and hold["result"] == "done"
    assert hold["piston_travel_mm_per_min"] == pytest.approx(
        60 * hold["piston_travel_mm"] / hold["duration_s"], rel=1e-12)
    assert rep["simulated"] and rep["seed"] == "4" and rep["truncated"] is None
    assert [f["kind"] for f in rep["faults"]] == ["depth_dropout", "link_silence"]


def _truth_arrays(contents) -> dict[str, np.ndarray]:
    """Per tick: the segment (-1 outside one or aborting), time, true depth and piston, the
    reference depth and the integrator, from the log's /float/state and /sim/truth."""
    states, truth = contents.topic(FLOAT_STATE), contents.topic(SIM_TRUTH)
    assert [s["t_s"] for s in states] == [m["t_s"] for m in truth]
    return {"seg": np.array([-1 if s["segment"] is None or s["state"] == "abort" else s["segment"]
                             for s in states]),
            "t": np.array([s["t_s"] for s in states]),
            "z": np.array([m["depth_m"] for m in truth]),
            "x": np.array([m["piston_mm"] for m in truth]),
            "ref": np.array([np.nan if s["reference_depth_m"] is None else s["reference_depth_m"]
                             for s in states]),
            "integ": np.array([s["integrator_mm"] for s in states])}


def _check_the_dive_step(dive: dict, truth: dict[str, np.ndarray]) -> None:
    """The dive's step: from its first tick, through the hold that keeps its target."""
    seg, t, z = truth["seg"], truth["t"], truth["z"]
    step = (seg == 0) | (seg == 1)
    ts, zs = t[step], z[step]
    z0 = z[seg == 0][0]
    err = zs - 1.0
    outside = np.nonzero(np.abs(err) > 0.05 * 1.0)[0]
    assert dive["kind"] == "dive" and dive["target_depth_m"] == 1.0
    assert dive["overshoot_pct"] == pytest.approx(100 * max(0.0, err.max()) / abs(1.0 - z0), rel=1e-9)
    assert dive["settling_s"] == pytest.approx(ts[outside[-1]] - ts[0], rel=1e-9)


def _check_segment_figures(s: dict, truth: dict[str, np.ndarray], m: np.ndarray) -> None:
    """One segment's duration, travel, integrator and errors against the ticks `m` of the truth."""
    t, z, x = truth["t"], truth["z"], truth["x"]
    assert s["duration_s"] == pytest.approx(t[m][-1] - t[m][0], rel=1e-9)
    assert s["piston_travel_mm"] == pytest.approx(np.abs(np.diff(x[m])).sum(), rel=1e-9)
    assert s["final_integrator_mm"] == pytest.approx(truth["integ"][m][-1], rel=1e-9)
    if s["target_depth_m"] is not None:
        e = z[m] - truth["ref"][m]
        assert s["rms_error_m"] == pytest.approx(np.sqrt(np.mean(e * e)), rel=1e-9)
        assert s["final_error_m"] == pytest.approx(z[m][-1] - s["target_depth_m"], rel=1e-9)


# -- plot --------------------------------------------------------------------------------------


# -- export ------------------------------------------------------------------------------------


# -- replay ------------------------------------------------------------------------------------


# -- truncated and bad input -------------------------------------------------------------------

def test_a_truncated_log_is_read_up_to_the_cut(run, tmp_path, capsys):
    log, _ = run
    full = read_log(log)
    data = log.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    part = read_log(cut)
    assert part.truncated
    n = len(part.topic(FLOAT_STATE))
    assert 0 < n < len(full.topic(FLOAT_STATE))
    assert part.topic(FLOAT_STATE) == full.topic(FLOAT_STATE)[:n]
    assert main(["report", str(cut)]) == 0
    out, err = capsys.readouterr()
    last_t = part.topic(FLOAT_STATE)[-1]["t_s"]
    assert err.startswith(f"{cut}: warning: the log is truncated") and f"up to t = {last_t:.2f} s" in err
    assert "[truncated log]" in out
    assert main(["plot", str(cut), "-o", str(tmp_path / "cut.png")]) == 0
    png_size(tmp_path / "cut.png")


@pytest.mark.parametrize("command", [["report"], ["plot"], ["export", "--csv", "out"], ["replay"]])
def test_bad_logs_exit_2_with_the_file_name(tmp_path, monkeypatch, capsys, command):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.mcap").write_text("name: not a log\n")
    with RunLog(tmp_path / "empty.mcap", simulated=True):
        pass  # a valid MCAP file with no messages
    (tmp_path / "head.mcap").write_bytes(b"\x89MCAP0\r\n")  # cut right after the magic
    for name, message in [("missing.mcap", "missing.mcap: cannot read the log"),
                          ("notes.mcap", "notes.mcap: not an MCAP file"),
                          ("empty.mcap", "empty.mcap: no "),  # /float/state, or any messages
                          ("head.mcap", "head.mcap: no ")]:
        args = [command[0], name, *command[1:]]
        assert main(args) == 2, args
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err, (args, err)
        assert err.splitlines()[-1].startswith(f"{name}: "), (args, err)


# -- status line and progress bar ----------------------------------------------------------------


# -- Foxglove layout ----------------------------------------------------------------------------

def test_the_foxglove_layout_names_logged_fields(run):
    layout = json.loads((ROOT / "foxglove" / "profiler-layout.json").read_text())
    contents = read_log(run[0])

    def leaves(node):
        if isinstance(node, str):
            yield node
        else:
            yield from leaves(node["first"])
            yield from leaves(node["second"])

    panels = list(leaves(layout["layout"]))
    assert set(panels) == set(layout["configById"])
    paths = []
    for panel in panels:
        config = layout["configById"][panel]
        paths += [p["value"] for p in config.get("paths", [])]
        if "topicPath" in config:
            paths.append(config["topicPath"])
    from profiler.log.topics import TOPICS  # every topic's fields, those of real-time runs too

    fields = {spec.topic: {f.name for f in spec.fields} for spec in TOPICS}
    for path in paths:
        topic, _, field = path.partition(".")
        if topic in contents.schemas:  # a simulation's log: it has these topics
            assert not field or field in contents.schemas[topic]["properties"], path
        assert topic in fields and (not field or field in fields[topic]), path
    assert {"/float/state.depth_m", "/float/state.depth_est_m", "/float/state.target_depth_m",
            "/sim/truth.depth_m", "/float/state.piston_mm", "/float/state.voltage_v",
            "/float/state.integrator_mm", "/mission/event"} <= set(paths)


def test_the_report_is_the_logs_mission_replayed_through_the_metrics(run):
    contents = read_log(run[0])
    config, _ = embedded_config(contents)
    mission = embedded_mission(contents, config)
    rep = report(contents, config, mission)
    states = contents.topic(FLOAT_STATE)
    assert (rep.mission, rep.simulated, rep.seed) == ("looks", True, "4")
    assert rep.ticks == len(states) and rep.duration_s == states[-1]["t_s"] and rep.truncated is None
    assert [s.kind for s in rep.segments] == [s.kind for s in mission.segments]
    assert [f["kind"] for f in rep.faults] == ["depth_dropout", "link_silence"]  # the embedded plant's
    assert all(ev["kind"] not in ("start", "segment_done") for ev in rep.events)
    assert json.loads(json.dumps(rep.as_dict()))["ticks"] == rep.ticks


def test_a_log_without_states_is_not_a_run_log(tmp_path):
    empty = tmp_path / "empty.mcap"
    RunLog(empty, simulated=True).close()
    contents = read_log(empty)
    with pytest.raises(InputError, match="no /float/state messages: not a profiler run log"):
        report(contents)
    assert embedded_config(contents)[0] == FloatConfig() and embedded_mission(contents, FloatConfig()) is None
