"""The columns of C from inverse dynamics (the one place this loop is written).

With q̈ = 0, ``τ(q, q̇) = C(q) q̇² + G(q)`` (``q̇²`` the products ``q̇_i q̇_j``, i ≤ j, in
:func:`linearity.dynamics.pairs` order), so column (i, i) of C is ``τ(e_i) − G`` and column
(i, j), i < j, is ``τ(e_i + e_j) − G − C_ii − C_jj``.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .factored import pairs


def c_columns(tau: Callable[[np.ndarray], np.ndarray], n: int, g0: np.ndarray | None = None) -> np.ndarray:
    """C (N × N(N+1)/2, N·m·s²/rad²) from ``tau(q̇)``, the joint torques at one q with q̈ = 0;
    ``g0`` = ``tau(0)`` (the gravity vector) when already known."""
    zero, eye = np.zeros(n), np.eye(n)
    g = np.array(tau(zero) if g0 is None else g0, dtype=float)
    cv = [np.array(tau(eye[i]), dtype=float) - g for i in range(n)]
    pr = pairs(n)
    out = np.empty((n, len(pr)))
    for k, (i, j) in enumerate(pr):
        out[:, k] = cv[i] if i == j else tau(eye[i] + eye[j]) - g - cv[i] - cv[j]
    return out


def rnea_c(model, data, q: np.ndarray, g0: np.ndarray | None = None) -> np.ndarray:
    """C at ``q`` from Pinocchio's RNEA on ``model``/``data`` (``g0``: its gravity vector at q,
    if already computed)."""
    from .._util.pin import pin
    zero = np.zeros(model.nv)
    return c_columns(lambda v: pin.rnea(model, data, q, v, zero), model.nv, g0)
