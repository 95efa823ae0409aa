"""Filling the suite's bytecode cache once, before the workers start (see ``tests/conftest.py``).

On a fresh clone the cache is empty, and the two pytest workers and the first ``linearity …``
commands of the docs tests would all compile the same numpy, SciPy, Pinocchio, matplotlib and
toolkit sources at once: about 45 s of CPU, where one compilation is about 10 s.  So the
controller checks a few packages' cached bytecode against their sources, the way Python checks
it (source mtime and size in the header), and, when some is missing or stale, imports the
stack in two processes (one per half of it) before any test runs.  Nothing else changes: a
warm cache is only read."""
from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

#: what the two warm-up processes import, in halves of about the same compile time (8 s each
#: here): the toolkit (numpy, SciPy, Pinocchio, CasADi, coal, yourdfpy) and MuJoCo; what the
#: tests, views and notebook kernels bring besides
_HALVES = (
    "import importlib, pkgutil, warnings\n"
    "warnings.simplefilter('ignore')\n"
    "import linearity\n"
    "names = [m.name for m in pkgutil.walk_packages(linearity.__path__, 'linearity.')]\n"
    "for m in names + ['scipy.signal', 'scipy.stats', 'mujoco']:\n"
    "    try:\n"
    "        importlib.import_module(m)\n"
    "    except Exception:\n"
    "        pass\n",
    "import importlib\n"
    "for m in ('matplotlib.pyplot', 'trimesh', 'dask', 'hypothesis', 'ipykernel.kernelapp', 'nbclient'):\n"
    "    try:\n"
    "        importlib.import_module(m)\n"
    "    except Exception:\n"
    "        pass\n",
)
#: packages whose cached ``__init__`` bytecode stands for the whole cache
_PROBES = ("numpy", "scipy", "pinocchio", "casadi", "matplotlib", "linearity", "ipykernel")


def _stale(name: str) -> bool:
    """Whether ``name``'s ``__init__`` has no cached bytecode that matches its source."""
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.origin or not spec.origin.endswith(".py"):
        return False
    cached = Path(importlib.util.cache_from_source(spec.origin))
    try:
        header = cached.read_bytes()[:16]
    except OSError:
        return True
    if header[4:8] != b"\0\0\0\0":   # hash-based bytecode: checked by Python itself
        return False
    st = os.stat(spec.origin)
    return (int.from_bytes(header[8:12], "little") != int(st.st_mtime) & 0xFFFFFFFF
            or int.from_bytes(header[12:16], "little") != st.st_size & 0xFFFFFFFF)


def warm_up(timeout: float = 600) -> None:
    """Fill the cache in two processes when it is cold (module docstring); quiet, and a
    failure here only leaves the cache to fill itself as the tests run."""
    if not sys.pycache_prefix or not any(_stale(p) for p in _PROBES):
        return
    env = dict(os.environ, MPLBACKEND="Agg")
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env, stdin=subprocess.DEVNULL,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for code in _HALVES]
    try:
        for p in procs:
            p.wait(timeout=timeout)
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
