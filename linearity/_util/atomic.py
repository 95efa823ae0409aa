"""Single files written completely or not at all (a temporary file in the same folder, then an
atomic rename), with the mode a new file gets (the umask's) or the one it replaces."""
from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path

from .errors import UserError
from .paths import check_output, hidden

_displayed: dict[str, Path] = {}  # staged path → final path (for messages)


def shown(path: Path) -> Path:
    """The final path of a staged output (for messages), or ``path`` itself."""
    return _displayed.get(os.path.normpath(path), path)


def remember_shown(staged: Path, final: Path) -> None:
    """Name ``final`` in the messages about the staged output ``staged``."""
    _displayed[os.path.normpath(staged)] = final


def forget_shown(staged: Path) -> None:
    _displayed.pop(os.path.normpath(staged), None)


# ---------------------------------------------------------------------- single files
def atomic_write(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write text (UTF-8) or bytes to ``path`` atomically."""
    path = Path(path)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    return _atomic(path, lambda tmp: Path(tmp).write_bytes(raw))


def write_output(path: str | os.PathLike, data: str | bytes, what: str) -> Path:
    """Write ``data`` to the (staged) output ``path``; a write error (a full disk, ``ulimit -f``,
    a quota) is a :class:`UserError` naming ``what`` and the path."""
    p = Path(path)
    try:
        if isinstance(data, bytes):
            p.write_bytes(data)
        else:
            p.write_text(data, encoding="utf-8")
    except OSError as e:
        raise UserError(f"cannot write {what} {shown(p)}: {e.strerror or e}") from None
    return p


def new_file_mode() -> int:
    """The mode ``open()`` would give a new file under the current umask (0644 under 022)."""
    return 0o666 & ~umask()


def umask() -> int:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    old = os.umask(0o022)  # no /proc: read it by setting it (briefly)
    os.umask(old)
    return old


def mode_for(target: Path) -> int:
    """The mode of the file that ``target`` replaces (without setuid/setgid), or a new one's."""
    try:
        return stat.S_IMODE(os.stat(target).st_mode) & ~(stat.S_ISUID | stat.S_ISGID)
    except OSError:
        return new_file_mode()


def _atomic(path: Path, write: Callable[[str], object], suffix: str = ".tmp") -> Path:
    check_output(path)
    folder = path.parent if str(path.parent) else Path(".")
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=hidden(path.name, ""), suffix=suffix[:16])
        os.close(fd)
        write(tmp)
        os.chmod(tmp, mode_for(path))
        os.replace(tmp, path)
        tmp = None
    except OSError as e:
        raise UserError(f"cannot write {shown(path)}: {e.strerror or e}") from None
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
    return path
