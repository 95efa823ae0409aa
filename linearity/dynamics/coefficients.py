"""Dense coefficient tensors of H, C and G in the joint basis of :mod:`linearity.dynamics.basis`,
sampled from an engine on the exact grid.

Exponential in the depth of the tree (5^depth grid points per link): used only to read an
engine's *own* coefficients (``coefficients_from="self"``, the LD engine; guarded by
:mod:`linearity.dynamics.guard`, then split exactly into factored terms by
:func:`linearity.dynamics.factored.factored_from_blocks`) and by the test oracle.  The index
itself integrates the factored form (:mod:`linearity.dynamics.factored`,
:mod:`linearity.index.gram`), polynomial in N.

Every entry is linear in the inertial parameters π (report order, 10 per link) plus an
optional π-independent part (springs).  The contribution of link n's 10 parameters to an
entry is a tensor-product polynomial in the joints it depends on; it is stored as a
:class:`Block` ``(dims, coef)`` with ``coef`` of shape ``(10, b_d1, b_d2, …)`` over the joints
``dims`` (b = 5 for revolute, 3 for prismatic).  Which joints a block depends on follows from
invariance: rotating (or sliding) everything beyond joint i as a rigid body leaves ``H_ij``
unchanged, so link n's part of ``H_ij`` (i ancestor of j, both supporting n) depends only on
the joints between i (exclusive) and n (inclusive); link n's part of ``G_i`` depends on the
joints supporting n.

The coefficients are obtained by sampling an engine (:mod:`linearity.dynamics.samplers`) on
the grid of :func:`linearity.dynamics.basis.nodes` and interpolating: exact, because each entry lies
in the finite basis.  ``C`` follows from H's coefficients through the Christoffel symbols
(report layout, docs/method.md §3) with no further sampling:
``C[r,(i,j)] = 2Γ^r_ij`` (i < j), ``Γ^r_ii`` (i = j),
``Γ^r_ij = ½(∂H_ri/∂q_j + ∂H_rj/∂q_i − ∂H_ij/∂q_r)``.
"""
from __future__ import annotations

import itertools
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import basis as B

#: key of the π-independent (spring) part of an entry; its block has one column
CONST = -1


@dataclass
class Block:
    """One link's (or the constant part's) contribution to one entry, in the raw basis.

    ``dims``: joint indices (0-based, ascending) the block depends on.
    ``coef``: ``(ncols, *sizes)`` raw-basis coefficients; ``ncols`` = 10 (link) or 1 (const).
    """

    dims: tuple[int, ...]
    coef: np.ndarray

    def restrict(self, keep: tuple[int, ...]) -> np.ndarray:
        """Coefficients on the joints ``keep`` only (index 0, the constant, on the others).

        Valid for products with a block that depends on ``keep`` only."""
        idx: list = [slice(None)]
        for d in self.dims:
            idx.append(slice(None) if d in keep else 0)
        return self.coef[tuple(idx)]

    def embed(self, dims: tuple[int, ...], sizes: dict[int, int]) -> np.ndarray:
        """Coefficients over a superset ``dims`` (zeros off index 0 on the new joints)."""
        if dims == self.dims:
            return self.coef
        out = np.zeros((self.coef.shape[0],) + tuple(sizes[d] for d in dims))
        idx: list = [slice(None)]
        for d in dims:
            idx.append(slice(None) if d in self.dims else 0)
        out[tuple(idx)] = self.coef
        return out


#: an entry: blocks keyed by link index (0-based) or :data:`CONST`
Entry = dict[int, Block]


def pairs(n: int) -> list[tuple[int, int]]:
    """Columns of C, 0-based: (0,0), (0,1), …, (0,n-1), (1,1), …, (n-1,n-1)."""
    return [(i, j) for i in range(n) for j in range(i, n)]


