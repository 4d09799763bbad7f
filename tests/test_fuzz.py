"""An adversarial suite that keeps the files harmless: the committed corpus (tests/fuzz/)
and hypothesis strategies for every file kind (mission, float configuration, plant with its
faults, calibration, sweep spec). Every input is either accepted or an InputError (exit 2)
naming the place; none is a crash, a hang or a memory blow-up. Logs and the link's byte
stream have theirs in test_hostile_logs.py and tests/hal/test_link_book.py."""
import resource
import time
from pathlib import Path
from typing import get_args

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from common.errors import InputError
from profiler.cli import main

CORPUS = sorted((Path(__file__).parent / "fuzz").glob("*.yaml"))
MISSION = "name: fuzz\nsegments:\n  - dive: {depth_m: 1.0, timeout_s: 120}\n  - surface: {timeout_s: 120}\n"
#: an input may take this long at most (a guard against hangs, not a measure of speed)
GUARD_S = 20.0


def _mission(path):
    from profiler.brain.config import FloatConfig
    from profiler.brain.mission import load_mission
    from profiler.cli import build_brain
    config = FloatConfig()
    build_brain(load_mission(path, config), config)


def _config(path):
    from common import yamlfile
    from profiler.brain.config import load_config
    from profiler.brain.mission import parse_mission
    from profiler.cli import build_brain
    from hal.types import Sample
    config, _ = load_config(path)
    brain = build_brain(parse_mission(yamlfile.parse(MISSION, "m.yaml"), config), config)
    for k in range(20):
        brain.tick(Sample(k * config.sensors.dt_s, 0.0, 0.0))


def _plant(path):
    from common import yamlfile
    from sim.plant import PlantConfig
    from sim.simhal import SimHal
    doc = yamlfile.load(path)
    plant = yamlfile.validate(PlantConfig, doc, {} if doc.data is None else doc.data)
    with SimHal(plant, seed=0) as hal:
        for _ in range(20):
            hal.read()
            hal.command(14.0)


def _calibration(path):
    from profiler.tools.calibration import apply_calibration, load_calibration
    from profiler.brain.config import FloatConfig
    cal, _ = load_calibration(path)
    apply_calibration(FloatConfig(), cal)


def _sweep(path):
    from profiler.tools.sweep import load_spec, plan_runs
    plan_runs(load_spec(path), 0, 3)


LOADERS = {"mission": _mission, "config": _config, "plant": _plant, "calibration": _calibration,
           "sweep": _sweep}


def accepted_or_input_error(load, path):
    t0 = time.monotonic()
    try:
        load(path)
    except InputError as e:
        text = str(e)
        assert text and len(text) < 20_000, text[:200]
        assert "Traceback" not in text
    assert time.monotonic() - t0 < GUARD_S, path


@pytest.mark.parametrize("kind", sorted(LOADERS))
def test_the_corpus_is_harmless_for_every_file_kind(kind):
    assert len(CORPUS) >= 30
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    for path in CORPUS:
        accepted_or_input_error(LOADERS[kind], path)
    grown_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0) / 1024
    assert grown_mb < 300, grown_mb


@pytest.mark.parametrize("name", ["alias-bomb.yaml", "deep-flow.yaml", "python-tag-map.yaml", "tiny.yaml",
                                  "huge-timeouts.yaml", "long-value.yaml", "bad-utf8.yaml"])
def test_the_corpus_through_the_command_line_is_exit_2(tmp_path, capsys, name):
    path = next(p for p in CORPUS if p.name == name)
    m = tmp_path / "m.yaml"
    m.write_text(MISSION)
    log = str(tmp_path / "l.mcap")
    for args in (["validate", str(path)], ["validate", str(m), "--config", str(path)],
                 ["simulate", str(m), "--plant", str(path), "--log", log],
                 ["simulate", str(m), "--calibration", str(path), "--log", log]):
        code = main(args)
        err = capsys.readouterr().err
        assert code in (0, 2), (args, err[-500:])
        assert "Traceback" not in err and len(err) < 5000


# -- hypothesis: documents shaped like each file kind, with hostile values ---------------------

_numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-(10**40), 10**40),
                     st.sampled_from([0, -0.0, 1e-300, 1e-6, 1e6, 1e300, -1e300, 2**63, 5e-324]))
_scalars = st.one_of(_numbers, st.booleans(), st.none(), st.text(max_size=12))
_values = st.recursive(_scalars, lambda inner: st.lists(inner, max_size=3) |
                       st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=6)


