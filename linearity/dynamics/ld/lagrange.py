"""Energies in LD form and Lagrange's equations → H, C (report layout), G.

Report eq. 2.9–2.11 (docs/method.md §2–3).  For link k, with velocities in ``B_k``:

* angular velocity ``ω_k = Σ_{i≤k, revolute} q̇_i w_ik``, ``w_ik`` = ``S_i`` in ``B_k`` = the
  third row of ``[M_{i+1…k}]`` (LD terms ``R, W, Z``);
* velocity of ``O_k``: ``v_k = Σ_i q̇_i u_ik`` with ``u_ik`` = the moment of line ``S_i`` about
  ``O_k`` = the third row of the dual ``Δ[M_{i+1…k}]`` (``R0, W0, Z0``) for a revolute joint,
  ``w_ik`` for a prismatic one;
* ``E_k = ½ ω_kᵀ J_k ω_k + ½ m_k v_k·v_k + MS_k·(v_k × ω_k)``, so
  ``H_ab = Σ_k w_akᵀ J_k w_bk + m_k u_ak·u_bk + MS_k·(u_ak × w_bk + u_bk × w_ak)``;
* ``U = Σ U_spring − Σ_k gᵀ(m_k P_k + A_k MS_k)`` with ``A_k = [M_{1…k}]`` and
  ``P_k = Σ_{p≤k} a_p x_{p−1} + S_pp z_p`` (x, z axes as LD columns), ``G = ∂U/∂q``;
* ``C[r,(i,j)] = ∂H_ri/∂q_j + ∂H_rj/∂q_i − ∂H_ij/∂q_r`` for i<j and
  ``C[r,(i,i)] = ∂H_ri/∂q_i − ½ ∂H_ii/∂q_r`` (i.e. 2Γ and Γ), every ∂ by the LD rules.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import symengine as se

from ..coefficients import pairs  # 0-based (i, j), i ≤ j, in the report's q̇² order
from .chain import SymChain
from .derivatives import LDAlgebra, chop_all, nterms

_ZERO = se.Integer(0)


@dataclass
class Equations:
    """Closed-form ``H q̈ + C q̇² + G = τ`` of one chain, as symengine expressions.

    ``H`` N×N, ``C`` N × N(N+1)/2 (report layout), ``G`` N (gravity + springs).  ``level`` is
    ``semi`` / ``none`` (in LD symbols, see ``alg.info``) or ``full`` (cosines and sines)."""

    chain: SymChain
    alg: LDAlgebra
    level: str
    H: list
    C: list
    G: list
    grouping: bool = False
    timings: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.chain.n

    def __repr__(self) -> str:
        name = self.chain.table.name if self.chain.table is not None else "chain"
        return (f"Equations({name!r}, n={self.n}, level={self.level!r}, grouping={self.grouping}, "
                f"terms={self.term_count()})")

    def __str__(self) -> str:
        """The report-style listing (:meth:`linearity.dynamics.ld.printing.Printer.text`)."""
        from .printing import Printer
        name = self.chain.table.name if self.chain.table is not None else "chain"
        return Printer(self, name=name).text()

    def to_dict(self) -> dict:
        """JSON-ready: size, level, grouping, term count and every entry as text (report names)."""
        return {"n": self.n, "level": self.level, "grouping": self.grouping, "terms": self.term_count(),
                "entries": {name: str(e) for name, e in self.entries()}}

    def entries(self):
        """(name, expression) of every H (upper triangle), C and G entry, 1-based names."""
        n = self.n
        out = [(f"H({i + 1},{j + 1})", self.H[i][j]) for i in range(n) for j in range(i, n)]
        out += [(f"C({r + 1},{k + 1})", self.C[r][k]) for r in range(n) for k in range(len(self.C[r]))]
        out += [(f"GRPSP({i + 1},1)", self.G[i]) for i in range(n)]
        return out

    def term_count(self, upper_only: bool = True) -> int:
        """Total number of terms of H (upper triangle, or all N² if not ``upper_only``), C, G."""
        n = self.n
        t = sum(nterms(e) for _, e in self.entries())
        if not upper_only:
            t += sum(nterms(self.H[i][j]) for i in range(n) for j in range(i))
        return t

    def used_ld_symbols(self) -> dict:
        """LD symbols that occur in the equations (and, recursively, nothing else)."""
        used = set()
        for _, e in self.entries():
            used |= {s for s in e.free_symbols if s in self.alg.info}
        return {s: self.alg.expansion(s) for s in sorted(used, key=str)}

    def to_full(self, progress: Callable[[str], None] | None = None,
                deadline: float | None = None, method: str = "derivative") -> Equations:
        """The same equations at level ``full`` (every LD symbol multiplied out, sin² → 1 − cos²).

        ``method``: ``substitute`` multiplies out the LD-form H, C and G; ``derivative``
        (default, much cheaper for C) multiplies out H and G and forms C from the
        multiplied-out H with the same derivative rules (∂c_i = −s_i, ∂s_i = c_i): identical
        polynomials, since sin² → 1 − cos² gives one canonical form."""
        if self.level == "full":
            return self
        if method not in ("derivative", "substitute"):
            raise ValueError(method)
        t0 = time.perf_counter()

        def conv(e):
            if deadline is not None and time.perf_counter() > deadline:
                raise TimeoutError("full expansion exceeded its time budget")
            return self.alg.full(e)
        n = self.n
        H = [[None] * n for _ in range(n)]
        for i in range(n):
            for j in range(i, n):
                H[i][j] = H[j][i] = conv(self.H[i][j])
            if progress:
                progress(f"full expansion: H row {i + 1}/{n}")
        if method == "substitute":
            C = []
            for r in range(n):
                C.append([conv(e) for e in self.C[r]])
                if progress:
                    progress(f"full expansion: C row {r + 1}/{n}")
        else:
            C = coriolis_matrix(self.alg, H, progress)
            C = [[self.alg.reduce_sin2(e) for e in row] for row in C]
        G = [conv(e) for e in self.G]
        H, C, G = chop_all(H, C, G)
        out = Equations(self.chain, self.alg, "full", H, C, G, self.grouping, dict(self.timings))
        out.timings["full"] = time.perf_counter() - t0
        return out


def _dot(u, v):
    return sum((a * b for a, b in zip(u, v) if a != 0 and b != 0), _ZERO)


def _cross(u, v):
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def _Jv(J, w):
    """``J w`` for the report-order inertia entries (XX, XY, XZ, YY, YZ, ZZ)."""
    xx, xy, xz, yy, yz, zz = J
    return [xx * w[0] + xy * w[1] + xz * w[2], xy * w[0] + yy * w[1] + yz * w[2],
            xz * w[0] + yz * w[1] + zz * w[2]]


def link_jacobians(alg: LDAlgebra, k: int):
    """Columns ``w_ik`` (angular) and ``u_ik`` (linear, at ``O_k``) in ``B_k``, i = 1…k."""
    ch = alg.ch
    W, U = [], []
    for i in range(1, k + 1):
        srow = [alg.entry(2, c, i + 1, k) for c in range(3)]
        if ch.kinds[i - 1] == "revolute":
            W.append(srow)
            U.append([alg.dentry(2, c, i + 1, k) for c in range(3)])
        else:
            W.append([_ZERO] * 3)
            U.append(srow)
    return W, U


def kinetic_energy_ld(alg: LDAlgebra, k: int, qd: list, parts=("J", "m", "MS")):
    """Kinetic energy of link k in LD form (eq. 2.10), as an expression in the symbols ``qd``."""
    ch = alg.ch
    W, U = link_jacobians(alg, k)
    om = [sum((qd[i] * W[i][c] for i in range(k)), _ZERO) for c in range(3)]
    v = [sum((qd[i] * U[i][c] for i in range(k)), _ZERO) for c in range(3)]
    p = ch.pi[10 * (k - 1):10 * k]
    E = _ZERO
    if "J" in parts:
        E += _dot(om, _Jv(p[:6], om)) / 2
    if "m" in parts:
        E += p[9] * _dot(v, v) / 2
    if "MS" in parts:
        E += _dot(p[6:9], _cross(v, om))
    return E


def inertia_matrix(alg: LDAlgebra, progress=None) -> list:
    """H (N×N) from the kinetic energies in LD form (eq. 2.10)."""
    ch = alg.ch
    n = ch.n
    H = [[_ZERO] * n for _ in range(n)]
    for k in range(1, n + 1):
        W, U = link_jacobians(alg, k)
        p = ch.pi[10 * (k - 1):10 * k]
        J, MS, m = p[:6], p[6:9], p[9]
        JW = [_Jv(J, w) for w in W]
        for a in range(k):
            for b in range(a, k):
                h = _dot(W[a], JW[b])
                if m != 0:
                    h += m * _dot(U[a], U[b])
                h += _dot(MS, [x + y for x, y in zip(_cross(U[a], W[b]), _cross(U[b], W[a]))])
                H[a][b] += h
        if progress:
            progress(f"H: link {k}/{n}")
    for a in range(n):
        for b in range(a, n):
            H[a][b] = se.expand(H[a][b])
            H[b][a] = H[a][b]
    return H


def potential_energy(alg: LDAlgebra) -> se.Basic:
    """Gravity potential ``U = −Σ gᵀ(m_k P_k + A_k MS_k)`` (eq. 2.11), g in ``B_0``."""
    ch = alg.ch
    n = ch.n
    g = ch.g
    U = _ZERO
    P = [_ZERO] * 3
    for k in range(1, n + 1):
        x_prev = [alg.entry(r, 0, 1, k - 1) for r in range(3)]
        z_k = [alg.entry(r, 2, 1, k) for r in range(3)]
        P = [P[r] + ch.a[k] * x_prev[r] + ch.S[k] * z_k[r] for r in range(3)]
        p = ch.pi[10 * (k - 1):10 * k]
        AMS = [sum((alg.entry(r, c, 1, k) * p[6 + c] for c in range(3)), _ZERO) for r in range(3)]
        U -= _dot(g, [p[9] * P[r] + AMS[r] for r in range(3)])
    return se.expand(U)


def coriolis_matrix(alg: LDAlgebra, H: list, progress=None) -> list:
    """C (N × N(N+1)/2, report layout) from ∂H/∂q by the LD derivative rules."""
    n = alg.ch.n
    dH = {}
    for a in range(n):
        for b in range(a, n):
            for m in range(n):
                d = alg.diff_q(H[a][b], m + 1)
                dH[(a, b, m)] = dH[(b, a, m)] = d
        if progress:
            progress(f"C: ∂H row {a + 1}/{n}")
    C = []
    for r in range(n):
        row = []
        for i, j in pairs(n):
            e = dH[r, i, i] - dH[i, i, r] / 2 if i == j else dH[r, i, j] + dH[r, j, i] - dH[i, j, r]
            row.append(se.expand(e))
        C.append(row)
    return C


def gravity_vector(alg: LDAlgebra, springs_U=None) -> list:
    """G = ∂U/∂q (gravity, plus springs when ``springs_U`` is given)."""
    U = potential_energy(alg)
    if springs_U is not None:
        U = U + springs_U
    return [alg.diff_q(U, m + 1) for m in range(alg.ch.n)]


def derive(chain: SymChain, level: str = "semi", springs_U=None,
           progress: Callable[[str], None] | None = None, grouping: bool = False) -> Equations:
    """Lagrange's equations of ``chain`` at expansion level ``full`` / ``semi`` / ``none``."""
    if level not in ("full", "semi", "none"):
        raise ValueError(f"expansion level must be full, semi or none, not {level!r}")
    t0 = time.perf_counter()
    alg = LDAlgebra(chain, "none" if level == "none" else "semi")
    H = inertia_matrix(alg, progress)
    t1 = time.perf_counter()
    C = coriolis_matrix(alg, H, progress)
    t2 = time.perf_counter()
    G = gravity_vector(alg, springs_U)
    t3 = time.perf_counter()
    H, C, G = chop_all(H, C, G)
    eq = Equations(chain, alg, "semi" if level == "full" else level, H, C, G, grouping,
                   {"H": t1 - t0, "C": t2 - t1, "G": t3 - t2})
    if level == "full":
        eq = eq.to_full(progress)
    return eq
