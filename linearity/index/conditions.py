"""Exact conditions for linear dynamics: the linear equations on free parameters under which
LE = 0 (report eq. 2.44–2.46 and 2.50), and the constant equations of motion they leave
(eq. 2.47–2.49 and 2.51).

Since ``LE(π̃) = π̃ᵀQ̃π̃`` with Q̃ ⪰ 0 (π̃ = [π, 1]), LE = 0 exactly when ``Q̃π̃ = 0``.  With the
parameters split into free ones F and fixed ones X (values given, including the constant
slot), ``LE = π_FᵀQ_FFπ_F + 2π_Fᵀq + c_X`` with ``q = Q̃_FXπ̃_X``.  Its least value over π_F is
``c_X − qᵀQ_FF⁺q``; when that is 0 the zero set is the affine space
``{π_F : A π_F = b}``, where the rows of A span the range of Q_FF (the orthogonal complement
of its null space) and ``b = A π_F*`` for any minimiser ``π_F*``.  A is brought to reduced
row-echelon form in the report's parameter order, so each equation solves for one
parameter (``MX2 + 0.3 M3 = 0``).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._util.errors import UserError
from .._util.result import Result
from ..model.params import PARAM_NAMES

if TYPE_CHECKING:
    from ..model.robot import Robot

#: eigenvalues of Q_FF below this fraction of the largest count as zero
RANK_RTOL = 1e-11


@dataclass
class Conditions(Result):
    """``A π_free = b`` ⇔ LE = 0 (when ``linearisable``); else the least LE reachable."""

    text_renderer = "linearity.present.text:conditions_text"

    parameters: list[str]
    A: np.ndarray
    b: np.ndarray
    linearisable: bool
    le_min: float
    le_now: float
    pi_best: np.ndarray             # full π with the free part at a minimiser (min-norm)
    free_index: np.ndarray
    #: free parameters that LE does not depend on at all (any value keeps LE unchanged)
    absent: list[str] = field(default_factory=list)

    @property
    def equations(self) -> list[str]:
        return [format_equation(row, rhs, self.parameters) for row, rhs in zip(self.A, self.b)]

    def satisfied(self, pi: np.ndarray, tol: float = 1e-9) -> bool:
        x = np.asarray(pi, dtype=float)[self.free_index]
        scale = max(1.0, float(np.abs(self.b).max(initial=0.0)))
        return bool(np.all(np.abs(self.A @ x - self.b) <= tol * scale))

    def __repr__(self) -> str:
        state = "linearisable" if self.linearisable else f"LE_min={self.le_min:.6g}"
        return f"Conditions({len(self.parameters)} free, {len(self.A)} equations, {state})"

    def to_dict(self) -> dict:
        """JSON-ready: the equations, A and b, LE now and at best, the best free values."""
        return {"parameters": self.parameters, "A": self.A.tolist(), "b": self.b.tolist(),
                "equations": self.equations, "linearisable": self.linearisable,
                "LE_min": self.le_min, "LE_now": self.le_now, "not_in_LE": self.absent,
                "pi_best": dict(zip(self.parameters, self.pi_best[self.free_index].tolist()))}


def _clean(x: float, digits: int = 10) -> float:
    if x == 0 or not np.isfinite(x):
        return 0.0
    r = float(f"{x:.{digits}g}")
    return float(round(r)) if abs(r - round(r)) < 1e-9 * max(1.0, abs(r)) else r


def format_number(x: float) -> str:
    x = _clean(x)
    return str(int(x)) if x == int(x) and abs(x) < 1e15 else f"{x:.10g}"


def format_linear(coefs: np.ndarray, names: Sequence[str], const: float = 0.0, tol: float = 1e-12) -> str:
    """``c1 N1 + c2 N2 + … + const`` with unit coefficients shown bare."""
    terms: list[str] = []
    for c, nm in zip(coefs, names):
        c = _clean(float(c))
        if abs(c) <= tol:
            continue
        sign = "-" if c < 0 else "+"
        mag = abs(c)
        body = nm if mag == 1 else f"{format_number(mag)} {nm}"
        terms.append(f"{sign} {body}")
    const = _clean(const)
    if abs(const) > tol or not terms:
        terms.append(f"{'-' if const < 0 else '+'} {format_number(abs(const))}")
    s = " ".join(terms)
    return s[2:] if s.startswith("+ ") else "-" + s[2:]


def format_equation(row: np.ndarray, rhs: float, names: Sequence[str]) -> str:
    return f"{format_linear(row, names)} = {format_number(rhs)}"


def rref(M: np.ndarray, tol: float = 1e-10) -> tuple[np.ndarray, list[int]]:
    """Reduced row-echelon form (pivots searched column by column, left to right)."""
    A = np.array(M, dtype=float)
    rows, cols = A.shape
    piv: list[int] = []
    r = 0
    scale = max(np.abs(A).max(initial=0.0), 1e-300)
    for c in range(cols):
        if r >= rows:
            break
        k = r + int(np.argmax(np.abs(A[r:, c])))
        if abs(A[k, c]) <= tol * scale:
            continue
        A[[r, k]] = A[[k, r]]
        A[r] /= A[r, c]
        for i in range(rows):
            if i != r:
                A[i] -= A[i, c] * A[r]
        piv.append(c)
        r += 1
    A = A[:r]
    A[np.abs(A) < tol] = 0.0
    return A, piv


def free_indices(robot: Robot, free_links: Sequence[int] | None = None,
                 free_params: Sequence[str] | None = None) -> np.ndarray:
    """Indices into π of the free parameters: whole links (1-based) and/or names (``MX2``)."""
    names = robot.param_names
    idx: set[int] = set()
    from .._util.numbers import parse_int
    for L in free_links or ():
        L = parse_int(L, "free link")
        if not 1 <= L <= robot.n:
            raise UserError(f"--free link {L} does not exist; {robot.name} has links 1..{robot.n}")
        idx.update(range(10 * (int(L) - 1), 10 * int(L)))
    for nm in free_params or ():
        if nm not in names:
            raise UserError(f"unknown parameter '{nm}'; names are {', '.join(PARAM_NAMES)} followed by the "
                            f"link number, e.g. MX2")
        idx.add(names.index(nm))
    if not idx:
        raise UserError("no free parameters: give links (--free 2,3) or parameter names")
    return np.array(sorted(idx))


def linear_conditions(index, free_links: Sequence[int] | None = None,
                      free_params: Sequence[str] | None = None, pi: np.ndarray | None = None) -> Conditions:
    """The exact linear conditions on the free parameters for LE = 0 (module docstring).

    ``index`` is a :class:`~linearity.index.le.LinearityIndex`; fixed parameters take their
    values from ``pi`` (default the robot's own)."""
    robot = index.robot
    F = free_indices(robot, free_links, free_params)
    P = index.P
    pit = index.pi_tilde(pi)
    Qt = index.Qt
    X = np.setdiff1d(np.arange(P + 1), F)
    Qff = Qt[np.ix_(F, F)]
    q = Qt[np.ix_(F, X)] @ pit[X]
    cx = float(pit[X] @ Qt[np.ix_(X, X)] @ pit[X])
    lam, V = np.linalg.eigh(Qff)
    lmax = max(float(lam.max(initial=0.0)), 1e-300)
    keep = lam > RANK_RTOL * lmax
    # minimiser (min-norm) and least LE
    x = -V[:, keep] @ ((V[:, keep].T @ q) / lam[keep])
    le_min = max(cx + float(q @ x), 0.0)
    le_now = index.value(pit[:P])
    scale = max(le_now, cx, 1e-300)
    linearisable = le_min <= 1e-10 * scale
    A, _ = rref(V[:, keep].T)
    pi_best = pit[:P].copy()
    pi_best[F] = x
    b = A @ x
    A = np.vectorize(_clean)(A)
    b = np.vectorize(_clean)(b) if b.size else b
    names = [robot.param_names[i] for i in F]
    absent = [names[k] for k in range(len(F)) if np.all(np.abs(Qff[k]) <= RANK_RTOL * lmax)]
    return Conditions(names, A, b, linearisable, le_min, le_now, pi_best, F, absent)


def constant_equations(index, conditions: Conditions, pi: np.ndarray | None = None) -> list[str]:
    """The equations of motion left when the conditions hold (eq. 2.47–2.49, 2.51):
    ``τ_i = Σ_j H̄_ij q̈_j + Ḡ_i``, with the region means H̄, Ḡ written in the free parameters
    that the conditions leave free (pivot parameters substituted), fixed ones as numbers."""
    robot = index.robot
    n = robot.n
    pit = index.pi_tilde(pi)
    F = conditions.free_index
    names = conditions.parameters
    A, b = conditions.A, conditions.b
    _, piv = rref(A) if A.size else (A, [])
    nonpiv = [k for k in range(len(F)) if k not in piv]

    def reduce(form: np.ndarray) -> tuple[np.ndarray, float]:
        """linear form over π̃ → (coefs over free non-pivot params, constant)."""
        f = form[F].astype(float).copy()
        const = float(np.delete(form, F) @ np.delete(pit, F))
        for r, c in enumerate(piv):           # pivot c = b_r − Σ A[r, k] x_k (k non-pivot)
            coef = f[c]
            if coef != 0:
                const += coef * b[r]
                f -= coef * A[r]
                f[c] = 0.0
        return f, const

    qnames = [("θ" if t == "revolute" else "d") for t in robot.joint_types]
    lines = []
    for i in range(n):
        parts = []
        for j in range(n):
            f, c = reduce(index.means[("H", (i, j))])
            if np.all(np.abs(f) < 1e-12) and abs(c) < 1e-12:
                continue
            expr = format_linear(f[nonpiv], [names[k] for k in nonpiv], c)
            parts.append(f"({expr}) {qnames[j]}''{j + 1}")
        f, c = reduce(index.means[("G", (i,))])
        if not (np.all(np.abs(f) < 1e-12) and abs(c) < 1e-12):
            parts.append(f"({format_linear(f[nonpiv], [names[k] for k in nonpiv], c)})")
        lines.append(f"τ{i + 1} = " + (" + ".join(parts) if parts else "0"))
    return lines
