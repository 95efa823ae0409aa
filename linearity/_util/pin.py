"""One place that imports Pinocchio (quietly) and, when available, ``pinocchio.casadi``.

PyPI's ``pin`` wheel has no ``pinocchio.casadi`` (upstream issue #2759); conda-forge's
``pinocchio`` and source builds with ``BUILD_WITH_CASADI_SUPPORT=ON`` have it.  The toolkit
uses it when present (``HAVE_CPIN``) and falls back to the exact regressor engine otherwise.
"""
from __future__ import annotations

import warnings

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message="to-Python converter for", category=RuntimeWarning)
    import pinocchio as pin  # noqa: F401

    try:
        import pinocchio.casadi as cpin  # noqa: F401
        HAVE_CPIN = True
    except ImportError:  # PyPI's pin
        cpin = None
        HAVE_CPIN = False

__all__ = ["pin", "cpin", "HAVE_CPIN"]
