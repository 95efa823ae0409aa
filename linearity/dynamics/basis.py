"""The per-joint function basis in which every entry of H, C and G is a finite sum.

Why a finite basis exists: along a revolute joint angle θ, every rotation matrix entry is
linear in ``(cos θ, sin θ)``; the kinetic energy is quadratic in them, so each entry of H
(and of C, its derivatives) is a trigonometric polynomial of degree ≤ 2 in θ; the potential
energy is linear in them, so G has degree ≤ 1.  Along a prismatic displacement d, H and C
are polynomials of degree ≤ 2 and G of degree ≤ 1.  A product of such one-dimensional
bases over the joints therefore holds every entry exactly.

Bases (one per joint, "raw", independent of any region):

* revolute: ``(1, cos θ, sin θ, cos 2θ, sin 2θ)`` (size 5);
* prismatic: ``(1, d, d²)`` with d in metres (size 3).

Sampling a function of this form on :func:`nodes` (5 equispaced angles, or 3 distinct
displacements) and solving the square interpolation system recovers its coefficients
exactly: this is the inverse discrete Fourier transform for the angles, Vandermonde
interpolation for the displacements.  No approximation is involved, only rounding.
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

REVOLUTE, PRISMATIC = "revolute", "prismatic"
SIZE = {REVOLUTE: 5, PRISMATIC: 3}


def size(kind: str) -> int:
    return SIZE[kind]


def nodes(kind: str, degree: int = 2, scale: float = 1.0) -> np.ndarray:
    """Sample points that determine a function of the given degree exactly.

    ``degree`` is the trigonometric degree (revolute) or polynomial degree (prismatic):
    ``2·degree + 1`` equispaced angles, or ``degree + 1`` displacements spread over
    ``[-scale, scale]`` (m)."""
    if kind == REVOLUTE:
        k = 2 * degree + 1
        return 2.0 * math.pi * np.arange(k) / k
    return np.linspace(-scale, scale, degree + 1) if degree > 0 else np.zeros(1)


def evaluate(kind: str, x: ArrayLike) -> np.ndarray:
    """Basis values at points ``x`` (a number or an array; shape ``x.shape + (size,)``)."""
    x = np.asarray(x, dtype=float)
    if kind == REVOLUTE:
        return np.stack([np.ones_like(x), np.cos(x), np.sin(x), np.cos(2 * x), np.sin(2 * x)], axis=-1)
    return np.stack([np.ones_like(x), x, x * x], axis=-1)


def evaluate_casadi(kind: str, x):
    """Basis values as a CasADi column (``x`` a scalar SX/MX)."""
    import casadi as ca
    if kind == REVOLUTE:
        c, s = ca.cos(x), ca.sin(x)
        return ca.vertcat(1, c, s, c * c - s * s, 2 * s * c)
    return ca.vertcat(1, x, x * x)


def interpolation_matrix(kind: str, degree: int = 2, scale: float = 1.0) -> np.ndarray:
    """``W`` (size × n_nodes) with ``coefficients = W @ samples`` for a function of at most
    ``degree`` on :func:`nodes`; coefficients of higher basis elements come out as 0."""
    x = nodes(kind, degree, scale)
    full = evaluate(kind, x)                  # n_nodes × size
    keep = 2 * degree + 1 if kind == REVOLUTE else degree + 1
    w = np.zeros((SIZE[kind], len(x)))
    w[:keep] = np.linalg.inv(full[:, :keep])
    return w


def derivative_matrix(kind: str) -> np.ndarray:
    """``D`` with ``coef(∂f/∂x) = D @ coef(f)`` in the raw basis."""
    if kind == REVOLUTE:
        d = np.zeros((5, 5))
        d[2, 1] = -1.0  # d cos = -sin
        d[1, 2] = 1.0   # d sin = cos
        d[4, 3] = -2.0  # d cos2 = -2 sin2
        d[3, 4] = 2.0   # d sin2 = 2 cos2
        return d
    d = np.zeros((3, 3))
    d[0, 1] = 1.0
    d[1, 2] = 2.0
    return d


def apply_along(coef: np.ndarray, axis: int, mat: np.ndarray) -> np.ndarray:
    """Multiply the tensor ``coef`` by ``mat`` along ``axis`` (``mat @`` that index)."""
    moved = np.moveaxis(coef, axis, -1)
    out = moved @ mat.T
    return np.moveaxis(out, -1, axis)