def all_entries(co, g: np.ndarray) -> Iterable[tuple[str, tuple[int, ...], Any]]:
    """``(kind, index, entry)`` of every entry the Linearity Index sums, in its order: H (both
    triangles), C (:func:`pairs` columns), G at gravity ``g``; ``co`` has ``n`` and
    ``h_entry``, ``c_entry``, ``g_entry`` (dense coefficients or the factored form)."""
    n = co.n
    for i in range(n):
        for j in range(n):
            yield "H", (i, j), co.h_entry(i, j)
    for r in range(n):
        for k, (i, j) in enumerate(pairs(n)):
            yield "C", (r, k), co.c_entry(r, i, j)
    for i in range(n):
        yield "G", (i,), co.g_entry(i, g)


def add_blocks(entry: Entry, key: int, block: Block, scale: float, sizes: dict[int, int]) -> None:
    """``entry[key] += scale · block`` (merging joint sets)."""
    if scale == 0.0:
        return
    if key not in entry:
        entry[key] = Block(block.dims, scale * block.coef)
        return
    old = entry[key]
    dims = tuple(sorted(set(old.dims) | set(block.dims)))
    entry[key] = Block(dims, old.embed(dims, sizes) + scale * block.embed(dims, sizes))


def derivative(block: Block, d: int, kinds: list[str]) -> Block | None:
    """∂/∂q_d of a block (None when it does not depend on q_d)."""
    if d not in block.dims:
        return None
    ax = 1 + block.dims.index(d)
    return Block(block.dims, B.apply_along(block.coef, ax, B.derivative_matrix(kinds[d])))


def contract(block: Block, phis: list[np.ndarray]) -> np.ndarray:
    """Evaluate a block at one configuration: ``(ncols,)`` from per-joint basis values."""
    out = block.coef
    for d in reversed(block.dims):
        out = out @ phis[d]
    return out


@dataclass
class DynamicsCoefficients:
    """Raw-basis coefficients of H (upper triangle) and G of one robot.

    ``H[(i, j)]`` (i ≤ j) and ``G[i]`` are :data:`Entry` dicts.  G's link blocks have an
    extra leading gravity axis: ``coef`` of shape ``(3, 10, *sizes)`` (response to a unit
    gravity vector along base x, y, z in m/s²); G's :data:`CONST` block (springs) has shape
    ``(1, *sizes)``.
    """

    kinds: list[str]
    H: dict[tuple[int, int], Entry]
    G: dict[int, Entry]
    n: int = field(init=False)

    def __post_init__(self) -> None:
        self.n = len(self.kinds)

    @property
    def sizes(self) -> dict[int, int]:
        return {d: B.size(k) for d, k in enumerate(self.kinds)}

    # ------------------------------------------------------------------ entries
    def h_entry(self, i: int, j: int) -> Entry:
        return self.H[(min(i, j), max(i, j))]

    def c_entry(self, r: int, i: int, j: int) -> Entry:
        """Raw blocks of ``C[r, (i, j)]`` (i ≤ j), from the Christoffel symbols."""
        sizes = self.sizes
        out: Entry = {}
        fac = 1.0 if i < j else 0.5
        for (a, b), d, s in (((r, i), j, 1.0), ((r, j), i, 1.0), ((i, j), r, -1.0)):
            for key, blk in self.h_entry(a, b).items():
                dblk = derivative(blk, d, self.kinds)
                if dblk is not None:
                    add_blocks(out, key, dblk, s * fac, sizes)
        return out

    def g_entry(self, i: int, g: np.ndarray) -> Entry:
        """G_i's blocks for gravity vector ``g`` (base frame, m/s²)."""
        out: Entry = {}
        for key, blk in self.G[i].items():
            if key == CONST:
                out[key] = blk
            else:
                out[key] = Block(blk.dims, np.tensordot(np.asarray(g, float), blk.coef, axes=(0, 0)))
        return out

    def entries(self, g: np.ndarray) -> Iterable[tuple[str, tuple[int, ...], Entry]]:
        """Every entry the Linearity Index sums: H (both triangles), C, G."""
        return all_entries(self, g)

    # ------------------------------------------------------------------ evaluation
    def _phis(self, q: np.ndarray) -> list[np.ndarray]:
        return [B.evaluate(k, x) for k, x in zip(self.kinds, q)]

    @staticmethod
    def _value(entry: Entry, phis: list[np.ndarray], pi: np.ndarray) -> float:
        v = 0.0
        for key, blk in entry.items():
            y = contract(blk, phis)
            v += float(y[0]) if key == CONST else float(y @ pi[10 * key:10 * key + 10])
        return v

    def H_at(self, q: np.ndarray, pi: np.ndarray) -> np.ndarray:
        phis = self._phis(q)
        h = np.zeros((self.n, self.n))
        for (i, j), e in self.H.items():
            h[i, j] = h[j, i] = self._value(e, phis, pi)
        return h

    def C_at(self, q: np.ndarray, pi: np.ndarray) -> np.ndarray:
        phis = self._phis(q)
        pr = pairs(self.n)
        c = np.zeros((self.n, len(pr)))
        for r in range(self.n):
            for k, (i, j) in enumerate(pr):
                c[r, k] = self._value(self.c_entry(r, i, j), phis, pi)
        return c

    def G_at(self, q: np.ndarray, pi: np.ndarray, g: np.ndarray) -> np.ndarray:
        phis = self._phis(q)
        return np.array([self._value(self.g_entry(i, g), phis, pi) for i in range(self.n)])


