"""Output files that respect the file system: only a regular file is written, atomically.

A symlink is written through (its target is replaced, the link stays), a device, a FIFO, a
socket or a directory is refused, the old file's mode is kept and a new file gets the
ordinary mode (0666 less the umask), not the 0600 of a temporary file.
"""
from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from common.errors import InputError, Problem


def stat_or_none(path: Path, what: str, named: Path | None = None) -> os.stat_result | None:
    """os.stat(path), or None when nothing is there; InputError naming `named` (default
    `path`) when it cannot be looked at."""
    try:
        return os.stat(path)
    except FileNotFoundError:
        return None
    except OSError as e:
        shown = path if named is None else named
        raise InputError(Problem(f"cannot use the {what}: {e.strerror or e}", str(shown))) from None


def output_target(path: str | Path, what: str) -> Path:
    """The regular file that writing `path` replaces: `path`, or the file its symlink points
    to. InputError when that is not a regular file or cannot be written."""
    path = Path(path)
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    st = stat_or_none(target, what, path)
    if st is not None and not stat.S_ISREG(st.st_mode):
        kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else "not a regular file")
        via = f" (through the symlink to {target})" if target != path else ""
        raise InputError(Problem(f"the {what} is {kind}{via}: only a regular file is written", str(path)))
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(Problem(f"cannot write the {what}: no folder {folder}", str(path)))
    if not os.access(folder, os.W_OK) or (st is not None and not os.access(target, os.W_OK)):
        raise InputError(Problem(f"cannot write the {what} (permission denied)", str(path)))
    return target


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_atomically(path: str | Path, text: str, what: str = "file") -> Path:
    """Write `text` so that a reader sees the old file or the new one, never a part: a
    temporary file beside the target, flushed to disk, given the old file's mode (or the
    ordinary one), then renamed over it. Returns the file written (a symlink's target)."""
    target = output_target(path, what)
    try:
        old = os.stat(target)
    except FileNotFoundError:
        old = None
    folder = target.parent if str(target.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    except OSError as e:
        raise InputError(Problem(f"cannot write the {what}: {e.strerror or e}", str(path))) from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fchmod(f.fileno(), stat.S_IMODE(old.st_mode) if old else 0o666 & ~_umask())
            if old is not None and (old.st_uid, old.st_gid) != (os.getuid(), os.getgid()):
                try:
                    os.fchown(f.fileno(), old.st_uid, old.st_gid)
                except OSError:  # not ours to give away: the file becomes the writer's
                    pass
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return target
