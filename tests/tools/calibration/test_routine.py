"""Neutral-buoyancy calibration: the estimator, the calibration file, `profiler
calibrate` on plants whose neutral position the brain is not told, and runs that start from a
calibration."""

import pytest

from profiler.tools.calibration.file import apply_calibration, load_calibration
from profiler.cli import main
from profiler.brain.config import CalibrateParams, FloatConfig
from profiler.log import read_log
from profiler.brain.mission import parse_mission
from common.yamlfile import parse
from sim.plant import PlantConfig

from tests.helpers import check_log, write
from profiler.tools.calibration.routine import Calibrator, calibration_mission_text


# -- the estimator ---------------------------------------------------------------------------


# -- the calibration file ---------------------------------------------------------------------


# -- profiler calibrate --------------------------------------------------------------------

def calibrate(tmp_path, plant: str, *extra: str, config: str | None = None):
    args = ["calibrate", "--plant", str(write(tmp_path, "plant.yaml", plant)), "--out", str(tmp_path / "cal.yaml"),
            "--log", str(tmp_path / "cal.mcap")]
    if config is not None:
        args += ["--config", str(write(tmp_path, "float.yaml", config))]
    return main(args + list(extra))


def test_calibrate_finds_an_offset_it_is_not_told(tmp_path, capsys):
    plant = "neutral_offset_mm: 3.2\nneutral_drift_mm_per_m: 0.3\n"
    assert calibrate(tmp_path, plant, "--seed", "3") == 0
    out = capsys.readouterr().out
    assert "calibrated at 2 m" in out and "wrote" in out
    cal, _ = load_calibration(tmp_path / "cal.yaml")
    assert cal.depth_m == 2.0 and cal.neutral_drift_mm_per_m == 0.0     # one depth: the prior
    assert cal.neutral_piston_mm == pytest.approx(3.2 + 0.3 * 2.0, abs=0.1)
    assert 0 < cal.uncertainty_mm <= FloatConfig().calibrate.target_uncertainty_mm
    assert cal.points[0].hold_s <= 120
    log = tmp_path / "cal.mcap"
    check_log(log, "--sim")
    contents = read_log(log)
    kinds = [e["kind"] for e in contents.topic("/mission/event")]
    assert "calibrated" in kinds and kinds[-1] == "segment_done"
    assert contents.metadata["run"]["command"] == "calibrate"
    assert "calibration-result.yaml" in contents.attachments and "calibration.yaml" not in contents.attachments
    assert contents.topic("/float/state")[-1]["state"] == "done"


def test_calibrate_at_two_depths_measures_the_drift(tmp_path):
    plant = "model: physical\nneutral_offset_mm: -1.5\nneutral_drift_mm_per_m: -0.4\n"
    assert calibrate(tmp_path, plant, "--depth", "1", "4", "--quiet") == 0
    cal, _ = load_calibration(tmp_path / "cal.yaml")
    assert cal.depth_m == 1.0 and len(cal.points) == 2
    # the physical plant's own hull and pressure terms are linear in depth, 0 by default
    assert cal.neutral_drift_mm_per_m == pytest.approx(-0.4, abs=0.05)
    assert cal.neutral_piston_mm == pytest.approx(-1.9, abs=0.1)


def test_no_convergence_exits_4_and_leaves_the_old_file(tmp_path, capsys):
    old = write(tmp_path, "cal.yaml", "depth_m: 2\nneutral_piston_mm: 0.5\nuncertainty_mm: 0.05\n").read_text()
    assert calibrate(tmp_path, "neutral_offset_mm: 1.0\n", "--force", config="calibrate: {hold_timeout_s: 15}\n") == 4
    err = capsys.readouterr().err
    assert "FAILED: no convergence at 2 m within 15 s" in err and "left untouched" in err
    assert (tmp_path / "cal.yaml").read_text() == old
    events = read_log(tmp_path / "cal.mcap").topic("/mission/event")
    assert "calibration_failed" in [e["kind"] for e in events]


def test_a_float_that_cannot_hold_the_depth_exits_4(tmp_path, capsys):
    # a float pushed about by a depth sensor ten times noisier than configured, against a
    # tolerance tighter than that noise: the depth is not held (or, its estimated speed never
    # under 1 cm/s for 10 s, not even settled at), and the calibration fails, not aborted
    plant = "neutral_offset_mm: 1.0\nsensors: {depth_noise_m: 0.02}\n"
    assert calibrate(tmp_path, plant, config="calibrate: {hold_tolerance_m: 0.002, hold_lost_s: 1}\n") == 4
    err = capsys.readouterr().err
    assert "FAILED: could not hold 2 m" in err or "FAILED: could not reach 2 m" in err, err
    assert not (tmp_path / "cal.yaml").exists()


