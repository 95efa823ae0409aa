"""The locks of output runs (``fcntl.flock``, held for the whole run): a folder run locks
``.DIR.linearity.lock`` beside DIR and DIR itself exclusively; a run writing single files locks
each file (``.<name>.linearity.lock``, removed afterwards) and its folder shared, and is refused
while a folder run builds that folder."""
from __future__ import annotations

import contextlib
import errno
import fcntl
import os
from pathlib import Path

from .atomic import new_file_mode
from .errors import UserError
from .paths import hidden

LOCK_NAME = ".linearity.lock"


def lock_folder(folder: Path, exclusive: bool) -> int:
    """``flock`` on the folder itself: exclusive for a run that owns the folder
    (:func:`output_folder`), shared for runs writing single files into it."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError as e:
        raise UserError(f"cannot write into {folder}: {e.strerror or e}") from None
    try:
        fcntl.flock(fd, (fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH) | fcntl.LOCK_NB)
    except OSError as e:
        os.close(fd)
        if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise UserError(f"another linearity run is writing into {folder}; wait for it to finish "
                            "or choose another output") from None
        raise UserError(f"cannot lock {folder}: {e.strerror or e}") from None
    return fd


def lock_file(target: Path, folder: bool = False) -> tuple[Path, int]:
    """An exclusive ``flock`` on ``.<name>.linearity.lock`` next to ``target`` (removed when
    released): two runs writing the same file (or ``folder``: into the same output folder, which
    is swapped, so its own inode cannot carry the lock) are refused."""
    lock = target.parent / hidden(target.name, LOCK_NAME[1:])
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, new_file_mode())
        except OSError as e:
            raise UserError(f"cannot write {target}: {e.strerror or e}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            os.close(fd)
            if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                if folder:
                    raise UserError(f"another linearity run is writing into {target}; wait for it to "
                                    "finish or choose another output") from None
                raise UserError(f"another linearity run is writing {target}; wait for it to finish "
                                "or choose another file") from None
            raise UserError(f"cannot lock {lock}: {e.strerror or e}") from None
        try:  # the file we locked may have been removed by the run that just finished
            if os.fstat(fd).st_ino == os.stat(lock).st_ino:
                return lock, fd
        except OSError:
            pass
        os.close(fd)


def release(lock: Path | None, fd: int) -> None:
    if lock is not None:
        with contextlib.suppress(OSError):
            os.unlink(lock)
    os.close(fd)


def probe_folder_run(folder: Path) -> None:
    """Refuse a single-file output into ``folder`` while a folder run is building ``folder``
    (it holds ``.<folder>.linearity.lock`` beside it; before it swaps, ``folder`` may not exist
    or be the old one)."""
    absf = Path(os.path.abspath(folder))
    if not absf.name:
        return
    lock = absf.parent / hidden(absf.name, LOCK_NAME[1:])
    try:
        fd = os.open(lock, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
    except OSError:
        return   # no folder run (the lock file is removed when the run ends)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError as e:
        if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise UserError(f"another linearity run is writing into {folder}; wait for it to finish "
                            "or choose another output") from None
    finally:
        os.close(fd)
