"""Output files, written completely or not at all.

* :func:`~linearity._util.atomic.atomic_write`: one file — a temporary file in the same folder,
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
(:func:`~linearity._util.run.run_scope` remembers the inputs read through
:func:`~linearity._util.reading.read_input`, resolved through
symbolic links; checked again when the run commits), an existing non-regular file (a device,
FIFO, socket or folder is never replaced), or a name too long for the file system.  ``-``
names standard output for text outputs (``Outputs.file(…, stdout=True)``).

The pieces: the run's state (:mod:`linearity._util.run`), the path checks
(:mod:`linearity._util.paths`), single files (:mod:`linearity._util.atomic`), the locks
(:mod:`linearity._util.locks`) and the folder swap (:mod:`linearity._util.folder_swap`).
Inputs are read by :mod:`linearity._util.reading`.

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
import json
import os
import secrets
import shutil
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from . import folder_swap as swap
from .atomic import atomic_write, forget_shown, mode_for, remember_shown, umask
from .errors import UserError
from .folder_swap import MANIFEST
from .locks import lock_file, lock_folder, probe_folder_run, release
from .paths import SAFE_NAME, check_output, hidden, safe_name
from .run import current_run

STDOUT = "-"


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
            run = current_run()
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
        swap.check_folder_target(out)
        parent = Path(os.path.dirname(os.path.abspath(out)))
        self._ensure_folder(parent, exclusive=False)
        lock, fd = lock_file(out, folder=True)   # .DIR.linearity.lock beside DIR
        self._locks[lock] = (lock, fd)
        swap.recover(out)
        if os.path.isdir(out):   # single-file runs inside it hold a shared lock on it
            self._locks[Path(os.path.normpath(out))] = (None, lock_folder(out, exclusive=True))
            swap.check_replaceable(out, self.command)
        self._refuse_inputs_inside()
        for old in swap.stale_siblings(out):   # left by a killed run (we hold the lock)
            shutil.rmtree(old, ignore_errors=True)
        try:
            self._staging = Path(tempfile.mkdtemp(prefix=hidden(name, "tmp-"), dir=parent))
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
        run = current_run()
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
            probe_folder_run(target.parent if str(target.parent) else Path("."))
            self._ensure_folder(target.parent if str(target.parent) else Path("."))
            key_t = Path(os.path.normpath(target))
            if key_t not in self._locks:
                self._locks[key_t] = lock_file(target)
            staged = target.parent / hidden(target.stem, f"{self.token}.part{target.suffix[:16]}")
        self._targets[target] = (staged, what)
        remember_shown(staged, target)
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
        self._locks[folder] = (None, lock_folder(folder, exclusive))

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
                os.chmod(staged, mode_for(final))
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
                held.enter_context(swap.signals_held())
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
            swap.fsync_dir(Path(os.path.dirname(os.path.abspath(self.folder))))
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
        swap.check_folder_target(out)
        written = [f.name for f, (st, _) in self._targets.items() if st.exists() and self._in_folder(f)]
        self._refuse_inputs_inside(set(written))
        for final, (staged, _what) in self._targets.items():
            if staged.exists() and self._in_folder(final):
                os.chmod(staged, mode_for(final))
        manifest = {"command": self.command, "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                    "files": written}
        atomic_write(staging / MANIFEST.format(command=self.command), json.dumps(manifest, indent=2) + "\n")
        exists = os.path.isdir(out)
        if exists:
            swap.check_replaceable(out, self.command)
            swap.carry_over(out, staging, set(written) | set(self._previous_files()), self.command)
        swap.fsync_tree(staging, [*written, MANIFEST.format(command=self.command)])
        os.chmod(staging, swap.folder_mode(out) if exists else 0o777 & ~umask())
        return exists

    def _swap_folder(self, exists: bool) -> Path | None:
        """Rename the staged folder to the output folder, or swap the two (the old folder, to
        be removed, is returned)."""
        assert self.folder is not None and self._staging is not None
        out, staging = self.folder, self._staging
        old = None
        if not exists:
            os.rename(staging, out)   # atomic; fails if a non-empty out appeared meanwhile
        elif swap.exchange(staging, out):
            old = staging           # the old folder now has the staging name
        else:                       # no renameat2: two renames, the old one set aside first
            old = staging.parent / hidden(Path(os.path.abspath(out)).name, f"old-{self.token}")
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
            forget_shown(staged)
            if staged.exists() and staged.parent != self._staging:
                with contextlib.suppress(OSError):
                    os.unlink(staged)
        if self._stdout is not None:
            shutil.rmtree(self._stdout[0].parent, ignore_errors=True)
            self._stdout = None
        for lock, fd in reversed(list(self._locks.values())):
            release(lock, fd)
        self._locks.clear()
        for p in self._created:  # deepest first
            with contextlib.suppress(OSError):
                p.rmdir()
        self._created.clear()


@contextlib.contextmanager
def _committed(run: Outputs) -> Iterator[Outputs]:
    """``run`` for the block: committed when it ends, aborted (nothing changed) if it raises."""
    try:
        yield run
    except BaseException:
        run.abort()
        raise
    run.commit()


@contextlib.contextmanager
def outputs(command: str) -> Iterator[Outputs]:
    """A run writing loose files (each named by an option): ``run.file(target, what)``."""
    with _committed(Outputs(command)) as run:
        yield run


@contextlib.contextmanager
def output_folder(folder: str | os.PathLike, command: str) -> Iterator[Outputs]:
    """A run writing a folder of its own: ``run.path(name)``; the folder is built beside
    ``folder`` and appears (or replaces the old one) at once, see the module docstring."""
    with _committed(Outputs(command, folder)) as run:
        yield run
