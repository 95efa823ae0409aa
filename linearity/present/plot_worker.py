"""The design figures drawn in a child process, off the critical path of ``linearity optimize``.

Importing matplotlib (0.5–2 s) and drawing the two PNGs costs more than the whole design
(imports, index, IPOPT, files).  :class:`FigureWorker` starts a child process at once, which
imports matplotlib while the caller loads the model and solves; the caller then
:meth:`~FigureWorker.submit`\\ s the report and the staged file paths, the child draws the
figures with the same function as the in-process path (the ``design.figures`` writer of
:mod:`linearity.present.text`, so the PNGs hold the same pixels) and the caller waits for it
before its outputs are committed.

* The mounting drawings of a design with catalogue parts (:mod:`linearity.present.drawings`)
  travel with the job as data (:class:`~linearity.present.drawings.LinkDrawing`) and are
  drawn after the figures, by the same function as in process.
* Start method: ``fork`` where it is safe and cheap (Linux, one thread: the child shares the
  imports already done, numpy and the package), otherwise a fresh interpreter (``spawn``,
  :mod:`subprocess`: macOS, Windows, a caller with threads such as a notebook kernel);
  ``FigureWorker(method="spawn")`` forces it.
* An error in the child (or its death) is a :class:`~linearity._util.errors.UserError` in the
  caller: one line, and the output folder is not written.
* Ctrl-C / SIGTERM: the child is in the caller's process group and dies with it (default signal
  handlers); leaving the ``with`` block (normally or by an exception) kills a child still
  running, and a child whose caller died reads end-of-file and exits.  No orphan is left.
* A ``spawn`` child reads the default matplotlib settings (``matplotlibrc``), not ``rcParams``
  changed in the caller: the library's :func:`linearity.design.optimize` draws in process
  unless it is given a worker (``plots=FigureWorker()``).

>>> with FigureWorker() as w:                                           # doctest: +SKIP
...     run = L.optimize("studies/designs/ur5_springs_nonadjacent.toml", "out/x", plots=w)
"""
from __future__ import annotations

import contextlib
import os
import pickle
import signal
import subprocess
import sys
import tempfile
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any

from .._util.errors import UserError

#: the files the design figures may be written to (``path_of(name)`` of the writer)
FIGURE_NAMES = ("contributions.png", "parameters.png")
METHODS = ("auto", "fork", "spawn")

#: the spawned child's program: default signals first (Ctrl-C kills it quietly), then matplotlib
_CHILD = ("import signal; signal.signal(signal.SIGINT, signal.SIG_DFL); "
          "from linearity.present.plot_worker import _spawned_main; _spawned_main()")


def _fork_safe() -> bool:
    """Fork only on Linux, with one thread (forking a threaded process can deadlock the child)."""
    return sys.platform.startswith("linux") and hasattr(os, "fork") and threading.active_count() == 1


