"""Output files, written completely or not at all.

* :func:`atomic_write` / :func:`save_figure`: one file — a temporary file in the same folder,
  then an atomic rename.
* :func:`outputs`: the loose files of one run (each named by an option) as a unit.  Every file
  is written to a hidden sibling (``.NAME.<token>.part``) first; only when the whole run
  succeeded are they moved into place, the old ones set aside and restored if a move fails.
  If anything fails (an error, a full disk, Ctrl-C) no new file appears and the old ones are
  left as they were.
* :func:`output_folder`: a folder of its own (``optimize --out DIR``), which appears at once.
  The run builds it in a hidden sibling folder ``.DIR.tmp-XXXX`` (same file system), writes a
  manifest ``.linearity-<command>.json`` last, fsyncs it, and then renames it to DIR (a new
  DIR) or swaps it with the old DIR in one step (Linux ``renameat2(RENAME_EXCHANGE)``; where
  that is missing, two renames: old DIR → ``.DIR.old-XXXX``, new → DIR, with signals held in
  between) and removes the old folder.  A reader sees the old folder or the new one, never a
  mixture (a run killed between the two renames leaves the old folder as ``.DIR.old-XXXX``:
  the next run puts it back first).  An existing DIR is replaced only if it is empty or written by linearity (it has
  ``report.json`` or the manifest); the entries of the old folder that are neither written by
  this run nor listed in the old manifest (the user's own files) are carried over as hard
  links.  DIR must not be a symbolic link, a file or a special file, nor hold the current
  folder or an input of the run that would not be carried over.  The folder's mode: ``mkdir``'s
  (umask) for a new folder, the old one's for a replaced folder.  Leftover ``.DIR.tmp-*`` and
  ``.DIR.old-*`` folders of a killed run are removed by the next run into DIR.

Locks (``fcntl.flock``, held for the whole run): a folder run locks ``.DIR.linearity.lock``
beside DIR and DIR itself (if it exists) exclusively; a run writing single files locks each
file (``.<name>.linearity.lock``, removed afterwards) and its folder shared, and is refused
while a folder run builds that folder — so a second run into the same output folder, or
writing the same file, is refused instead of mixing its files with the first one's, while
runs writing different files into one folder go ahead.  The same path named twice
(``--csv x.png --plot x.png``) is refused.

Modes: a new file gets the mode the umask gives (0644 under umask 022), a replaced file
keeps its mode, without setuid/setgid bits.  Every failure is a :class:`UserError` naming the
path and the cause.

Every output is checked first (:func:`check_output`): it must not be an input of the same run
(:func:`run_scope` remembers the inputs read through :func:`read_input`, resolved through
symbolic links; checked again when the run commits), an existing non-regular file (a device,
FIFO, socket or folder is never replaced), or a name too long for the file system.  ``-``
names standard output for text outputs (``Outputs.file(…, stdout=True)``).

Inputs: :func:`read_input` reads regular files only, non-blocking (a FIFO is refused, never
waited on), within a size cap (:data:`MAX_TABLE_BYTES` for models and tables,
:data:`MAX_DATA_BYTES` for data, after a memory estimate); ``--force`` (:func:`run_scope`)
lifts the caps.  A missing file, a symbolic-link loop, a folder, a FIFO and a device each get
their own message.

Usage from a command::

    with output_folder(out, "optimize") as run:          # a folder of its own
        write_urdf(robot, pi, run.path("robot.urdf"))    # write to the staged path
        atomic_write(run.path("report.json"), text)
        shown = run.final(run.path("report.json"))       # the path it will have
    # here the whole folder is in place, swapped in at once

    with outputs("simulate") as run:                     # loose files named by options
        csv = run.file(args.csv, "--csv")                # None stays None
        plot = run.file(args.plot, "--plot")
"""
from __future__ import annotations

import contextlib
import contextvars
import errno
import fcntl
import hashlib
import json
import os
import re
import secrets
import shutil
import stat
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from .errors import UserError

#: Names of designs, runs and other things that become file names.
SAFE_NAME = re.compile(r"^[A-Za-z0-9._-]+$")
LOCK_NAME = ".linearity.lock"
MANIFEST = ".linearity-{command}.json"
#: Longest file name (bytes) and path (bytes) an output may have.
NAME_MAX = 255
PATH_MAX = 4096
#: Size caps of inputs (bytes), lifted by ``--force``: models and tables (URDF, TOML, JSON,
#: DH, SRDF, weights, designs) and data (identification CSV).
MAX_TABLE_BYTES = 50 * 1024 ** 2
MAX_DATA_BYTES = 2 * 1024 ** 3
STDOUT = "-"


