"""The Linearity Index as an exact function of joint-origin offsets (docs/method.md §5.8).

Joint k's origin, in its parent's frame, moves to ``p_k + s_k d_k`` (``d_k`` unit, ``s_k`` in
``[lo_k, hi_k]``, m).  The offsets enter the kinematics linearly: the position of every link
frame is a sum of rotated translations, so the velocity Jacobians are affine in the offsets
jointly.  Every coefficient of H and C (of π and of the spring features σ) is therefore a
polynomial of total degree ≤ 2 in ``s``, of G of degree ≤ 2 (≤ 1 without springs), and the
index's Gram matrix ``Qz(s)`` (``LE = zᵀ Qz(s) z``, ``z = [π; σ; 1]``) has total degree ≤ 4.

:class:`LengthIndex` recovers that polynomial exactly: it builds the exact index
(:class:`~linearity.index.LinearityIndex`) of the moved robot at the nodes of a lower set of
a tensor grid (``i_1 + … + i_L ≤ 4``, five distinct points per offset: unisolvent for total
degree 4, C(L+4, 4) builds), and solves for the monomial coefficients in the scaled offsets
``t = (s − mid)/half`` ∈ [−1, 1]^L.  No sampling of joint space and no quadrature: the
result equals the index of the moved robot up to rounding (tests: 1e-10 relative on random
chains with revolute and prismatic joints).  CasADi gets the polynomial, so IPOPT has exact
derivatives in the offsets as well as in π and σ.
"""
from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._util.errors import UserError
from .le import LinearityIndex

#: total degree of Qz(s) in the offsets
DEGREE = 4
#: nodes per offset, in [-1, 1] (distinct; the order makes the lower set well conditioned)
NODES_1D = np.array([-1.0, 1.0, 0.0, -0.5, 0.5])
#: coefficients below this fraction of their rows' scale are rounding noise (see _fit)
ROUND_REL = 1e-13


def monomials(n_free: int, degree: int = DEGREE) -> list[tuple[int, ...]]:
    """Exponent tuples α with |α| ≤ degree (graded order)."""
    out = [a for a in itertools.product(range(degree + 1), repeat=n_free) if sum(a) <= degree]
    return sorted(out, key=lambda a: (sum(a), [-e for e in a]))