def test_a_leak_beyond_the_pistons_reach_ends_the_calibration(tmp_path, capsys):
    # a fast leak during the hold: the neutral position leaves the piston's travel and the
    # float sinks away; whichever sees it first ends the calibration (the supervisor: exit 3,
    # neutral_out_of_reach; the calibration's own hold check: exit 4), and nothing is written
    plant = "neutral_offset_mm: 3.2\nfaults:\n  - {kind: leak, at_s: 40, rate_mm_per_min: 60}\n"
    status = calibrate(tmp_path, plant, config="surface_timeout_s: 60\n")
    err = capsys.readouterr().err
    assert (status, "neutral_out_of_reach" in err or "could not hold 2 m" in err) in ((3, True), (4, True)), err
    assert not (tmp_path / "cal.yaml").exists()


def test_an_abort_exits_3_and_writes_nothing(tmp_path, capsys):
    plant = "neutral_offset_mm: 1.0\nfaults:\n  - {kind: depth_dropout, at_s: 45, duration_s: 5}\n"
    assert calibrate(tmp_path, plant) == 3
    err = capsys.readouterr().err
    assert "ABORTED" in err and "no depth reading" in err
    assert not (tmp_path / "cal.yaml").exists()


def test_calibrate_over_the_serial_link(tmp_path, capsys):
    from sim.virtual_arduino import VirtualArduino

    cfg = write(tmp_path, "f.yaml", "surface_duration_s: 2.0\nsettle: {duration_s: 2.0}\n"
                                    "serial: {link_lost_s: 1.5, connect_timeout_s: 2.0}\n")
    # Lockstep at real time: the board waits for a host that keeps up, and runs on in real time
    # when it stalls. The paper's PID holds: the default controller's first LP plan can stall
    # the loop for longer than link_timeout_s (0.2 s) on a loaded machine.
    # The float starts at the surface: the pre-flight checks refuse a surface pressure measured
    # at 2 m.
    plant = PlantConfig.model_validate({"neutral_offset_mm": 2.5, "initial": {"piston_mm": 2.5}})
    with VirtualArduino(plant, seed=2, speed=1, link=tmp_path / "ttyFLOAT") as dev:
        code = main(["calibrate", "--port", str(dev.port), "--config", str(cfg), "--out", str(tmp_path / "c.yaml"),
                     "--log", str(tmp_path / "c.mcap"), "--controller", "pid"])
    assert dev.error is None, dev.error
    assert code == 0, capsys.readouterr()
    cal, _ = load_calibration(tmp_path / "c.yaml")
    assert cal.neutral_piston_mm == pytest.approx(2.5, abs=0.1)
    assert read_log(tmp_path / "c.mcap").metadata["run"]["hal"] == "serial"


# -- runs that start calibrated ------------------------------------------------------------

MISSION = """\
name: short
limits: {max_depth_m: 4.5}
segments:
  - dive: {depth_m: 1.5, timeout_s: 300}
  - hold: {duration_s: 10}
  - surface: {timeout_s: 300}
"""
CAL = "# test\ndepth_m: 2.0\nneutral_piston_mm: 3.8\nneutral_drift_mm_per_m: 0.3\nuncertainty_mm: 0.03\n"


def test_simulate_starts_at_the_calibrated_neutral_and_replay_uses_the_embedded_one(tmp_path, capsys):
    mission = write(tmp_path, "m.yaml", MISSION)
    cal = write(tmp_path, "cal.yaml", CAL)
    plant = write(tmp_path, "p.yaml", "neutral_offset_mm: 3.2\nneutral_drift_mm_per_m: 0.3\n")
    log = tmp_path / "run.mcap"
    assert main(["simulate", str(mission), "--plant", str(plant), "--calibration", str(cal), "--log", str(log),
                 "--quiet"]) == 0
    contents = read_log(log)
    assert contents.attachments["calibration.yaml"] == CAL
    meta = contents.metadata["calibration"]
    assert meta["from"] == "--calibration" and float(meta["surface_neutral_mm"]) == pytest.approx(3.2)
    # the default controller's neutral estimate at the surface: the calibrated one
    assert contents.topic("/float/state")[0]["integrator_mm"] == pytest.approx(3.2)
    check_log(log, "--sim")
    # the paper's PI starts its integrator there too
    pi = write(tmp_path, "pi.yaml", MISSION.replace("name: short\n", "name: short\ncontroller: pi\n"))
    assert main(["simulate", str(pi), "--plant", str(plant), "--calibration", str(cal), "--log",
                 str(tmp_path / "pi.mcap"), "--quiet"]) == 0
    assert read_log(tmp_path / "pi.mcap").topic("/float/state")[0]["integrator_mm"] == pytest.approx(3.2, abs=0.01)
    # the replay starts from the embedded calibration (the file is gone) and reproduces the run
    cal.unlink()
    capsys.readouterr()
    assert main(["replay", str(log), "--log", str(tmp_path / "re.mcap")]) == 0
    assert "the voltage is the recorded one at every tick" in capsys.readouterr().out
    assert read_log(tmp_path / "re.mcap").metadata["calibration"] == meta
    assert main(["report", str(log)]) == 0
    assert "started calibrated (--calibration" in capsys.readouterr().out


