"""The 10 inertial parameters of a link, in the report's names and convention.

Convention (docs/method.md §2, report eq. 2.9–2.11): for link j, in its own frame ``B_j``
(Pinocchio's joint frame, which is the URDF child-link frame):

* ``XX YY ZZ XY XZ YZ``: inertia tensor about the frame origin ``O_j`` (kg·m²),
  **not** about the centre of mass; ``XY`` etc. are the tensor elements ``I_xy``
  (``I = [[XX, XY, XZ], [XY, YY, YZ], [XZ, YZ, ZZ]]``);
* ``MX MY MZ``: first moments ``m_j·(x_j, y_j, z_j)`` (kg·m), with the centre of mass
  ``(x_j, y_j, z_j)`` in ``B_j``;
* ``M``: mass (kg).

Per link the vector is ``π_j = (XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M)``; the robot's
``π`` stacks links 1…N.  Pinocchio's ``Inertia.toDynamicParameters()`` holds the same
numbers in the order ``[m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]``.
"""
from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass

import numpy as np

from .._util.errors import UserError

PARAM_NAMES: tuple[str, ...] = ("XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M")
N_PARAMS = 10

# report index k  <-  pinocchio index _PIN_FROM_REPORT[k]
#   pinocchio order: [m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]
_PIN_INDEX_OF_REPORT = np.array([4, 5, 7, 6, 8, 9, 1, 2, 3, 0])
_REPORT_INDEX_OF_PIN = np.argsort(_PIN_INDEX_OF_REPORT)


class PhysicalConsistencyWarning(UserWarning):
    """A link's inertial parameters cannot belong to a real rigid body."""


class InconsistentInertiaError(UserError):
    """Raised instead of :class:`PhysicalConsistencyWarning` in strict mode or in a design."""


def param_names(n_links: int, start: int = 1) -> list[str]:
    """Names ``XX1, XY1, …, M1, XX2, …`` for ``n_links`` links (1-based link numbers)."""
    return [f"{p}{j}" for j in range(start, start + n_links) for p in PARAM_NAMES]


def report_from_pinocchio(dp: np.ndarray) -> np.ndarray:
    """Pinocchio ``toDynamicParameters`` order → report order (works on stacked links)."""
    dp = np.asarray(dp, dtype=float)
    blocks = dp.reshape(-1, N_PARAMS)
    return blocks[:, _PIN_INDEX_OF_REPORT].reshape(dp.shape)


def pinocchio_from_report(pi: np.ndarray) -> np.ndarray:
    """Report order → Pinocchio ``toDynamicParameters`` order (works on stacked links)."""
    pi = np.asarray(pi, dtype=float)
    blocks = pi.reshape(-1, N_PARAMS)
    return blocks[:, _REPORT_INDEX_OF_PIN].reshape(pi.shape)


def permutation_pinocchio_from_report(n_links: int) -> np.ndarray:
    """Index array ``p`` with ``dp = pi[p]`` for ``n_links`` stacked links (read-only, cached:
    the regressor loops call this once per sample)."""
    return _permutation(int(n_links))


@functools.lru_cache(maxsize=64)
def _permutation(n_links: int) -> np.ndarray:
    p = np.concatenate([_REPORT_INDEX_OF_PIN + N_PARAMS * j for j in range(n_links)])
    p.flags.writeable = False
    return p


@dataclass(frozen=True)
class LinkInertia:
    """A link's inertia in readable form: mass (kg), CoM (m) and inertia about the CoM (kg·m²),
    all in the link frame."""

    mass: float
    com: np.ndarray
    inertia_com: np.ndarray

    @classmethod
    def from_report(cls, p: np.ndarray) -> LinkInertia:
        p = np.asarray(p, dtype=float)
        m = p[9]
        h = p[6:9]
        c = h / m if m != 0 else np.zeros(3)
        return cls(m, c, inertia_about_origin(p) - m * _shift(c))


def _shift(c: np.ndarray) -> np.ndarray:
    """Parallel-axis term ``[c]×ᵀ[c]× = (c·c)I − c cᵀ`` (per unit mass)."""
    c = np.asarray(c, dtype=float)
    return np.dot(c, c) * np.eye(3) - np.outer(c, c)


