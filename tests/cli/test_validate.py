"""`profiler validate` (profiler.cli.validate): its exit statuses."""
from profiler.cli import main
from tests.brain.test_mission import GOOD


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
