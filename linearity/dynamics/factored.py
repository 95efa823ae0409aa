"""H, C and G in factored (matrix-product) form: polynomial in the number of joints.

Every entry of H, C and G is a short sum of **terms**.  A term is a row vector built joint by
joint along an ancestor chain of the kinematic tree,

    ``h(q) = v0 · W_{k1}(q_{k1}) · W_{k2}(q_{k2}) ⋯``,  ``W_k(q) = Σ_b φ_b(q_k) W_k[b]``,

(``φ`` the raw basis of :mod:`linearity.dynamics.basis`, ``W_k[b]`` small constant matrices), paired
with the parameters in one of two ways (:attr:`Term.mode`):

* ``"composite"`` at root joint ``d``: ``f = h · π^c_d(q)``, where ``π^c_d`` is the composite
  parameter vector of the subtree of ``d`` in frame ``d`` (the CRBA recursion, linear in π):
  ``π^c_x = π_x + Σ_{c child of x} Λ_c(q_c) π^c_c``, with ``Λ_c`` (10×10, degree ≤ 2 in q_c)
  the map of report-order parameters from frame c to its parent's frame.  So
  ``f = Σ_{n ∈ sub(d)} F_n · π_n`` with ``F_d = h``, ``F_c = F_{parent(c)} Λ_c``;
* ``"columns"`` with a column key (a link index, or :data:`CONST` for the π-independent
  spring part): ``f = h · π̃[key]`` directly.

Where the factors come from (frames: Pinocchio's joint frames; spatial vectors linear first):
``A_k = Ad(ᵖM_k(q_k)⁻¹)`` (6×6, degree 1) carries motion vectors from the parent frame into
frame k; ``S_k`` is joint k's motion subspace; ``L_k`` (6×10) maps u to the regressor of
``uᵀ M(π) S_k``.  Then, with the Jacobian column of joint i in frame j written as the row
``S_iᵀ A_{k1}ᵀ ⋯ A_jᵀ`` over the joints on the path (i, j]:

* ``H_ij = (S_iᵀ ∏ A_kᵀ · L_jᵀ) · π^c_j`` (i ancestor of j; 0 when neither is an ancestor);
* ``G_i = (−[g; 0]ᵀ ∏_{k ≤ i} A_kᵀ · L_iᵀ) · π^c_i`` (gravity as a base acceleration);
* ``C`` from H by the Christoffel symbols: ∂/∂q_k replaces one factor by its derivative (a
  head factor, or ``Λ_k`` inside ``π^c``, which moves the root to k).

Each joint occurs in at most one factor of a term, so box integrals of products of two
terms factorise joint by joint (:mod:`linearity.index.gram`).  Storage is O(N²) small matrices
for H and G and O(N³) term headers for C; nothing grows like 5^N.
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from .._util.pin import pin
from . import basis as B
from .coefficients import all_entries, pairs

#: column key of the π-independent (spring) part of an entry
CONST = -1

#: spatial-inertia basis E_a (6×6, linear; angular) of the report's parameter order
#: (XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M): M(π) = Σ_a π_a E_a
_E = np.zeros((10, 6, 6))
for _a, (_r, _c) in enumerate([(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]):
    _E[_a, 3 + _r, 3 + _c] = _E[_a, 3 + _c, 3 + _r] = 1.0
for _a, _h in enumerate(np.eye(3)):
    _sk = np.array([[0, -_h[2], _h[1]], [_h[2], 0, -_h[0]], [-_h[1], _h[0], 0]])
    _E[6 + _a, :3, 3:] = -_sk
    _E[6 + _a, 3:, :3] = _sk
_E[9, :3, :3] = np.eye(3)


def spatial_inertia(p: np.ndarray) -> np.ndarray:
    """6×6 spatial inertia about the frame origin from a report-order 10-vector."""
    return np.tensordot(np.asarray(p, float), _E, axes=(0, 0))


def inertia_params(M: np.ndarray) -> np.ndarray:
    """Report-order 10-vector of a 6×6 spatial inertia (inverse of :func:`spatial_inertia`)."""
    I = M[3:, 3:]
    return np.array([I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2],
                     M[5, 1], M[3, 2], M[4, 0], M[0, 0]])


@dataclass(frozen=True)
class Term:
    """One term of an entry (see the module docstring).

    ``v0``: initial row (D0,); ``sites``: factor ids into :attr:`Factored.factors`, in
    topological joint order, at most one per joint; ``mode``: ``"composite"`` (``key`` = root
    joint, 0-based) or ``"columns"`` (``key`` = link index, :data:`CONST`, or an extra column
    group such as ``("spring", s)``, see :class:`linearity.index.gram.GramBuilder`)."""

    v0: np.ndarray
    sites: tuple[int, ...]
    mode: str
    key: int | tuple

    def scaled(self, s: float) -> Term:
        return Term(s * self.v0, self.sites, self.mode, self.key)

    @property
    def index(self) -> int:
        """``key`` as a joint/link index: the root joint of a ``composite`` term, or the link
        (or :data:`CONST`) of a ``columns`` term that is not an extra column group."""
        key = self.key
        assert not isinstance(key, tuple), f"term key {key!r} is a column group, not a joint"
        return key


#: an entry is a list of terms (their sum)
Entry = list


class Factored:
    """Factored H, C, G of one robot (module docstring).

    ``factors[fid] = (joint, W)`` with ``W`` of shape (basis size, Din, Dout) in the raw basis.
    Tree structure: ``parent[k]`` (−1 for a joint on the base), ``children``, ``ancestors``.
    """

    def __init__(self, kinds: list[str], parent: list[int]):
        self.kinds = list(kinds)
        self.n = len(kinds)
        self.parent = list(parent)
        self.children: list[list[int]] = [[] for _ in range(self.n)]
        for k, p in enumerate(self.parent):
            if p >= 0:
                self.children[p].append(k)
        self.ancestors: list[list[int]] = []        # root first, k itself last
        for k in range(self.n):
            p = self.parent[k]
            self.ancestors.append((self.ancestors[p] if p >= 0 else []) + [k])
        self._anc_sets = [set(a) for a in self.ancestors]
        self.factors: list[tuple[int, np.ndarray]] = []
        self._fid: dict = {}
        self._H: dict[tuple[int, int], list[Term]] = {}
        self._G: dict[int, list[Term]] = {}      # gravity-free part: terms with v0 = [g; 0]-linear
        self._g_heads: dict[int, tuple[int, ...]] = {}
        self._springs: dict[int, list[Term]] = {}
        self.has_kinematics = False
        #: kinematic factors (filled by :func:`factored_from_robot`): motion subspaces S_k (6,)
        #: and the factor ids of A_kᵀ, A_kᵀL_kᵀ and Λ_k per joint
        self.S: list[np.ndarray] = []
        self._A: list[int] = []
        self._AL: list[int] = []
        self._lam: list[int] = []

    # ------------------------------------------------------------------ structure
    def is_ancestor(self, a: int, b: int) -> bool:
        """a is an ancestor of b or b itself (0-based joints)."""
        return a in self._anc_sets[b]

    def path(self, a: int, b: int) -> list[int]:
        """Joints on the path (a, b] (a ancestor of b; a = −1 for the base)."""
        anc = self.ancestors[b]
        return anc[anc.index(a) + 1:] if a >= 0 else list(anc)

    def add_factor(self, joint: int, W: np.ndarray, tag=None) -> int:
        if tag is not None and tag in self._fid:
            return self._fid[tag]
        self.factors.append((joint, np.asarray(W, float)))
        fid = len(self.factors) - 1
        if tag is not None:
            self._fid[tag] = fid
        return fid

    def derivative_factor(self, fid: int) -> int:
        tag = ("d", fid)
        if tag in self._fid:
            return self._fid[tag]
        j, W = self.factors[fid]
        return self.add_factor(j, np.tensordot(B.derivative_matrix(self.kinds[j]), W, axes=(1, 0)), tag)

    # ------------------------------------------------------------------ entries
    def h_entry(self, i: int, j: int) -> list[Term]:
        return self._H.get((min(i, j), max(i, j)), [])

    def g_entry(self, i: int, g: np.ndarray) -> list[Term]:
        """G_i's terms for gravity ``g`` (base frame, m/s²), springs included."""
        out: list[Term] = []
        if i in self._g_heads:
            v0 = np.zeros(6)
            v0[:3] = -np.asarray(g, float)
            if np.any(v0):
                out.append(Term(v0, self._g_heads[i], "composite", i))
        out.extend(self._G.get(i, []))
        out.extend(self._springs.get(i, []))
        return out

    def derivative(self, t: Term, k: int) -> Term | None:
        """∂t/∂q_k as a term (None when t does not depend on q_k)."""
        for s, fid in enumerate(t.sites):
            if self.factors[fid][0] == k:
                sites = t.sites[:s] + (self.derivative_factor(fid),) + t.sites[s + 1:]
                return Term(t.v0, sites, t.mode, t.key)
        if t.mode == "composite" and k != t.index and self.is_ancestor(t.index, k):
            path = self.path(t.index, k)
            lam = tuple(self._lam[m] for m in path[:-1]) + (self.derivative_factor(self._lam[k]),)
            return Term(t.v0, t.sites + lam, "composite", k)
        return None

    def c_entry(self, r: int, i: int, j: int) -> list[Term]:
        """Terms of ``C[r, (i, j)]`` (i ≤ j) from the Christoffel symbols (report layout)."""
        out: list[Term] = []
        fac = 1.0 if i < j else 0.5
        for (a, b), d, s in (((r, i), j, 1.0), ((r, j), i, 1.0), ((i, j), r, -1.0)):
            for t in self.h_entry(a, b):
                dt = self.derivative(t, d)
                if dt is not None:
                    out.append(dt.scaled(s * fac))
        return out

    def entries(self, g: np.ndarray) -> Iterable[tuple[str, tuple[int, ...], list[Term]]]:
        """Every entry the Linearity Index sums: H (both triangles), C, G."""
        return all_entries(self, g)

    # ------------------------------------------------------------------ evaluation (checks)
    def _site_value(self, fid: int, phis: list[np.ndarray]) -> np.ndarray:
        j, W = self.factors[fid]
        return np.tensordot(phis[j], W, axes=(0, 0))

    def head(self, t: Term, phis: list[np.ndarray]) -> np.ndarray:
        h = t.v0
        for fid in t.sites:
            h = h @ self._site_value(fid, phis)
        return h

    def _composite(self, pi: np.ndarray, phis: list[np.ndarray]) -> list[np.ndarray]:
        pc = [pi[10 * k:10 * k + 10].astype(float).copy() for k in range(self.n)]
        for k in reversed(range(self.n)):
            p = self.parent[k]
            if p >= 0:
                pc[p] = pc[p] + self._site_value(self._lam[k], phis) @ pc[k]
        return pc

    def value(self, terms: list[Term], q: np.ndarray, pi: np.ndarray) -> float:
        """An entry at one configuration (for checks; point evaluations use Pinocchio)."""
        phis = [B.evaluate(k, x) for k, x in zip(self.kinds, q)]
        pc = self._composite(pi, phis) if self.has_kinematics else None
        v = 0.0
        for t in terms:
            h = self.head(t, phis)
            if t.mode == "composite":
                assert pc is not None
                v += float(h @ pc[t.index])
            elif t.key == CONST:
                v += float(h[0])
            else:
                v += float(h @ pi[10 * t.index:10 * t.index + 10])
        return v


    def H_at(self, q: np.ndarray, pi: np.ndarray) -> np.ndarray:
        n = self.n
        h = np.zeros((n, n))
        for i in range(n):
            for j in range(i, n):
                h[i, j] = h[j, i] = self.value(self.h_entry(i, j), q, pi)
        return h

    def C_at(self, q: np.ndarray, pi: np.ndarray) -> np.ndarray:
        pr = pairs(self.n)
        return np.array([[self.value(self.c_entry(r, i, j), q, pi) for (i, j) in pr] for r in range(self.n)])

    def G_at(self, q: np.ndarray, pi: np.ndarray, g: np.ndarray) -> np.ndarray:
        return np.array([self.value(self.g_entry(i, g), q, pi) for i in range(self.n)])

