"""Design variables → π (a CasADi SX map), bounds, constraints, and their names.

The variables, in this order:

* free link parameters ``XX2``, ``M2`` … (report names, SI units), with their bounds;
* for every link whose own parameters are free, 10 entries of the Cholesky factor L of its
  pseudo-inertia (:mod:`linearity.model.validity`), named ``L2[a,b]``;
* for every bolt-on body (or symmetric pair) with a mass range, its mass ``<name>.m`` (kg,
  each body of a pair); with a rail, the rail parameter ``<name>.s`` ∈ [0, 1]; with a box,
  the position ``<name>.x/.y/.z`` (m, link frame);
* for every designed spring (``[[springs]]``) with a stiffness range, ``<name>.k`` (N/m), and
  its free attachment coordinates ``<name>.from.x`` … / ``<name>.to.s`` (m, in the frames of
  its two links).

π(x) = host parameters (published, fixed or free) + the bodies' parameters
(:mod:`linearity.design.bodies`) + the springs' masses; σ(x) = each spring's features
``k (1, a, d, a ⊗ d)`` (:func:`linearity.model.springs.feature_vector`), and LE is the index's
quadratic form in ``[π; σ; 1]``.  π and σ are affine in x unless a body position is free or
a spring has two free attachment points, or a free stiffness and a free point; then the LE
minimisation is a convex problem (Q ⪰ 0, linear or convex quadratic constraints and LMIs).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from .._util.errors import InfeasibleDesignError, UserError
from ..model import params as P
from ..model import validity as V
from ..model.params import InconsistentInertiaError, PhysicalConsistencyWarning
from .bodies import pair_params, unit_inertia
from .constraints import Constraint
from .geometry import add_geometry_limits, add_pair_rows
from .lengths import resolve_lengths, rod_params
from .links import resolve_link, spring_links
from .loads import add_joint_load_rows

if TYPE_CHECKING:
    from ..index.le import LinearityIndex
    from ..index.lengths import LengthIndex
    from ..index.torque import TorqueIndex
    from ..model.robot import Robot
    from .spec import DesignSpec

#: Default lower bound on a free link mass (kg): positive mass.
MIN_LINK_MASS = 1e-6


@dataclass
class DesignProblem:
    """Everything IPOPT needs, plus names to explain the answer."""

    spec: DesignSpec
    robot: Robot
    index: LinearityIndex | TorqueIndex | LengthIndex
    x: ca.SX
    names: list[str]
    lbx: np.ndarray
    ubx: np.ndarray
    x0: np.ndarray
    kinds: list[str]
    pi_expr: ca.SX
    host_expr: ca.SX
    g_expr: ca.SX
    constraints: list[Constraint]
    psd_rows: dict[int, list[int]]          # link → rows of g
    bodies: list[dict]
    free_position_vars: list[int]
    pi_before: np.ndarray
    thickness: float
    warnings: list[str] = field(default_factory=list)
    modified_links: list[int] = field(default_factory=list)
    chol: str = "exp"
    #: designed springs' features σ(x) (16 per spring, index order) and their records
    sigma_expr: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    springs: list[dict] = field(default_factory=list)
    #: True when some constraint is nonlinear (spring limits with free attachment points)
    nonlinear_constraints: bool = False
    #: extra configurations (per spring) where the limits are imposed (exchange method)
    spring_samples: dict[int, list] = field(default_factory=dict)
    spring_scales: dict[int, float] = field(default_factory=dict)
    #: the geometry exchange state (:mod:`linearity.design.geometry`): ``{"lin": {variable: value}
    #: (the linearisation point of the clearance planes), "samples": {spring: [q, …]}}``
    geometry_state: dict = field(default_factory=dict)
    #: bracket feet (:func:`linearity.design.geometry.add_offset_limit`): ``(variable names, link)``
    feet: list = field(default_factory=list)
    #: the starting point of the design file (``x0`` may be replaced by a warm start)
    spec_x0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: ``[payload]`` resolved on the robot (link 1-based, point in B_link, level masses, mean,
    #: variance, direction f in π) or None; σ(x) per payload level (equal to ``sigma_expr``
    #: for every level unless a spring is adjusted); the ``[tolerance]`` spec or None
    payload: dict | None = None
    level_sigma: list = field(default_factory=list)
    tolerance: Any = None

    @property
    def adjusted(self) -> bool:
        """Some spring has a separate value per payload level."""
        return any(sp.adjust for sp in self.spec.springs)
    #: offsets s (m, one per [[lengths]] table, SX; fixed ones constant) and their resolution
    length_expr: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    lengths: list = field(default_factory=list)

    @property
    def n_vars(self) -> int:
        return len(self.names)

    @property
    def convex(self) -> bool:
        """π affine in x (no free body positions, no free lengths): LE is convex on a convex set."""
        return not self.free_position_vars

    def functions(self):
        """CasADi functions x → π, x → host π, x → g."""
        return (ca.Function("pi", [self.x], [self.pi_expr]),
                ca.Function("host", [self.x], [self.host_expr]),
                ca.Function("g", [self.x], [self.g_expr]))

    def sigma_function(self):
        """CasADi function x → σ (the designed springs' features)."""
        return ca.Function("sigma", [self.x], [self.sigma_expr])

    def length_function(self):
        """CasADi function x → s (the joint-origin offsets, m)."""
        return ca.Function("lengths", [self.x], [self.length_expr])






class _Builder:
    """The state shared by the steps of :func:`build_problem` (one method per concern)."""

    def __init__(self, spec: DesignSpec, robot, index, thickness: float, chol: str):
        self.spec, self.robot, self.index = spec, robot, index
        self.thickness, self.chol = thickness, chol
        n = robot.n
        self.pi0 = robot.pi.reshape(n, 10).copy()
        self.names: list[str] = []
        self.lbx: list[float] = []
        self.ubx: list[float] = []
        self.x0: list[float] = []
        self.kinds: list[str] = []
        self.syms: list[ca.SX] = []
        self.warnings: list[str] = []
        #: each link's own parameters (published, fixed or free symbols), report order
        self.host: list[list] = [list(map(float, self.pi0[j])) for j in range(n)]
        self.constraints: list[Constraint] = []
        self.gs: list = []
        self.psd_rows: dict[int, list[int]] = {}
        self.seen: dict[int, str] = {}
        self.free_links: set[int] = set()
        self.modified: set[int] = set()
        self.published_bad = {j: P.consistency_problems(self.pi0[j]) for j in range(n)}
        self.pi_links: list[list] = []
        self.bodies: list[dict] = []
        self.free_pos: list[int] = []
        self.springs: list[dict] = []
        self.sigmas: list = []
        #: payload masses per level (kg; empty without [payload]) and each level's features σ
        self.level_masses: list[float] = []
        self.level_sigmas: list[list] = []
        self.payload: dict | None = None
        self.nonlinear = False
        self.samples: dict[int, list] = {}
        self.scales: dict[int, float] = {}
        self.geometry: dict = {}
        self.feet: list = []
        self.rod_links: set[int] = set()
        self.offsets: list = []
        self.lengths: list = []

    def var(self, name: str, lo: float, hi: float, start: float, kind: str) -> ca.SX:
        s = ca.SX.sym(name)
        self.syms.append(s)
        self.names.append(name)
        self.lbx.append(lo)
        self.ubx.append(hi)
        self.x0.append(float(np.clip(start, lo, hi)))
        self.kinds.append(kind)
        return s

    def add(self, expr, c: Constraint) -> int:
        self.gs.append(expr)
        self.constraints.append(c)
        return len(self.gs) - 1

    # ---------------------------------------------------------------- [[links]]
    def link_parameters(self) -> None:
        """Free, bounded and fixed link parameters, and centre-of-mass boxes."""
        robot, pi0, host = self.robot, self.pi0, self.host
        for ls in self.spec.links:
            j = resolve_link(robot, ls.link, f"{ls.key}.link")
            if j in self.seen:
                raise UserError(f"{ls.key}.link: link {j + 1} is already described by {self.seen[j]}; merge them")
            self.seen[j] = ls.key
            lab = j + 1
            for pn, v in ls.fixed.items():
                host[j][P.PARAM_NAMES.index(pn)] = v
                self.modified.add(j)
            if ls.mass is not None and "M" not in ls.free:
                raise UserError(f"{ls.key}.mass: the mass is not free; add \"mass\" (or \"M\") to {ls.key}.free")
            for pn in ls.bounds:
                if pn not in ls.free:
                    raise UserError(f"{ls.key}.bounds.{pn}: {pn} is not free; add it to {ls.key}.free")
            for k, pn in enumerate(P.PARAM_NAMES):
                if pn not in ls.free:
                    continue
                lo, hi = ls.bounds.get(pn, (-np.inf, np.inf))
                if pn == "M":
                    mlo, mhi = ls.mass if ls.mass is not None else (MIN_LINK_MASS, np.inf)
                    lo, hi = max(lo, mlo, MIN_LINK_MASS), min(hi, mhi)
                    if lo > hi:
                        raise InfeasibleDesignError(
                            f"{ls.key}: the mass bounds of link {lab} are contradictory ([{lo:g}, {hi:g}] kg "
                            f"after combining mass, bounds.M and M > 0); relax {ls.key}.mass")
                host[j][k] = self.var(f"{pn}{lab}", lo, hi, pi0[j, k], "param")
            if ls.free:
                self.free_links.add(j)
                self.modified.add(j)
            if ls.com_lower is not None:
                self._com_box(ls, j)

    def _com_box(self, ls, j: int) -> None:
        lab = j + 1
        m = self.host[j][9]
        for a in range(3):
            h = self.host[j][6 + a]
            ax = "xyz"[a]
            for bound, sign, word in ((ls.com_lower[a], 1, "≥"), (ls.com_upper[a], -1, "≤")):
                expr = sign * (h - bound * m)
                if isinstance(expr, float):
                    if expr < -1e-12:
                        raise InfeasibleDesignError(
                            f"{ls.key}: the centre of mass of link {lab} is fixed at {ax} = "
                            f"{h / m:g} m, outside com_{'lower' if sign > 0 else 'upper'}[{a}] = "
                            f"{bound:g}; free {['MX', 'MY', 'MZ'][a]} or widen the box")
                    continue
                self.add(expr, Constraint(
                    f"link {lab} centre of mass {ax} {word} {bound:g} m", 0.0, np.inf,
                    f"widen {ls.key}.com_{'lower' if sign > 0 else 'upper'}[{a}]"))

    # ---------------------------------------------------------------- physical validity of hosts
    def host_validity(self) -> None:
        """Fixed values checked numerically; free links get the pseudo-inertia LMI (log-Cholesky)."""
        robot, host = self.robot, self.host
        for j in sorted(self.modified - self.free_links - self.rod_links):  # fixed values: check numerically
            probs = P.consistency_problems(np.array(host[j], dtype=float))
            if probs:
                raise InconsistentInertiaError(
                    f"the fixed values of link {j + 1} make it physically inconsistent ({'; '.join(probs)}); "
                    f"change them or free the link's inertia (free = [\"inertia\"])")
        for j in sorted(self.free_links | self.rod_links):
            start = self._value_at_start(host[j])
            lvec0 = V.initial_factor(start, self.thickness)
            lv = []
            for k in range(10):
                a, b = [(a, b) for a in range(4) for b in range(a + 1)][k]
                if a != b:
                    lv.append(self.var(f"L{j + 1}[{a},{b}]", -np.inf, np.inf, lvec0[k], "chol"))
                elif self.chol == "exp":  # log-Cholesky: L_aa = exp(θ_aa) > 0, no bound, no boundary saddles
                    lv.append(ca.exp(self.var(f"logL{j + 1}[{a},{a}]", -np.inf, np.inf,
                                              np.log(max(lvec0[k], 1e-150)), "chol")))
                else:  # L_aa ≥ 0: reaches the boundary of the cone exactly (polishing)
                    lv.append(self.var(f"L{j + 1}[{a},{a}]", 0.0, np.inf, lvec0[k], "chol"))
            res = V.psd_residuals(host[j], lv, self.thickness)
            rows = []
            for (a, b), r in zip(V.TRI, res):
                rows.append(self.add(r, Constraint(
                    f"link {j + 1} pseudo-inertia J[{a},{b}] = (L Lᵀ)[{a},{b}]", 0.0, 0.0,
                    f"free more parameters of link {j + 1} (e.g. its inertia) or widen its mass/centre-of-mass bounds",
                    kind="psd", link=j)))
            self.psd_rows[j] = rows
            if self.published_bad[j]:
                self.warnings.append(
                    f"link {j + 1} ({robot.link_names[j]}) is physically inconsistent as published "
                    f"({'; '.join(self.published_bad[j])}); the design constrains it to be consistent")
        for j in range(robot.n):
            if self.published_bad[j] and j not in self.modified:
                self.warnings.append(
                    f"link {j + 1} ({robot.link_names[j]}) is physically inconsistent as published "
                    f"({'; '.join(self.published_bad[j])}); the design leaves it unchanged")

    def _value_at_start(self, exprs: list) -> np.ndarray:
        """Numbers or SX expressions of the variables made so far, at their starts."""
        f = ca.Function("v", [ca.vertcat(*self.syms)], [ca.vertcat(*[ca.SX(v) if isinstance(v, float) else v
                                                                     for v in exprs])])
        return np.asarray(f(np.array(self.x0, float))).reshape(-1)

    # ---------------------------------------------------------------- [[lengths]]
    def designed_lengths(self) -> None:
        """Joint-origin offsets (``<name>.offset``, m), rods on the parent links, ``total_length``."""
        from ..index.lengths import LengthIndex
        if not self.spec.lengths:
            return
        if not isinstance(self.index, LengthIndex):
            raise UserError(f"{self.spec.source}: a design with [[lengths]] needs the index as a function of the "
                            "lengths; build it with linearity.design.spec.build_index(spec, robot)")
        total: ca.SX | float = 0.0
        for r in resolve_lengths(self.spec, self.robot):
            s = (self.var(f"{r.spec.name}.offset", r.lo, r.hi, float(np.clip(0.0, r.lo, r.hi)), "length")
                 if r.free else r.lo)
            if r.free:
                self.free_pos.append(len(self.names) - 1)
            self.offsets.append(s)
            self.lengths.append(r)
            if r.spec.link_model == "rod":
                rod = rod_params(r.spec.density, r.origin, r.direction, s)
                self.host[r.parent] = [u + v for u, v in zip(self.host[r.parent], rod)]
                self.modified.add(r.parent)
                if r.free:
                    self.rod_links.add(r.parent)
            o = [float(r.origin[a]) + s * float(r.direction[a]) for a in range(3)]
            total = total + ca.sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2])
        if self.spec.total_length is not None and not isinstance(total, float):
            lo, hi = self.spec.total_length
            self.add(total, Constraint(f"total length (sum of the moved origins' norms) in [{lo:g}, {hi:g}] m",
                                       lo, hi, "widen constraints.total_length or the offsets", kind="length"))

    # ---------------------------------------------------------------- [[bodies]]
    def bolt_on_bodies(self) -> None:
        """Bodies (or symmetric pairs) with fixed or free mass and position, added to π."""
        robot = self.robot
        self.pi_links = [list(h) for h in self.host]
        for b in self.spec.bodies:
            j = resolve_link(robot, b.link, f"{b.key}.link")
            if self.published_bad[j] and j not in self.free_links:
                raise InconsistentInertiaError(
                    f"{b.key}: link {j + 1} ({robot.link_names[j]}) is physically inconsistent as published "
                    f"({'; '.join(self.published_bad[j])}), so adding '{b.name}' would give an inconsistent "
                    f"design; free its parameters ([[links]] link = {j + 1}, free = [\"all\"]) or fix the model")
            U = unit_inertia(b.shape, b.radius, b.length, b.size, b.axis)
            mlo, mhi = b.mass
            m = self.var(f"{b.name}.m", mlo, mhi, 0.5 * (mlo + mhi), "mass") if mhi > mlo else mlo
            p = self.position(b.name, b.position, b.start)
            self.add_to_link(j, pair_params(m, p, U, b.mirror))
            self.bodies.append({"spec": b, "link": j, "mass": m, "position": p, "count": b.count, "U": U})

    def position(self, name: str, position: tuple, start, track: bool = True) -> list:
        """A point fixed (``at``), on a rail or in a box (m, link frame); free coordinates become
        variables ``<name>.s`` or ``<name>.x/.y/.z`` (listed as non-convex when ``track``)."""
        kind, data = position
        if kind == "at":
            return [float(v) for v in data]
        if kind == "rail":
            p0, p1 = np.array(data[0]), np.array(data[1])
            s = self.var(f"{name}.s", 0.0, 1.0, start[0] if start else 0.5, "position")
            if track:
                self.free_pos.append(len(self.names) - 1)
            return [p0[k] + s * (p1[k] - p0[k]) for k in range(3)]
        lo, hi = np.array(data[0]), np.array(data[1])
        p: list[ca.SX | float] = []
        for k in range(3):
            if hi[k] > lo[k]:
                st = start[k] if start else 0.5 * (lo[k] + hi[k])
                p.append(self.var(f"{name}.{'xyz'[k]}", lo[k], hi[k], st, "position"))
                if track:
                    self.free_pos.append(len(self.names) - 1)
            else:
                p.append(float(lo[k]))
        return p

    def add_to_link(self, j: int, params: list) -> None:
        self.pi_links[j] = [u + v for u, v in zip(self.pi_links[j], params)]
        self.modified.add(j)

    # ---------------------------------------------------------------- [[springs]]
    def designed_springs(self, samples: dict[int, list] | None = None) -> None:
        """Stiffness and attachment variables, features σ (one set per payload level for an
        adjusted spring), spring masses and realism limits (at every level)."""
        robot, index = self.robot, self.index
        groups = [spring_links(robot, sp) for sp in self.spec.springs]
        if groups and list(getattr(index, "spring_groups", [])) != groups:
            raise UserError(f"{self.spec.source}: the index was built without this design's springs; build it "
                            "with LinearityIndex(robot, **spec.index_options(robot))")
        region = np.asarray(index.region, float)
        n_levels = max(len(self.level_masses), 1)
        self.level_sigmas = [[] for _ in range(n_levels)]
        for s_idx, (sp, (i, j)) in enumerate(zip(self.spec.springs, groups)):
            levels = self._spring_levels(sp, n_levels)
            k, a, d = levels[0]
            for lev, (kl, al, dl) in enumerate(levels):
                self.level_sigmas[lev].append(self._features(kl, al, dl))
            self.sigmas.append(self.level_sigmas[0][-1])
            self._spring_mass(sp, i, j, a, d)
            rec = {"spec": sp, "from": i, "to": j, "k": k, "a": a, "d": d,
                   "free_points": any(_free(al) or _free(dl) for _, al, dl in levels),
                   "l_max_fixed": None, "samples": None, "levels": levels if sp.adjust else None}
            if sp.max_force is not None or sp.max_length is not None:
                self._spring_limits(sp, rec, levels, s_idx, region, (samples or {}).get(s_idx, []),
                                    self._moved_on_path(i, j))
            if sp.min_length is not None or sp.geometric:
                self._geometry_limits(sp, rec, levels, s_idx)
            self.springs.append(rec)
        if sum(sp.clearance is not None for sp in self.spec.springs) and len(self.springs) > 1:
            add_pair_rows(self, self.springs, self.geometry)   # springs keep clear of each other

    def _spring_levels(self, sp, n_levels: int) -> list[tuple]:
        """``(k, a, d)`` per payload level: shared values, and a separate variable per level for the
        adjusted quantity (``<name>.k@i``, ``<name>.to@i.s`` …, i = 1…levels)."""
        lo, hi = sp.stiffness
        adj = sp.adjust

        def stiff(tag: str):
            return self.var(f"{sp.name}.k{tag}", lo, hi, 0.5 * (lo + hi), "stiffness") if hi > lo else float(lo)

        def point(end: str, tag: str):
            where, start = (sp.at_from, sp.start_from) if end == "from" else (sp.at_to, sp.start_to)
            return self.position(f"{sp.name}.{end}{tag}", where, start, track=False)
        k = None if adj == "stiffness" else stiff("")
        a = None if adj == "from" else point("from", "")
        d = None if adj == "to" else point("to", "")
        out = []
        for lev in range(n_levels if adj else 1):
            tag = f"@{lev + 1}"
            n0 = len(self.names)
            kl = stiff(tag) if adj == "stiffness" else k
            al = point("from", tag) if adj == "from" else a
            dl = point("to", tag) if adj == "to" else d
            free_k, free_a, free_d = _free([kl]), _free(al), _free(dl)
            if free_k and (free_a or free_d) or (free_a and free_d):   # σ not affine in x: non-convex
                self.free_pos += [m for m in range(len(self.names)) if m >= n0 or self._is_var(m, kl, al, dl)]
            out.append((kl, al, dl))
        if not adj:
            out = out * max(n_levels, 1)
        return out

    def _is_var(self, m: int, k, a, d) -> bool:
        """Variable ``m`` appears in ``k``, ``a`` or ``d``."""
        sym = self.syms[m]
        return any(isinstance(v, ca.SX) and ca.depends_on(v, sym) for v in [k, *a, *d])

    @staticmethod
    def _features(k, a, d):
        from ..model.springs import feature_vector_casadi
        return feature_vector_casadi(k, a, d)

    def _spring_mass(self, sp, i: int, j: int, a, d) -> None:
        """Half the spring's mass at each attachment point on a moving link; an adjusted point's
        half sits at the middle of its rail or box (the adjuster), the same at every level."""
        if sp.mass <= 0:
            return
        zero_u = np.zeros((3, 3))
        pa = _middle(sp.at_from) if sp.adjust == "from" else a
        pd = _middle(sp.at_to) if sp.adjust == "to" else d
        self.add_to_link(j - 1, pair_params(0.5 * sp.mass, pd, zero_u, None))
        if i > 0:
            self.add_to_link(i - 1, pair_params(0.5 * sp.mass, pa, zero_u, None))

    def _geometry_limits(self, sp, rec: dict, levels: list[tuple], s_idx: int) -> None:
        """Geometry limits (:mod:`linearity.design.geometry`) at every distinct payload level's
        points: an adjusted point moves per level, and each position must be buildable."""
        add_geometry_limits(self, sp, rec, s_idx, self.geometry)
        if sp.adjust in ("from", "to"):   # each level's own bracket feet: names tagged @level
            from dataclasses import replace
            for lev, (_, al, dl) in enumerate(levels[1:], start=2):
                add_geometry_limits(self, replace(sp, name=f"{sp.name}@{lev}"), {**rec, "a": al, "d": dl},
                                    s_idx, self.geometry)

    def _spring_limits(self, sp, rec: dict, levels: list[tuple], s_idx: int, region: np.ndarray,
                       extra: list, moved: list | None = None) -> None:
        """Force and length limits over the region, at every distinct level (``moved``: joint
        origins moved by [[lengths]] on the spring's path, which make the limits sampled)."""
        from ..model.springs import length_max, relative_transform, sample_configurations
        robot, i, j = self.robot, rec["from"], rec["to"]
        distinct = levels if sp.adjust else levels[:1]
        if not (rec["free_points"] or moved):
            lmax = length_max(robot, i, j, rec["a"], rec["d"], region)[0]
            for kl, _, _ in distinct:
                self._fixed_point_limits(sp, rec, region, lmax, kl)
            return
        Q = sample_configurations(robot, i, j, region)
        if len(extra):
            Q = np.vstack([Q, np.asarray(extra, float)])
        rec["samples"] = Q
        for kl, al, dl in distinct:
            self._sampled_limits(sp, kl, al, dl, i, j, Q, relative_transform, self.scales.get(s_idx, 1.0),
                                 moved)

    def _fixed_point_limits(self, sp, rec: dict, region: np.ndarray, lmax: float, k=None) -> None:
        """Fixed attachment points: the length range is known, the force limit bounds k."""
        rec["l_max_fixed"] = lmax
        lo, hi = sp.stiffness
        if sp.max_length is not None and lmax > sp.max_length * (1 + 1e-12):
            raise InfeasibleDesignError(
                f"{sp.label}: with its fixed attachment points the spring stretches to {lmax:.4g} m over the "
                f"region, above max_length = {sp.max_length:g} m; move the points or raise max_length")
        if sp.max_force is not None:
            if lo * lmax > sp.max_force * (1 + 1e-12):
                raise InfeasibleDesignError(
                    f"{sp.label}: max_force = {sp.max_force:g} N cannot be met at the lower stiffness bound "
                    f"{lo:g} N/m: the spring stretches to {lmax:.4g} m over the region ({lo * lmax:.4g} N); "
                    "lower the stiffness bound, move the points or raise max_force")
            if hi > lo:
                self.add((rec["k"] if k is None else k) * lmax, Constraint(
                    f"spring {sp.name} largest force k·l_max ≤ {sp.max_force:g} N (l_max = {lmax:.6g} m)",
                    -np.inf, sp.max_force, f"raise {sp.key}.max_force or move the attachment points",
                    kind="spring"))

    def _moved_on_path(self, i: int, j: int) -> list:
        """The [[lengths]] moving a joint between links i and j (1-based): ``(record, offset)``."""
        from ..model.springs import path_joints
        path = path_joints(self.robot, i, j)
        return [(r, s) for r, s in zip(self.lengths, self.offsets) if r.joint + 1 in path]

    def _sampled_limits(self, sp, k, a, d, i: int, j: int, Q: np.ndarray, relative_transform,
                        scale: float = 1.0, moved: list | None = None) -> None:
        """Free attachment points: ``l² ≤ (s L)²`` and ``k² l² ≤ (s F)²`` at the sample
        configurations (convex quadratic in the points for a fixed k); ``s`` ≤ 1 tightens them.
        A moved joint origin on the spring's path (``moved``) shifts ``B_j`` in ``B_i`` by
        ``R_{i,parent}(q) s d``."""
        self.nonlinear = True
        L = None if sp.max_length is None else scale * sp.max_length
        F = None if sp.max_force is None else scale * sp.max_force
        for s, q in enumerate(Q):
            R, p0 = relative_transform(self.robot, i, j, q)
            p: list = [float(v) for v in p0]
            for r, off in moved or []:
                Rp = np.eye(3) if r.parent + 1 == i else relative_transform(self.robot, i, r.parent + 1, q)[0]
                shift = Rp @ r.direction
                p = [p[m] + off * float(shift[m]) for m in range(3)]
            v = [a[m] - p[m] - sum(R[m, c] * d[c] for c in range(3)) for m in range(3)]
            l2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
            if L is not None:
                self.add(l2, Constraint(f"spring {sp.name} length ≤ {sp.max_length:g} m at sample {s + 1}",
                                        -np.inf, L ** 2,
                                        f"raise {sp.key}.max_length or widen the attachment boxes",
                                        kind="spring"))
            if F is not None:
                self.add(k * k * l2, Constraint(f"spring {sp.name} force ≤ {sp.max_force:g} N at sample {s + 1}",
                                                -np.inf, F ** 2,
                                                f"raise {sp.key}.max_force or lower its stiffness bounds",
                                                kind="spring"))

    def joint_load_limits(self) -> None:
        """``[constraints] max_joint_load``: the springs' pull on each joint they span, at sample
        configurations and the exchange step's worst (:mod:`linearity.design.loads`)."""
        lim = getattr(self.spec, "max_joint_load", None)
        if lim is None or not self.springs:
            return
        if self.lengths:
            raise UserError("constraints.max_joint_load with [[lengths]] is not supported yet (the springs' "
                            "lines would move with the joint origins); drop one of them")
        add_joint_load_rows(self, lim, self.geometry.get("joint_loads"))

    # ---------------------------------------------------------------- [payload]
    def payload_levels(self) -> None:
        """The payload's link and point (checked on the robot), its levels and direction f."""
        ps = self.spec.payload
        if ps is None:
            return
        from ..model.payload import PayloadError, payload_direction
        try:
            levels = ps.resolve(self.robot)
        except PayloadError as e:
            raise UserError(f"{self.spec.source}: {e}") from None
        j, p = levels[0].link, levels[0].point
        self.level_masses = [pl.mass for pl in levels]
        f = payload_direction(self.robot, j, p)
        self.payload = {"mass": list(ps.mass), "link": j, "link_name": self.robot.link_names[j - 1],
                        "point": list(p), "levels": list(self.level_masses), "mean": ps.mean,
                        "variance": ps.variance, "direction": f}

    # ---------------------------------------------------------------- [constraints]
    def mass_constraints(self) -> None:
        """``total_added_mass`` over the bodies and ``link_mass`` per link."""
        spec, robot = self.spec, self.robot
        if spec.total_added_mass is not None:
            lo, hi = spec.total_added_mass
            tot: ca.SX | float = 0
            tlo = thi = 0.0
            for bd in self.bodies:
                tot = tot + bd["count"] * bd["mass"]
                tlo += bd["count"] * bd["spec"].mass[0]
                thi += bd["count"] * bd["spec"].mass[1]
            for sp in spec.springs:     # spring masses count as added mass
                tot, tlo, thi = tot + sp.mass, tlo + sp.mass, thi + sp.mass
            if not self.bodies and not any(sp.mass > 0 for sp in spec.springs):
                raise UserError("constraints.total_added_mass: there are no [[bodies]] to add mass")
            if tlo > hi + 1e-12:
                raise InfeasibleDesignError(
                    f"constraints.total_added_mass: the bodies' lower mass bounds already add up to {tlo:g} kg, "
                    f"above the budget {hi:g} kg; lower the bodies' mass bounds or raise the budget")
            if thi < lo - 1e-12:
                raise InfeasibleDesignError(
                    f"constraints.total_added_mass: the bodies can add at most {thi:g} kg, below the required "
                    f"{lo:g} kg; raise the bodies' upper mass bounds or lower constraints.total_added_mass")
            if not isinstance(tot, float):
                self.add(tot, Constraint(f"total added mass in [{lo:g}, {hi:g}] kg", lo, hi,
                                         "change constraints.total_added_mass", kind="mass"))
        for ref, (lo, hi) in spec.link_mass.items():
            j = resolve_link(robot, ref, f"constraints.link_mass.{ref}")
            expr = self.pi_links[j][9]
            if isinstance(expr, float):
                if not lo - 1e-12 <= expr <= hi + 1e-12:
                    raise InfeasibleDesignError(
                        f"constraints.link_mass.{ref}: link {j + 1} has the fixed mass {expr:g} kg, outside "
                        f"[{lo:g}, {hi:g}]; free its mass or add bodies")
                continue
            self.add(expr, Constraint(f"link {j + 1} total mass in [{lo:g}, {hi:g}] kg", lo, hi,
                                      f"change constraints.link_mass.{ref} or the mass bounds on link {j + 1}",
                                      kind="mass"))

    # ---------------------------------------------------------------- the problem
    def finish(self) -> DesignProblem:
        spec, robot = self.spec, self.robot
        if not self.syms:
            raise UserError(f"{spec.source}: the design has no free variable (every mass, position and stiffness "
                            "is fixed); give a mass or stiffness range, a rail or a box, or free link parameters")
        x = ca.vertcat(*self.syms)

        def to_sx(rows):
            return ca.vertcat(*[ca.SX(v) if isinstance(v, float) else v for r in rows for v in r])

        gs = self.gs
        g_expr = ca.vertcat(*[ca.SX(v) if isinstance(v, (int, float)) else v for v in gs]) if gs else ca.SX(0, 1)
        sigma = ca.vertcat(*[ca.SX(v) for v in self.sigmas]) if self.sigmas else ca.SX(0, 1)
        level_sigma = [ca.vertcat(*[ca.SX(v) for v in lev]) if lev else ca.SX(0, 1) for lev in self.level_sigmas]
        svec = ca.vertcat(*[ca.SX(v) for v in self.offsets]) if self.offsets else ca.SX(0, 1)
        for w in self.warnings:
            warnings.warn(w, PhysicalConsistencyWarning, stacklevel=4)
        return DesignProblem(spec=spec, robot=robot, index=self.index, x=x, names=self.names,
                             lbx=np.array(self.lbx, dtype=float), ubx=np.array(self.ubx, dtype=float),
                             x0=np.array(self.x0, dtype=float), kinds=self.kinds,
                             pi_expr=to_sx(self.pi_links), host_expr=to_sx(self.host), g_expr=g_expr,
                             constraints=self.constraints, psd_rows=self.psd_rows, bodies=self.bodies,
                             free_position_vars=sorted(set(self.free_pos)), pi_before=robot.pi.copy(),
                             thickness=self.thickness, warnings=self.warnings,
                             modified_links=sorted(self.modified), chol=self.chol, sigma_expr=sigma,
                             springs=self.springs, nonlinear_constraints=self.nonlinear,
                             spring_samples=dict(self.samples), spring_scales=dict(self.scales),
                             payload=self.payload, level_sigma=level_sigma, tolerance=spec.tolerance,
                             length_expr=svec, lengths=list(self.lengths), geometry_state=dict(self.geometry),
                             feet=list(self.feet))