# ---------------------------------------------------------------------- one run's inputs
class _Run:
    def __init__(self, force: bool, trust_xacro: bool = False) -> None:
        self.force = force
        self.trust_xacro = trust_xacro
        self.inputs: dict[str, str] = {}  # resolved path → what it was read as
        self.stdout_taken = False


#: the current run: a context variable, not a module global, so that a run is explicit state of
#: the caller's context (a thread started inside a run starts without one, as a Dask worker does)
_RUN: contextvars.ContextVar[_Run | None] = contextvars.ContextVar("linearity_run", default=None)


@contextlib.contextmanager
def run_scope(force: bool = False, trust_xacro: bool = False) -> Iterator[None]:
    """One command run (the CLI wraps every command in it): inputs read in it are remembered
    and no output of the run may replace one; ``force`` lifts the input size caps;
    ``trust_xacro`` expands ``.xacro`` files with xacro's own Python (``--trust-xacro``)."""
    token = _RUN.set(_Run(force, trust_xacro))
    try:
        yield
    finally:
        _RUN.reset(token)


def note_input(path: str | os.PathLike, what: str = "input") -> None:
    """Remember ``path`` as an input of the current run (outside :func:`run_scope`: nothing)."""
    run = _RUN.get()
    if run is not None:
        run.inputs.setdefault(os.path.realpath(path), what)


def forced() -> bool:
    """Whether the current run was given ``--force``."""
    run = _RUN.get()
    return bool(run and run.force)


def trusted_xacro() -> bool:
    """Whether the current run was given ``--trust-xacro``."""
    run = _RUN.get()
    return bool(run and run.trust_xacro)


def stdout_taken() -> bool:
    """Whether an output of the current run is standard output (``-``): summaries then go to
    stderr."""
    run = _RUN.get()
    return bool(run and run.stdout_taken)


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "a special file"


def check_input(p: Path, what: str) -> None:
    """Refuse (:class:`UserError`) an input path that is missing, a symbolic-link loop, a
    folder, a FIFO, a device or a socket, each with its own message."""
    try:
        st = os.stat(p)
    except ValueError:  # an embedded NUL byte
        raise UserError(f"{what}: the file name {_short(repr(str(p)))} holds a NUL byte") from None
    except FileNotFoundError:
        if os.path.islink(p):
            raise UserError(f"{what} {p} is a symbolic link to a missing file") from None
        raise UserError(f"{what} not found: {p}") from None
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise UserError(f"{what} {p} is a symbolic link loop; point it at a file") from None
        if e.errno == errno.ENAMETOOLONG:
            raise UserError(f"{what}: the file name {_short(str(p))} is too long") from None
        raise UserError(f"cannot read {what} {p}: {e.strerror or e}") from None
    if not stat.S_ISREG(st.st_mode):
        how = ("; give the file inside it" if stat.S_ISDIR(st.st_mode) else
               "; save the data to a regular file first" if stat.S_ISFIFO(st.st_mode) else "")
        raise UserError(f"{what} {p} is {_kind(st.st_mode)}, not a regular file{how}")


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
            raise UserError(f"{what} {p} is {_kind(st.st_mode)}, not a regular file")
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


#: TOML inputs: the largest file (bytes) and the deepest nesting (brackets, or the parts of a
#: dotted key) read; ``tomllib`` takes quadratic time in a key's depth.  ``--force`` lifts both.
MAX_TOML_BYTES = 4 * 1024 ** 2
MAX_TOML_DEPTH = 64
_TOML_TOKEN = re.compile(r'"""|\'\'\'|\\.|["\'#\n\[\]{}.=,]')


