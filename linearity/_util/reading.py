"""Input files read safely: regular files only, opened non-blocking (a FIFO is refused, never
waited on), within a size cap (:data:`MAX_TABLE_BYTES` for models and tables,
:data:`MAX_DATA_BYTES` for data, after a memory estimate); ``--force``
(:func:`linearity._util.run.run_scope`) lifts the caps.  A missing file, a symbolic-link loop, a
folder, a FIFO and a device each get their own message.  Every file read is remembered as an
input of the run, which no output of the run may replace."""
from __future__ import annotations

import errno
import os
import stat
from collections.abc import Callable
from pathlib import Path

from .errors import UserError
from .paths import file_kind, mb, short
from .run import forced, note_input
from .toml_limits import check_toml_text

#: Size caps of inputs (bytes), lifted by ``--force``: models and tables (URDF, TOML, JSON,
#: DH, SRDF, weights, designs) and data (identification CSV).
MAX_TABLE_BYTES = 50 * 1024 ** 2
MAX_DATA_BYTES = 2 * 1024 ** 3


def check_input(p: Path, what: str) -> None:
    """Refuse (:class:`UserError`) an input path that is missing, a symbolic-link loop, a
    folder, a FIFO, a device or a socket, each with its own message."""
    try:
        st = os.stat(p)
    except ValueError:  # an embedded NUL byte
        raise UserError(f"{what}: the file name {short(repr(str(p)))} holds a NUL byte") from None
    except FileNotFoundError:
        if os.path.islink(p):
            raise UserError(f"{what} {p} is a symbolic link to a missing file") from None
        raise UserError(f"{what} not found: {p}") from None
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise UserError(f"{what} {p} is a symbolic link loop; point it at a file") from None
        if e.errno == errno.ENAMETOOLONG:
            raise UserError(f"{what}: the file name {short(str(p))} is too long") from None
        raise UserError(f"cannot read {what} {p}: {e.strerror or e}") from None
    if not stat.S_ISREG(st.st_mode):
        how = ("; give the file inside it" if stat.S_ISDIR(st.st_mode) else
               "; save the data to a regular file first" if stat.S_ISFIFO(st.st_mode) else "")
        raise UserError(f"{what} {p} is {file_kind(st.st_mode)}, not a regular file{how}")


def read_input(path: str | os.PathLike, what: str, data: bool = False,
               estimate: Callable[[int], object] | None = None) -> bytes:
    """The bytes of the input file ``path`` (``what`` names it in errors: "design file",
    "--springs file"), checked first: a regular file (never a FIFO, device, folder; opened
    non-blocking), at most :data:`MAX_TABLE_BYTES` (``data``: :data:`MAX_DATA_BYTES`) unless
    ``--force``; ``estimate(size)`` (bytes) may refuse before the file is read (a memory
    estimate).  Remembered as an input of the run."""
    p = Path(path)
    check_input(p, what)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(p, flags)
    except OSError as e:
        raise UserError(f"cannot read {what} {p}: {e.strerror or e}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):  # swapped after the check
            raise UserError(f"{what} {p} is {file_kind(st.st_mode)}, not a regular file")
        _check_size(p, what, st.st_size, data)
        if estimate is not None:
            estimate(st.st_size)
        with os.fdopen(os.dup(fd), "rb") as f:
            raw = f.read()
    except OSError as e:
        raise UserError(f"cannot read {what} {p}: {e.strerror or e}") from None
    finally:
        os.close(fd)
    note_input(p, what)
    return raw


def read_input_text(path: str | os.PathLike, what: str, data: bool = False,
                    estimate: Callable[[int], object] | None = None) -> str:
    """:func:`read_input` decoded as UTF-8 (a byte-order mark is dropped)."""
    raw = read_input(path, what, data, estimate)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise UserError(f"cannot read {what} {path}: it is not UTF-8 text") from None
    if str(path).lower().endswith(".toml"):
        check_toml_text(text, f"{what} {path}")
    return text


def _check_size(p: Path, what: str, size: int, data: bool) -> None:
    if forced():
        return
    cap = MAX_DATA_BYTES if data else MAX_TABLE_BYTES
    if size > cap:
        raise UserError(f"{what} {p} is {mb(size)}, over the cap of {mb(cap)} for "
                        f"{'data' if data else 'models and tables'}; add --force to read it anyway")
