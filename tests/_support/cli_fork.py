"""Running the docs' ``linearity …`` lines as written, without paying Python's start-up for each.

A fresh ``linearity`` process spends about 0.35 s of CPU importing numpy and Pinocchio before
it reads its arguments, and 0.5 s more for matplotlib, SciPy or MuJoCo: about half of the CPU
the 57 docs lines take.  So the docs tests run each line in a fresh process *forked* from one
that has imported those once (:class:`ForkedCli`, POSIX only):

* **the words are bash's**: bash runs the line with ``linearity`` defined as a function that
  prints its arguments, so quoting, globs and comments are bash's own (:func:`bash_words`);
* **the entry point is the script's**: the child sets ``sys.argv`` to the installed script and
  its words and calls ``sys.exit(linearity.cli.main())``, the two lines of the script pip writes;
* **the process is the command's own**: its working directory, environment, standard streams
  (stdin empty, stdout and stderr to files) and exit status, and a normal interpreter exit.

A line that is not one simple ``linearity`` command (a pipe, ``&&``, a redirection) runs
through bash itself.  The import behaviour of a fresh process is tested elsewhere
(``tests/cli/test_lazy_imports.py``), and the README's set-up job, which the docs tests run
first, goes through the real script."""
from __future__ import annotations

import json
import os
import selectors
import shutil
import subprocess
import sys
from pathlib import Path

#: imported once by the parent of the forks: what the docs' commands import between them
_PRELOAD = ("numpy", "scipy.integrate", "scipy.optimize", "scipy.signal", "scipy.stats", "pinocchio",
            "casadi", "matplotlib.pyplot", "mujoco", "yourdfpy", "trimesh")

_SERVER = r"""
import atexit, importlib, json, os, pkgutil, sys, threading, traceback, warnings
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    for name in sys.argv[2:]:
        try:
            importlib.import_module(name)
        except ImportError:
            pass
    import linearity
    for m in pkgutil.walk_packages(linearity.__path__, "linearity."):
        try:
            importlib.import_module(m.name)
        except ImportError:
            pass
script = sys.argv[1]
print("ready", flush=True)
for line in sys.stdin:
    req = json.loads(line)
    pid = os.fork()
    if pid == 0:
        os.chdir(req["cwd"])
        os.environ.clear()
        os.environ.update(req["env"])
        for fd, path, flags in ((0, os.devnull, os.O_RDONLY),
                                (1, req["out"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC),
                                (2, req["err"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC)):
            f = os.open(path, flags, 0o644)
            os.dup2(f, fd)
            os.close(f)
        sys.stdin = open(os.devnull)
        sys.argv = [script] + req["argv"]
        from linearity.cli import main
        try:
            rc = main()
        except SystemExit as e:
            rc = e.code
        except BaseException:
            traceback.print_exc()
            rc = 1
        if isinstance(rc, str):
            print(rc, file=sys.stderr)
            rc = 1
        # Python's own exit, up to the module teardown: non-daemon threads joined, atexit
        # handlers (weakref finalizers, pools) run, the standard streams flushed
        threading._shutdown()
        atexit._run_exitfuncs()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(rc or 0)
    _, status = os.waitpid(pid, 0)
    print(json.dumps({"rc": os.waitstatus_to_exitcode(status)}), flush=True)
"""


def bash_words(line: str, cwd: Path, env: dict) -> list[list[str]] | None:
    """The argument lists bash passes to ``linearity`` when it runs ``line`` in ``cwd``; None
    when the line is not exactly one simple ``linearity`` command."""
    if any(c in line.split("#", 1)[0] for c in "|&;<>$`\\"):
        return None
    script = 'linearity() { printf "%s\\0" "$@"; printf "\\1"; }\n' + line
    p = subprocess.run(["bash", "-c", script], cwd=cwd, env=env, capture_output=True, timeout=60)
    calls = p.stdout.split(b"\1")[:-1]
    if p.returncode != 0 or len(calls) != 1:
        return None
    return [w.decode() for w in calls[0].split(b"\0")[:-1]]


class ForkedCli:
    """One parent process with the toolkit imported; :meth:`run` forks a child per command
    (module docstring).  A context manager: the parent ends with the block."""

    def __init__(self, env: dict, timeout: float = 900):
        self.env, self.timeout = dict(env), timeout
        script = shutil.which("linearity", path=env.get("PATH"))
        assert script, "the linearity script is not on PATH"
        self.proc = subprocess.Popen([sys.executable, "-c", _SERVER, script, *_PRELOAD], env=self.env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                     start_new_session=True)
        assert self._reply() == "ready"

    def _reply(self) -> str:
        sel = selectors.DefaultSelector()
        sel.register(self.proc.stdout, selectors.EVENT_READ)
        if not sel.select(self.timeout):
            os.killpg(self.proc.pid, 9)     # the parent and the command it waits for
            raise TimeoutError(f"no answer from the forking parent in {self.timeout:.0f} s")
        return self.proc.stdout.readline().strip()

    def run(self, argv: list[str], cwd: Path, out: Path, err: Path) -> int:
        """Exit status of ``linearity ARGV`` in ``cwd``, its streams written to ``out``/``err``."""
        req = {"argv": argv, "cwd": str(cwd), "env": self.env, "out": str(out), "err": str(err)}
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        return int(json.loads(self._reply())["rc"])

    def __enter__(self) -> ForkedCli:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is not None and self.proc.poll() is None:   # a failure or Ctrl-C: stop now
            os.killpg(self.proc.pid, 9)
        if self.proc.poll() is None:
            self.proc.stdin.close()
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()


def can_fork() -> bool:
    """Forking is the fast path; elsewhere every line goes through bash."""
    return hasattr(os, "fork") and sys.platform != "darwin" and os.name == "posix"