# ---------------------------------------------------------------------- from kinematics
def _interp(kind: str, samples: np.ndarray, degree: int, scale: float) -> np.ndarray:
    W = B.interpolation_matrix(kind, degree, scale)
    return np.tensordot(W, samples, axes=(1, 0))


def _scales(robot) -> list[float]:
    return [max(abs(lo), abs(hi), 0.1) if k == B.PRISMATIC else 1.0
            for k, lo, hi in zip(robot.joint_types, robot.lower, robot.upper)]


def factored_from_robot(robot) -> Factored:
    """The factored H, C, G of ``robot`` from its Pinocchio model (numbers only: O(N²) work)."""
    model = robot.model
    n = robot.n
    kinds = list(robot.joint_types)
    parent = [model.parents[k + 1] - 1 for k in range(n)]
    fa = Factored(kinds, parent)
    fa.has_kinematics = True
    data = model.createData()
    scales = _scales(robot)
    S = []
    At, Lam, Lt = [], [], []
    for k in range(n):
        kind = kinds[k]
        nodes = B.nodes(kind, 2, scales[k])
        a_s, l_s = [], []
        for x in nodes:
            q = np.zeros(n)
            q[k] = x
            pin.forwardKinematics(model, data, q)
            A = np.asarray(data.liMi[k + 1].inverse().action)       # parent motion → frame k
            a_s.append(A.T)
            l_s.append(np.stack([inertia_params(A.T @ _E[a] @ A) for a in range(10)], axis=1))
        At.append(_interp(kind, np.array(a_s), 2, scales[k]))        # degree 1, exact at degree 2
        Lam.append(_interp(kind, np.array(l_s), 2, scales[k]))
        pin.forwardKinematics(model, data, np.zeros(n))
        J = np.asarray(pin.computeJointJacobian(model, data, np.zeros(n), k + 1)).reshape(6, n)
        S.append(J[:, k].copy())
        Lt.append(np.stack([_E[a] @ S[k] for a in range(10)], axis=1))   # u ↦ uᵀ E_a S_k
    _clean(At)
    _clean(Lam)
    fa.S = S
    fa._A = [fa.add_factor(k, At[k], ("A", k)) for k in range(n)]
    fa._AL = [fa.add_factor(k, At[k] @ Lt[k], ("AL", k)) for k in range(n)]
    fa._lam = [fa.add_factor(k, Lam[k], ("Lam", k)) for k in range(n)]
    for j in range(n):
        for i in fa.ancestors[j]:
            if i == j:
                fa._H[(j, j)] = [Term(S[j] @ Lt[j], (), "composite", j)]
            else:
                path = fa.path(i, j)
                sites = tuple(fa._A[k] for k in path[:-1]) + (fa._AL[j],)
                fa._H[(min(i, j), max(i, j))] = [Term(S[i].copy(), sites, "composite", j)]
        anc = fa.ancestors[j]
        fa._g_heads[j] = tuple(fa._A[k] for k in anc[:-1]) + (fa._AL[j],)
    if getattr(robot, "springs", None):
        _add_springs(fa, robot)
    return fa


