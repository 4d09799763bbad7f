"""No outside input makes a parser raise anything but its documented error (hypothesis):
mission and float-configuration files (InputError), plant files (InputError), and the bytes
on the serial wire (bad frames are counted, never raised)."""
import string

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from common.errors import InputError
from hal.wire import Decoder, Motor, cobs_decode, cobs_encode, encode
from profiler.brain.config import FloatConfig, parse_config
from profiler.brain.mission import parse_mission
from common.yamlfile import parse, validate
from sim.plant import PlantConfig

FAST = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(string.printable, max_size=8))
keys = st.sampled_from(["name", "controller", "limits", "segments", "dive", "hold", "profile", "surface",
                        "repeat", "depth_m", "duration_s", "timeout_s", "to_depth_m", "speed_m_s",
                        "max_depth_m", "actuator", "body", "sensors", "faults", "kind", "at_s",
                        "gain_mm_per_s_per_v", "travel_mm", "water", "bottom_m", "x"])
trees = st.recursive(scalars, lambda kids: st.one_of(st.lists(kids, max_size=4),
                                                     st.dictionaries(keys, kids, max_size=5)),
                     max_leaves=20)


def yaml_text(tree) -> str:
    import yaml
    return yaml.safe_dump(tree, default_flow_style=None, allow_unicode=True)


@FAST
@given(st.text(max_size=300))
def test_any_text_as_a_mission_is_loaded_or_refused_cleanly(text):
    try:
        parse_mission(parse(text, "m.yaml"), FloatConfig())
    except InputError as e:
        assert e.problems and all(p.file == "m.yaml" for p in e.problems)


@FAST
@given(trees)
def test_any_yaml_tree_as_a_mission(tree):
    try:
        parse_mission(parse(yaml_text(tree), "m.yaml"), FloatConfig())
    except InputError as e:
        assert e.problems


@FAST
@given(trees)
def test_any_yaml_tree_as_a_float_configuration(tree):
    try:
        parse_config(parse(yaml_text(tree), "f.yaml"))
    except InputError as e:
        assert e.problems


@FAST
@given(trees)
def test_any_yaml_tree_as_a_plant_file(tree):
    try:
        doc = parse(yaml_text(tree), "p.yaml")
        validate(PlantConfig, doc, {} if doc.data is None else doc.data)
    except InputError as e:
        assert e.problems


@FAST
@given(st.lists(st.binary(max_size=64), max_size=20))
def test_any_bytes_on_the_wire_are_counted_never_raised(chunks):
    d = Decoder(synced=True)
    for chunk in chunks:
        for frame in d.feed(chunk):
            assert frame is not None
    assert d.good + d.bad >= 0


@FAST
@given(st.binary(max_size=300))
def test_cobs_round_trips(data):
    assert cobs_decode(cobs_encode(data)) == data


@FAST
@given(st.binary(max_size=40), st.integers(0, 200))
def test_a_good_frame_survives_garbage_around_it(garbage, where):
    frame = encode(Motor(seq=7, duty_bp=-1234, ref_seq=3))
    d = Decoder(synced=False)
    stream = garbage + b"\x00" + frame + garbage[:where] + b"\x00"
    frames = d.feed(stream)
    assert any(isinstance(f, Motor) and f.duty_bp == -1234 for f in frames)
