"""Path checks and names: what a path is (a folder, a FIFO, a device …), whether it may be
written as an output (:func:`check_output`), safe file-name parts (:func:`safe_name`) and hidden
sibling names within the file system's limits; with the short forms messages use."""
from __future__ import annotations

import errno
import hashlib
import os
import re
import stat
from pathlib import Path

from .errors import UserError
from .run import current_run

#: Names of designs, runs and other things that become file names.
SAFE_NAME = re.compile(r"^[A-Za-z0-9._-]+$")
#: Longest file name (bytes) and path (bytes) an output may have.
NAME_MAX = 255
PATH_MAX = 4096


def file_kind(mode: int) -> str:
    """What a file that is not a regular file is, for messages ("a FIFO (named pipe)")."""
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "a special file"


def mb(b: float) -> str:
    """A size in bytes as MB or GB, for messages."""
    return f"{b / 1024 ** 2:.3g} MB" if b < 1024 ** 3 else f"{b / 1024 ** 3:.3g} GB"


def short(s: str, n: int = 60) -> str:
    """``s`` cut to ``n`` characters, for messages."""
    return s if len(s) <= n else s[:n] + "…"


def check_output(path: str | os.PathLike, what: str | None = None) -> Path:
    """Refuse (:class:`UserError`) an output path that is too long, an existing non-regular
    file (device, FIFO, socket, folder) or an input of the current run."""
    p = Path(path)
    label = f"{what}: " if what else ""
    raw = os.fsencode(str(p))
    if len(raw) > PATH_MAX or any(len(os.fsencode(part)) > NAME_MAX for part in p.parts):
        raise UserError(f"{label}cannot write {short(str(p))}: the file name is too long (at most "
                        f"{NAME_MAX} bytes per name, {PATH_MAX} in all)")
    try:
        st = os.stat(p)
    except FileNotFoundError:
        st = None
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise UserError(f"{label}cannot write {p}: it is a symbolic link loop") from None
        if e.errno == errno.ENAMETOOLONG:
            raise UserError(f"{label}cannot write {short(str(p))}: the file name is too long") from None
        st = None  # e.g. a parent that is a file: the write reports it
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise UserError(f"{label}cannot write {p}: it is a folder; give a file name")
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise UserError(f"{label}cannot write {p}: it is {file_kind(st.st_mode)}, not a regular file; "
                        "give a file name (it is never replaced)")
    _refuse_input(p, label)
    return p


def _refuse_input(p: Path, label: str) -> None:
    run = current_run()
    if run is None:
        return
    src = run.inputs.get(os.path.realpath(p))
    if src is not None:
        raise UserError(f"{label}cannot write {p}: it is an input of this run ({src}); writing it "
                        "would destroy the input: give another file name")


def hidden(name: str, tag: str) -> str:
    """A hidden sibling name ``.NAME.TAG`` that stays within :data:`NAME_MAX`."""
    if len(os.fsencode(name)) > NAME_MAX - 40 - len(tag):
        name = hashlib.sha1(os.fsencode(name)).hexdigest()[:16]
    return f".{name}.{tag}"


def safe_name(name: str, what: str = "name") -> str:
    """``name`` if it is a plain file-name part (``[A-Za-z0-9._-]+``, not ``.``/``..``);
    :class:`UserError` otherwise (it would escape the output folder or be a hidden file)."""
    if not isinstance(name, str) or not SAFE_NAME.match(name) or name.startswith("."):
        raise UserError(f"{what}: {name!r} is not a usable name: use letters, digits, '.', '_' "
                        "and '-' only (it becomes a file name), not starting with '.'")
    return name
