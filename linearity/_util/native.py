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

**malloc.**  Dask's nanny starts its workers with ``MALLOC_TRIM_THRESHOLD_=65536`` (and a
``LocalCluster`` puts it into the environment of the process that made it, so every process
started there after inherits it).  A fixed threshold turns off glibc's dynamic mmap threshold:
each of IPOPT's large temporary arrays is then mapped and unmapped afresh, and the same starts
took 21-26 % longer (on Dask's workers, and on this toolkit's own after a ``LocalCluster``).
:func:`solver_malloc` raises the thresholds while a solve runs, and sets the ones of the
environment back afterwards; without such variables (glibc's own dynamic thresholds) it does
nothing.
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