def test_the_float_configuration_names_its_calibration_relative_to_itself(tmp_path, monkeypatch, capsys):
    write(tmp_path, "float/cal.yaml", CAL)
    cfg = write(tmp_path, "float/float.yaml", "calibration: cal.yaml\n")
    mission = write(tmp_path, "m.yaml", MISSION)
    monkeypatch.chdir(tmp_path / "float")
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    log = tmp_path / "run.mcap"
    assert main(["simulate", str(mission), "--config", str(cfg), "--log", str(log), "--quiet"]) == 0
    meta = read_log(log).metadata["calibration"]
    assert meta["from"] == "the float configuration" and meta["file"].endswith("float/cal.yaml")
    # without a calibration anywhere none is used: never picked up silently
    assert main(["simulate", str(mission), "--log", str(tmp_path / "plain.mcap"), "--quiet"]) == 0
    plain = read_log(tmp_path / "plain.mcap")
    assert "calibration" not in plain.metadata and "calibration.yaml" not in plain.attachments


def test_bad_calibration_inputs_exit_2_with_places(tmp_path, capsys):
    mission = write(tmp_path, "m.yaml", MISSION)
    bad = write(tmp_path, "bad.yaml", "depth_m: 2\nneutral_piston_mm: x\nuncertainty_mm: 0.1\n")
    assert main(["simulate", str(mission), "--calibration", str(bad)]) == 2
    assert f"{bad}:2:1: neutral_piston_mm" in capsys.readouterr().err
    cfg = write(tmp_path, "f.yaml", "limits: {max_depth_m: 10}\ncalibration: missing.yaml\n")
    assert main(["simulate", str(mission), "--config", str(cfg)]) == 2
    assert f"{cfg}:2:1: calibration: " in capsys.readouterr().err
    assert main(["validate", str(mission), "--config", str(cfg)]) == 2
    assert "no such file" in capsys.readouterr().err


def test_calibrate_writes_what_the_brain_learnt_and_the_next_mission_starts_from_it(tmp_path):
    # a float whose body gains twice what the configuration says
    assert calibrate(tmp_path, "body: {gain_m_per_s_per_mm: 0.0312}\n", "--quiet") == 0
    cal, text = load_calibration(tmp_path / "cal.yaml")
    assert "learnt:" in text
    assert cal.learnt is not None
    assert cal.learnt.body_gain_m_per_s_per_mm == pytest.approx(0.0312, rel=0.15)
    assert cal.learnt.actuator_gain_mm_per_s_per_v == pytest.approx(0.444, rel=0.05)
    config = apply_calibration(FloatConfig(), cal)
    assert config.body.gain_m_per_s_per_mm == cal.learnt.body_gain_m_per_s_per_mm
    assert config.actuator.gain_mm_per_s_per_v == cal.learnt.actuator_gain_mm_per_s_per_v


def test_the_calibration_mission_dives_and_holds_at_each_depth_then_surfaces():
    params = CalibrateParams()
    text = calibration_mission_text([1.0, 3.0], params, controller="pi")
    mission = parse_mission(parse(text), FloatConfig())
    assert mission.name == "calibrate" and mission.controller == "pi"
    assert [s.kind for s in mission.segments] == ["dive", "hold", "dive", "hold", "surface"]
    assert f"hold: {{depth_m: 3, duration_s: {params.hold_timeout_s + 5.0:g}}}" in text
    assert "controller" not in calibration_mission_text([2.0], params)


def test_a_calibrator_needs_one_hold_segment_per_depth():
    config = FloatConfig()
    calibrator = Calibrator(config, [1.0, 3.0], brain=None)
    assert not calibrator.converged and calibrator.failure is None and calibrator.results == []
    with pytest.raises(ValueError, match="one hold segment per depth"):
        Calibrator(config, [1.0, 3.0], brain=None, hold_segments=[1])