def _clean(mats: list[np.ndarray]) -> None:
    for M in mats:
        M[np.abs(M) < 1e-15 * max(np.abs(M).max(), 1e-300)] = 0.0


def _add_springs(fa: Factored, robot) -> None:
    """π-independent spring terms of G: each zero-free-length spring between links i and j
    contributes ``S(q)·σ`` (:func:`linearity.model.springs.spring_features`, degree ≤ 1 in every
    revolute and ≤ 2 in every prismatic joint of its path), split exactly into one ``columns``
    term per G row.  Springs with a free length are not trigonometric polynomials: the
    engines add them at points, and the exact index refuses them."""
    from ..model.springs import feature_vector, proximal_link
    from .coefficients import spring_feature_blocks
    for sp in robot.springs:
        if not sp.polynomial:
            continue
        sigma = feature_vector(sp)
        for row, blk in spring_feature_blocks(robot, proximal_link(robot, sp), sp.link).items():
            coef = np.tensordot(sigma, blk.coef, axes=(0, 0))[None]
            if not np.any(coef):
                continue
            v0, sites = _tt_sites(fa, blk.dims, coef)
            fa._springs.setdefault(row, []).append(Term(v0, sites, "columns", CONST))


def spring_group_terms(fa: Factored, robot, groups: list[tuple[int, int]]) -> dict[int, list[Term]]:
    """Designed-spring feature terms: G row → ``columns`` terms keyed ``("spring", s)`` whose
    16 columns multiply the features ``σ_s`` of group ``s = (from link i, to link j)``."""
    from .coefficients import spring_feature_blocks
    out: dict[int, list[Term]] = {}
    for s, (i, j) in enumerate(groups):
        for row, blk in spring_feature_blocks(robot, i, j).items():
            v0, sites = _tt_sites(fa, blk.dims, blk.coef)
            out.setdefault(row, []).append(Term(v0, sites, "columns", ("spring", s)))
    return out


