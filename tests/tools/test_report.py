"""Looking at logs: plot, report, export, replay, bad input, the progress bar."""
from __future__ import annotations

import csv
import dataclasses
import io
import json
import struct
import sys
from pathlib import Path

import numpy as np
import pytest

import profiler.tools
from profiler.cli import compose
from profiler.brain import Brain
from profiler.cli import build_brain, main
from profiler.brain.config import FloatConfig
from profiler.tools.export import csv_name
from profiler.log import FLOAT_STATE, MISSION_EVENT, SIM_TRUTH, RunLog, read_log
from profiler.brain.mission import parse_mission
from profiler.tools.replay import LogHal
from profiler.tools.report import embedded_config, embedded_mission
from profiler.flight.runner import fly
from common.yamlfile import parse
from sim.plant import PlantConfig
from sim.simhal import SimHal

from tests.helpers import tick_record
from profiler.brain.records import Tick
from profiler.log.sink import NullSink

ROOT = Path(__file__).resolve().parents[2]

# No controller named: whatever the project's default brain is today.
MISSION = """\
name: looks
limits: {max_depth_m: 4.5}
segments:
  - dive: {depth_m: 1.0, timeout_s: 300}
  - hold: {duration_s: 20}
  - profile: {to_depth_m: 1.5, speed_m_s: 0.05}
  - surface: {timeout_s: 300}
"""
# Short gaps: null depth readings and whole missing samples, too short to abort.
PLANT = """\
faults:
  - {kind: depth_dropout, at_s: 20, duration_s: 0.1}
  - {kind: link_silence, at_s: 30, duration_s: 0.1}
"""


@pytest.fixture(scope="module")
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