def check_toml_text(text: str, what: str) -> None:
    """Refuse (:class:`UserError`) TOML text over :data:`MAX_TOML_BYTES` or nested deeper than
    :data:`MAX_TOML_DEPTH` (tables, arrays, dotted keys), before ``tomllib`` parses it; one
    pass over its punctuation, strings and comments skipped."""
    if forced():
        return
    if len(text) > MAX_TOML_BYTES:
        raise UserError(f"{what} is {_mb(len(text))}, over the cap of {_mb(MAX_TOML_BYTES)} for TOML "
                        "files; add --force to read it anyway")
    depth = deepest = dots = 0
    quote: str | None = None
    comment = value = False
    for m in _TOML_TOKEN.finditer(text):
        t = m.group(0)
        if comment:
            comment = t != "\n"
            continue
        if quote is not None:
            if t == quote or (t == "\n" and len(quote) == 1):
                quote = None
            continue
        if t in ('"', "'", '"""', "\'\'\'"):
            quote = t
        elif t == "#":
            comment = True
        elif t in "[{":
            depth += 1
        elif t in "]}":
            depth = max(depth - 1, 0)
        elif t == "." and not value:
            dots += 1
        elif t == "=":
            value = True
        if t in ("\n", ",", "{"):
            value, dots = False, 0
        deepest = max(deepest, depth + dots)
        if deepest > MAX_TOML_DEPTH:
            raise UserError(f"{what} is nested more than {MAX_TOML_DEPTH} levels deep (tables, arrays or "
                            "dotted keys); flatten it, or add --force to read it anyway")


def _check_size(p: Path, what: str, size: int, data: bool) -> None:
    if forced():
        return
    cap = MAX_DATA_BYTES if data else MAX_TABLE_BYTES
    if size > cap:
        raise UserError(f"{what} {p} is {_mb(size)}, over the cap of {_mb(cap)} for "
                        f"{'data' if data else 'models and tables'}; add --force to read it anyway")


def _mb(b: float) -> str:
    return f"{b / 1024 ** 2:.3g} MB" if b < 1024 ** 3 else f"{b / 1024 ** 3:.3g} GB"


def _short(s: str, n: int = 60) -> str:
    return s if len(s) <= n else s[:n] + "…"


# ---------------------------------------------------------------------- output checks
def check_output(path: str | os.PathLike, what: str | None = None) -> Path:
    """Refuse (:class:`UserError`) an output path that is too long, an existing non-regular
    file (device, FIFO, socket, folder) or an input of the current run."""
    p = Path(path)
    label = f"{what}: " if what else ""
    raw = os.fsencode(str(p))
    if len(raw) > PATH_MAX or any(len(os.fsencode(part)) > NAME_MAX for part in p.parts):
        raise UserError(f"{label}cannot write {_short(str(p))}: the file name is too long (at most "
                        f"{NAME_MAX} bytes per name, {PATH_MAX} in all)")
    try:
        st = os.stat(p)
    except FileNotFoundError:
        st = None
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise UserError(f"{label}cannot write {p}: it is a symbolic link loop") from None
        if e.errno == errno.ENAMETOOLONG:
            raise UserError(f"{label}cannot write {_short(str(p))}: the file name is too long") from None
        st = None  # e.g. a parent that is a file: the write reports it
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise UserError(f"{label}cannot write {p}: it is a folder; give a file name")
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise UserError(f"{label}cannot write {p}: it is {_kind(st.st_mode)}, not a regular file; "
                        "give a file name (it is never replaced)")
    _refuse_input(p, label)
    return p


def _refuse_input(p: Path, label: str) -> None:
    run = _RUN.get()
    if run is None:
        return
    src = run.inputs.get(os.path.realpath(p))
    if src is not None:
        raise UserError(f"{label}cannot write {p}: it is an input of this run ({src}); writing it "
                        "would destroy the input: give another file name")


def _hidden(name: str, tag: str) -> str:
    """A hidden sibling name ``.NAME.TAG`` that stays within :data:`NAME_MAX`."""
    if len(os.fsencode(name)) > NAME_MAX - 40 - len(tag):
        name = hashlib.sha1(os.fsencode(name)).hexdigest()[:16]
    return f".{name}.{tag}"


_displayed: dict[str, Path] = {}  # staged path → final path (for messages)


def _shown(path: Path) -> Path:
    return _displayed.get(os.path.normpath(path), path)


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
        raise UserError(f"cannot write {what} {_shown(p)}: {e.strerror or e}") from None
    return p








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
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=_hidden(path.name, ""), suffix=suffix[:16])
        os.close(fd)
        write(tmp)
        os.chmod(tmp, _mode_for(path))
        os.replace(tmp, path)
        tmp = None
    except OSError as e:
        raise UserError(f"cannot write {_shown(path)}: {e.strerror or e}") from None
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


def _lock_file(target: Path, folder: bool = False) -> tuple[Path, int]:
    """An exclusive ``flock`` on ``.<name>.linearity.lock`` next to ``target`` (removed when
    released): two runs writing the same file (or ``folder``: into the same output folder, which
    is swapped, so its own inode cannot carry the lock) are refused."""
    lock = target.parent / _hidden(target.name, LOCK_NAME[1:])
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