# ---------------------------------------------------------------------- from dense blocks
def _tt_sites(fa: Factored, dims: tuple[int, ...], coef: np.ndarray) -> tuple[np.ndarray, tuple[int, ...]]:
    """Exact tensor-train split of a dense block ``coef`` (ncols, *sizes) over ``dims``:
    returns ``(v0, sites)`` with ``v0 · ∏ W_k = coef`` along the basis indices."""
    ncols = coef.shape[0]
    if not dims:
        return coef.reshape(ncols).copy(), ()
    T = np.moveaxis(coef, 0, -1)                       # *sizes, ncols
    sites = []
    r = 1
    M = T.reshape(1, -1)
    for a, d in enumerate(dims):
        s = T.shape[a]
        M = M.reshape(r * s, -1)
        if a == len(dims) - 1:
            core = M.reshape(r, s, ncols)
            sites.append(fa.add_factor(d, np.transpose(core, (1, 0, 2))))
            break
        U, sv, Vt = np.linalg.svd(M, full_matrices=False)
        keep = max(int((sv > 1e-15 * sv[0]).sum()), 1)
        U, sv, Vt = U[:, :keep], sv[:keep], Vt[:keep]
        sites.append(fa.add_factor(d, np.transpose(U.reshape(r, s, keep), (1, 0, 2))))
        M = sv[:, None] * Vt
        r = keep
    return np.ones(1), tuple(sites)


