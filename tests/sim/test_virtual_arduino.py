"""The stand-in board (sim.virtual_arduino): a bad plant file is refused with its place."""
import pytest


def test_the_stand_in_boards_name_the_place_of_a_bad_plant_file(tmp_path):
    from common.errors import InputError
    from sim.virtual_arduino import load_plant
    bad = tmp_path / "bad.yaml"
    bad.write_text("actuator: {gain_mm_per_s_per_v: 0.4\n")
    with pytest.raises(InputError) as e:
        load_plant(str(bad))
    assert e.value.problems[0].line == 2 and e.value.problems[0].file == str(bad)
    bad.write_text("actuator: {gain_mm_per_s_per_v: -1}\n")
    with pytest.raises(InputError, match=r"actuator\.gain_mm_per_s_per_v: input should be greater than or equal "
                                         r"to 0\.001 \(got -1\)"):
        load_plant(str(bad))