class LengthIndex:
    """``LE(π, σ, s) = zᵀ Qz(s) z`` exactly, ``z = [π; σ; 1]``, for offsets ``s`` of the
    origins of ``joints`` (0-based) along ``directions`` (unit, parent frame) in ``bounds``
    ((L, 2), m; ``lo == hi`` fixes an offset).  ``index_options``: those of
    :class:`~linearity.index.LinearityIndex` (region, weights, targets, spring_groups …).

    ``base`` is the index of the published robot (s = 0); :meth:`at` the exact index of the
    robot moved by ``s`` (built on demand, for reports and checks)."""

    def __init__(self, robot, joints: Sequence[int], directions: ArrayLike, bounds: ArrayLike,
                 **index_options):
        self.robot = robot
        self.joints = [int(j) for j in joints]
        self.directions = np.asarray(directions, float).reshape(len(self.joints), 3)
        self.bounds = np.asarray(bounds, float).reshape(len(self.joints), 2)
        self.options = dict(index_options)
        self.base = LinearityIndex(robot, **self.options)
        self.region, self.volume = self.base.region, self.base.volume
        self.weights, self.gravity = self.base.weights, self.base.gravity
        self.spring_groups, self.layout = self.base.spring_groups, self.base.layout
        self.P, self.Z, self.n = self.base.P, self.base.Z, self.base.n
        self.h_target, self.c_target, self.g_target = (self.base.h_target, self.base.c_target,
                                                       self.base.g_target)
        lo, hi = self.bounds[:, 0], self.bounds[:, 1]
        self.free = [k for k in range(len(self.joints)) if hi[k] > lo[k]]
        self.mid = 0.5 * (lo + hi)
        self.half = 0.5 * (hi - lo)
        self.exponents = monomials(len(self.free))
        self._cache: dict[tuple, LinearityIndex] = {}
        self._fit()

    # ------------------------------------------------------------------ construction
    def _fit(self) -> None:
        """The monomial coefficients ``Qz_α`` of ``Qz(t)`` from exact builds at the nodes."""
        nodes = [a for a in self.exponents]        # the lower set: node index = exponent tuple
        V = np.array([[np.prod([NODES_1D[i] ** e for i, e in zip(nd, al)]) for al in self.exponents]
                      for nd in nodes])
        data = []
        for nd in nodes:
            t = np.zeros(len(self.joints))
            t[self.free] = NODES_1D[list(nd)] if nd else []
            data.append(self.at(self.mid + self.half * t, cache=False).Qz.reshape(-1))
        coef = np.linalg.solve(V, np.array(data))
        Z = self.Z
        coefs = [0.5 * (c.reshape(Z, Z) + c.reshape(Z, Z).T) for c in coef]
        # Rounding noise of the solve: |Q_ij(t)| ≤ √(Q_ii Q_jj) (Q ⪰ 0), so an entry below
        # ROUND_REL of √(D_i D_j), D_i = Σ_α |C_α,ii| ≥ max_t Q_ii(t), is set to an exact zero.
        D = np.sqrt(sum(np.abs(np.diag(C)) for C in coefs))
        floor = ROUND_REL * np.outer(D, D)
        #: Qz(t) = Σ_α t^α coefs[α], t = (s − mid)/half on the free offsets
        self.coefs = [np.where(np.abs(C) > floor, C, 0.0) for C in coefs]
        self.condition = float(np.linalg.cond(V))

    def shifts(self, s: ArrayLike) -> dict[int, np.ndarray]:
        """Joint → translation added to its origin (m, parent frame) at offsets ``s``."""
        s = np.asarray(s, float).reshape(-1)
        return {j: s[k] * self.directions[k] for k, j in enumerate(self.joints)}

    def moved_robot(self, s: ArrayLike):
        """The robot with its joint origins moved by ``s`` (m)."""
        return self.robot.with_joint_origins(self.shifts(s))

    def at(self, s: ArrayLike, cache: bool = True) -> LinearityIndex:
        """The exact index of the robot moved by ``s`` (m), built directly (no polynomial)."""
        s = np.asarray(s, float).reshape(-1)
        key = tuple(s.tolist())
        if cache and key in self._cache:
            return self._cache[key]
        ix = LinearityIndex(self.moved_robot(s), **self.options)
        if cache:
            self._cache[key] = ix
        return ix

    # ------------------------------------------------------------------ evaluation
    def _t(self, s) -> np.ndarray:
        s = self.mid if s is None else np.asarray(s, float).reshape(-1)
        if s.size != len(self.joints):
            raise UserError(f"offsets have {s.size} entries; the index has {len(self.joints)} lengths")
        return ((s - self.mid) / np.where(self.half > 0, self.half, 1.0))[self.free]

    def Qz_at(self, s: ArrayLike) -> np.ndarray:
        """``Qz(s)`` (Z × Z) from the polynomial."""
        t = self._t(s)
        Qz: np.ndarray = np.zeros(())
        for al, C in zip(self.exponents, self.coefs):
            Qz = Qz + np.prod(t ** np.array(al)) * C
        return Qz

    def value(self, pi=None, sigma=None, s=None) -> float:
        """LE at π (default the robot's), spring features σ (default 0) and offsets ``s``
        (default 0: the published robot, then the base index is used)."""
        if s is None:
            return self.base.value(pi, sigma)
        z = self.base._z(pi, sigma)
        return float(max(z @ self.Qz_at(s) @ z, 0.0))

    def expression(self, pi, sigma, s):
        """LE as a CasADi expression of π (SX, 10N), σ (SX, 16 per spring group, or empty) and
        the offsets ``s`` (SX, one per length, m); sparse in the coefficients."""
        import casadi as ca
        from scipy import sparse
        z = ca.vertcat(pi, sigma if sigma is not None else ca.SX(0, 1), ca.SX(1.0))
        t = [(s[k] - self.mid[k]) / self.half[k] for k in self.free]
        const = [k for k in range(z.numel()) if z[k].is_constant()]
        var = [k for k in range(z.numel()) if k not in const]
        zc = np.array([float(z[k]) for k in const])
        zv = z[var] if var else ca.SX(0, 1)
        total: Any = 0
        for al, C in zip(self.exponents, self.coefs):
            mono: Any = 1
            for k, e in enumerate(al):
                if e:
                    mono = mono * t[k] ** e
            part: Any = float(zc @ C[np.ix_(const, const)] @ zc)
            if var:
                lin = C[np.ix_(var, const)] @ zc
                part = (part + ca.bilin(ca.DM(sparse.csc_matrix(C[np.ix_(var, var)])), zv, zv)
                        + 2 * ca.dot(ca.DM(sparse.csc_matrix(lin[:, None])), zv))
            total = total + mono * part
        return total

    def contributions(self, pi=None, sigma=None, s=None) -> dict[str, np.ndarray]:
        """Per-entry contributions at offsets ``s`` (the exact index of the moved robot)."""
        ix = self.base if s is None else self.at(s)
        return ix.contributions(pi) if sigma is None else ix.contributions(pi, sigma)
