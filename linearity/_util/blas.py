"""One BLAS thread for IPOPT: CasADi's bundled OpenBLAS, which its MUMPS and IPOPT call.

OpenBLAS starts one thread per core.  On the small dense blocks of IPOPT's linear algebra they
only spin: on two cores a serial Panda design spent 16 % more CPU than wall time for the same
per-iteration time, and two parallel workers with two threads each iterated 10-18 % slower
than one alone (``docs/parallel.md``).  Worse, the summation order follows the thread count, so
IPOPT's iterates, and a multistart's starts, depended on the machine's number of cores.

:func:`limit_solver_threads` sets that library to one thread, once per process, after IPOPT is
loaded (:func:`linearity._util.ipopt.nlp_solver` and each parallel worker call it).  A user
who sets ``OPENBLAS_NUM_THREADS`` or ``OMP_NUM_THREADS`` keeps their choice.  NumPy's own
OpenBLAS (``scipy_openblas``, other symbol names) is left alone.
"""
from __future__ import annotations

import contextlib
import ctypes
import glob
import os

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
