"""Pre-flight checks, the example floats, plants and missions, the mission keys of the deck,
and the small promises of the command line (seeds, --force, names)."""
from __future__ import annotations


import pytest

from common.errors import InputError
from common.yamlfile import parse
from profiler.brain.config import FloatConfig
from profiler.brain.mission import parse_mission
from profiler.log import read_log
from profiler.tools import preflight

from tests.helpers import ROOT, cli, write

# the two experiment missions fly to completion in tests/tools/identify/ (default_logs)
MISSIONS = sorted(p for p in (ROOT / "missions").glob("*.yaml") if not p.stem.startswith("experiment-"))
FLOATS = sorted((ROOT / "floats").glob("*.yaml"))
PLANTS = sorted((ROOT / "plants").glob("*.yaml"))
CAL = "depth_m: 2.0\nneutral_piston_mm: {x}\nuncertainty_mm: 0.05\n"
SHORT = """\
name: short
limits: {max_depth_m: 4.5, max_duration_s: 900}
segments:
  - dive: {depth_m: 1.5, timeout_s: 300}
  - hold: {duration_s: 20}
  - surface: {timeout_s: 300}
"""


# -- refusals: exit 2, the file, the key, the value, nothing started -------------------------

@pytest.mark.parametrize("command", ["validate", "simulate", "preflight", "run"])
@pytest.mark.parametrize("text, place", [
    ("neutral_piston_mm: 99", "cal.yaml:2:1: neutral_piston_mm: 99 mm is out of the piston's reach"),
    ("neutral_piston_mm: -40", "cal.yaml:2:1: neutral_piston_mm: -40 mm is out of the piston's reach"),
])
def test_a_calibration_out_of_reach_is_refused(tmp_path, capsys, command, text, place):
    cal = write(tmp_path, "cal.yaml", CAL.format(x=text.split()[-1]))
    log = tmp_path / "x.mcap"
    extra = {"simulate": ["--log", log], "run": ["--hal", "sim", "--log", log], "preflight": ["--hal", "sim"]}
    code, out, err = cli(capsys, command, ROOT / "missions/cycle.yaml", "--calibration", cal, *extra.get(command, []))
    assert code == 2 and place in err and "[-20, 20] mm" in err, err
    assert "Traceback" not in err and not log.exists()


def test_a_config_neutral_offset_out_of_reach_is_refused(tmp_path, capsys):
    cfg = write(tmp_path, "f.yaml", "# typo\nneutral_offset_mm: 30\n")
    code, _, err = cli(capsys, "simulate", ROOT / "missions/cycle.yaml", "--config", cfg, "--log", tmp_path / "x.mcap")
    assert code == 2 and f"{cfg}:2:1: neutral_offset_mm: 30 mm is out of the piston's reach" in err
    assert "drops its weight" in err


def test_missions_that_cannot_succeed_are_refused_with_their_places(tmp_path, capsys):
    m = write(tmp_path, "m.yaml", """\
name: impossible
limits: {max_duration_s: 600}
segments:
  - hold: {depth_m: 1, duration_s: 500}
  - hold: {duration_s: 500}
  - profile: {to_depth_m: 4, speed_m_s: 0.01, timeout_s: 60}
  - dive: {depth_m: 8}
""")
    code, _, err = cli(capsys, "preflight", m, "--hal", "sim")
    assert code == 2, err
    assert f"{m}:7: segment 3 (dive to 8 m): 8 m is too close to the bottom at 5 m" in err
    assert f"{m}:6: segment 2 (profile to 4 m at 0.01 m/s): expected to take" in err and "timeout of 60 s" in err
    assert f"{m}:2:10: max_duration_s: the mission is expected to take" in err and "600 s" in err
    # validate says the same, with the water's depth given
    code, _, err2 = cli(capsys, "validate", m, "--water-depth", "5")
    assert code == 2 and "too close to the bottom at 5 m (--water-depth)" in err2


def test_the_water_depth_comes_from_the_plant(tmp_path, capsys):
    m = write(tmp_path, "m.yaml", SHORT.replace("1.5", "4.9").replace("4.5", "6"))
    deep = write(tmp_path, "p.yaml", "water: {bottom_m: 10}\n")
    assert cli(capsys, "preflight", m, "--plant", deep)[0] == 0
    code, _, err = cli(capsys, "preflight", m, "--hal", "sim")
    assert code == 2 and "the default plant's water.bottom_m" in err