def table(text: str) -> list[str]:
    """print_summary's lines: the header and one per segment."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("seg  segment"))
    end = start + 1
    while end < len(lines) and lines[end][:3].strip().isdigit():
        end += 1
    return lines[start:end]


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

def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return struct.unpack(">II", data[16:24])


def test_plot_figure_has_the_panels_and_lines(run):
    from profiler.tools import plot

    log, _ = run
    contents = read_log(log)
    fig = plot.figure(contents, embedded_config(contents)[0])
    axes = {ax.get_label(): ax for ax in fig.axes}
    assert list(axes) == ["depth", "piston", "voltage", "integrator"]
    lines = {name: [line.get_label() for line in ax.get_lines()] for name, ax in axes.items()}
    assert {"measured", "estimated", "true", "target", "reference"} <= set(lines["depth"])
    assert {"measured", "estimated", "reference", "true"} <= set(lines["piston"])
    assert "commanded" in lines["voltage"]
    assert {"integrator", "true neutral"} <= set(lines["integrator"])
    assert axes["depth"].yaxis_inverted()  # depth grows down the page
    names = {t.get_text() for t in axes["depth"].texts}
    assert {"dive 0", "hold 1", "profile 2"} <= names


def test_plot_writes_pngs(run, tmp_path, capsys):
    log, _ = run
    out = tmp_path / "fig.png"
    assert main(["plot", str(log), "-o", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    w, h = png_size(out)
    assert w > 1000 and h > 900 and out.stat().st_size > 50_000
    assert main(["plot", str(log), "-o", str(tmp_path / "p.png"), "--split", "--start", "10", "--end", "60"]) == 0
    for panel in ("depth", "piston", "voltage", "integrator"):
        w, h = png_size(tmp_path / f"p-{panel}.png")
        assert w > 1000 and h > 200


def test_plot_without_matplotlib_says_how_to_install_it(run, monkeypatch, capsys):
    log, _ = run
    for name in [m for m in sys.modules if m.split(".")[0] == "matplotlib"] + ["matplotlib"]:
        monkeypatch.setitem(sys.modules, name, None)  # import matplotlib... -> ImportError
    monkeypatch.delitem(sys.modules, "profiler.tools.plot", raising=False)
    monkeypatch.delattr(profiler.tools, "plot", raising=False)  # `from profiler.tools import plot` looks here first
    assert main(["plot", str(log)]) == 2
    err = capsys.readouterr().err
    assert "pip install 'profiler[plot]'" in err and "Traceback" not in err


# -- export ------------------------------------------------------------------------------------

def test_csv_round_trips(run, tmp_path, capsys):
    log, _ = run
    assert main(["export", str(log), "--csv", str(tmp_path / "csv")]) == 0
    contents = read_log(log)
    for topic in (FLOAT_STATE, SIM_TRUTH, MISSION_EVENT):
        schema = contents.schemas[topic]["properties"]
        with open(tmp_path / "csv" / csv_name(topic), newline="") as f:
            rows = list(csv.DictReader(f))
        assert len(rows) == len(contents.topic(topic))

        def value(name: str, text: str) -> object:
            kind = schema[name]["type"]
            kinds = kind if isinstance(kind, list) else [kind]
            if text == "" and "null" in kinds:
                return None
            if "boolean" in kinds:
                return {"true": True, "false": False}[text]
            if "integer" in kinds:
                return int(text)
            return float(text) if "number" in kinds else text

        for row, msg, ns in zip(rows, contents.topic(topic), contents.log_times_ns[topic]):
            assert int(row.pop("log_time_ns")) == ns
            assert {k: value(k, v) for k, v in row.items()} == msg
    # the dropout's null readings survive as empty cells
    assert any(s["depth_m"] is None for s in contents.topic(FLOAT_STATE))


# -- replay ------------------------------------------------------------------------------------

def simulate_in_process(path: Path, stop_at_tick: int | None = None) -> list[Tick]:
    """As `profiler simulate` does, keeping every Tick in memory at full precision."""
    config = FloatConfig()
    mission = parse_mission(parse(MISSION), config)
    brain = build_brain(mission, config)
    ticks: list[Tick] = []
    calls = [0]

    def stop() -> str | None:
        calls[0] += 1
        return "stopped by SIGTERM" if stop_at_tick is not None and calls[0] > stop_at_tick else None

    plant = PlantConfig.model_validate(parse(PLANT).data)
    with SimHal(plant, seed=9) as hal, RunLog(path, simulated=True) as log:
        log.attach("mission.yaml", MISSION)
        log.attach("plant.yaml", PLANT)
        fly(hal, brain, log, stop_requested=stop, on_tick=ticks.append)
    return ticks


def replay_in_process(path: Path) -> tuple[list[Tick], LogHal]:
    contents = read_log(path)
    config, _ = embedded_config(contents)
    brain = build_brain(embedded_mission(contents, config), config)
    ticks: list[Tick] = []
    with LogHal(contents) as hal:
        fly(hal, brain, NullSink(), stop_requested=hal.stop_request, on_tick=ticks.append)
    return ticks, hal


@pytest.mark.parametrize("stop_at_tick", [None, 2000])
def test_replay_reproduces_every_tick_exactly(tmp_path, stop_at_tick):
    original = simulate_in_process(tmp_path / "a.mcap", stop_at_tick)
    replayed, hal = replay_in_process(tmp_path / "a.mcap")
    assert len(replayed) == len(original) > 2000
    # every field bit for bit: voltage, piston reference, integrator, state, events, estimates
    assert replayed == original
    assert hal.differences() == (0, None, 0.0)
    kinds = [e.kind for t in original for e in t.events]
    assert ("abort" in kinds) == (stop_at_tick is not None)


def test_replay_command_writes_the_same_outputs(run, tmp_path, capsys):
    log, _ = run
    out = tmp_path / "replay.mcap"
    code = main(["replay", str(log), "--log", str(out)])
    text = capsys.readouterr().out
    assert code in (0, 3) and "the voltage is the recorded one at every tick" in text
    a, b = read_log(log), read_log(out)
    assert b.topic(FLOAT_STATE) == a.topic(FLOAT_STATE)
    assert b.topic(MISSION_EVENT) == a.topic(MISSION_EVENT)
    assert b.topic(SIM_TRUTH) == a.topic(SIM_TRUTH)
    assert b.attachments == a.attachments and b.metadata["run"]["command"] == "replay"
    # and its report is the original's
    assert main(["report", str(out)]) == 0
    assert table(capsys.readouterr().out) == table(text)


def test_replay_shows_what_a_change_does(run, tmp_path, monkeypatch, capsys):
    log, _ = run

    def other_brain(mission, config, *args, **kwargs):
        other = "pi" if mission.controller != "pi" else "pid"
        return Brain(dataclasses.replace(mission, controller=other), config)

    monkeypatch.setattr(compose, "build_brain", other_brain)
    main(["replay", str(log), "--log", str(tmp_path / "r.mcap")])
    assert "the voltage differs from the recording at" in capsys.readouterr().out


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


def test_replay_needs_the_embedded_mission(tmp_path, capsys):
    path = tmp_path / "bare.mcap"
    with RunLog(path, simulated=True) as log:
        log.tick(tick_record())
    assert main(["replay", str(path)]) == 2
    assert capsys.readouterr().err.startswith(f"{path}: no mission.yaml attachment")
    assert main(["report", str(path)]) == 0  # a report goes on, naming segments by state
    assert "hold (segment 0)" in capsys.readouterr().out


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