def _release(lock: Path | None, fd: int) -> None:
    if lock is not None:
        with contextlib.suppress(OSError):
            os.unlink(lock)
    os.close(fd)


# ---------------------------------------------------------------------- output folders
def _not_carried(name: str, command: str) -> bool:
    """Names inside an old output folder never carried into the new one: earlier versions'
    staging folders of ``command`` and their lock file."""
    return name.startswith(f".staging-{command}-") or name == LOCK_NAME


#: hidden entries of linearity's own that do not make a folder "not empty"
_OWN_HIDDEN = (".staging-", ".linearity")


def _check_folder_target(out: Path) -> None:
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
        raise UserError(f"cannot write into {out}: it is {_kind(st.st_mode)}, not a folder (never "
                        "replaced); give another output folder (--out)")


def _check_replaceable(out: Path, command: str) -> None:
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


def _probe_folder_run(folder: Path) -> None:
    """Refuse a single-file output into ``folder`` while a folder run is building ``folder``
    (it holds ``.<folder>.linearity.lock`` beside it; before it swaps, ``folder`` may not exist
    or be the old one)."""
    absf = Path(os.path.abspath(folder))
    if not absf.name:
        return
    lock = absf.parent / _hidden(absf.name, LOCK_NAME[1:])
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


def _recover(out: Path) -> None:
    """A run killed between the two renames of the fallback left no DIR and the old folder as
    ``.DIR.old-*``: put it back (we hold the folder's lock)."""
    if os.path.lexists(out):
        return
    old = [p for p in _stale_siblings(out) if p.name.startswith(_hidden(Path(os.path.abspath(out)).name, "old-"))]
    if old:
        newest = max(old, key=lambda p: p.stat().st_mtime)
        with contextlib.suppress(OSError):
            os.rename(newest, out)


def _stale_siblings(out: Path) -> list[Path]:
    """Hidden staging and set-aside folders of ``out`` left by a killed run."""
    parent = Path(os.path.dirname(os.path.abspath(out)))
    base = _hidden(Path(os.path.abspath(out)).name, "")
    found = []
    with contextlib.suppress(OSError):
        for e in os.scandir(parent):
            if (e.name.startswith(base + "tmp-") or e.name.startswith(base + "old-")) \
                    and e.is_dir(follow_symlinks=False):
                found.append(Path(e.path))
    return found


def _carry_over(out: Path, staging: Path, runs: set[str], command: str) -> None:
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
                raise UserError(f"cannot replace {out}: it holds {e.path}, {_kind(st.st_mode)}, which "
                                "a new run cannot carry over; move it out of the folder")
    copy(out, staging, True)