def test_preflight_prints_what_the_float_flies_with(tmp_path, capsys):
    cal = write(tmp_path, "cal.yaml", CAL.format(x="1.5"))
    code, out, _ = cli(capsys, "preflight", ROOT / "missions/pool-steps.yaml",
                       "--plant", ROOT / "plants/heavy-3mm.yaml", "--calibration", cal)
    assert code == 0
    for want in ("controller pi", "float configuration: defaults", "max depth 4.5 m",
                 f"calibration: {cal}: neutral +1.50 mm",
                 "water depth: 5 m", "expected duration:", "preflight passed"):
        assert want in out, out


# -- every example flies -------------------------------------------------------------------

@pytest.mark.parametrize("mission", MISSIONS, ids=lambda p: p.stem)
def test_every_example_mission_completes_in_simulation(tmp_path, capsys, mission):
    code, out, err = cli(capsys, "simulate", mission, "--log", tmp_path / "m.mcap", "--quiet")
    assert code == 0, out + err


@pytest.mark.parametrize("config", FLOATS, ids=lambda p: p.stem)
def test_every_example_float_loads_and_flies(tmp_path, capsys, config):
    code, out, err = cli(capsys, "simulate", write(tmp_path, "m.yaml", SHORT), "--config", config,
                         "--log", tmp_path / "m.mcap", "--quiet")
    assert code == 0, out + err


@pytest.mark.parametrize("plant", PLANTS, ids=lambda p: p.stem)
def test_every_example_plant_loads_and_flies(tmp_path, capsys, plant):
    code, out, err = cli(capsys, "simulate", write(tmp_path, "m.yaml", SHORT.replace("20}", "100}")),
                         "--plant", plant, "--log", tmp_path / "m.mcap")
    if plant.stem == "piston-stall":
        # the honest summary: the fault, the abort's cause, the drop weight
        assert code == 3 and "faults: piston_stall" in out and "abort cause: piston_stall" in out, out
        assert "drop weight: " in out
    else:
        assert code == 0, out + err


