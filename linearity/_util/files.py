"""Output files, written completely or not at all.

* :func:`atomic_write` / :func:`save_figure`: one file — a temporary file in the same folder,
  then an atomic rename.
* :func:`outputs` / :func:`output_folder`: the files of one run as a unit.  Every file is
  written into a staging place first (a hidden sibling file, or a hidden staging folder
  inside the output folder); only when the whole run succeeded are they moved into place,
  and for an output folder a manifest ``.linearity-<command>.json`` is written last.  Files
  that an earlier run of the same command left in that folder (listed in its manifest) and
  that this run did not write again are removed.  If anything fails (an error, a full disk,
  Ctrl-C) no new file appears and the old ones are left as they were.  Locks
  (``fcntl.flock``, held for the whole run): a run that owns a folder locks the folder
  exclusively, a run writing single files locks each file (``.<name>.linearity.lock``, removed
  afterwards) and its folder shared — so a second run into the same output folder, or writing
  the same file, is refused instead of mixing its files with the first one's, while runs
  writing different files into one folder go ahead.  The same path named twice
  (``--csv x.png --plot x.png``) is refused.

Modes: a new file gets the mode the umask gives (0644 under umask 022), a replaced file
keeps its mode.  Every failure is a :class:`UserError` naming the path and the cause.

Usage from a command::

    with output_folder(out, "optimize") as run:          # a folder of its own
        write_urdf(robot, pi, run.path("robot.urdf"))    # write to the staged path
        atomic_write(run.path("report.json"), text)
        shown = run.final(run.path("report.json"))       # the path it will have
    # here every file is in place, with the manifest written last

    with outputs("simulate") as run:                     # loose files named by options
        csv = run.file(args.csv, "--csv")                # None stays None
        plot = run.file(args.plot, "--plot")
"""
from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import re
import secrets
import shutil
import stat
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from .errors import UserError

#: Names of designs, runs and other things that become file names.
SAFE_NAME = re.compile(r"^[A-Za-z0-9._-]+$")
LOCK_NAME = ".linearity.lock"
MANIFEST = ".linearity-{command}.json"


