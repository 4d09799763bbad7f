"""`calibrate --out` writes only a regular file: a device or a FIFO is refused, a symlink is
written through (and said so), the old file's mode is kept, a new file gets ordinary modes."""
import os
import stat

import pytest

from common.errors import InputError
from profiler.cli import main
from common.outfile import write_atomically


@pytest.fixture
def umask022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def mode(path):
    return stat.S_IMODE(os.stat(path).st_mode)


def test_a_new_file_gets_the_ordinary_mode(tmp_path, umask022):
    p = tmp_path / "cal.yaml"
    write_atomically(p, "a: 1\n")
    assert mode(p) == 0o644 and p.read_text() == "a: 1\n"


@pytest.mark.parametrize("old_mode", [0o644, 0o640, 0o600, 0o664])
def test_the_old_files_mode_is_kept(tmp_path, umask022, old_mode):
    p = tmp_path / "cal.yaml"
    p.write_text("old\n")
    os.chmod(p, old_mode)
    write_atomically(p, "new\n")
    assert mode(p) == old_mode and p.read_text() == "new\n"


def test_a_symlink_is_written_through(tmp_path, umask022):
    real = tmp_path / "real.yaml"
    real.write_text("old\n")
    os.chmod(real, 0o640)
    link = tmp_path / "cal.yaml"
    link.symlink_to(real)
    assert write_atomically(link, "new\n") == real
    assert link.is_symlink() and real.read_text() == "new\n" and mode(real) == 0o640


def test_a_device_a_fifo_and_a_directory_are_refused(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    link = tmp_path / "to-fifo"
    link.symlink_to(fifo)
    for path, says in (("/dev/full", "a device"), (fifo, "a FIFO"), (tmp_path, "a directory"),
                       (link, "a FIFO (through the symlink")):
        with pytest.raises(InputError, match="only a regular file is written") as e:
            write_atomically(path, "x\n")
        assert says in str(e.value)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_calibrate_refuses_a_device_before_anything_moves(tmp_path, capsys):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for out in ("/dev/full", str(fifo)):
        assert main(["calibrate", "--hal", "sim", "--out", out, "--force", "--log", str(tmp_path / "c.mcap")]) == 2
        err = capsys.readouterr().err
        assert out in err and "only a regular file is written" in err
    assert not (tmp_path / "c.mcap").exists()
