"""Bolt-on bodies: point mass, solid cylinder, box — their 10 report-order parameters in the
host link frame ``B_j`` as functions of mass and position.

For a body of mass ``m`` (kg) whose centre of mass sits at ``p`` (m, in ``B_j``) and whose
inertia about its centre of mass is ``m·U`` (``U`` the unit-mass shape inertia, kg·m²/kg,
axes of the shape along the link axes), the report-order vector is (docs/method.md §2)

    I_O = m·U + m·((p·p)1 − p pᵀ),   (MX, MY, MZ) = m·p,   M = m.

The entries are polynomials in ``(m, p)`` and are written with plain arithmetic, so the same
function takes floats or CasADi symbols.  A positive-mass body is physically consistent by
construction (its pseudo-inertia is m·(shape second moments) ⪰ 0).

A symmetric pair (the report's rail-and-slider attachment, docs/method.md §8) is two equal bodies
at ``p`` and ``S p``, where ``S`` mirrors about a plane of the link (``"xy"``: z → −z,
``"xz"``: y → −y, ``"yz"``: x → −x); the mirrored shape inertia is ``S U S``.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._util.errors import UserError

SHAPES = ("point", "cylinder", "box")
MIRRORS = {"xy": np.diag([1.0, 1.0, -1.0]), "xz": np.diag([1.0, -1.0, 1.0]),
           "yz": np.diag([-1.0, 1.0, 1.0])}
_AXES = {"x": 0, "y": 1, "z": 2}


def unit_inertia(shape: str, radius: float = 0.0, length: float = 0.0,
                 size: Sequence[float] = (0.0, 0.0, 0.0), axis: str = "x") -> np.ndarray:
    """Inertia about the centre of mass per kg (m²), in the host link frame.

    * ``point``: zero;
    * ``cylinder`` (solid, radius r, length l, axis along ``axis``): ½r² about the axis,
      (3r² + l²)/12 about the two transverse axes;
    * ``box`` (edges ``size = (lx, ly, lz)`` along x, y, z): (ly² + lz²)/12 etc."""
    if shape == "point":
        return np.zeros((3, 3))
    if shape == "cylinder":
        if axis not in _AXES:
            raise UserError(f"cylinder axis must be x, y or z, got '{axis}'")
        if radius < 0 or length < 0:
            raise UserError("cylinder radius and length must be non-negative (m)")
        u = np.full(3, (3 * radius ** 2 + length ** 2) / 12.0)
        u[_AXES[axis]] = 0.5 * radius ** 2
        return np.diag(u)
    if shape == "box":
        lx, ly, lz = (float(v) for v in size)
        if min(lx, ly, lz) < 0:
            raise UserError("box size must be non-negative (m)")
        return np.diag([(ly ** 2 + lz ** 2) / 12, (lx ** 2 + lz ** 2) / 12, (lx ** 2 + ly ** 2) / 12])
    raise UserError(f"unknown body shape '{shape}'; use one of {', '.join(SHAPES)}")


def body_params(m, p: Sequence, U: np.ndarray) -> list:
    """Report-order 10 parameters (list) of a body of mass ``m`` at ``p`` with unit inertia ``U``.

    ``m`` and the entries of ``p`` may be floats or CasADi symbols."""
    x, y, z = p[0], p[1], p[2]
    r2 = x * x + y * y + z * z
    xx = m * (float(U[0, 0]) + r2 - x * x)
    xy = m * (float(U[0, 1]) - x * y)
    xz = m * (float(U[0, 2]) - x * z)
    yy = m * (float(U[1, 1]) + r2 - y * y)
    yz = m * (float(U[1, 2]) - y * z)
    zz = m * (float(U[2, 2]) + r2 - z * z)
    return [xx, xy, xz, yy, yz, zz, m * x, m * y, m * z, m]


def mirror_matrix(plane: str) -> np.ndarray:
    """The reflection ``S`` about the link plane ``"xy"``, ``"xz"`` or ``"yz"``."""
    if plane not in MIRRORS:
        raise UserError(f"mirror plane must be one of {', '.join(MIRRORS)}, got '{plane}'")
    return MIRRORS[plane]


def pair_params(m, p: Sequence, U: np.ndarray, plane: str | None) -> list:
    """Parameters of a body at ``p`` plus, if ``plane`` is given, its mirror image at ``S p``
    (same mass).  Returned as one report-order list (the sum of the two)."""
    a = body_params(m, p, U)
    if plane is None:
        return a
    S = mirror_matrix(plane)
    q = [float(S[k, k]) * p[k] for k in range(3)]
    b = body_params(m, q, S @ U @ S)
    return [u + v for u, v in zip(a, b)]
