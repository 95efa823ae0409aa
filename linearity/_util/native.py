"""Native-library settings that decide IPOPT's speed: one BLAS thread, and glibc's malloc left
to its own thresholds while a solver runs.

**One BLAS thread.**  CasADi's bundled OpenBLAS (which its MUMPS and IPOPT call) starts one
thread per core.  OpenBLAS starts one thread per core.  On the small dense blocks of IPOPT's linear algebra they
only spin: on two cores a serial Panda design spent 16 % more CPU than wall time for the same
per-iteration time, and two parallel workers with two threads each iterated 10-18 % slower
than one alone (``docs/parallel.md``).  Worse, the summation order follows the thread count, so
IPOPT's iterates, and a multistart's starts, depended on the machine's number of cores.

:func:`limit_solver_threads` sets that library to one thread, once per process, after IPOPT is
loaded (:func:`linearity._util.ipopt.nlp_solver` and each parallel worker call it).  A user
who sets ``OPENBLAS_NUM_THREADS`` or ``OMP_NUM_THREADS`` keeps their choice.  NumPy's own
OpenBLAS (``scipy_openblas``, other symbol names) is left alone.

**NumPy's BLAS in the geometry checks.**  NumPy's own OpenBLAS also starts one thread per core,
and switches to them at a size: the collision bound's products of 512 configurations by a
hull's 200-440 faces (an inner dimension of 3) crossed it.  On a machine with other work those
threads waited for each other: 512 rows took 250 ms where 256 took 8 ms, and the UR5 catalogue
layout's checks 10.9 s where one thread took 2.5 s.  :func:`numpy_blas_threads` sets it for a
block and sets it back.

**malloc.**  Dask's nanny starts its workers with ``MALLOC_TRIM_THRESHOLD_=65536`` (and a
``LocalCluster`` puts it into the environment of the process that made it, so every process
started there after inherits it).  A fixed threshold turns off glibc's dynamic mmap threshold:
each of IPOPT's large temporary arrays is then mapped and unmapped afresh, and the same starts
took 21-26 % longer (on Dask's workers, and on this toolkit's own after a ``LocalCluster``).
:func:`solver_malloc` raises the thresholds while a solve (or a parallel task: the sweep's
simulations lost as much) runs, and sets the ones of the environment back afterwards; without
such variables (glibc's own dynamic thresholds) it does nothing.
"""
from __future__ import annotations

import contextlib
import ctypes
import glob
import os
from collections.abc import Iterator

_done = False


def _user_chose() -> bool:
    return any(os.environ.get(v, "").strip() for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"))


def _loaded_openblas() -> list[str]:
    """Paths of CasADi's OpenBLAS libraries mapped into this process (Linux's
    ``/proc/self/maps``; elsewhere those in CasADi's package folder)."""
    paths: list[str] = []
    try:
        with open("/proc/self/maps") as f:
            for line in f:
                p = line.rsplit(" ", 1)[-1].strip()
                if "openblas" in os.path.basename(p).lower() and "casadi" in p.lower() and p not in paths:
                    paths.append(p)
        return paths
    except OSError:
        pass
    try:
        import casadi
    except ImportError:
        return []
    return sorted(glob.glob(os.path.join(os.path.dirname(casadi.__file__), "*openblas*")))


def limit_solver_threads() -> bool:
    """Set CasADi's OpenBLAS to one thread, unless the user chose a thread count; True once
    done (then a no-op)."""
    global _done
    if _done or _user_chose():
        _done = True
        return _done
    found = False
    for path in _loaded_openblas():
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(path).openblas_set_num_threads(1)
            found = True
    _done = found   # IPOPT not loaded yet: try again at the next solver
    return _done


def solver_threads() -> int | None:
    """The thread count of CasADi's OpenBLAS as loaded now (None: not loaded)."""
    for path in _loaded_openblas():
        with contextlib.suppress(OSError, AttributeError):
            return int(ctypes.CDLL(path).openblas_get_num_threads())
    return None


#: glibc's mallopt parameters, and its default fixed thresholds (bytes)
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_DEFAULT_THRESHOLD = 128 * 1024
#: the thresholds while a solver runs (bytes)
SOLVER_MMAP_THRESHOLD = 32 * 1024 * 1024
SOLVER_TRIM_THRESHOLD = 64 * 1024 * 1024
_ENV = ("MALLOC_TRIM_THRESHOLD_", "MALLOC_MMAP_THRESHOLD_")


def _env_bytes(name: str) -> int:
    try:
        return int(os.environ.get(name, "").strip())
    except ValueError:
        return _DEFAULT_THRESHOLD


def _mallopt():
    try:
        return ctypes.CDLL("libc.so.6").mallopt
    except (OSError, AttributeError):
        return None


@contextlib.contextmanager
def solver_malloc() -> Iterator[None]:
    """Inside the block glibc keeps IPOPT's temporary arrays on its heap (mmap threshold
    :data:`SOLVER_MMAP_THRESHOLD`, trim threshold :data:`SOLVER_TRIM_THRESHOLD`) when the
    environment fixed a malloc threshold (a Dask worker); after it, the environment's thresholds
    again.  Elsewhere, and without glibc, it does nothing."""
    mallopt = _mallopt() if any(os.environ.get(v, "").strip() for v in _ENV) else None
    if mallopt is None:
        yield
        return
    mallopt(_M_MMAP_THRESHOLD, SOLVER_MMAP_THRESHOLD)
    mallopt(_M_TRIM_THRESHOLD, SOLVER_TRIM_THRESHOLD)
    try:
        yield
    finally:
        mallopt(_M_MMAP_THRESHOLD, _env_bytes("MALLOC_MMAP_THRESHOLD_"))
        mallopt(_M_TRIM_THRESHOLD, _env_bytes("MALLOC_TRIM_THRESHOLD_"))


_NUMPY_BLAS: list = []   # [(set, get)] of NumPy's OpenBLAS once looked up, or [None]
_NUMPY_SYMBOLS = (("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
                  ("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"),
                  ("openblas_set_num_threads64_", "openblas_get_num_threads64_"))


def _numpy_blas():
    """(set, get) of NumPy's bundled OpenBLAS thread count, or None (another BLAS, no /proc)."""
    if not _NUMPY_BLAS:
        found = None
        try:
            with open("/proc/self/maps") as f:
                paths = {ln.rsplit(" ", 1)[-1].strip() for ln in f if "openblas" in ln.lower()}
        except OSError:
            paths = set()
        for p in sorted(x for x in paths if "numpy" in x.lower()):
            with contextlib.suppress(OSError):
                lib = ctypes.CDLL(p)
                for set_name, get_name in _NUMPY_SYMBOLS:
                    if hasattr(lib, set_name) and hasattr(lib, get_name):
                        found = (getattr(lib, set_name), getattr(lib, get_name))
                        break
            if found:
                break
        _NUMPY_BLAS.append(found)
    return _NUMPY_BLAS[0]


@contextlib.contextmanager
def numpy_blas_threads(n: int = 1) -> Iterator[None]:
    """NumPy's OpenBLAS on ``n`` threads inside the block, its count before after it (a no-op
    without NumPy's OpenBLAS)."""
    fns = _numpy_blas()
    if fns is None:
        yield
        return
    set_n, get_n = fns
    before = int(get_n())
    if before == n:
        yield
        return
    set_n(n)
    try:
        yield
    finally:
        set_n(before)
