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

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .._util.errors import RegionError, UserError
from .._util.numbers import MAX_WEIGHT, MIN_REGION_WIDTH, finite_array
from ..dynamics import CONST, Dynamics, build_dynamics, pairs
from .integrate import box_volume

if TYPE_CHECKING:
    from ..model.robot import Robot

H_TARGETS = ("constant", "diagonal")
C_TARGETS = ("zero", "constant")
G_TARGETS = ("constant", "zero")


# ---------------------------------------------------------------------- inputs
#: A joint range wider than this (rad or m) is a placeholder (``±999999`` on a mobile base),
#: not a workspace: integrating over it gives meaningless numbers (LE ~ 1e27).
MAX_DEFAULT_RANGE = 1e3


def _placeholder_error(robot: Robot, k: int, lo: float, hi: float) -> RegionError:
    unit = "rad" if robot.joint_types[k] == "revolute" else "m"
    return RegionError(f"joint {k + 1} ({robot.joint_names[k]}) has limits [{lo:g}, {hi:g}] {unit}, wider than "
                       f"{MAX_DEFAULT_RANGE:g}: a placeholder, not a workspace; give the region to integrate over "
                       "(--region lo:hi,… one per joint, * for a joint's own limits; or [region] in a design)")


def check_region(robot: Robot, region) -> np.ndarray:
    """The region as an (N, 2) array of ``[lo, hi]`` (rad or m); joint limits by default.
    Limits wider than :data:`MAX_DEFAULT_RANGE` are refused as a default region (the error
    names the joint): give the region.  The default region obeys the same rules as a given
    one (within ±1e4, at least 1e-9 wide)."""
    src = "" if region is not None else " (the joint limits, the default region; give a region)"
    if region is None:
        reg = robot.limits().astype(float)
        for k, (lo, hi) in enumerate(reg):
            if hi - lo > MAX_DEFAULT_RANGE:
                raise _placeholder_error(robot, k, lo, hi)
    else:
        try:
            reg = np.asarray(region, dtype=float)
        except (TypeError, ValueError):
            raise RegionError(f"region: expected {robot.n} intervals lo:hi (numbers), got "
                              f"{type(region).__name__}") from None
    if reg.shape != (robot.n, 2):
        raise RegionError(f"region needs {robot.n} intervals lo:hi (one per joint), got shape {reg.shape}")
    for k, (lo, hi) in enumerate(reg):
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise RegionError(f"region of joint {k + 1} ({robot.joint_names[k]}) is not finite: [{lo}, {hi}]")
        from ..model.robot import MAX_JOINT_VALUE
        if max(abs(lo), abs(hi)) > MAX_JOINT_VALUE:
            raise RegionError(f"region of joint {k + 1} ({robot.joint_names[k]}) [{lo:g}, {hi:g}] reaches "
                              f"beyond ±{MAX_JOINT_VALUE:g} (rad or m){src}")
        if not hi > lo:
            raise RegionError(f"region of joint {k + 1} ({robot.joint_names[k]}) is empty or inverted: "
                              f"[{lo:g}, {hi:g}]; give lo < hi")
        if not hi - lo >= MIN_REGION_WIDTH:
            raise RegionError(f"region of joint {k + 1} ({robot.joint_names[k]}) [{lo:g}, {hi:g}] is "
                              f"{hi - lo:.3g} wide, below the narrowest {MIN_REGION_WIDTH:g} (rad or m); "
                              "widen it")
    return reg