# ---------------------------------------------------------------------- single files
def atomic_write(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write text (UTF-8) or bytes to ``path`` atomically."""
    path = Path(path)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    return _atomic(path, lambda tmp: Path(tmp).write_bytes(raw))


def save_figure(fig, path: str | os.PathLike, dpi: int = 130, tight: bool = True) -> Path:
    """Save a matplotlib figure to ``path`` atomically (format from the suffix, default png)
    and close it.  ``tight``: crop to the drawn area (``bbox_inches="tight"``, a second draw)."""
    import sys
    path = Path(path)
    suffix = path.suffix or ".png"
    try:
        return _atomic(path, lambda tmp: fig.savefig(tmp, dpi=dpi, bbox_inches="tight" if tight else None,
                                                      format=suffix.lstrip(".")), suffix=suffix)
    except ValueError as e:  # unknown image format
        raise UserError(f"cannot write figure {path}: {e}") from None
    finally:
        plt = sys.modules.get("matplotlib.pyplot")   # a figure() figure is not pyplot's to close
        if plt is not None:
            plt.close(fig)


def figure(figsize: tuple[float, float]):
    """A matplotlib ``Figure`` on an Agg canvas, without importing ``pyplot`` (0.7 s of import
    and its global figure registry: the figure is freed when it is dropped)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def pyplot():
    """matplotlib.pyplot with the non-interactive Agg backend."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def safe_name(name: str, what: str = "name") -> str:
    """``name`` if it is a plain file-name part (``[A-Za-z0-9._-]+``, not ``.``/``..``);
    :class:`UserError` otherwise (it would escape the output folder or be a hidden file)."""
    if not isinstance(name, str) or not SAFE_NAME.match(name) or name.startswith("."):
        raise UserError(f"{what}: {name!r} is not a usable name: use letters, digits, '.', '_' "
                        "and '-' only (it becomes a file name), not starting with '.'")
    return name


def new_file_mode() -> int:
    """The mode ``open()`` would give a new file under the current umask (0644 under 022)."""
    return 0o666 & ~_umask()


def _umask() -> int:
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


def _mode_for(target: Path) -> int:
    try:
        return stat.S_IMODE(os.stat(target).st_mode)
    except OSError:
        return new_file_mode()


def _refuse_folder(path: Path, what: str | None = None) -> None:
    if path.is_dir():
        raise UserError(f"{what + ': ' if what else ''}cannot write {path}: it is a folder; give a file name")


def _atomic(path: Path, write: Callable[[str], object], suffix: str = ".tmp") -> Path:
    _refuse_folder(path)
    folder = path.parent if str(path.parent) else Path(".")
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=suffix)
        os.close(fd)
        write(tmp)
        os.chmod(tmp, _mode_for(path))
        os.replace(tmp, path)
        tmp = None
    except OSError as e:
        raise UserError(f"cannot write {path}: {e.strerror or e}") from None
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
    return path


# ---------------------------------------------------------------------- locks
def _lock_folder(folder: Path, exclusive: bool) -> int:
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


def _lock_file(target: Path) -> tuple[Path, int]:
    """An exclusive ``flock`` on ``.<name>.linearity.lock`` next to ``target`` (removed when
    released): two runs writing the same file are refused."""
    lock = target.parent / f".{target.name}{LOCK_NAME}"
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
                raise UserError(f"another linearity run is writing {target}; wait for it to finish "
                                "or choose another file") from None
            raise UserError(f"cannot lock {lock}: {e.strerror or e}") from None
        try:  # the file we locked may have been removed by the run that just finished
            if os.fstat(fd).st_ino == os.stat(lock).st_ino:
                return lock, fd
        except OSError:
            pass
        os.close(fd)


def _release(lock: Path | None, fd: int) -> None:
    if lock is not None:
        with contextlib.suppress(OSError):
            os.unlink(lock)
    os.close(fd)


# ---------------------------------------------------------------------- runs
class Outputs:
    """The output files of one run; see the module docstring.  Use :func:`outputs` or
    :func:`output_folder` (context managers) rather than this class directly."""

    def __init__(self, command: str, folder: str | os.PathLike | None = None):
        self.command = safe_name(command, "command")
        self.token = secrets.token_hex(4)
        self._targets: dict[Path, tuple[Path, str]] = {}  # final → (staged, what)
        self._locks: dict[Path, tuple[Path | None, int]] = {}  # folder or file → (lock file, fd)
        self._created: list[Path] = []  # folders this run created (removed again if left empty)
        self.folder: Path | None = None
        self._staging: Path | None = None
        if folder is not None:
            self.folder = Path(folder)
            if self.folder.exists() and not self.folder.is_dir():
                raise UserError(f"cannot write into {self.folder}: it is a file, not a folder")
            self._ensure_folder(self.folder, exclusive=True)
            self._staging = self.folder / f".staging-{self.command}-{self.token}"
            try:
                self._staging.mkdir()
            except OSError as e:
                self.abort()
                raise UserError(f"cannot write into {self.folder}: {e.strerror or e}") from None

    # -------------------------------------------------------------- registering files
    def path(self, name: str) -> Path:
        """The staged path of ``name`` (a plain file name) in the output folder."""
        if self.folder is None:
            raise TypeError("path() needs an output folder; use file() for loose files")
        return self._register(self.folder / safe_name(name, "output file name"), name)

    def file(self, target: str | os.PathLike | None, what: str = "output") -> Path | None:
        """The staged path to write instead of ``target`` (``None`` passes through); ``what``
        (the option, e.g. ``--csv``) names it in errors."""
        if target is None:
            return None
        return self._register(Path(target), what)

    def final(self, staged: str | os.PathLike) -> Path:
        """The final path of a staged path (for messages and reports)."""
        staged = Path(staged)
        for final, (st, _) in self._targets.items():
            if st == staged:
                return final
        return staged

    @property
    def files(self) -> list[Path]:
        """Final paths of the registered files, in registration order."""
        return list(self._targets)

    def _register(self, target: Path, what: str) -> Path:
        if not target.name or target.name in (".", ".."):
            raise UserError(f"{what}: {target} is not a file name")
        _refuse_folder(target, what)
        key = Path(os.path.realpath(target))
        for final, (staged, other) in self._targets.items():
            if Path(os.path.realpath(final)) == key:
                if other == what:
                    return staged  # the same output asked for again
                raise UserError(f"{what} and {other} both name {target}; give different files")
        if self.folder is not None and self._staging is not None and target.parent == self.folder:
            staged = self._staging / target.name
        else:
            self._ensure_folder(target.parent if str(target.parent) else Path("."))
            key_t = Path(os.path.normpath(target))
            if key_t not in self._locks:
                self._locks[key_t] = _lock_file(target)
            staged = target.parent / f".{target.stem}.{self.token}.part{target.suffix}"
        self._targets[target] = (staged, what)
        return staged

    def _ensure_folder(self, folder: Path, exclusive: bool = False) -> None:
        folder = Path(os.path.normpath(folder))
        if folder in self._locks:
            return
        missing = []
        p = folder
        while not p.exists() and p != p.parent:
            missing.append(p)
            p = p.parent
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise UserError(f"cannot create folder {folder}: {e.strerror or e}") from None
        self._created += missing
        self._locks[folder] = (None, _lock_folder(folder, exclusive))

    # -------------------------------------------------------------- the end
    def commit(self) -> None:
        """Move every staged file into place (old ones set aside, restored if this fails),
        remove the previous run's leftovers, write the manifest last."""
        placed: list[tuple[Path, Path | None]] = []  # (final, backup or None)
        backups_dir = None
        try:
            for final, (staged, _what) in self._targets.items():
                if not staged.exists():
                    continue  # registered but not written (e.g. a plot that had nothing to show)
                os.chmod(staged, _mode_for(final))
            backups_dir = Path(tempfile.mkdtemp(prefix=".old-", dir=self._staging)) if self._staging \
                else None
            for final, (staged, _what) in self._targets.items():
                if not staged.exists():
                    continue
                backup = None
                if final.exists():
                    backup = (backups_dir or final.parent) / (f".{final.name}.{self.token}.old"
                                                              if backups_dir is None else final.name)
                    os.replace(final, backup)
                placed.append((final, backup))
                os.replace(staged, final)
            if self.folder is not None:
                written = [f.name for f in self._targets if f.exists() and f.parent == self.folder]
                for name in self._previous_files():
                    old = self.folder / name
                    if name not in written and old.is_file() and backups_dir is not None:
                        backup = backups_dir / name
                        os.replace(old, backup)
                        placed.append((old, backup))
                manifest = {"command": self.command, "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                            "files": written}
                atomic_write(self.folder / MANIFEST.format(command=self.command),
                             json.dumps(manifest, indent=2) + "\n")
        except BaseException as e:  # roll back: old files return, new ones go
            for final, backup in reversed(placed):
                with contextlib.suppress(OSError):
                    if backup is None:
                        os.unlink(final)
                    else:
                        os.replace(backup, final)
            self.abort()
            if not isinstance(e, (OSError, UserError)):
                raise  # an interrupt: nothing was changed
            msg = e.strerror if isinstance(e, OSError) and e.strerror else str(e)
            raise UserError(f"cannot write the outputs of {self.command}: {msg}; nothing was changed") from None
        for _final, backup in placed:
            if backup is not None:
                with contextlib.suppress(OSError):
                    os.unlink(backup)
        self.abort()  # removes staging, releases locks

    def _previous_files(self) -> list[str]:
        if self.folder is None:
            return []
        try:
            data = json.loads((self.folder / MANIFEST.format(command=self.command)).read_text())
            names = data.get("files", []) if isinstance(data, dict) else []
        except (OSError, ValueError):
            return []
        return [n for n in names if isinstance(n, str) and SAFE_NAME.match(n) and not n.startswith(".")]

    def abort(self) -> None:
        """Remove everything staged, folders this run created and left empty, and the locks."""
        if self._staging is not None:
            shutil.rmtree(self._staging, ignore_errors=True)
        for _final, (staged, _) in self._targets.items():
            if staged.exists() and staged.parent != self._staging:
                with contextlib.suppress(OSError):
                    os.unlink(staged)
        for lock, fd in reversed(list(self._locks.values())):
            _release(lock, fd)
        self._locks.clear()
        for p in self._created:  # deepest first
            with contextlib.suppress(OSError):
                p.rmdir()
        self._created.clear()


@contextlib.contextmanager
def outputs(command: str) -> Iterator[Outputs]:
    """A run writing loose files (each named by an option): ``run.file(target, what)``."""
    run = Outputs(command)
    try:
        yield run
    except BaseException:
        run.abort()
        raise
    run.commit()


@contextlib.contextmanager
def output_folder(folder: str | os.PathLike, command: str) -> Iterator[Outputs]:
    """A run writing a folder of its own: ``run.path(name)``; a manifest is written last and
    the previous run's other files are removed."""
    run = Outputs(command, folder)
    try:
        yield run
    except BaseException:
        run.abort()
        raise
    run.commit()
