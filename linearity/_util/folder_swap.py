"""The steps of an output folder that appears at once (:mod:`linearity._util.outputs`): the
checks of the target, the user's files carried over, fsync, the atomic swap
(``renameat2(RENAME_EXCHANGE)``) with signals held, and the recovery of a killed run."""
from __future__ import annotations

import contextlib
import errno
import os
import shutil
import stat
import sys
from collections.abc import Iterator
from pathlib import Path

from .atomic import umask
from .errors import UserError
from .locks import LOCK_NAME
from .paths import file_kind, hidden

MANIFEST = ".linearity-{command}.json"


def _not_carried(name: str, command: str) -> bool:
    """Names inside an old output folder never carried into the new one: earlier versions'
    staging folders of ``command`` and their lock file."""
    return name.startswith(f".staging-{command}-") or name == LOCK_NAME


#: hidden entries of linearity's own that do not make a folder "not empty"
_OWN_HIDDEN = (".staging-", ".linearity")


def check_folder_target(out: Path) -> None:
    """Refuse an output folder that is a symbolic link, a file or a special file."""
    try:
        st = os.lstat(out)
    except FileNotFoundError:
        return
    except OSError as e:
        raise UserError(f"cannot write into {out}: {e.strerror or e}") from None
    if stat.S_ISLNK(st.st_mode):
        raise UserError(f"cannot write into {out}: it is a symbolic link (never replaced); give the "
                        "folder it points to, or another output folder (--out)")
    if stat.S_ISREG(st.st_mode):
        raise UserError(f"cannot write into {out}: it is a file, not a folder; give another output "
                        "folder (--out)")
    if not stat.S_ISDIR(st.st_mode):
        raise UserError(f"cannot write into {out}: it is {file_kind(st.st_mode)}, not a folder (never "
                        "replaced); give another output folder (--out)")


def check_replaceable(out: Path, command: str) -> None:
    """An existing output folder is replaced only if it is empty or was written by linearity
    (it has ``report.json`` or the command's manifest)."""
    try:
        names = os.listdir(out)
    except OSError as e:
        raise UserError(f"cannot write into {out}: {e.strerror or e}") from None
    if "report.json" in names or MANIFEST.format(command=command) in names \
            or all(n.startswith(_OWN_HIDDEN) for n in names):
        return
    raise UserError(f"cannot write into {out}: it is not empty and not a folder written by linearity "
                    f"{command} (it has no report.json); give another output folder (--out) or "
                    "remove it")


def recover(out: Path) -> None:
    """A run killed between the two renames of the fallback left no DIR and the old folder as
    ``.DIR.old-*``: put it back (we hold the folder's lock)."""
    if os.path.lexists(out):
        return
    old = [p for p in stale_siblings(out) if p.name.startswith(hidden(Path(os.path.abspath(out)).name, "old-"))]
    if old:
        newest = max(old, key=lambda p: p.stat().st_mtime)
        with contextlib.suppress(OSError):
            os.rename(newest, out)


def stale_siblings(out: Path) -> list[Path]:
    """Hidden staging and set-aside folders of ``out`` left by a killed run."""
    parent = Path(os.path.dirname(os.path.abspath(out)))
    base = hidden(Path(os.path.abspath(out)).name, "")
    found = []
    with contextlib.suppress(OSError):
        for e in os.scandir(parent):
            if (e.name.startswith(base + "tmp-") or e.name.startswith(base + "old-")) \
                    and e.is_dir(follow_symlinks=False):
                found.append(Path(e.path))
    return found


def carry_over(out: Path, staging: Path, runs: set[str], command: str) -> None:
    """Hard-link (or copy, where links are refused) the entries of the old folder ``out`` that
    are not linearity's — not written by this run, not listed in the previous run's manifest
    (``runs``), not the manifest — into ``staging``, folders recursively, symbolic links as
    links."""
    skip = runs | {MANIFEST.format(command=command)}

    def link(src: str, dst: str) -> None:
        try:
            os.link(src, dst, follow_symlinks=False)
        except OSError:
            shutil.copy2(src, dst, follow_symlinks=False)

    def copy(src: Path, dst: Path, top: bool) -> None:
        for e in os.scandir(src):
            if top and (e.name in skip or _not_carried(e.name, command)):
                continue
            target = dst / e.name
            st = e.stat(follow_symlinks=False)
            if stat.S_ISLNK(st.st_mode):
                os.symlink(os.readlink(e.path), target)
            elif stat.S_ISDIR(st.st_mode):
                os.mkdir(target)
                copy(Path(e.path), target, False)
                os.chmod(target, stat.S_IMODE(st.st_mode))
            elif stat.S_ISREG(st.st_mode):
                link(e.path, str(target))
            else:
                raise UserError(f"cannot replace {out}: it holds {e.path}, {file_kind(st.st_mode)}, which "
                                "a new run cannot carry over; move it out of the folder")
    copy(out, staging, True)


def fsync_tree(root: Path, files: list[str]) -> None:
    """fsync the run's ``files`` in ``root`` and every folder under ``root`` (``root`` last);
    files carried over are links to data already on disk."""
    for n in files:
        fd = os.open(root / n, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    for dirpath, _dirs, _names in os.walk(root, topdown=False):
        fsync_dir(Path(dirpath))


def fsync_dir(folder: Path) -> None:
    """fsync a folder (its entries); ignored where folders cannot be synced."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def folder_mode(folder: Path) -> int:
    """The mode of the folder a run replaces (kept, without setuid), or ``mkdir``'s."""
    try:
        return stat.S_IMODE(os.stat(folder).st_mode) & ~stat.S_ISUID
    except OSError:
        return 0o777 & ~umask()


#: ``renameat2`` flag: exchange the two names atomically (Linux ≥ 3.15, glibc ≥ 2.28)
RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def exchange(a: Path, b: Path) -> bool:
    """Swap the folders ``a`` and ``b`` in one step (Linux ``renameat2(RENAME_EXCHANGE)``).
    False where that is not available (another system, an old C library or kernel, a file
    system without it): the caller then renames twice."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.EOPNOTSUPP, getattr(errno, "ENOTSUP", errno.EOPNOTSUPP)):
        return False
    raise OSError(err, os.strerror(err), str(b))


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP while folders are swapped: a signal that arrives is
    noted and raised again (to the handlers that were in place) when the block ends, so that
    Ctrl-C cannot fall between the two renames of the fallback.  Python runs signal handlers
    in the main thread only, so this works there (elsewhere it does nothing); a thread mask
    (``pthread_sigmask``) would not do, as another thread may take the signal."""
    import signal
    import threading
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    saved: dict[int, object] = {}
    for sig in (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", None)):
        if sig is None:
            continue
        with contextlib.suppress(ValueError, OSError):
            saved[sig] = signal.signal(sig, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)  # type: ignore[arg-type]
        for sig in dict.fromkeys(pending):
            signal.raise_signal(sig)
