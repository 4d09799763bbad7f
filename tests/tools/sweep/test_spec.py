"""Sweep specs (profiler.tools.sweep.spec): each key drawn in its range, reproducibly; a drawn plant
file reads back exactly; errors name the file, line and column, and impossible draws the runs and
the key; the example specs are valid."""
import re

import pytest

from common.errors import InputError
from common.yamlfile import parse
from profiler.tools import sweep
from profiler.tools.sweep.spec import plan_runs, sensor_seed
from sim.plant import PlantConfig
from tests.cli.test_sweep import SPEC, problems, spec_of
from tests.helpers import ROOT


def test_a_spec_draws_each_key_in_its_range_reproducibly():
    spec = spec_of(SPEC)
    assert [d.name for d in spec.draws] == ["body.time_constant_s", "body.gain_m_per_s_per_mm",
                                           "neutral_offset_mm", "sensors.depth_noise_m"]
    plans = sweep.plan_runs(spec, 7, 50)
    for p in plans:
        PlantConfig.model_validate(p.plant)  # nested and dotted keys merged into one plant
        assert 8.0 <= p.plant["body"]["time_constant_s"] <= 12.0
        assert 0.013 <= p.plant["body"]["gain_m_per_s_per_mm"] <= 0.018
        assert -2.0 <= p.plant["neutral_offset_mm"] <= 2.0
        assert p.plant["sensors"]["depth_noise_m"] in (0.001, 0.002)
        assert p.plant["sensors"]["piston_noise_mm"] == 0.3
    offsets = [p.plant["neutral_offset_mm"] for p in plans]
    assert len(set(offsets)) == 50 and 0.5 < sum(abs(x) for x in offsets) / 50 < 1.0
    assert {p.plant["sensors"]["depth_noise_m"] for p in plans} == {0.001, 0.002}
    # run i depends on the seed and i only: not on the number of runs ...
    assert sweep.plan_runs(spec, 7, 3, first=40)[2] == plans[42]
    assert sweep.plan_runs(spec, 8, 50)[42] != plans[42]
    assert len({p.sensor_seed for p in plans}) == 50
    # ... nor on the spec's other keys: a key added leaves the others' draws as they were
    more = spec_of(SPEC + "neutral_drift_mm_per_m: {uniform: [-0.1, 0.1]}\n")
    again = sweep.plan_runs(more, 7, 50)[42]
    assert {k: v for k, v in again.plant.items() if k != "neutral_drift_mm_per_m"} == plans[42].plant
    assert again.sensor_seed == plans[42].sensor_seed


def test_a_drawn_plant_file_reads_back_exactly():
    spec = spec_of(SPEC + "faults:\n  - {kind: leak, at_s: {uniform: [5, 50]}, rate_mm_per_min: 0.5}\n"
                          "actuator: {travel_mm: [-20.0, 20.0]}\n")
    plan = sweep.plan_runs(spec, 0, 5)[3]
    assert 5 <= plan.plant["faults"][0]["at_s"] <= 50
    text = sweep.plant_yaml(plan.plant, ["a header"])
    assert text.startswith("# a header\n")
    assert PlantConfig.model_validate(parse(text).data) == PlantConfig.model_validate(plan.plant)


@pytest.mark.parametrize("text, expected", [
    ("body:\n  time_constant_s: {uniform: [12, 8]}\n",
     "spec.yaml:2:21: uniform: low 12 must not be above high 8"),
    ("neutral_offset_mm: {normal: {mean: 0}}\n", "spec.yaml:1:21: missing key 'std'"),
    ("neutral_offset_mm: {normal: {mean: 0, std: -1}}\n", "spec.yaml:1:39: std: input should be greater"),
    ("neutral_offset_mm: {normal: {mean: 0, std: 1, sd: 2}}\n", "spec.yaml:1:47: unknown key 'sd'"),
    ("sensors:\n  depth_noise_m: {choice: 0.002}\n", "spec.yaml:2:19: choice takes a list"),
    ("sensors.depth_noise_m: {loguniform: [0, 0.1]}\n", "spec.yaml:1:25: low: input should be greater than 0"),
    ("body:\n  time_constant_s: 9\nbody.time_constant_s: 10\n",
     "spec.yaml:3:1: body.time_constant_s is given twice"),
    ("body:\n  tau_s: {uniform: [7, 13]}\n", "spec.yaml:2:3: unknown key 'tau_s'"),
    ("body:\n  time_constant_s: {uniforn: [7, 13]}\n",
     "spec.yaml:2:3: body.time_constant_s: input should be a valid number (got dict) "
     "(a distribution is one of: uniform, loguniform, normal, choice)"),
    ("neutral_offset_mm: {uniform: [0, .inf]}\n", "spec.yaml:1:34: inf is not a finite number"),
    ("- 1\n", "spec.yaml:1:1: a plant spec must be a mapping"),
])
def test_spec_errors_name_file_line_and_column(text, expected):
    found = problems(text)
    assert any(p.startswith(expected) for p in found), found


def test_a_spec_whose_draws_are_impossible_names_the_runs_and_the_key():
    found = problems("model: identified\n"
                     "body.time_constant_s: {normal: {mean: 1.0, std: 2.0}}\n", runs=50)
    assert re.match(r"spec\.yaml:2:1: run \d+ draws an invalid plant: body\.time_constant_s: "
                    r"input should be greater than or equal to 0\.5 \(got -", found[0]), found
    assert re.match(r"spec\.yaml: \d+ of 50 runs draw an invalid plant: narrow the distributions", found[-1])


def test_the_example_plant_specs_are_valid():
    specs = sorted((ROOT / "sweeps").glob("*.yaml"))
    assert specs
    for path in specs:
        spec = sweep.load_spec(path)
        assert spec.draws, path
        sweep.check_plants(spec, sweep.plan_runs(spec, 0, 200), PlantConfig.model_validate)


def test_each_run_has_its_own_sensor_seed_and_the_same_draws_for_the_same_sweep_seed():
    spec = spec_of(SPEC)
    a, b = plan_runs(spec, 3, 4), plan_runs(spec, 3, 4)
    assert [p.drawn for p in a] == [p.drawn for p in b] and [p.index for p in a] == [0, 1, 2, 3]
    seeds = [sensor_seed(3, i) for i in range(4)]
    assert [p.sensor_seed for p in a] == seeds and len(set(seeds)) == 4 and all(0 <= s < 2**32 for s in seeds)
    assert [p.drawn for p in plan_runs(spec, 3, 2, first=2)] == [p.drawn for p in a[2:]]
    assert plan_runs(spec, 4, 1)[0].drawn != a[0].drawn
    with pytest.raises(InputError, match="--seed -1: must be >= 0"):
        plan_runs(spec, -1, 1)
