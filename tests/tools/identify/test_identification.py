"""Model identification: the experiment segments (actuator_step, piston_step), the ready experiment
missions, and `profiler identify` on simulated logs: accuracy on the identified plant and on
plants the brain is not told, the model file, bad input. The missions run in the simulator
through the CLI; the default-plant logs are shared by the tests of this module."""
from __future__ import annotations

from pathlib import Path

import pytest

from profiler.brain.config import FloatConfig
from profiler.cli import main
from profiler.log import read_log
from profiler.log.writer import RunLog
from profiler.tools import identify as ident
from profiler.tools.identify.identification import identify, piston_noise_mm
from profiler.tools.report import embedded_config
from tests.helpers import ROOT, tick_record, write

MISSIONS = ROOT / "missions"
ACTUATOR_MISSION = MISSIONS / "experiment-actuator.yaml"
BODY_MISSION = MISSIONS / "experiment-body.yaml"
K_X, TAU_X, K_B, TAU_B = 0.444, 0.09, 0.0156, 10.1


def simulate(mission: Path, log: Path, plant: Path | None = None, seed: int = 0) -> int:
    args = ["simulate", str(mission), "--log", str(log), "--seed", str(seed), "--quiet"]
    if plant is not None:
        args += ["--plant", str(plant)]
    return main(args)


def fit(*logs: Path, output: str = "position") -> ident.Identification:
    pairs = []
    for p in logs:
        contents = read_log(p)
        pairs.append((contents, embedded_config(contents)[0]))
    return ident.identify(pairs, output=output)


# --------------------------------------------------------------------------- missions


# --------------------------------------------------------------------------- the runs


def test_the_papers_model_is_recovered_from_the_identified_plant(default_fit):
    r = default_fit
    act, body = r.actuator, r.body
    assert not r.left_out and len(act.trials) == 24 and len(body.trials) == 8
    assert act.gain.value == pytest.approx(K_X, rel=0.03)
    assert act.time_constant.value == pytest.approx(TAU_X, rel=0.10)
    assert body.gain.value == pytest.approx(K_B, rel=0.03)
    assert body.time_constant.value == pytest.approx(TAU_B, rel=0.03)
    assert abs(body.neutral.value) < 0.1
    # The intervals say how well: tau_x to about 3.5 %, the rest far better; the truth is inside.
    assert act.time_constant.relative_ci95 < 0.05
    for e, true in ((act.gain, K_X), (act.time_constant, TAU_X), (body.gain, K_B),
                    (body.time_constant, TAU_B), (body.neutral, 0.0)):
        assert abs(e.value - true) < e.ci95_max, (e, true)
    assert abs(act.pressure.value) < act.pressure.ci95_max        # no pressure load in eq. 9
    assert act.fit_true_velocity_pct > 99.5 and body.fit_true_velocity_pct > 99.5
    assert body.fit_pct > 99.5
    assert r.piston_noise_mm == pytest.approx(0.3, rel=0.05)
    assert r.depth_noise_m == pytest.approx(0.002, rel=0.05)
    assert ident.cautions(r) == []


OTHER_PLANT = """\
actuator: {gain_mm_per_s_per_v: 0.55, time_constant_s: 0.13}
body: {gain_m_per_s_per_mm: 0.019, time_constant_s: 7.5}
neutral_offset_mm: -2.0
"""
SHORT_ACTUATOR = """\
name: actuator-short
limits: {max_depth_m: 6.0}
segments:
  - actuator_step: {voltage_v: -5, rest_s: 3, tail_s: 3}
  - actuator_step: {voltage_v: 5, rest_s: 3, tail_s: 3}
  - repeat: 3
    segments:
      - actuator_step: {voltage_v: -10, rest_s: 3, tail_s: 3}
      - actuator_step: {voltage_v: 10, rest_s: 3, tail_s: 3}
  - surface: {}
"""
SHORT_BODY = """\
name: body-short
limits: {max_depth_m: 6.0}
segments:
  - dive: {depth_m: 4.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: 13, stop_depth_m: 4.5}
  - surface: {}
  - dive: {depth_m: 1.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: -13, stop_depth_m: 4.5}
  - surface: {}
  - dive: {depth_m: 4.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: 21, stop_depth_m: 4.5}
"""


def test_a_plant_the_brain_is_not_told_is_recovered(tmp_path, capsys):
    plant = write(tmp_path, "plant.yaml", OTHER_PLANT)
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    assert simulate(write(tmp_path, "a.yaml", SHORT_ACTUATOR), a, plant, seed=5) == 0
    assert simulate(write(tmp_path, "b.yaml", SHORT_BODY), b, plant, seed=5) == 0
    # the report and the figures, as a user sees them
    assert main(["identify", str(a), str(b), "--plot", str(tmp_path / "fit.png")]) == 0
    printed = capsys.readouterr().out
    assert "K_x" in printed and "tau_b" in printed and "x_n" in printed
    assert (tmp_path / "fit-actuator.png").stat().st_size > 10_000
    assert (tmp_path / "fit-body.png").stat().st_size > 10_000
    r = fit(a, b)
    assert not r.left_out
    assert r.actuator.gain.value == pytest.approx(0.55, rel=0.05)
    assert r.actuator.time_constant.value == pytest.approx(0.13, rel=0.10)
    assert r.body.gain.value == pytest.approx(0.019, rel=0.05)
    assert r.body.time_constant.value == pytest.approx(7.5, rel=0.05)
    assert r.body.neutral.value == pytest.approx(-2.0, abs=0.1)
    assert abs(r.actuator.time_constant.value - 0.13) < r.actuator.time_constant.ci95_max


# --------------------------------------------------------------------------- bad input


# --------------------------------------------------------------------------- the fit


def test_no_usable_trial_fits_nothing_and_says_why(tmp_path):
    log = tmp_path / "plain.mcap"
    with RunLog(log, simulated=True) as run_log:
        for k in range(10):
            run_log.tick(tick_record(t_s=k * 0.02))
    result = identify([(read_log(log), FloatConfig())])
    assert result.actuator is None and result.body is None and result.trial_counts == {"actuator": 0, "body": 0}
    assert result.logs == [str(log)] and result.sample_rate_hz is None and piston_noise_mm([]) is None