def _fsync_tree(root: Path, files: list[str]) -> None:
    """fsync the run's ``files`` in ``root`` and every folder under ``root`` (``root`` last);
    files carried over are links to data already on disk."""
    for n in files:
        fd = os.open(root / n, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    for dirpath, _dirs, _names in os.walk(root, topdown=False):
        _fsync_dir(Path(dirpath))


def _fsync_dir(folder: Path) -> None:
    """fsync a folder (its entries); ignored where folders cannot be synced."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _folder_mode(folder: Path) -> int:
    """The mode of the folder a run replaces (kept, without setuid), or ``mkdir``'s."""
    try:
        return stat.S_IMODE(os.stat(folder).st_mode) & ~stat.S_ISUID
    except OSError:
        return 0o777 & ~_umask()


#: ``renameat2`` flag: exchange the two names atomically (Linux ≥ 3.15, glibc ≥ 2.28)
RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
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
def _signals_held() -> Iterator[None]:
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
        self._stdout: tuple[Path, str] | None = None  # (staged file, what) for "-"
        if folder is not None:
            self.folder = Path(folder)
            try:
                self._open_folder()
            except BaseException:
                self.abort()
                raise

    def own_folder(self, folder: str | os.PathLike) -> Path:
        """Make ``folder`` this run's output folder (a run of loose files that also writes a
        folder of its own, ``identify --out``): files registered into it from now on are
        staged in its sibling staging folder and it appears at once, as with
        :func:`output_folder`.  Call it before registering files into ``folder``."""
        if self.folder is not None:
            raise TypeError("a run has one output folder")
        self.folder = Path(folder)
        self._open_folder()
        return self.folder

    # -------------------------------------------------------------- registering files
    def path(self, name: str) -> Path:
        """The staged path of ``name`` (a plain file name) in the output folder."""
        if self.folder is None:
            raise TypeError("path() needs an output folder; use file() for loose files")
        return self._register(self.folder / safe_name(name, "output file name"), name)

    def file(self, target: str | os.PathLike | None, what: str = "output",
             stdout: bool = False) -> Path | None:
        """The staged path to write instead of ``target`` (``None`` passes through); ``what``
        (the option, e.g. ``--csv``) names it in errors.  ``-`` is standard output if
        ``stdout`` (a text output; written when the run commits), an error otherwise."""
        if target is None:
            return None
        if str(target) == STDOUT:
            if not stdout:
                raise UserError(f"{what}: '-' (standard output) is not possible for this output; "
                                "give a file name")
            if self._stdout is not None:
                raise UserError(f"{what} and {self._stdout[1]} both name standard output ('-')")
            tmpdir = Path(tempfile.mkdtemp(prefix="linearity-stdout-"))
            self._stdout = (tmpdir / "out", what)
            run = _RUN.get()
            if run is not None:
                run.stdout_taken = True
            return self._stdout[0]
        return self._register(Path(target), what)

    # -------------------------------------------------------------- an output folder
    def _open_folder(self) -> None:
        """Check the output folder, lock it and make its hidden sibling staging folder."""
        assert self.folder is not None
        out = self.folder
        name = Path(os.path.abspath(out)).name
        if not name:
            raise UserError(f"cannot write into {out}: give a folder with a name (not the root)")
        _check_folder_target(out)
        parent = Path(os.path.dirname(os.path.abspath(out)))
        self._ensure_folder(parent, exclusive=False)
        lock, fd = _lock_file(out, folder=True)   # .DIR.linearity.lock beside DIR
        self._locks[lock] = (lock, fd)
        _recover(out)
        if os.path.isdir(out):   # single-file runs inside it hold a shared lock on it
            self._locks[Path(os.path.normpath(out))] = (None, _lock_folder(out, exclusive=True))
            _check_replaceable(out, self.command)
        self._refuse_inputs_inside()
        for old in _stale_siblings(out):   # left by a killed run (we hold the lock)
            shutil.rmtree(old, ignore_errors=True)
        try:
            self._staging = Path(tempfile.mkdtemp(prefix=_hidden(name, "tmp-"), dir=parent))
        except OSError as e:
            raise UserError(f"cannot write into {out}: {e.strerror or e}") from None

    def _refuse_inputs_inside(self, replaced: set[str] | None = None) -> None:
        """Refuse an existing folder that is (or holds) the current folder, or whose entry
        ``replaced`` (written by this run or the previous one: not carried over) holds an input
        of this run — replacing the folder would remove it."""
        assert self.folder is not None
        if not os.path.isdir(self.folder):
            return
        root = os.path.realpath(self.folder)
        prefix = root.rstrip(os.sep) + os.sep
        cwd = os.path.realpath(os.getcwd())
        if cwd == root or cwd.startswith(prefix):
            raise UserError(f"cannot replace {self.folder}: it is (or holds) the current folder; run "
                            "from another folder or give another output folder (--out)")
        replaced = set(replaced or ()) | set(self._previous_files()) | {MANIFEST.format(command=self.command)}
        run = _RUN.get()
        for src, what in (run.inputs.items() if run is not None else ()):
            if src.startswith(prefix) and src[len(prefix):].split(os.sep)[0] in replaced:
                raise UserError(f"cannot replace {self.folder}: it holds an input of this run ({what} "
                                f"{src}), which the new folder would not keep; give another output "
                                "folder (--out) or move the input out")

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
        check_output(target, what)
        key = Path(os.path.realpath(target))
        for final, (staged, other) in self._targets.items():
            if Path(os.path.realpath(final)) == key:
                if other == what:
                    return staged  # the same output asked for again
                raise UserError(f"{what} and {other} both name {target}; give different files")
        if self._staging is not None and self._in_folder(target):
            staged = self._staging / target.name
        else:
            _probe_folder_run(target.parent if str(target.parent) else Path("."))
            self._ensure_folder(target.parent if str(target.parent) else Path("."))
            key_t = Path(os.path.normpath(target))
            if key_t not in self._locks:
                self._locks[key_t] = _lock_file(target)
            staged = target.parent / _hidden(target.stem, f"{self.token}.part{target.suffix[:16]}")
        self._targets[target] = (staged, what)
        _displayed[os.path.normpath(staged)] = target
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
        """Put the run's outputs in place: the loose files one by one (the old ones set aside,
        restored if a move fails), then the output folder, if any, at once
        (:meth:`_prepare_folder`, :meth:`_swap_folder`); if that fails the loose files are
        rolled back too."""
        with contextlib.ExitStack() as held:  # signals held from the swap on: see below
            self._commit(held)

    def _commit(self, held: contextlib.ExitStack) -> None:
        placed: list[tuple[Path, Path | None]] = []  # (final, backup or None)
        old: Path | None = None
        try:
            for final, (_staged, what) in self._targets.items():
                check_output(final, what)  # inputs read after the outputs were registered
            exists = self._prepare_folder() if self.folder is not None else False
            for final, (staged, _what) in self._targets.items():
                if not staged.exists() or self._in_folder(final):
                    continue  # registered but not written (e.g. a plot that had nothing to show)
                os.chmod(staged, _mode_for(final))
            for final, (staged, _what) in self._targets.items():
                if not staged.exists() or self._in_folder(final):
                    continue
                backup = None
                if final.exists():
                    backup = final.parent / f".{final.name}.{self.token}.old"
                    os.replace(final, backup)
                placed.append((final, backup))
                os.replace(staged, final)
            if self.folder is not None:
                # Ctrl-C or SIGTERM from here on comes after the commit (rolled back or done),
                # never between the two renames of the fallback or between the swap and the end
                held.enter_context(_signals_held())
                old = self._swap_folder(exists)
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
        if self.folder is not None:
            _fsync_dir(Path(os.path.dirname(os.path.abspath(self.folder))))
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        self._write_stdout()
        self.abort()  # removes staging, releases locks

    def _in_folder(self, final: Path) -> bool:
        return self.folder is not None and os.path.normpath(final.parent) == os.path.normpath(self.folder)

    def _prepare_folder(self) -> bool:
        """Complete the staged folder: modes, the manifest, the user's own files carried over
        from the old folder, fsync.  Whether the output folder exists (to be swapped)."""
        assert self.folder is not None and self._staging is not None
        out, staging = self.folder, self._staging
        _check_folder_target(out)
        written = [f.name for f, (st, _) in self._targets.items() if st.exists() and self._in_folder(f)]
        self._refuse_inputs_inside(set(written))
        for final, (staged, _what) in self._targets.items():
            if staged.exists() and self._in_folder(final):
                os.chmod(staged, _mode_for(final))
        manifest = {"command": self.command, "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                    "files": written}
        atomic_write(staging / MANIFEST.format(command=self.command), json.dumps(manifest, indent=2) + "\n")
        exists = os.path.isdir(out)
        if exists:
            _check_replaceable(out, self.command)
            _carry_over(out, staging, set(written) | set(self._previous_files()), self.command)
        _fsync_tree(staging, [*written, MANIFEST.format(command=self.command)])
        os.chmod(staging, _folder_mode(out) if exists else 0o777 & ~_umask())
        return exists

    def _swap_folder(self, exists: bool) -> Path | None:
        """Rename the staged folder to the output folder, or swap the two (the old folder, to
        be removed, is returned)."""
        assert self.folder is not None and self._staging is not None
        out, staging = self.folder, self._staging
        old = None
        if not exists:
            os.rename(staging, out)   # atomic; fails if a non-empty out appeared meanwhile
        elif _exchange(staging, out):
            old = staging           # the old folder now has the staging name
        else:                       # no renameat2: two renames, the old one set aside first
            old = staging.parent / _hidden(Path(os.path.abspath(out)).name, f"old-{self.token}")
            os.rename(out, old)
            try:
                os.rename(staging, out)
            except BaseException:
                os.rename(old, out)
                raise
        self._staging = None
        return old

    def _write_stdout(self) -> None:
        if self._stdout is None or not self._stdout[0].exists():
            return
        sys.stdout.flush()
        with open(self._stdout[0], "rb") as f:
            shutil.copyfileobj(f, sys.stdout.buffer)
        sys.stdout.buffer.flush()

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
            _displayed.pop(os.path.normpath(staged), None)
            if staged.exists() and staged.parent != self._staging:
                with contextlib.suppress(OSError):
                    os.unlink(staged)
        if self._stdout is not None:
            shutil.rmtree(self._stdout[0].parent, ignore_errors=True)
            self._stdout = None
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
    """A run writing a folder of its own: ``run.path(name)``; the folder is built beside
    ``folder`` and appears (or replaces the old one) at once, see the module docstring."""
    run = Outputs(command, folder)
    try:
        yield run
    except BaseException:
        run.abort()
        raise
    run.commit()
