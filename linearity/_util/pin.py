"""One place that imports Pinocchio (quietly) and, when available, ``pinocchio.casadi``.

PyPI's ``pin`` wheel has no ``pinocchio.casadi`` (upstream issue #2759); conda-forge's
``pinocchio`` and source builds with ``BUILD_WITH_CASADI_SUPPORT=ON`` have it.  The toolkit
uses it when present (``HAVE_CPIN``) and falls back to the exact regressor engine otherwise.
"""
from __future__ import annotations

import functools
import warnings

import numpy as np

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message="to-Python converter for", category=RuntimeWarning)
    import pinocchio as pin  # noqa: F401

    try:
        import pinocchio.casadi as cpin  # noqa: F401
        HAVE_CPIN = True
    except ImportError:  # PyPI's pin
        cpin = None
        HAVE_CPIN = False

__all__ = ["pin", "cpin", "HAVE_CPIN", "symmetric"]


@functools.lru_cache(maxsize=64)
def _strict_lower(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.tril_indices(n, -1)


def symmetric(m) -> np.ndarray:
    """The full symmetric matrix (a copy) of a Pinocchio mass matrix whose upper triangle
    alone is filled (CRBA's ``data.M``, ``computeRNEADerivatives``' ``M``)."""
    m = np.array(m, dtype=float)
    lower = _strict_lower(m.shape[0])
    m[lower] = m.T[lower]
    return m