def parse_region(text: str, robot: Robot) -> np.ndarray:
    """``"0:2*pi,-pi/2:pi/4,…"`` → (N, 2) array; one ``lo:hi`` per joint, or ``*`` for the
    joint's own limits (refused if they are a placeholder wider than :data:`MAX_DEFAULT_RANGE`)."""
    from .._util.numbers import NumberError, parse_intervals
    parts = text.split(",") if isinstance(text, str) else []
    star = [p.strip() == "*" for p in parts]
    try:   # '*' parsed as a stand-in interval, so that errors number the entries as given
        out = parse_intervals(",".join("0:1" if st else p for p, st in zip(parts, star)) if parts else text,
                              "--region")
    except NumberError as e:
        raise RegionError(str(e)) from None
    if len(out) != robot.n:
        raise RegionError(f"--region has {len(out)} intervals; {robot.name} has {robot.n} joints")
    for k, st in enumerate(star):
        if st:
            lo, hi = float(robot.lower[k]), float(robot.upper[k])
            if hi - lo > MAX_DEFAULT_RANGE:
                raise _placeholder_error(robot, k, lo, hi)
            out[k] = (lo, hi)
    return check_region(robot, out)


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
            unknown = set(w) - {"H", "C", "G"}
            if unknown:
                raise UserError(f"weights: unknown keys {sorted(unknown)}; use H, C, G")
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
    from .._util.files import read_input_text
    text = read_input_text(path, "weights file")
    try:
        if path.suffix == ".toml":
            import tomllib
            return tomllib.loads(text)
        return json.loads(text)
    except RecursionError:
        raise UserError(f"weights file {path} is nested too deeply") from None
    except Exception as e:  # json/toml decode errors
        raise UserError(f"weights file {path} is not valid {path.suffix[1:] or 'JSON'}: {e}") from None