def _shaped(model, depth=0):
    """Mappings with the model's keys (and a stray one now and then), hostile values."""
    fields = {}
    for name, f in model.model_fields.items():
        subs = [k for k in (get_args(f.annotation) or (f.annotation,))
                if isinstance(k, type) and issubclass(k, BaseModel)]
        fields[name] = _shaped(subs[0], depth + 1) if subs and depth < 3 else _values
    keys = st.sampled_from(sorted(fields) + ["stray"])
    return keys.flatmap(lambda _: st.fixed_dictionaries({}, optional={**fields, "stray": _values}))


def _dump(data):
    return yaml.safe_dump(data, allow_unicode=True)


def _models():
    from profiler.tools.calibration import CalibrationFile
    from profiler.brain.config import FloatConfig
    from sim.plant import PlantConfig
    return {"config": FloatConfig, "plant": PlantConfig, "calibration": CalibrationFile}


_segment = st.one_of(
    st.fixed_dictionaries({"dive": st.fixed_dictionaries({}, optional={"depth_m": _numbers, "timeout_s": _numbers})}),
    st.fixed_dictionaries({"hold": st.fixed_dictionaries({}, optional={"depth_m": _numbers, "duration_s": _numbers})}),
    st.fixed_dictionaries({"profile": st.fixed_dictionaries({}, optional={"to_depth_m": _numbers,
                                                                          "speed_m_s": _numbers})}),
    st.fixed_dictionaries({"surface": st.fixed_dictionaries({}, optional={"timeout_s": _numbers, "hold_s": _numbers})}),
    st.fixed_dictionaries({"repeat": st.integers(-5, 10**12), "segments": st.just([{"hold": {"duration_s": 1}}])}),
    _values)
_limits = st.dictionaries(st.sampled_from(["max_depth_m", "max_duration_s"]), _numbers)
_missions = st.fixed_dictionaries({"name": st.one_of(st.just("fuzz"), _scalars)},
                                  optional={"controller": _scalars, "segments": st.lists(_segment, max_size=4),
                                            "limits": _limits})
_faults = st.lists(st.fixed_dictionaries({"kind": st.sampled_from(["depth_dropout", "depth_frozen", "depth_spike",
                                                                   "depth_drift", "piston_frozen", "piston_stall",
                                                                   "leak", "link_silence", "nosuch"])},
                                         optional={"at_s": _numbers, "duration_s": _numbers, "magnitude_m": _numbers,
                                                   "rate_m_per_s": _numbers, "rate_mm_per_min": _numbers}), max_size=3)
_distribution = st.one_of(st.fixed_dictionaries({"uniform": st.lists(_numbers, max_size=3)}),
                          st.fixed_dictionaries({"log_uniform": st.lists(_numbers, max_size=3)}),
                          st.fixed_dictionaries({"normal": st.dictionaries(
                              st.sampled_from(["mean", "std", "min", "max"]), _numbers)}),
                          st.fixed_dictionaries({"choice": st.lists(_values, max_size=3)}), _values)
_specs = st.dictionaries(st.sampled_from(["body.time_constant_s", "actuator.gain_mm_per_s_per_v", "water.bottom_m",
                                          "neutral_offset_mm", "sensors.rate_hz", "model", "nosuch.key"]),
                         _distribution, max_size=3)

_FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                         HealthCheck.too_slow])


@pytest.mark.parametrize("kind", ["config", "plant", "calibration"])
@_FUZZ
@given(data=st.data())
def test_shaped_documents_are_accepted_or_refused_with_a_place(tmp_path, kind, data):
    doc = data.draw(_shaped(_models()[kind]))
    if kind == "plant" and data.draw(st.booleans()):
        doc["faults"] = data.draw(_faults)
    path = tmp_path / f"{kind}.yaml"
    path.write_text(_dump(doc))
    accepted_or_input_error(LOADERS[kind], path)


@_FUZZ
@given(doc=_missions)
def test_missions_are_accepted_or_refused_with_a_place(tmp_path, doc):
    path = tmp_path / "mission.yaml"
    path.write_text(_dump(doc))
    accepted_or_input_error(_mission, path)


@_FUZZ
@given(doc=_specs)
def test_sweep_specs_are_accepted_or_refused_with_a_place(tmp_path, doc):
    path = tmp_path / "spec.yaml"
    path.write_text(_dump(doc))
    accepted_or_input_error(_sweep, path)


@_FUZZ
@given(text=st.text(alphabet=st.sampled_from(list("[]{}:,-&*!?|>'\"#%@`ab1.e+ \n\t<")), max_size=300))
def test_yaml_made_of_its_own_punctuation_never_crashes_the_parser(text):
    from common import yamlfile
    try:
        yamlfile.parse(text, "f.yaml")
    except InputError:
        pass