# ---------------------------------------------------------------------- construction
def _grid(kinds: list[str], dims: tuple[int, ...], degree: int,
          scales: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """Grid points (npts × len(dims)) in C order, and per-joint interpolation matrices."""
    axes = [B.nodes(kinds[d], degree, scales[d]) for d in dims]
    mats = [B.interpolation_matrix(kinds[d], degree, scales[d]) for d in dims]
    if not dims:
        return np.zeros((1, 0)), mats
    pts = np.array(list(itertools.product(*axes)))
    return pts, mats


def _interpolate(samples: np.ndarray, mats: list[np.ndarray], lead: int) -> np.ndarray:
    """Samples (npts, *lead_shape) on the C-order grid → coefficients (*lead_shape, *sizes)."""
    shape = samples.shape[1:]
    grid_shape = tuple(m.shape[1] for m in mats)
    t = samples.reshape(grid_shape + shape)
    t = np.moveaxis(t, list(range(len(mats))), list(range(len(shape), len(shape) + len(mats))))
    for a, m in enumerate(mats):
        t = B.apply_along(t, len(shape) + a, m)
    return t


def _supports(model) -> list[list[int]]:
    """0-based joint indices supporting each joint (root first, itself last)."""
    return [[s - 1 for s in model.supports[j][1:]] for j in range(1, model.njoints)]


def build_coefficients(robot, sampler, progress=None) -> DynamicsCoefficients:
    """Sample ``sampler`` on the exact grids and interpolate (see module docstring).

    ``sampler`` provides ``h_link(n, Q) -> (npts, N, N, 10)`` and ``g_link(n, Q) ->
    (npts, 3, N, 10)`` for full configurations ``Q`` (npts × N).  The springs of ``robot``
    (any two links of a branch) enter G's :data:`CONST` block through
    :func:`spring_feature_blocks` contracted with each spring's features."""
    kinds = list(robot.joint_types)
    n = len(kinds)
    scales = _scales(robot)
    sup = _supports(robot.model)
    H: dict[tuple[int, int], Entry] = {(i, j): {} for i in range(n) for j in range(i, n)}
    G: dict[int, Entry] = {i: {} for i in range(n)}
    for link in range(n):
        if progress:
            progress(link, n)
        s = sup[link]
        # --- H: depends on the supporting joints except the root
        hdims = tuple(s[1:])
        pts, mats = _grid(kinds, hdims, 2, scales)
        Q = np.zeros((len(pts), n))
        Q[:, list(hdims)] = pts
        samples = sampler.h_link(link, Q)                    # npts, N, N, 10
        coef = _interpolate(samples, mats, 3)                # N, N, 10, *sizes
        for a, i in enumerate(s):
            for j in s[a:]:
                keep = tuple(d for d in hdims if s.index(d) > a)
                blk = Block(hdims, coef[i, j])
                H[(i, j)][link] = Block(keep, np.ascontiguousarray(blk.restrict(keep)))
        # --- G: depends on every supporting joint, degree 1 (sampled at degree 2 for prismatic)
        gdims = tuple(s)
        pts, mats = _grid(kinds, gdims, 1, scales)
        Q = np.zeros((len(pts), n))
        Q[:, list(gdims)] = pts
        samples = sampler.g_link(link, Q)                    # npts, 3, N, 10
        coef = _interpolate(samples, mats, 3)                # 3, N, 10, *sizes
        for i in s:
            G[i][link] = Block(gdims, np.ascontiguousarray(coef[:, i]))
    # --- springs: π-independent part of G (CONST), from each spring's feature blocks
    if getattr(robot, "springs", None):
        from ..model.springs import check_springs, feature_vector, proximal_link
        for sp in check_springs(robot):
            if not sp.polynomial:   # not a trigonometric polynomial (the index refuses it)
                continue
            blocks = spring_feature_blocks(robot, proximal_link(robot, sp), sp.link, scales)
            sig = feature_vector(sp)
            for i, blk in blocks.items():
                add_blocks(G[i], CONST, Block(blk.dims, np.tensordot(sig, blk.coef, axes=(0, 0))[None]),
                           1.0, {d: B.size(k) for d, k in enumerate(kinds)})
    _prune(H)
    _prune(G)
    return DynamicsCoefficients(kinds, H, G)


def _scales(robot) -> np.ndarray:
    return np.array([max(abs(lo), abs(hi), 0.1) if k == B.PRISMATIC else 1.0
                     for k, lo, hi in zip(robot.joint_types, robot.lower, robot.upper)])


def spring_feature_blocks(robot, from_link: int, link: int, scales: np.ndarray | None = None
                          ) -> dict[int, Block]:
    """Raw-basis coefficients of the spring features ``S(q)`` (:func:`linearity.model.springs.
    spring_features`) of a zero-free-length spring from link ``from_link`` (0 = ground) to
    ``link``: ``{i: Block(dims, coef (16, *sizes))}`` for every row ``i`` of G it reaches, with
    ``G_spring,i = Σ_f coef[f]·basis · σ_f``.

    The spring's energy depends on the joints of its path only, with degree ≤ 1 in each
    revolute and ≤ 2 in each prismatic one, so ``S`` is sampled on that grid (exact)."""
    from ..model.springs import N_FEATURES, path_joints, spring_features
    kinds = list(robot.joint_types)
    n = len(kinds)
    scales = _scales(robot) if scales is None else scales
    dims = tuple(j - 1 for j in path_joints(robot, from_link, link))
    axes = [B.nodes(kinds[d], 1 if kinds[d] == B.REVOLUTE else 2, scales[d]) for d in dims]
    mats = [B.interpolation_matrix(kinds[d], 1 if kinds[d] == B.REVOLUTE else 2, scales[d]) for d in dims]
    pts = np.array(list(itertools.product(*axes))) if dims else np.zeros((1, 0))
    Q = np.zeros((len(pts), n))
    Q[:, list(dims)] = pts
    samples = np.array([spring_features(robot, from_link, link, q) for q in Q])   # npts, N, 16
    coef = _interpolate(np.swapaxes(samples, 1, 2), mats, 2)                      # 16, N, *sizes
    out: dict[int, Block] = {}
    for i in range(n):
        c = np.ascontiguousarray(coef[:, i])
        scale = np.abs(coef).max(initial=0.0)
        c[np.abs(c) < 1e-15 * scale] = 0.0
        if np.any(c):
            out[i] = Block(dims, c)
    assert coef.shape[0] == N_FEATURES
    return out


def _prune(entries: dict) -> None:
    """Set rounding-level coefficients (< 1e-15 of the entry's largest) to exact zero and
    drop blocks that vanish."""
    for entry in entries.values():
        scale = max((np.abs(b.coef).max() for b in entry.values()), default=0.0)
        for k in list(entry):
            c = entry[k].coef
            c[np.abs(c) < 1e-15 * scale] = 0.0
            if not np.any(c):
                del entry[k]
