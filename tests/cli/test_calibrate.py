"""`profiler calibrate` (profiler.cli.calibrate): bad input exits 2 with nothing started, an existing
calibration file is kept unless --force."""
import pytest

from common.errors import InputError
from profiler.cli import calibrate, main
from tests.helpers import command_args


@pytest.mark.parametrize("args, message", [
    (["--depth", "0.25"], "must be deeper than"),
    (["--depth", "150"], "beyond the float configuration's max_depth_m"),
    (["--depth", "1", "1.05"], "closer than 0.1 m"),
    (["--hal", "serial", "--plant", "p.yaml"], "--plant is the simulated float"),
    (["--hal", "sim", "--port", "/dev/ttyX"], "--port is the board's serial port"),
    (["--port", "/nonexistent/tty"], "cannot open the port"),
])
def test_calibrate_bad_input_exits_2_with_nothing_started(tmp_path, capsys, args, message):
    log = tmp_path / "x.mcap"
    assert main(["calibrate", *args, "--out", str(tmp_path / "c.yaml"), "--log", str(log)]) == 2
    assert message in capsys.readouterr().err
    assert not log.exists() and not (tmp_path / "c.yaml").exists()


def test_an_existing_calibration_file_is_kept_unless_forced(tmp_path):
    out = tmp_path / "cal.yaml"
    out.write_text("old\n")
    args = command_args(calibrate, "--hal", "sim", "--out", out, "--log", tmp_path / "x.mcap")
    assert args.command_fn is calibrate.command and args.depth is None and not args.force
    with pytest.raises(InputError, match="the calibration file exists: give --force"):
        calibrate.command(args)
    assert out.read_text() == "old\n" and not (tmp_path / "x.mcap").exists()
    assert command_args(calibrate, "--depth", 1, "--depth", 4).depth == [1.0, 4.0]
