"""Closed-form box integrals of the joint basis: no quadrature, no sampling.

Algorithm.  Over one joint interval ``[lo, hi]`` (length L), the averages
``⟨φ_k φ_l⟩ = (1/L)∫ φ_k φ_l`` of products of two basis functions (:mod:`linearity.dynamics.basis`)
are exact closed forms: writing each revolute basis function as a sum of ``e^{imθ}``
(|m| ≤ 2), a product is a sum of ``e^{imθ}`` (|m| ≤ 4) and
``∫_lo^hi e^{imθ}dθ = e^{im(lo+hi)/2}·2 sin(mL/2)/m`` (``L`` for m = 0), a form without
cancellation for short intervals; for prismatic ``(1, d, d²)``,
``∫ d^p = (hi^{p+1} − lo^{p+1})/(p+1)``.  The Cholesky factor ``Ĝ = RᵀR`` of this normalised
Gram matrix turns raw coefficients ``c`` into coefficients ``c̃ = R c`` in a basis that is
orthonormal over the interval and whose first element is the constant 1 (R is upper
triangular with ``R[0,0] = 1``).  Over a box the basis is the tensor product, so the
transformed coefficients of a multi-joint term come from applying each joint's R along its
axis, and then, exactly,

* ``⟨f⟩ = c̃[0,…,0]`` and ``⟨f g⟩ = Σ_α c̃_f[α] c̃_g[α]``,

so ``⟨f²⟩ − ⟨f⟩²`` (the report's ``E(f, f_av)/V``) and ``⟨f²⟩`` (``E(f, 0)/V``) are sums of
squares of coefficients.  A term that does not depend on a joint keeps only index 0 along
that joint's axis, so terms of different joint sets multiply over their common joints
only.  Every step is exact in exact arithmetic; the only error is floating-point rounding.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .._util.errors import RegionError
from .basis import PRISMATIC, REVOLUTE

# e^{imθ} weights of the revolute basis (1, cos, sin, cos2, sin2), m = -2..2
_W = np.zeros((5, 5), dtype=complex)
_W[0, 2] = 1
_W[1, 1] = _W[1, 3] = 0.5
_W[2, 3], _W[2, 1] = -0.5j, 0.5j          # sin = (e^{i} - e^{-i})/(2i)
_W[3, 0] = _W[3, 4] = 0.5
_W[4, 4], _W[4, 0] = -0.5j, 0.5j


def _exp_mean(m: int, lo: float, hi: float) -> complex:
    """(1/L)∫_lo^hi e^{imθ} dθ, exactly and without cancellation."""
    L = hi - lo
    if m == 0:
        return 1.0
    return np.exp(1j * m * 0.5 * (lo + hi)) * (2.0 * math.sin(0.5 * m * L) / m) / L


@lru_cache(maxsize=4096)
def gram(kind: str, lo: float, hi: float) -> np.ndarray:
    """Normalised Gram matrix ``⟨φ_k φ_l⟩`` over ``[lo, hi]`` (exact)."""
    if kind == REVOLUTE:
        em = np.array([_exp_mean(m, lo, hi) for m in range(-4, 5)])
        g = np.zeros((5, 5))
        for k in range(5):
            for l in range(5):
                acc = 0j
                for a in range(5):
                    for b in range(5):
                        w = _W[k, a] * _W[l, b]
                        if w != 0:
                            acc += w * em[(a - 2) + (b - 2) + 4]
                g[k, l] = acc.real
        return g
    L = hi - lo
    mom = [(hi ** (p + 1) - lo ** (p + 1)) / ((p + 1) * L) for p in range(5)]
    return np.array([[mom[k + l] for l in range(3)] for k in range(3)])


@lru_cache(maxsize=4096)
def orthonormal_transform(kind: str, lo: float, hi: float) -> np.ndarray:
    """Upper-triangular ``R`` with ``Ĝ = RᵀR``: ``c̃ = R c`` (see the module docstring)."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise RegionError(f"region bounds must be finite, got [{lo}, {hi}]")
    if not hi > lo:
        raise RegionError(f"region interval [{lo:g}, {hi:g}] is empty or inverted; give lo < hi")
    g = gram(kind, lo, hi)
    try:
        lower = np.linalg.cholesky(g)
    except np.linalg.LinAlgError:
        raise RegionError(
            f"region interval [{lo:g}, {hi:g}] is too short for the exact index in double "
            f"precision (its basis functions are numerically dependent); widen it") from None
    r = lower.T
    r[np.abs(r) < 1e-15 * np.abs(r).max()] = 0.0
    return r


def mean_vector(kind: str, lo: float, hi: float) -> np.ndarray:
    """``⟨φ_k⟩`` over ``[lo, hi]``: the first row of the Gram matrix (φ_0 = 1)."""
    return gram(kind, lo, hi)[0].copy()


def exact_rule(kind: str, lo: float, hi: float, degree: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights with ``Σ w f(x) = ∫_lo^hi f`` **exactly** for every trigonometric
    polynomial of degree ≤ ``degree`` (revolute) or polynomial of degree ≤ 2·degree − 1
    (prismatic) — products of two H, C or G entries have degree ≤ 4 (resp. ≤ 4).

    Revolute: ``2·degree + 1`` equispaced angles centred on the interval; the weights solve
    the moment equations with the closed-form moments ``∫ cos kθ``, ``∫ sin kθ`` (the matrix
    is a scaled discrete Fourier transform, perfectly conditioned).  So the sum is the exact
    integral of the trigonometric interpolant, which is the function itself: this is the
    closed form written as a weighted sum, not an approximation.  Prismatic: Gauss–Legendre
    with ``degree`` nodes."""
    L = hi - lo
    if kind == REVOLUTE:
        m = 2 * degree + 1
        x = 0.5 * (lo + hi) + 2.0 * math.pi * (np.arange(m) - degree) / m
        rows, mom = [np.ones(m)], [L]
        for k in range(1, degree + 1):
            e = _exp_mean(k, lo, hi) * L           # ∫ e^{ikθ} = ∫cos + i∫sin
            rows += [np.cos(k * x), np.sin(k * x)]
            mom += [e.real, e.imag]
        return x, np.linalg.solve(np.array(rows), np.array(mom))
    t, w = np.polynomial.legendre.leggauss(degree)
    return 0.5 * (hi - lo) * t + 0.5 * (hi + lo), 0.5 * (hi - lo) * w


def box_volume(region: np.ndarray) -> float:
    """Volume of the box (rad^r · m^p)."""
    region = np.asarray(region, dtype=float)
    return float(np.prod(region[:, 1] - region[:, 0]))


__all__ = ["gram", "orthonormal_transform", "mean_vector", "exact_rule", "box_volume", "REVOLUTE", "PRISMATIC"]