# ---------------------------------------------------------------------- the index
class LinearityIndex:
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

    def __init__(self, robot: Robot, region=None, weights=None, h_target: str = "constant",
                 c_target: str = "zero", g_target: str = "constant", gravity: ArrayLike | None = None,
                 dynamics: Dynamics | None = None, engine: str = "auto", progress=None,
                 max_memory: float | None = None, spring_groups: Sequence[tuple[int, int]] = ()):
        for name, val, allowed in (("h_target", h_target, H_TARGETS), ("c_target", c_target, C_TARGETS),
                                   ("g_target", g_target, G_TARGETS)):
            if val not in allowed:
                raise UserError(f"{name} must be one of {', '.join(allowed)}, got '{val}'")
        if getattr(robot, "coupling", None) is not None:
            robot.require_uncoupled("the exact Linearity Index")
        if getattr(robot, "springs", None):
            from ..model.springs import require_polynomial
            require_polynomial(robot.springs, "the exact Linearity Index")
        robot.recheck("the Linearity Index")
        self.robot = robot
        self.n = n = robot.n
        self.region = check_region(robot, region)
        self.volume = box_volume(self.region)
        self.weights = Weights.from_any(weights, n)
        self.h_target, self.c_target, self.g_target = h_target, c_target, g_target
        from ..model.robot import check_gravity
        self.gravity = robot.gravity if gravity is None else check_gravity(gravity)
        self.dynamics = dynamics if dynamics is not None else build_dynamics(robot, engine)
        self._progress = progress
        #: refuse builds estimated above this many bytes (default: half the machine's memory)
        self.max_memory = max_memory
        #: designed springs: (from link, to link) per group, 1-based (0 = ground)
        self.spring_groups = [(int(i), int(j)) for i, j in spring_groups]
        self._build()

    # ------------------------------------------------------------------ construction
    def _build(self) -> None:
        from .gram import GramBuilder, add_item, symmetrise
        from .guard import check_index_build
        n = self.n
        check_index_build(self.robot, self.dynamics, self.max_memory)
        fa = self.dynamics.coefficients
        P = 10 * n
        self.P = P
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
        Qz = _clean_psd(symmetrise(Qt))
        #: the whole form over z = [π; σ; 1] (Z × Z)
        self.Qz = Qz
        self._Qt = Qz[np.ix_(pi_cols, pi_cols)]      # over π̃ = [π, 1]: σ = 0
        self.Q = self._Qt[:P, :P].copy()
        self.b = self._Qt[:P, P].copy()
        self.c = float(self._Qt[P, P])

    # ------------------------------------------------------------------ entries
    def entry_terms(self, kind: str, idx: tuple[int, ...]) -> list:
        """The factored terms of one entry: ``("H", (i, j))``, ``("C", (r, k))`` (k in
        :func:`pairs` order) or ``("G", (i,))`` (this index's gravity), 0-based."""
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
        gb = self._gram
        return gb.expand(gb.cross_items(self.entry_terms(*a), self.entry_terms(*b)))

    # ------------------------------------------------------------------ evaluation
    @property
    def Qt(self) -> np.ndarray:
        """The augmented form ``Q̃ = [[Q, b], [bᵀ, c]]`` ((P+1)², P = 10N) with
        ``LE = π̃ᵀQ̃π̃``, ``π̃ = [π, 1]``; positive semidefinite."""
        return np.block([[self.Q, self.b[:, None]], [self.b[None, :], np.array([[self.c]])]])

    def pi_tilde(self, pi=None) -> np.ndarray:
        """``π̃ = [π, 1]`` (P+1) for ``pi`` (default the robot's own), its size checked."""
        return self._pit(pi)

    def _pit(self, pi) -> np.ndarray:
        pi = self.robot.pi if pi is None else finite_array(pi, "π")
        if pi.size != self.P:
            raise UserError(f"π has {pi.size} entries; {self.robot.name} needs {self.P}")
        return np.append(pi, 1.0)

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
            p = self._pit(pi)
            return float(max(p @ self._Qt @ p, 0.0))
        z = self._z(pi, sigma)
        return float(max(z @ self.Qz @ z, 0.0))

    def gradient(self, pi=None) -> np.ndarray:
        """∂LE/∂π = 2(Qπ + b)."""
        p = self._pit(pi)
        return 2.0 * (self._Qt[:self.P] @ p)

    def value_and_gradient(self, pi) -> tuple[float, np.ndarray]:
        """``(LE, ∂LE/∂π)`` in one numpy call (no checks beyond the length; ~µs)."""
        p = np.empty(self.P + 1)
        try:
            p[:self.P] = pi
        except (TypeError, ValueError):
            self._pit(pi)  # the error value() gives
            raise
        p[self.P] = 1.0
        if not np.isfinite(p).all():
            self._pit(pi)  # raises as value() does
        v = self._Qt @ p
        return max(float(p @ v), 0.0), 2.0 * v[:self.P]

    def expression(self, pi, sigma=None):
        """LE as a CasADi expression of ``pi`` (SX/MX, 10N) and, with spring groups, of the
        features ``sigma`` (16 per group) — or of any design variables they are expressions of."""
        import casadi as ca
        if sigma is None or self.Z == self.P + 1:
            return ca.bilin(ca.DM(self.Q), pi, pi) + 2 * ca.dot(ca.DM(self.b), pi) + self.c
        z = ca.vertcat(pi, sigma)
        Z = self.Z
        return (ca.bilin(ca.DM(self.Qz[:Z - 1, :Z - 1]), z, z) + 2 * ca.dot(ca.DM(self.Qz[:Z - 1, Z - 1]), z)
                + self.c)

    def function(self):
        """``ca.Function("LE", [pi], [LE, grad])`` with the exact gradient."""
        import casadi as ca
        pi = ca.SX.sym("pi", self.P)
        Q = ca.DM(self.Q)
        b = ca.DM(self.b)
        Qp = ca.mtimes(Q, pi)
        le = ca.dot(pi, Qp) + 2 * ca.dot(b, pi) + self.c
        return ca.Function("LE", [pi], [le, 2 * (Qp + b)], ["pi"], ["LE", "grad"])

    def contributions(self, pi=None, sigma=None) -> dict[str, np.ndarray]:
        """Weighted contribution of every entry: ``{"H": N×N, "C": N×N(N+1)/2, "G": N}``;
        they add up to :meth:`value` (``σ``: designed-spring features, default 0)."""
        p = self._z(pi, sigma)
        n = self.n
        kern = self._gram.kernels(p)
        out = {"H": np.zeros((n, n)), "C": np.zeros((n, n * (n + 1) // 2)), "G": np.zeros(n)}
        for kind, idx, w, centred, items in self._entries:
            if w == 0.0:
                continue
            v = kern.value(items)
            if centred:
                v -= float(self._zmeans[(kind, idx)] @ p) ** 2
            out[kind][idx] = w * max(v, 0.0)
        return out

    def __repr__(self) -> str:
        return (f"LinearityIndex({self.robot.name!r}, LE={self.value():.6g}, engine={self.dynamics.engine!r}, "
                f"h_target={self.h_target!r}, c_target={self.c_target!r}, g_target={self.g_target!r})")

    def __str__(self) -> str:
        from ..present.text import index_text
        return index_text(self)

    def to_dict(self, pi=None) -> dict:
        """JSON-ready: LE, volume, region, options, contributions, totals per matrix."""
        return self.summary(pi)

    def summary(self, pi=None, sigma=None) -> dict:
        """JSON-ready: LE, volume, region, options, contributions, totals per matrix."""
        contrib = self.contributions(pi, sigma)
        return {
            "model": self.robot.name,
            "LE": self.value(pi, sigma),
            "volume": self.volume,
            "region": self.region.tolist(),
            "options": {"h_target": self.h_target, "c_target": self.c_target, "g_target": self.g_target},
            "gravity": self.gravity.tolist(),
            "engine": self.dynamics.engine,
            "contributions": {k: v.tolist() for k, v in contrib.items()},
            "totals": {k: float(v.sum()) for k, v in contrib.items()},
            "pairs": [[i + 1, j + 1] for i, j in pairs(self.n)],
        }


def _clean_psd(Q: np.ndarray) -> np.ndarray:
    """Rows whose diagonal is at rounding level (≤ 1e-15 of the largest diagonal) are zero in
    a positive semidefinite matrix (|Q_ij| ≤ √(Q_ii Q_jj)); set them to exact zeros so that
    rounding noise off the diagonal does not make Q indefinite."""
    d = np.diag(Q)
    zero = np.abs(d) <= 1e-15 * max(float(np.abs(d).max(initial=0.0)), 1e-300)
    if zero.any():
        Q = Q.copy()
        Q[zero, :] = 0.0
        Q[:, zero] = 0.0
    return Q


def region_means(robot: Robot, region=None, pi=None, gravity=None, dynamics: Dynamics | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Exact means ``(H̄, Ḡ)`` of H(q) and G(q) (springs included) over the box ``region``
    (default: the joint limits): the constant targets of the index and the best
    constant-coefficient model ``τ ≈ H̄ q̈ + Ḡ``, exact when LE = 0.

    Each term's mean is its product of per-joint factor means (:mod:`linearity.index.gram`)."""
    from .gram import GramBuilder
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
# ---------------------------------------------------------------------- independent check
def monte_carlo(robot: Robot, n_samples: int, region=None, weights=None, h_target: str = "constant",
                c_target: str = "zero", g_target: str = "constant", pi=None, seed: int = 0):
    """Monte-Carlo estimate of LE (and its standard error) straight from Pinocchio's CRBA,
    RNEA and generalized gravity, with no use of this package's coefficients.

    For checking only: it converges as 1/√n and is never used for a result."""
    from .._util.pin import pin
    reg = check_region(robot, region)
    w = Weights.from_any(weights, robot.n)
    rob = robot if pi is None else robot.with_pi(pi)
    m, d = rob.model, rob.model.createData()
    n = robot.n
    pr = pairs(n)
    rng = np.random.default_rng(seed)
    Q = rng.uniform(reg[:, 0], reg[:, 1], size=(n_samples, n))
    zero = np.zeros(n)
    eye = np.eye(n)
    Hs = np.empty((n_samples, n, n))
    Cs = np.empty((n_samples, n, len(pr)))
    Gs = np.empty((n_samples, n))
    for s, q in enumerate(Q):
        h = pin.crba(m, d, q)
        Hs[s] = np.triu(h) + np.triu(h, 1).T
        g = pin.computeGeneralizedGravity(m, d, q)
        Gs[s] = g
        cv = [pin.rnea(m, d, q, eye[i], zero) - g for i in range(n)]
        for k, (i, j) in enumerate(pr):
            Cs[s, :, k] = cv[i] if i == j else pin.rnea(m, d, q, eye[i] + eye[j], zero) - g - cv[i] - cv[j]
    # per-sample integrand f(q) = Σ w (entry − target)²; targets that are means use sample means
    def dev(x, centred):
        return x - x.mean(axis=0) if centred else x
    hc = np.where(np.eye(n, dtype=bool) | (h_target == "constant"), 1, 0).astype(bool)
    Hd = np.where(hc[None], dev(Hs, True), Hs)
    f = (w.H[None] * Hd ** 2).sum(axis=(1, 2))
    f += (w.C[None] * dev(Cs, c_target == "constant") ** 2).sum(axis=(1, 2))
    f += (w.G[None] * dev(Gs, g_target == "constant") ** 2).sum(axis=1)
    return float(f.mean()), float(f.std(ddof=1) / math.sqrt(n_samples))