def test_the_readme_calibrate_command_works_with_the_example_plant(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = cli(capsys, "calibrate", "--plant", ROOT / "plants/heavy-3mm.yaml", "--out", "cal.yaml",
                         "--log", "cal.mcap", "--quiet")
    assert code == 0, err
    from profiler.tools.calibration import load_calibration

    cal, _ = load_calibration(tmp_path / "cal.yaml")
    assert cal.neutral_piston_mm == pytest.approx(3.0, abs=0.15)
    # a calibration does not silently replace one that is there (default --out calibration.yaml)
    write(tmp_path, "calibration.yaml", "x")
    code, _, err = cli(capsys, "calibrate", "--plant", ROOT / "plants/heavy-3mm.yaml", "--log", "c3.mcap")
    assert code == 2 and "calibration.yaml: the calibration file exists: give --force" in err
    assert not (tmp_path / "c3.mcap").exists() and (tmp_path / "calibration.yaml").read_text() == "x"


# -- the command line keeps its word -------------------------------------------------------


def test_the_controller_has_one_name_everywhere(tmp_path, capsys):
    m = write(tmp_path, "m.yaml", "controller: tracking\n" + SHORT)
    code, out, _ = cli(capsys, "validate", m)
    assert code == 0 and "controller tracking" in out
    code, out, _ = cli(capsys, "validate", ROOT / "missions/cycle.yaml")
    assert code == 0 and "controller tracking" in out
    code, out, _ = cli(capsys, "simulate", m, "--log", tmp_path / "m.mcap")
    assert code == 0 and "controller tracking" in out


def test_validate_takes_a_calibration(tmp_path, capsys):
    cal = write(tmp_path, "cal.yaml", CAL.format(x="2.0"))
    assert cli(capsys, "validate", ROOT / "missions/cycle.yaml", "--calibration", cal)[0] == 0


# -- the mission keys of the deck ----------------------------------------------------------

def _events(log):
    return [(e["kind"], e["to_state"], e["t_s"]) for e in read_log(log).topic("/mission/event")]


def test_surface_hold_stays_up_at_full_buoyancy(tmp_path, capsys):
    m = write(tmp_path, "m.yaml", """\
name: interval
limits: {max_depth_m: 4.5}
segments:
  - dive: {depth_m: 1.0, timeout_s: 300}
  - surface: {timeout_s: 300, hold_s: 60}
  - dive: {depth_m: 1.0, timeout_s: 300}
""")
    log = tmp_path / "m.mcap"
    assert cli(capsys, "simulate", m, "--log", log)[0] == 0
    states = read_log(log).topic("/float/state")
    surfaced = [s for s in states if s["segment"] == 1]
    assert surfaced[-1]["t_s"] - surfaced[0]["t_s"] > 60
    tail = [s for s in surfaced if s["t_s"] > surfaced[-1]["t_s"] - 50]
    assert all(s["piston_ref_mm"] == 25.0 for s in tail) and max(s["depth_est_m"] for s in tail) < 0.2


def test_a_profile_up_to_the_surface_rises_at_its_speed_then_surfaces(tmp_path, capsys):
    m = write(tmp_path, "m.yaml", """\
name: upcast
limits: {max_depth_m: 4.5}
segments:
  - dive: {depth_m: 3.0, timeout_s: 300}
  - profile: {to_depth_m: 0, speed_m_s: 0.05}
""")
    log = tmp_path / "m.mcap"
    code, out, err = cli(capsys, "simulate", m, "--log", log)
    assert code == 0, out + err
    up = [s for s in read_log(log).topic("/float/state") if s["segment"] == 1]
    assert up[-1]["depth_est_m"] < 0.2
    # at its speed: about 3 m / 0.05 m/s = 60 s, not the few seconds of a free ascent
    assert up[-1]["t_s"] - up[0]["t_s"] > 55
    refs = [s["reference_depth_m"] for s in up if s["reference_depth_m"] is not None]
    assert refs and min(refs) < 0.5


def test_a_dive_at_a_speed_limits_the_descent(tmp_path, capsys):
    m = write(tmp_path, "m.yaml", """\
name: slow
limits: {max_depth_m: 4.5}
segments:
  - dive: {depth_m: 3.0, timeout_s: 400, speed_m_s: 0.03}
  - surface: {}
""")
    log = tmp_path / "m.mcap"
    assert cli(capsys, "simulate", m, "--log", log)[0] == 0
    truth = read_log(log).topic("/sim/truth")
    first = [t for t in truth if t["t_s"] < 100]
    assert max(t["velocity_m_s"] for t in first) < 0.03 * 1.3


# -- honest status: estimates marked, events printed, Ctrl-C acknowledged --------------------


# -- the checks themselves (profiler.tools.preflight.check) -------------------------------------

def _inputs(text: str, **kw) -> preflight.Inputs:
    config = FloatConfig()
    return preflight.Inputs(parse_mission(parse(text, "m.yaml"), config), config, **kw)


def test_a_possible_mission_is_planned_segment_by_segment():
    plan = preflight.check(_inputs(SHORT))
    assert plan.controller == preflight.DEFAULT_CONTROLLER and plan.config_source == "defaults"
    assert [s.index for s in plan.segments] == [0, 1, 2] and plan.segments[1].expected_s == 20.0
    assert plan.expected_s == sum(s.expected_s for s in plan.segments) > 20.0
    assert plan.segments[0].timeout_s == 300 and plan.water_depth_m is None
    lines = preflight.describe(plan, FloatConfig())
    assert any(line.startswith("expected duration:") for line in lines)


def test_a_target_at_the_bottom_and_a_neutral_out_of_reach_are_problems_with_places():
    with pytest.raises(InputError) as e:
        preflight.check(_inputs(SHORT, water_depth_m=1.5, water_source="--water-depth"))
    assert [p.line for p in e.value.problems] == [4]  # the dive to 1.5 m, on the bottom
    far = FloatConfig(neutral_offset_mm=24.0)
    with pytest.raises(InputError, match=r"neutral_offset_mm: 24 mm is out of the piston's reach.*\[-20, 20\] mm"):
        preflight.check(preflight.Inputs(parse_mission(parse(SHORT, "m.yaml"), far), far))