def _free(vals) -> bool:
    """Some entry of ``vals`` (a point or ``[k]``) is a CasADi expression (a variable)."""
    return any(isinstance(v, ca.SX) for v in vals)


def _middle(position: tuple) -> list[float]:
    """The middle of a rail or box (m), the point itself for ``at``."""
    kind, data = position
    if kind == "at":
        return [float(v) for v in data]
    return [0.5 * (float(u) + float(v)) for u, v in zip(data[0], data[1])]


def build_problem(spec: DesignSpec, robot, index, thickness: float = V.DEFAULT_THICKNESS,
                  chol: str = "exp", spring_samples: dict[int, list] | None = None,
                  spring_scales: dict[int, float] | None = None,
                  geometry_state: dict | None = None) -> DesignProblem:
    """Turn a validated specification into symbols, bounds and constraints, one step per
    table of the specification: ``[[links]]`` → physical validity of the links → ``[[bodies]]``
    → ``[[springs]]`` → ``[constraints]``.

    ``spring_samples``: extra configurations per spring (index in ``spec.springs``) where the
    limits of springs with free attachment points are imposed (added by the exchange step of
    :func:`linearity.design.pipeline.optimize`); ``spring_scales``: factors (≤ 1) on the limits
    imposed at the samples (the same step); ``geometry_state``: the linearisation point and
    extra configurations of the geometry limits (:mod:`linearity.design.geometry`).

    ``chol``: ``"exp"`` (log-Cholesky diagonal, the default) or ``"bound"`` (diagonal ≥ 0, used
    to polish a solution that lies on the boundary of the physically valid set).

    Raises :class:`InfeasibleDesignError` for contradictions visible before solving and
    :class:`InconsistentInertiaError` for bodies bolted onto a physically inconsistent link
    whose own parameters are not free (the result could not be a real body)."""
    b = _Builder(spec, robot, index, thickness, chol)
    b.samples = dict(spring_samples or {})
    b.scales = dict(spring_scales or {})
    b.geometry = dict(geometry_state or {})
    b.link_parameters()
    b.designed_lengths()
    b.host_validity()
    b.bolt_on_bodies()
    b.payload_levels()
    b.designed_springs(b.samples)
    b.joint_load_limits()
    b.mass_constraints()
    return b.finish()
