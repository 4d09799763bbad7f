"""`profiler validate` (profiler.cli.validate): its exit statuses."""
import pytest

from common.errors import InputError
from profiler.cli import main, validate
from profiler.cli.common import EXIT_OK
from tests.brain.test_mission import GOOD
from tests.helpers import command_args, write


def test_validate_command_exit_status(tmp_path, capsys):
    good = tmp_path / "good.yaml"
    good.write_text(GOOD)
    assert main(["validate", str(good)]) == 0
    assert "valid: 11 segments" in capsys.readouterr().out
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: a\nsegments:\n  - dive: {depth_m: -2}\n")
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err == f"{bad}:3:12: depth_m: input should be greater than 0 (got -2)\n"
    assert "Traceback" not in err


def test_the_command_says_what_it_checked(tmp_path, capsys):
    args = command_args(validate, write(tmp_path, "good.yaml", GOOD))
    assert args.command_fn is validate.command
    assert validate.command(args) == EXIT_OK
    assert capsys.readouterr().out.startswith(
        f"{tmp_path / 'good.yaml'}: mission example-cycle is valid: 11 segments, controller pid, max depth 4.5 m, "
        "max duration 3600 s, expected ")
    with pytest.raises(InputError):
        validate.command(command_args(validate, write(tmp_path, "bad.yaml", GOOD.replace("1.5", "-1"))))