def inertia_about_origin(p: np.ndarray) -> np.ndarray:
    """The 3×3 inertia tensor about ``O_j`` from a report-order 10-vector."""
    xx, xy, xz, yy, yz, zz = p[:6]
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], dtype=float)


def report_vector(mass: float, com: np.ndarray, inertia_com: np.ndarray) -> np.ndarray:
    """Report-order 10-vector from mass (kg), CoM (m, link frame) and CoM inertia (kg·m²)."""
    com = np.asarray(com, dtype=float)
    io = np.asarray(inertia_com, dtype=float) + mass * _shift(com)
    return np.array([io[0, 0], io[0, 1], io[0, 2], io[1, 1], io[1, 2], io[2, 2],
                     *(mass * com), mass])


def pseudo_inertia_entries(p) -> list[list]:
    """The 4×4 pseudo-inertia ``[[Σ, h],[hᵀ, m]]``, ``Σ = ½tr(I_O)·1 − I_O``, as nested lists
    of the report-order entries ``p`` (floats or CasADi symbols).

    A link is physically consistent (a positive mass distribution can produce it) exactly
    when this matrix is positive semidefinite (Wensing, Kim & Slotine 2017)."""
    xx, xy, xz, yy, yz, zz, mx, my, mz, m = p
    half_tr = 0.5 * (xx + yy + zz)
    return [[half_tr - xx, -xy, -xz, mx],
            [-xy, half_tr - yy, -yz, my],
            [-xz, -yz, half_tr - zz, mz],
            [mx, my, mz, m]]


def pseudo_inertia(p: np.ndarray) -> np.ndarray:
    """The pseudo-inertia of one link as a 4×4 array (see :func:`pseudo_inertia_entries`)."""
    return np.array(pseudo_inertia_entries(list(np.asarray(p, dtype=float))), dtype=float)


def consistency_problems(p: np.ndarray, rtol: float = 1e-9) -> list[str]:
    """Every broken physical-consistency condition of one link, in words (empty if fine).

    Checks: mass > 0; the CoM inertia positive definite; its principal moments satisfy
    the triangle inequalities ``I1 + I2 ≥ I3`` (each permutation)."""
    p = np.asarray(p, dtype=float)
    out: list[str] = []
    m = p[9]
    if not np.isfinite(p).all():
        return ["parameters are not finite"]
    if m <= 0:
        out.append(f"mass {m:g} kg is not positive")
        return out
    li = LinkInertia.from_report(p)
    ic = 0.5 * (li.inertia_com + li.inertia_com.T)
    eig = np.linalg.eigvalsh(ic)
    scale = max(float(np.max(np.abs(eig))), 1e-300)
    if eig[0] <= rtol * scale:
        out.append(f"inertia about the centre of mass is not positive definite "
                   f"(principal moments {', '.join(f'{e:.6g}' for e in eig)} kg·m²)")
    i1, i2, i3 = eig
    for a, b, c, tag in ((i1, i2, i3, "I1 + I2 >= I3"), (i1, i3, i2, "I1 + I3 >= I2"),
                         (i2, i3, i1, "I2 + I3 >= I1")):
        if a + b < c - rtol * scale:
            out.append(f"triangle inequality {tag} fails for the principal moments "
                       f"({a:.6g} + {b:.6g} < {c:.6g} kg·m²)")
    return out


def check_links(pi: np.ndarray, link_names: list[str], strict: bool = False,
                context: str = "") -> dict[str, list[str]]:
    """Check every link of a stacked ``π``; warn (or raise if ``strict``) per broken link.

    Returns ``{link name: [problems]}`` for the links that fail."""
    pi = np.asarray(pi, dtype=float).reshape(-1, N_PARAMS)
    bad: dict[str, list[str]] = {}
    for name, p in zip(link_names, pi):
        probs = consistency_problems(p)
        if probs:
            bad[name] = probs
    for name, probs in bad.items():
        msg = (f"{context}link '{name}' is not physically consistent: " + "; ".join(probs))
        if strict:
            raise InconsistentInertiaError(
                msg + ". Fix the link's inertial data, or load without --strict to use it as published.")
        warnings.warn(msg, PhysicalConsistencyWarning, stacklevel=3)
    return bad
