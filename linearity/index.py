"""The Linearity Index (report §2.5, eq. 2.39; METHOD.md §5), exactly, as a quadratic form.

For a box R of joint space (volume V) and weights w,

``LE = [ Σ_ij wH_ij E(H_ij, H̄_ij) + Σ_ik wC_ik E(C_ik, 0) + Σ_i wG_i E(G_i, Ḡ_i) ] / V``,

``E(f, c) = ∫_R (f − c)² dV``, ``f̄`` the mean of f over R.  H is summed over both triangles
(weights given for the upper triangle apply to both), C over its N × N(N+1)/2 entries.
Options: ``h_target="diagonal"`` (off-diagonal H entries target 0), ``c_target="constant"``
(C entries target their means), ``g_target="zero"`` (G entries target 0).

Every entry is ``Y(q)·π + y₀(q)`` (``y₀``: springs), so ``LE(π) = πᵀQπ + 2bᵀπ + c`` with Q
positive semidefinite.

Springs as variables (``spring_groups``): each group ``(i, j)`` (a zero-free-length spring
from link i, 0 = ground, to link j) adds 16 columns ``σ = k (1, a, d, a ⊗ d)``
(:func:`linearity.springs.feature_vector`) to G, ``G_spring = S(q) σ``.  The index is then a
quadratic form in the extended vector ``z = [π; σ_1; …; σ_S; 1]`` (:attr:`LinearityIndex.Qz`,
column slices in :attr:`LinearityIndex.layout`): ``LE = zᵀ Qz z``.  ``Q, b, c`` are its
π-part with σ = 0 (no designed springs).  Q, b, c are integrated in closed form (:mod:`linearity.integrate`)
from the exact coefficient tensors (:mod:`linearity.dynamics.coefficients`): no quadrature,
no Monte Carlo.  Q is built once per robot, region, weights, options and gravity.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from . import basis as Bas
from .dynamics import CONST, Dynamics, build_dynamics, pairs
from .dynamics.coefficients import Block
from .errors import RegionError, UserError
from .integrate import box_volume, orthonormal_transform

H_TARGETS = ("constant", "diagonal")
C_TARGETS = ("zero", "constant")
G_TARGETS = ("constant", "zero")


# ---------------------------------------------------------------------- inputs
def check_region(robot, region) -> np.ndarray:
    """The region as an (N, 2) array of ``[lo, hi]`` (rad or m); joint limits by default."""
    if region is None:
        return robot.limits().astype(float)
    reg = np.asarray(region, dtype=float)
    if reg.shape != (robot.n, 2):
        raise RegionError(f"region needs {robot.n} intervals lo:hi (one per joint), got shape {reg.shape}")
    for k, (lo, hi) in enumerate(reg):
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise RegionError(f"region of joint {k + 1} ({robot.joint_names[k]}) is not finite: [{lo}, {hi}]")
        if not hi > lo:
            raise RegionError(f"region of joint {k + 1} ({robot.joint_names[k]}) is empty or inverted: "
                              f"[{lo:g}, {hi:g}]; give lo < hi")
    return reg


def parse_region(text: str, robot) -> np.ndarray:
    """``"0:2*pi,-pi/2:pi/4,…"`` → (N, 2) array; one ``lo:hi`` per joint."""
    from .models import parse_number
    parts = [p.strip() for p in text.split(",") if p.strip()]
    if len(parts) != robot.n:
        raise RegionError(f"--region has {len(parts)} intervals; {robot.name} has {robot.n} joints")
    out = []
    for k, p in enumerate(parts):
        if p.count(":") != 1:
            raise RegionError(f"--region interval {k + 1} '{p}' is not lo:hi")
        lo, hi = p.split(":")
        out.append([parse_number(lo, f"--region joint {k + 1}"), parse_number(hi, f"--region joint {k + 1}")])
    return check_region(robot, out)


@dataclass
class Weights:
    """Per-entry weights (default 1): ``H`` (N×N; the upper triangle is used for both),
    ``C`` (N × N(N+1)/2), ``G`` (N)."""

    H: np.ndarray
    C: np.ndarray
    G: np.ndarray

    @classmethod
    def ones(cls, n: int) -> "Weights":
        return cls(np.ones((n, n)), np.ones((n, n * (n + 1) // 2)), np.ones(n))

    @classmethod
    def from_any(cls, w, n: int) -> "Weights":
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
            try:
                out = cls(np.asarray(w.get("H", base.H), dtype=float),
                          np.asarray(w.get("C", base.C), dtype=float),
                          np.asarray(w.get("G", base.G), dtype=float))
            except (TypeError, ValueError):
                raise UserError("weights must be numbers") from None
        for name, arr, shape in (("H", out.H, (n, n)), ("C", out.C, (n, n * (n + 1) // 2)), ("G", out.G, (n,))):
            if arr.shape != shape:
                raise UserError(f"weights {name} must have shape {shape}, got {arr.shape}")
            if not np.isfinite(arr).all() or (arr < 0).any():
                raise UserError(f"weights {name} must be finite and non-negative")
        h = np.triu(out.H)
        return cls(h + np.triu(h, 1).T, out.C, out.G)


def _read_table(path: Path) -> dict:
    if not path.is_file():
        raise UserError(f"weights file not found: {path}")
    text = path.read_text()
    try:
        if path.suffix == ".toml":
            import tomllib
            return tomllib.loads(text)
        return json.loads(text)
    except Exception as e:  # json/toml decode errors
        raise UserError(f"weights file {path} is not valid {path.suffix[1:] or 'JSON'}: {e}") from None


# ---------------------------------------------------------------------- the index
class LinearityIndex:
    """``LE(π) = πᵀQπ + 2bᵀπ + c`` over a box, exactly (see the module docstring).

    Parameters: ``robot``; ``region`` ((N,2) lo/hi, default the joint limits); ``weights``
    (:class:`Weights`, dict or file); the three targets; ``gravity`` (base frame, m/s²,
    default the robot's); ``dynamics`` (a :class:`~linearity.dynamics.Dynamics` to reuse) or
    ``engine``.
    """

    def __init__(self, robot, region=None, weights=None, h_target: str = "constant",
                 c_target: str = "zero", g_target: str = "constant", gravity: Sequence[float] | None = None,
                 dynamics: Dynamics | None = None, engine: str = "auto", progress=None,
                 spring_groups: Sequence[tuple[int, int]] = ()):
        for name, val, allowed in (("h_target", h_target, H_TARGETS), ("c_target", c_target, C_TARGETS),
                                   ("g_target", g_target, G_TARGETS)):
            if val not in allowed:
                raise UserError(f"{name} must be one of {', '.join(allowed)}, got '{val}'")
        if getattr(robot, "springs", None):
            from .springs import require_polynomial
            require_polynomial(robot.springs, "the exact Linearity Index")
        self.robot = robot
        self.n = n = robot.n
        self.region = check_region(robot, region)
        self.volume = box_volume(self.region)
        self.weights = Weights.from_any(weights, n)
        self.h_target, self.c_target, self.g_target = h_target, c_target, g_target
        self.gravity = robot.gravity if gravity is None else np.asarray(gravity, dtype=float).reshape(3)
        self.dynamics = dynamics if dynamics is not None else build_dynamics(robot, engine)
        self._progress = progress
        #: designed springs: (from link, to link) per group, 1-based (0 = ground)
        self.spring_groups = [(int(i), int(j)) for i, j in spring_groups]
        self._build()

    # ------------------------------------------------------------------ construction
    def _layout(self) -> dict:
        """Column slice of every parameter group in ``z = [π; σ_1; …; σ_S; 1]``: link k (0-based
        int) → its 10 parameters, ``("spring", s)`` → the 16 features of spring group s,
        :data:`CONST` → the last column."""
        from .springs import N_FEATURES
        P = 10 * self.n
        lay: dict = {k: slice(10 * k, 10 * k + 10) for k in range(self.n)}
        for s in range(len(self.spring_groups)):
            lay[("spring", s)] = slice(P + N_FEATURES * s, P + N_FEATURES * (s + 1))
        Z = P + N_FEATURES * len(self.spring_groups) + 1
        lay[CONST] = slice(Z - 1, Z)
        return lay

    def _spring_blocks(self) -> dict[int, dict]:
        """G row → {("spring", s): feature Block} of the designed spring groups."""
        from .dynamics.coefficients import spring_feature_blocks
        out: dict[int, dict] = {i: {} for i in range(self.n)}
        for s, (i, j) in enumerate(self.spring_groups):
            for row, blk in spring_feature_blocks(self.robot, i, j).items():
                out[row][("spring", s)] = blk
        return out

    def _build(self) -> None:
        n = self.n
        coeffs = self.dynamics.coefficients
        kinds = coeffs.kinds
        self._R = [orthonormal_transform(k, float(lo), float(hi)) for k, (lo, hi) in zip(kinds, self.region)]
        P = 10 * n
        self.P = P
        self.layout = self._layout()
        Z = self.layout[CONST].stop
        self.Z = Z
        extra = self._spring_blocks() if self.spring_groups else {}
        wt = self.weights
        # per-entry exact Gram matrices (Z × Z over z = [π, σ, 1])
        self._entries: list[tuple[str, tuple[int, ...], float, np.ndarray]] = []
        Qt = np.zeros((Z, Z))
        #: mean of every entry over the region as a linear form over z = [π, σ, 1]
        self.means: dict[tuple[str, tuple[int, ...]], np.ndarray] = {}
        todo = list(coeffs.entries(self.gravity))
        for count, (kind, idx, entry) in enumerate(todo):
            if self._progress and count % 16 == 0:
                self._progress(count, len(todo))
            if kind == "H":
                w = wt.H[idx]
                centred = self.h_target == "constant" or idx[0] == idx[1]
            elif kind == "C":
                w = wt.C[idx]
                centred = self.c_target == "constant"
            else:
                w = wt.G[idx]
                centred = self.g_target == "constant"
                if extra.get(idx[0]):
                    entry = {**entry, **extra[idx[0]]}
            qe, mean = self._entry_gram(entry, centred)
            self._entries.append((kind, idx, float(w), qe))
            self.means[(kind, idx)] = mean
            if w != 0.0:
                Qt += w * qe
        Qt = 0.5 * (Qt + Qt.T)
        self._Qt = Qt
        #: the whole form over z = [π; σ; 1] (Z × Z)
        self.Qz = Qt
        self.Q = Qt[:P, :P].copy()
        self.b = Qt[:P, Z - 1].copy()
        self.c = float(Qt[Z - 1, Z - 1])

    def _transform(self, blk: Block) -> np.ndarray:
        t = blk.coef
        for a, d in enumerate(blk.dims):
            t = Bas.apply_along(t, 1 + a, self._R[d])
        return t

    def _entry_gram(self, entry: dict[int, Block], centred: bool) -> tuple[np.ndarray, np.ndarray]:
        """``⟨f f⟩`` (or ``⟨f f⟩ − ⟨f⟩⟨f⟩``) of one entry as a Z × Z matrix over
        ``z = [π, σ, 1]`` (columns from :attr:`layout`), and ``⟨f⟩`` as a Z vector."""
        Z = self.Z
        lay = self.layout
        out = np.zeros((Z, Z))
        mean = np.zeros(Z)
        items = [(k, b.dims, self._transform(b)) for k, b in entry.items()]
        for a, (ka, da, ta) in enumerate(items):
            ca_ = lay[ka]
            mean[ca_] += ta[(slice(None),) + (0,) * len(da)]
            for kb, db, tb in items[a:]:
                cb_ = lay[kb]
                common = tuple(d for d in da if d in db)
                A = _restrict(ta, da, common).reshape(ta.shape[0], -1)
                Bm = _restrict(tb, db, common).reshape(tb.shape[0], -1)
                m = A @ Bm.T
                if centred:
                    m -= np.outer(A[:, 0], Bm[:, 0])
                out[ca_, cb_] += m
                if ka != kb:
                    out[cb_, ca_] += m.T
        return out, mean

    # ------------------------------------------------------------------ evaluation
    def _pit(self, pi, sigma=None) -> np.ndarray:
        """``z = [π, σ, 1]`` (σ = 0 when not given)."""
        pi = self.robot.pi if pi is None else np.asarray(pi, dtype=float).reshape(-1)
        if pi.size != self.P:
            raise UserError(f"π has {pi.size} entries; {self.robot.name} needs {self.P}")
        ns = self.Z - 1 - self.P
        sig = np.zeros(ns) if sigma is None else np.asarray(sigma, dtype=float).reshape(-1)
        if sig.size != ns:
            raise UserError(f"σ has {sig.size} entries; the index has {len(self.spring_groups)} spring "
                            f"group(s), {ns} features")
        return np.concatenate([pi, sig, [1.0]])

    def value(self, pi=None, sigma=None) -> float:
        """LE at ``π`` (default: the robot's own parameters) and designed-spring features
        ``σ`` (16 per group, default 0).  Units: those of H², C², G² combined as the report
        does (SI)."""
        p = self._pit(pi, sigma)
        return float(max(p @ self._Qt @ p, 0.0))

    def gradient(self, pi=None) -> np.ndarray:
        """∂LE/∂π = 2(Qπ + b) (σ = 0)."""
        p = self._pit(pi)
        return 2.0 * (self._Qt[:self.P] @ p)

    def expression(self, pi, sigma=None):
        """LE as a CasADi expression of ``pi`` (SX/MX, 10N) and, with spring groups, of the
        features ``sigma`` (16 per group) — or of any design variables they are expressions of."""
        import casadi as ca
        if sigma is None or self.Z == self.P + 1:
            return ca.bilin(ca.DM(self.Q), pi, pi) + 2 * ca.dot(ca.DM(self.b), pi) + self.c
        z = ca.vertcat(pi, sigma)
        Z = self.Z
        return (ca.bilin(ca.DM(self._Qt[:Z - 1, :Z - 1]), z, z) + 2 * ca.dot(ca.DM(self._Qt[:Z - 1, Z - 1]), z)
                + self.c)

    def function(self):
        """``ca.Function("LE", [pi], [LE, grad])`` with the exact gradient (σ = 0)."""
        import casadi as ca
        pi = ca.SX.sym("pi", self.P)
        Q = ca.DM(self.Q)
        b = ca.DM(self.b)
        Qp = ca.mtimes(Q, pi)
        le = ca.dot(pi, Qp) + 2 * ca.dot(b, pi) + self.c
        return ca.Function("LE", [pi], [le, 2 * (Qp + b)], ["pi"], ["LE", "grad"])

    def contributions(self, pi=None, sigma=None) -> dict[str, np.ndarray]:
        """Weighted contribution of every entry: ``{"H": N×N, "C": N×N(N+1)/2, "G": N}``;
        they add up to :meth:`value`."""
        p = self._pit(pi, sigma)
        n = self.n
        out = {"H": np.zeros((n, n)), "C": np.zeros((n, n * (n + 1) // 2)), "G": np.zeros(n)}
        for kind, idx, w, qe in self._entries:
            out[kind][idx] = w * max(float(p @ qe @ p), 0.0)
        return out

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


def region_means(robot, region=None, pi=None, gravity=None, dynamics: Dynamics | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Exact means ``(H̄, Ḡ)`` of H(q) and G(q) (springs included) over the box ``region``
    (default: the joint limits): the constant targets of the index and the best
    constant-coefficient model ``τ ≈ H̄ q̈ + Ḡ``, exact when LE = 0.

    Each block's mean is its coefficient tensor contracted with the closed-form means of the
    basis functions (:func:`linearity.integrate.mean_vector`)."""
    from .dynamics.coefficients import contract
    from .integrate import mean_vector
    reg = check_region(robot, region)
    dyn = dynamics if dynamics is not None else build_dynamics(robot)
    co = dyn.coefficients
    p = robot.pi if pi is None else np.asarray(pi, dtype=float).reshape(-1)
    g = robot.gravity if gravity is None else np.asarray(gravity, dtype=float).reshape(3)
    mus = [mean_vector(k, float(lo), float(hi)) for k, (lo, hi) in zip(co.kinds, reg)]
    n = robot.n
    H = np.zeros((n, n))
    for (i, j), entry in co.H.items():
        H[i, j] = H[j, i] = co._value(entry, mus, p)
    G = np.array([co._value(co.g_entry(i, g), mus, p) for i in range(n)])
    return H, G


def _restrict(t: np.ndarray, dims: tuple[int, ...], keep: tuple[int, ...]) -> np.ndarray:
    idx: list = [slice(None)]
    for d in dims:
        idx.append(slice(None) if d in keep else 0)
    return t[tuple(idx)]


# ---------------------------------------------------------------------- independent check
def monte_carlo(robot, n_samples: int, region=None, weights=None, h_target: str = "constant",
                c_target: str = "zero", g_target: str = "constant", pi=None, seed: int = 0):
    """Monte-Carlo estimate of LE (and its standard error) straight from Pinocchio's CRBA,
    RNEA and generalized gravity, with no use of this package's coefficients.

    For checking only: it converges as 1/√n and is never used for a result."""
    from ._pin import pin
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