class FigureWorker:
    """A child process drawing the design figures (see the module docstring); a context
    manager: ``with FigureWorker() as w: optimize(..., plots=w)``.  ``method``: ``auto``
    (fork where safe, else spawn), ``fork`` or ``spawn``."""

    def __init__(self, method: str = "auto") -> None:
        if method not in METHODS:
            raise UserError(f"unknown start method '{method}'; choose one of {', '.join(METHODS)}")
        self.method = method
        self._pid: int | None = None              # the child (fork) …
        self._proc: subprocess.Popen | None = None  # … or (spawn)
        self._job: IO[bytes] | None = None         # to the child
        self._reply: IO[bytes] | None = None       # from the child
        self._stderr: IO[bytes] | None = None      # the child's stderr (its last line names a failure)
        self._writer: threading.Thread | None = None

    def __enter__(self) -> FigureWorker:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def started(self) -> str | None:
        """How the running child was started (``fork``/``spawn``), or None."""
        return "fork" if self._pid is not None else "spawn" if self._proc is not None else None

    def start(self) -> FigureWorker:
        """Start the child (it imports matplotlib, then waits for :meth:`submit`)."""
        if self.started:
            return self
        self._stderr = tempfile.TemporaryFile()  # noqa: SIM115  (closed by close())
        try:
            if self.method == "fork" or (self.method == "auto" and _fork_safe()):
                self._fork()
            else:
                self._spawn()
        except OSError as e:
            self.close()
            raise UserError(f"cannot start the process drawing the figures: {e.strerror or e}; "
                            "use --no-plots") from None
        return self

    def _spawn(self) -> None:
        root = str(Path(__file__).resolve().parents[2])    # the folder holding the linearity package
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p))
        self._proc = subprocess.Popen([sys.executable, "-c", _CHILD], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE, stderr=self._stderr, env=env)
        self._job, self._reply = self._proc.stdin, self._proc.stdout

    def _fork(self) -> None:
        assert self._stderr is not None
        job_r, job_w = os.pipe()
        reply_r, reply_w = os.pipe()
        for f in (sys.stdout, sys.stderr):    # nothing buffered is written twice
            with contextlib.suppress(Exception):
                f.flush()
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:   # the child: never returns into the caller's code
            code = 1
            try:
                for s in (signal.SIGINT, signal.SIGTERM):
                    signal.signal(s, signal.SIG_DFL)
                _die_with_parent(parent)
                os.close(job_w)
                os.close(reply_r)
                os.dup2(self._stderr.fileno(), 2)
                os.dup2(self._stderr.fileno(), 1)
                _serve(os.fdopen(job_r, "rb"), os.fdopen(reply_w, "wb"), parallel=(os.cpu_count() or 1) > 1)
                code = 0
            finally:
                os._exit(code)
        os.close(job_r)
        os.close(reply_w)
        self._pid = pid
        self._job, self._reply = os.fdopen(job_w, "wb"), os.fdopen(reply_r, "rb")

    def submit(self, rep: dict, path_of: Callable[[str], Path], drawings: Sequence[Any] = ()
               ) -> Callable[[], list[Path]]:
        """Send ``rep`` (pickled: the child sees what the in-process writer would), the
        mounting ``drawings`` (:class:`linearity.present.drawings.LinkDrawing`, each drawn to
        ``path_of(d.file)``) and the staged paths; returns ``wait()``, which gives the paths
        written (as the in-process writer does) or raises :class:`UserError`."""
        self.start()
        job = self._job
        assert job is not None
        paths = {name: str(path_of(name)) for name in FIGURE_NAMES}
        paths |= {d.file: str(path_of(d.file)) for d in drawings}
        try:
            data = pickle.dumps((rep, paths, list(drawings)), protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as e:   # noqa: BLE001  (a report that cannot be pickled is a bug: say so in one line)
            raise UserError(f"cannot hand the report to the process drawing the figures: {e}; "
                            "use --no-plots") from None

        def send() -> None:   # in a thread: the child reads only once matplotlib is imported
            with contextlib.suppress(OSError, ValueError):
                job.write(data)
                job.close()
        self._writer = threading.Thread(target=send, daemon=True)
        self._writer.start()
        return self._wait

    def _wait(self) -> list[Path]:
        assert self._reply is not None
        try:
            raw = self._reply.read()
            rc = self._reap()
            if self._writer is not None:
                self._writer.join()
            try:
                reply = pickle.loads(raw) if raw else None
            except Exception:   # noqa: BLE001  (a truncated reply: the child died while writing)
                reply = None
            if not isinstance(reply, dict) or rc != 0:
                raise UserError(f"the process drawing the figures stopped (exit status {rc}): "
                                f"{self._last_stderr_line() or 'no message'}; use --no-plots to skip the figures")
            if "error" in reply:
                raise UserError(f"cannot draw the figures: {reply['error']}")
            return [Path(p) for p in reply["figures"]]
        finally:
            self.close()   # the child is done: the worker can start another one for the next job

    def _reap(self, kill: bool = False) -> int | None:
        """Wait for the child (killing it first with ``kill``); its exit status (−signal when a
        signal ended it), None when there is no child."""
        if self._proc is not None:
            if kill and self._proc.poll() is None:
                self._proc.kill()
            rc = self._proc.wait()
            self._proc = None
            return rc
        if self._pid is not None:
            if kill:
                with contextlib.suppress(OSError):
                    os.kill(self._pid, signal.SIGKILL)
            status = 0
            with contextlib.suppress(ChildProcessError):
                _, status = os.waitpid(self._pid, 0)
            self._pid = None
            return os.waitstatus_to_exitcode(status)
        return None

    def _last_stderr_line(self) -> str:
        if self._stderr is None:
            return ""
        with contextlib.suppress(OSError, ValueError):
            self._stderr.seek(0)
            lines = [s.strip() for s in self._stderr.read().decode("utf-8", "replace").splitlines() if s.strip()]
            return lines[-1] if lines else ""
        return ""

    def close(self) -> None:
        """Stop the child if it still runs (an error or an interrupt in the caller), reap it and
        close the pipes."""
        self._reap(kill=True)
        if self._writer is not None:
            self._writer.join(timeout=10)
            self._writer = None
        for name in ("_job", "_reply", "_stderr"):
            f = getattr(self, name)
            setattr(self, name, None)
            if f is not None:
                with contextlib.suppress(OSError, ValueError):
                    f.close()


def _serve(job: IO[bytes], reply_to: IO[bytes], parallel: bool = False) -> None:
    """The child's work: import matplotlib, read one job, draw, reply (a dict).  ``parallel``
    (a forked child on Linux): every figure but the first is drawn by a fork of this process,
    which shares the imported matplotlib, at the same time as the first."""
    sys.stdout = sys.stderr      # anything a library prints goes to the captured stderr
    failed = None
    try:
        _skip_set_docstrings()
        _warm_up()               # while the caller works: matplotlib, a font, the PNG writer
        from .design_plots import FIGURES
        from .drawings import draw_link
    except Exception as e:      # noqa: BLE001  (e.g. no matplotlib: the caller's one-line error)
        failed = _one_line(e)
    try:
        rep, paths, drawings = pickle.load(job)
    except EOFError:             # the caller stopped before sending a job
        return
    reply: dict[str, Any]
    if failed is not None:
        reply = {"error": failed}
    else:   # the figures, then the mounting drawings: (function, its data, path) each
        jobs = [(fn, rep, paths[name]) for fn, name in FIGURES] + [(draw_link, d, paths[d.file]) for d in drawings]
        forked = [_fork_draw(*j) for j in jobs[1:]] if parallel else []
        done = [_draw(*j) for j in (jobs[:1] if parallel else jobs)]
        done += [_collect(*k) for k in forked]
        errors = [msg for kind, msg in done if kind == "error"]
        reply = {"error": errors[0]} if errors else {"figures": [p for _, p in done if p is not None]}
    reply_to.write(pickle.dumps(reply))
    reply_to.flush()


def _warm_up() -> None:
    """Pay the first-use costs of a figure once, before the job arrives and before the drawers
    fork (so that they share it): matplotlib's import, the modules a bar chart with ticks and a
    legend loads on first use, the font, the PNG writer, and the design report's helpers."""
    import io

    from ..design import report  # noqa: F401  (parameters_plot reads changed_parameters)
    from .figures import figure
    fig = figure((1.0, 1.0))
    ax = fig.subplots()
    ax.bar([0.0], [1.0], 0.4, label="a")
    ax.set_xticks([0.0])
    ax.set_xticklabels(["a"], rotation=90, fontsize=7)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_title("a")
    ax.legend()
    fig.savefig(io.BytesIO(), dpi=20, format="png")


def _draw(fn: Callable[[Any, Path], Path | None], rep: Any, path: str) -> tuple[str, str | None]:
    """``("ok", path written or None)`` or ``("error", one line)``: never a traceback (``rep``:
    the report, or a drawing's data)."""
    try:
        p = fn(rep, Path(path))
        return "ok", None if p is None else str(p)
    except Exception as e:      # noqa: BLE001
        return "error", _one_line(e)


def _one_line(e: Exception) -> str:
    """A user error's message, or the exception's type and message (never a traceback)."""
    msg = " ".join(str(e).split())
    return msg if isinstance(e, UserError) else f"{type(e).__name__}: {msg}"


def _fork_draw(fn, rep: Any, path: str) -> tuple[int, int]:
    """Draw one figure in a fork of this process; ``(pid, read end of its reply pipe)``."""
    r, w = os.pipe()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            os.close(r)
            _die_with_parent(parent)
            with os.fdopen(w, "wb") as f:
                f.write(pickle.dumps(_draw(fn, rep, path)))
            code = 0
        finally:
            os._exit(code)
    os.close(w)
    return pid, r


def _collect(pid: int, r: int) -> tuple[str, str | None]:
    with os.fdopen(r, "rb") as f:
        raw = f.read()
    _, status = os.waitpid(pid, 0)
    try:
        kind, msg = pickle.loads(raw)
        return kind, msg
    except Exception:   # noqa: BLE001
        return "error", f"a drawing process stopped (exit status {os.waitstatus_to_exitcode(status)})"


def _die_with_parent(parent: int) -> None:
    """Linux: this process gets SIGKILL when its parent dies (``PR_SET_PDEATHSIG``), so that a
    killed caller leaves no process drawing into its folder; exits at once if it already died."""
    with contextlib.suppress(Exception):
        import ctypes
        ctypes.CDLL(None).prctl(1, int(signal.SIGKILL))   # 1 = PR_SET_PDEATHSIG
    if os.getppid() != parent:
        os._exit(1)


def _spawned_main() -> None:
    """The spawned child: a job on stdin, the reply on stdout."""
    _serve(sys.stdin.buffer, sys.stdout.buffer)


def _skip_set_docstrings() -> None:
    """matplotlib writes the docstring of every ``Artist`` subclass's ``set()`` (all its
    properties, through ``inspect``) while it is imported: 0.1–0.2 s that no figure needs.  The
    child never shows a docstring, so it keeps only the flag that the method is generated.  (A
    private hook: if a matplotlib release changes it, the import simply takes the usual time;
    tests/present/test_plot_worker.py checks that the figures are the in-process pixels.)"""
    if "matplotlib.figure" in sys.modules:   # already imported (a fork of a caller that draws)
        return
    try:
        import matplotlib.artist as martist
        if not hasattr(martist.Artist, "_update_set_signature_and_docstring"):
            return

        def flag_only(cls) -> None:
            cls.set._autogenerated_signature = True
        martist.Artist._update_set_signature_and_docstring = classmethod(flag_only)
    except Exception:   # noqa: BLE001  (an optimisation only)
        pass
