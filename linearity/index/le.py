"""The Linearity Index (report §2.5, eq. 2.39; docs/method.md §5), exactly, as a quadratic form.

For a box R of joint space (volume V) and weights w,

``LE = [ Σ_ij wH_ij E(H_ij, H̄_ij) + Σ_ik wC_ik E(C_ik, 0) + Σ_i wG_i E(G_i, Ḡ_i) ] / V``,

``E(f, c) = ∫_R (f − c)² dV``, ``f̄`` the mean of f over R.  H is summed over both triangles
(weights given for the upper triangle apply to both), C over its N × N(N+1)/2 entries.
Options: ``h_target="diagonal"`` (off-diagonal H entries target 0), ``c_target="constant"``
(C entries target their means), ``g_target="zero"`` (G entries target 0).

Every entry is ``Y(q)·π + y₀(q)`` (``y₀``: springs), so ``LE(π) = πᵀQπ + 2bᵀπ + c`` with Q
positive semidefinite.  Q, b, c are integrated in closed form from the factored (matrix-
product) form of H, C, G (:mod:`linearity.dynamics.factored`) by joint-by-joint sweeps
(:mod:`linearity.index.gram`): no quadrature, no Monte Carlo, cost polynomial in N
(``docs/scale.md``).  Q is built once per robot, region, weights, options and gravity.

Springs as variables (``spring_groups``): each group ``(i, j)`` (a zero-free-length spring
from link i, 0 = ground, to link j) adds 16 columns ``σ = k (1, a, d, a ⊗ d)``
(:func:`linearity.model.springs.feature_vector`) to G, ``G_spring = S(q) σ``.  The index is then a
quadratic form in the extended vector ``z = [π; σ_1; …; σ_S; 1]`` (:attr:`LinearityIndex.Qz`,
column slices in :attr:`LinearityIndex.layout`): ``LE = zᵀ Qz z``; ``Q, b, c`` are its
π-part with σ = 0 (no designed springs).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .._util.errors import UserError
from .._util.inputs import check_keys
from .._util.numbers import MAX_WEIGHT, finite_array
from ..dynamics import CONST, Dynamics, build_dynamics, pairs
from .quadratic import (  # noqa: F401  (the targets are re-exported)
    C_TARGETS,
    G_TARGETS,
    H_TARGETS,
    QuadraticIndex,
    check_targets,
    clean_psd,
)
from .region import MAX_DEFAULT_RANGE, RegionError, check_region, parse_region  # noqa: F401  (re-exported)

if TYPE_CHECKING:
    from ..model.robot import Robot

@dataclass
class Weights:
    """Per-entry weights (default 1): ``H`` (N×N; the upper triangle is used for both),
    ``C`` (N × N(N+1)/2), ``G`` (N)."""

    H: np.ndarray
    C: np.ndarray
    G: np.ndarray

    @classmethod
    def ones(cls, n: int) -> Weights:
        return cls(np.ones((n, n)), np.ones((n, n * (n + 1) // 2)), np.ones(n))

    @classmethod
    def from_any(cls, w, n: int) -> Weights:
        """From None, a Weights, a dict ``{"H":…, "C":…, "G":…}`` (missing parts = 1), or a
        JSON/TOML file path holding such a table."""
        if w is None:
            return cls.ones(n)
        if isinstance(w, Weights):
            out = w
        else:
            if isinstance(w, (str, Path)):
                w = _read_table(Path(w))
            if not isinstance(w, dict):
                raise UserError("weights must be a table with keys H, C, G")
            check_keys(w, ("H", "C", "G"), "weights")
            base = cls.ones(n)
            if any(isinstance(v, bool) for v in _leaves(w)):
                raise UserError("weights must be numbers, not booleans")
            try:
                out = cls(np.asarray(w.get("H", base.H), dtype=float),
                          np.asarray(w.get("C", base.C), dtype=float),
                          np.asarray(w.get("G", base.G), dtype=float))
            except (TypeError, ValueError):
                raise UserError("weights must be numbers") from None
            except OverflowError:  # a 400-digit integer
                raise UserError(f"weights: a number is beyond ±1.8e308; the plausible range is "
                                f"0…{MAX_WEIGHT:g}") from None
        for name, arr, shape in (("H", out.H, (n, n)), ("C", out.C, (n, n * (n + 1) // 2)), ("G", out.G, (n,))):
            if arr.shape != shape:
                raise UserError(f"weights {name} must have shape {shape}, got {arr.shape}")
            if not np.isfinite(arr).all() or (arr < 0).any():
                raise UserError(f"weights {name} must be finite and non-negative")
            if (arr > MAX_WEIGHT).any():
                raise UserError(f"weights {name}: {arr.max():g} is outside the plausible range "
                                f"0…{MAX_WEIGHT:g}; scale the weights down")
        h = np.triu(out.H)
        return cls(h + np.triu(h, 1).T, out.C, out.G)

    def to_dict(self) -> dict:
        return {"H": self.H.tolist(), "C": self.C.tolist(), "G": self.G.tolist()}


def _leaves(x):
    if isinstance(x, dict):
        for v in x.values():
            yield from _leaves(v)
    elif isinstance(x, (list, tuple)):
        for v in x:
            yield from _leaves(v)
    else:
        yield x


def _read_table(path: Path) -> dict:
    from .._util.inputs import parse_table
    from .._util.reading import read_input_text
    text = read_input_text(path, "weights file")
    return parse_table(text, str(path), "weights file", json_format=path.suffix != ".toml")


# ---------------------------------------------------------------------- the index
class LinearityIndex(QuadraticIndex):
    """``LE(π) = πᵀQπ + 2bᵀπ + c`` over a box, exactly (see the module docstring).

    Parameters: ``robot``; ``region`` ((N,2) lo/hi, default the joint limits); ``weights``
    (:class:`Weights`, dict or file); the three targets; ``gravity`` (base frame, m/s²,
    default the robot's); ``dynamics`` (a :class:`~linearity.dynamics.Dynamics` to reuse) or
    ``engine``.

    >>> from linearity import load_robot
    >>> import math
    >>> li = LinearityIndex(load_robot("planar_3r"), region=[[0, 2 * math.pi]] * 3)
    >>> li.Q.shape, f"{li.value():.6g}"
    ((30, 30), '192.462')
    >>> pi = li.robot.pi
    >>> math.isclose(li.value(pi), pi @ li.Q @ pi + 2 * li.b @ pi + li.c)
    True
    """

    text_renderer = "linearity.present.text:index_text"

    name = "LE"
    what = "the exact Linearity Index"
    coupled_ok = True

    def __init__(self, robot: Robot, region=None, weights=None, h_target: str = "constant",
                 c_target: str = "zero", g_target: str = "constant", gravity: ArrayLike | None = None,
                 dynamics: Dynamics | None = None, engine: str = "auto", progress=None,
                 max_memory: float | None = None, spring_groups: Sequence[tuple[int, int]] = ()):
        check_targets(h_target, c_target, g_target)
        cp = getattr(robot, "coupling", None)
        self.weights = Weights.from_any(weights, robot.n if cp is None else cp.n)
        self._setup(robot, region, h_target, c_target, g_target, gravity, dynamics, engine, progress,
                    max_memory)
        #: designed springs: (from link, to link) per group, 1-based (0 = ground)
        self.spring_groups = [(int(i), int(j)) for i, j in spring_groups]
        self._build()

    # ------------------------------------------------------------------ construction
    def _build(self) -> None:
        if self.robot.coupling is not None:
            return self._build_coupled()
        from .gram import GramBuilder, add_item, symmetrise
        n, P = self.n, self.P
        self._check_build()
        fa = self.dynamics.coefficients
        extra: dict[int, list] = {}
        groups: dict = {}
        if self.spring_groups:
            from ..dynamics.factored import spring_group_terms
            from ..model.springs import N_FEATURES
            extra = spring_group_terms(fa, self.robot, self.spring_groups)
            groups = {("spring", s): N_FEATURES for s in range(len(self.spring_groups))}
        gb = GramBuilder(fa, self.region, groups)
        self._gram = gb
        #: column slice of every parameter group in z = [π; σ_1; …; σ_S; 1]: link k (0-based) →
        #: its 10 parameters, ("spring", s) → the 16 features of spring group s, CONST → the last
        self.layout: dict = {k: slice(10 * k, 10 * k + 10) for k in range(n)}
        self.layout.update(gb.groups)
        self.layout[CONST] = gb.key_slice(CONST)
        #: length of z
        self.Z = Z = gb.ncols
        pi_cols = np.r_[0:P, Z - 1]      # the π̃ = [π, 1] columns of z
        wt = self.weights
        #: per entry: (kind, index, weight, centred, items of ⟨f f⟩ for :meth:`contributions`)
        self._entries: list[tuple[str, tuple[int, ...], float, bool, dict]] = []
        #: mean of every entry over the region as a linear form over π̃ = [π, 1] (σ = 0)
        self.means: dict[tuple[str, tuple[int, ...]], np.ndarray] = {}
        #: the same over z = [π, σ, 1] (differs from :attr:`means` only with spring groups)
        self._zmeans: dict[tuple[str, tuple[int, ...]], np.ndarray] = {}
        acc: dict = {}
        mean_rows: list[np.ndarray] = []
        h_cache: dict = {}
        todo = list(fa.entries(self.gravity))
        for count, (kind, idx, terms) in enumerate(todo):
            if self._progress and count % 16 == 0:
                self._progress(count, len(todo))
            if kind == "H":
                w = wt.H[idx]
                centred = self.h_target == "constant" or idx[0] == idx[1]
                hk = (min(idx), max(idx))
                if hk not in h_cache:
                    h_cache[hk] = (gb.entry_items(terms), gb.mean(terms))
                items, mean = h_cache[hk]
            else:
                w = wt.C[idx] if kind == "C" else wt.G[idx]
                centred = (self.c_target if kind == "C" else self.g_target) == "constant"
                if kind == "G" and extra.get(idx[0]):
                    terms = list(terms) + extra[idx[0]]
                items, mean = gb.entry_items(terms), gb.mean(terms)
            self._entries.append((kind, idx, float(w), centred, items))
            self._zmeans[(kind, idx)] = mean
            self.means[(kind, idx)] = mean[pi_cols]
            if w != 0.0:
                for tgt, M in items.items():
                    add_item(acc, tgt, w * M)
                if centred:
                    mean_rows.append(math.sqrt(w) * mean)
        Qt = gb.expand(acc)
        if mean_rows:
            Mm = np.array(mean_rows)
            Qt -= Mm.T @ Mm
        Qz = clean_psd(symmetrise(Qt))
        #: the whole form over z = [π; σ; 1] (Z × Z)
        self.Qz = Qz
        self._set_form(Qz[np.ix_(pi_cols, pi_cols)])      # over π̃ = [π, 1]: σ = 0

    def _build_coupled(self) -> None:
        """Q̃ on coupled mimic coordinates: exact grid sums (:mod:`linearity.index.coupled`)."""
        from .coupled import coupled_moments, entry_keys
        if self.spring_groups:
            raise UserError("designed springs (spring groups) are not supported on coupled mimic joints; "
                            "lock the gripper (--mimic lock)")
        n, P = self.n, self.P
        Y, W, means, rules = coupled_moments(self.robot, self.dynamics, self.gravity, self.region,
                                             self.max_memory)
        #: the 1-D rule of every independent joint ("exact" or "Gauss-Legendre")
        self.rules = rules
        self._grid = (Y, W)
        self.layout = {k: slice(10 * k, 10 * k + 10) for k in range(self.robot.n)}
        self.layout[CONST] = slice(P, P + 1)
        self.Z = P + 1
        wt = self.weights
        self._entries = []
        self.means = {}
        self._zmeans = {}
        scale = np.zeros(len(means))
        mean_rows = []
        for e, (kind, idx) in enumerate(entry_keys(n)):
            w = float(wt.H[idx] if kind == "H" else wt.C[idx] if kind == "C" else wt.G[idx])
            if kind == "H":
                centred = self.h_target == "constant" or idx[0] == idx[1]
            else:
                centred = (self.c_target if kind == "C" else self.g_target) == "constant"
            self._entries.append((kind, idx, w, centred, {"row": e}))
            self.means[(kind, idx)] = self._zmeans[(kind, idx)] = means[e]
            scale[e] = w
            if w != 0.0 and centred:
                mean_rows.append(math.sqrt(w) * means[e])
        # Σ_nodes W Σ_e w_e Y_eᵀY_e (the exact rules' weights may be negative: no square roots)
        Yw = (Y * (W[:, None] * scale[None, :])[:, :, None]).reshape(-1, P + 1)
        Qt = Yw.T @ Y.reshape(-1, P + 1)
        if mean_rows:
            Mm = np.array(mean_rows)
            Qt -= Mm.T @ Mm
        from .gram import symmetrise
        self.Qz = clean_psd(symmetrise(Qt))
        self._set_form(self.Qz)

    def _require_factored(self, what: str) -> None:
        if self.robot.coupling is not None:
            raise UserError(f"{what} is for uncoupled joints: this index is on coupled mimic coordinates "
                            "(--mimic couple); lock the gripper (--mimic lock)")

    # ------------------------------------------------------------------ entries
    def entry_terms(self, kind: str, idx: tuple[int, ...]) -> list:
        """The factored terms of one entry: ``("H", (i, j))``, ``("C", (r, k))`` (k in
        :func:`pairs` order) or ``("G", (i,))`` (this index's gravity), 0-based."""
        self._require_factored("entry_terms")
        fa = self.dynamics.coefficients
        if kind == "H":
            return fa.h_entry(*idx)
        if kind == "C":
            i, j = pairs(self.n)[idx[1]]
            return fa.c_entry(idx[0], i, j)
        if kind == "G":
            return fa.g_entry(idx[0], self.gravity)
        raise UserError(f"entry kind must be H, C or G, got '{kind}'")

    def cross_gram(self, a: tuple[str, tuple[int, ...]], b: tuple[str, tuple[int, ...]]) -> np.ndarray:
        """Exact ``M`` ((P+1)², not centred, not weighted) with ``⟨f_a f_b⟩ = π̃ᵀ M π̃`` over this
        index's box (mean over the box), for two entries ``(kind, idx)`` (see
        :meth:`entry_terms`); :func:`linearity.index.gram.inner` for arbitrary term lists."""
        self._require_factored("cross_gram")
        gb = self._gram
        return gb.expand(gb.cross_items(self.entry_terms(*a), self.entry_terms(*b)))

    # ------------------------------------------------------------------ evaluation
    def _z(self, pi, sigma) -> np.ndarray:
        """``z = [π, σ, 1]`` (σ = 0 when not given; 16 features per spring group)."""
        p = self._pit(pi)
        ns = self.Z - 1 - self.P
        sig = np.zeros(ns) if sigma is None else finite_array(sigma, "σ")
        if sig.size != ns:
            raise UserError(f"σ has {sig.size} entries; the index has {len(self.spring_groups)} spring "
                            f"group(s), {ns} features")
        return np.concatenate([p[:-1], sig, [1.0]])

    def value(self, pi=None, sigma=None) -> float:
        """LE at ``π`` (default: the robot's own parameters) and designed-spring features ``σ``
        (16 per spring group, default 0).  Units: those of H², C², G² combined as the report
        does (SI)."""
        if sigma is None:
            return super().value(pi)
        z = self._z(pi, sigma)
        return float(max(z @ self.Qz @ z, 0.0))

    def expression(self, pi, sigma=None):
        """LE as a CasADi expression of ``pi`` (SX/MX, 10N) and, with spring groups, of the
        features ``sigma`` (16 per group) — or of any design variables they are expressions of."""
        import casadi as ca
        if sigma is None or self.Z == self.P + 1:
            return super().expression(pi)
        z = ca.vertcat(pi, sigma)
        Z = self.Z
        return (ca.bilin(ca.DM(self.Qz[:Z - 1, :Z - 1]), z, z) + 2 * ca.dot(ca.DM(self.Qz[:Z - 1, Z - 1]), z)
                + self.c)

    def contributions(self, pi=None, sigma=None) -> dict[str, np.ndarray]:
        """Weighted contribution of every entry: ``{"H": N×N, "C": N×N(N+1)/2, "G": N}``;
        they add up to :meth:`value` (``σ``: designed-spring features, default 0)."""
        p = self._z(pi, sigma)
        n = self.n
        out = {"H": np.zeros((n, n)), "C": np.zeros((n, n * (n + 1) // 2)), "G": np.zeros(n)}
        if self.robot.coupling is not None:
            Y, W = self._grid
            second = W @ (Y @ p) ** 2         # ⟨f²⟩ of every entry
        else:
            kern = self._gram.kernels(p)
        for kind, idx, w, centred, items in self._entries:
            if w == 0.0:
                continue
            v = float(second[items["row"]]) if self.robot.coupling is not None else kern.value(items)
            if centred:
                v -= float(self._zmeans[(kind, idx)] @ p) ** 2
            out[kind][idx] = w * max(v, 0.0)
        return out

    def __repr__(self) -> str:
        return (f"LinearityIndex({self.robot.name!r}, LE={self.value():.6g}, engine={self.dynamics.engine!r}, "
                f"h_target={self.h_target!r}, c_target={self.c_target!r}, g_target={self.g_target!r})")

    def to_dict(self, pi=None, sigma=None) -> dict:
        """JSON-ready: LE, volume, region, options, contributions, totals per matrix."""
        common = self._common_dict(self.contributions(pi, sigma))
        out = {"model": common.pop("model"), "LE": self.value(pi, sigma), **common}
        cp = self.robot.coupling
        if cp is not None:
            out.update(joints=list(cp.names), coupling=cp.describe(), rules=self.rules)
        return out


def region_means(robot: Robot, region=None, pi=None, gravity=None, dynamics: Dynamics | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Exact means ``(H̄, Ḡ)`` of H(q) and G(q) (springs included) over the box ``region``
    (default: the joint limits): the constant targets of the index and the best
    constant-coefficient model ``τ ≈ H̄ q̈ + Ḡ``, exact when LE = 0.

    Each term's mean is its product of per-joint factor means (:mod:`linearity.index.gram`)."""
    from .gram import GramBuilder
    if getattr(robot, "coupling", None) is not None:
        robot.require_uncoupled("region_means")
    reg = check_region(robot, region)
    dyn = dynamics if dynamics is not None else build_dynamics(robot)
    fa = dyn.coefficients
    p = robot.pi if pi is None else finite_array(pi, "π")
    pit = np.append(p, 1.0)
    from ..model.robot import check_gravity as _check_gravity
    g = robot.gravity if gravity is None else _check_gravity(gravity)
    gb = GramBuilder(fa, reg)
    n = robot.n
    H = np.zeros((n, n))
    for i in range(n):
        for j in range(i, n):
            H[i, j] = H[j, i] = float(gb.mean(fa.h_entry(i, j)) @ pit)
    G = np.array([float(gb.mean(fa.g_entry(i, g)) @ pit) for i in range(n)])
    return H, G


# ---------------------------------------------------------------------- the integration seam
def entry_mean(entry: list, gram) -> np.ndarray:
    """``⟨f⟩`` over the box of one entry (a list of factored terms) as a (P+1) vector over
    π̃ = [π, 1]; ``gram``: the :class:`~linearity.index.gram.GramBuilder` of the box."""
    return gram.mean(entry)


def entry_inner(a: list, b: list, gram, centred: bool = False) -> np.ndarray:
    """The exact box average ``⟨f g⟩`` of the product of two entries (``centred``: the
    covariance ``⟨f g⟩ − ⟨f⟩⟨g⟩``), as a (P+1)² matrix M over π̃ = [π, 1] with
    ``π̃ᵀ M π̃' = ⟨f(π) g(π')⟩``.  M is symmetric when ``a is b``; for two different entries it
    is not (a quadratic form uses ``M + Mᵀ``).  ``gram``: the
    :class:`~linearity.index.gram.GramBuilder` of the box.  Every integral of the Linearity Index
    and of the torque index goes through :mod:`linearity.index.gram`."""
    from .gram import symmetrise
    M = symmetrise(gram.expand(gram.entry_items(a))) if a is b else gram.expand(gram.cross_items(a, b))
    if centred:
        ma = gram.mean(a)
        M = M - np.outer(ma, ma if a is b else gram.mean(b))
    return M