class BlockFactored(Factored):
    """Factored form of dense raw-basis blocks: every block is one ``columns`` term."""

    def __init__(self, kinds: list[str], parent: list[int], G: dict):
        super().__init__(kinds, parent)
        self._Gblocks = G
        self._Gcache: dict = {}

    def g_entry(self, i: int, g: np.ndarray) -> list[Term]:
        key = (i, tuple(np.asarray(g, float)))
        if key not in self._Gcache:
            terms = []
            for k, blk in self._Gblocks[i].items():
                coef = blk.coef if k == CONST else np.tensordot(np.asarray(g, float), blk.coef, axes=(0, 0))
                v0, sites = _tt_sites(self, blk.dims, coef)
                terms.append(Term(v0, sites, "columns", k))
            self._Gcache[key] = terms
        return self._Gcache[key]


def factored_from_blocks(robot, H: dict, G: dict) -> Factored:
    """Factored form of dense raw-basis blocks (engines sampled on the exact grid, see
    :func:`linearity.dynamics.coefficients.build_coefficients`): every block becomes a
    ``columns`` term by an exact tensor-train split.  Exponential in the depth (the grid
    is); used for the engines' own coefficients (the LD engine), small robots only."""
    model = robot.model
    n = robot.n
    fa = BlockFactored(list(robot.joint_types), [model.parents[k + 1] - 1 for k in range(n)], G)
    for (i, j), entry in H.items():
        terms = []
        for key, blk in entry.items():
            v0, sites = _tt_sites(fa, blk.dims, blk.coef)
            terms.append(Term(v0, sites, "columns", key))
        fa._H[(i, j)] = terms
    return fa
