"""Design variables → π (a CasADi SX map), bounds, constraints, and their names.

The variables, in this order:

* free link parameters ``XX2``, ``M2`` … (report names, SI units), with their bounds;
* for every link whose own parameters are free, 10 entries of the Cholesky factor L of its
  pseudo-inertia (:mod:`linearity.design.validity`), named ``L2[a,b]``;
* for every bolt-on body (or symmetric pair) with a mass range, its mass ``<name>.m`` (kg,
  each body of a pair); with a rail, the rail parameter ``<name>.s`` ∈ [0, 1]; with a box,
  the position ``<name>.x/.y/.z`` (m, link frame).

π(x) = host parameters (published, fixed or free) + the bodies' parameters
(:mod:`linearity.design.bodies`).  π is affine in x unless a position is free, and then the
LE minimisation is a convex problem (Q ⪰ 0, linear constraints and LMIs).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .. import params as P
from ..errors import InfeasibleDesignError, UserError
from ..params import InconsistentInertiaError, PhysicalConsistencyWarning
from . import validity as V
from .bodies import pair_params, unit_inertia
from .spec import BodySpec, DesignSpec

#: Default lower bound on a free link mass (kg): positive mass.
MIN_LINK_MASS = 1e-6


@dataclass
class Constraint:
    """A named constraint ``lb ≤ g ≤ ub`` and what to relax if it blocks."""

    name: str
    lb: float
    ub: float
    hint: str
    kind: str = "linear"     # "linear", "psd" or "mass"
    link: int | None = None  # 0-based link for "psd" rows


@dataclass
class DesignProblem:
    """Everything IPOPT needs, plus names to explain the answer."""

    spec: DesignSpec
    robot: object
    index: object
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

    @property
    def n_vars(self) -> int:
        return len(self.names)

    @property
    def convex(self) -> bool:
        """π affine in x (no free body positions): LE is convex on a convex set."""
        return not self.free_position_vars

    def functions(self):
        """CasADi functions x → π, x → host π, x → g."""
        return (ca.Function("pi", [self.x], [self.pi_expr]),
                ca.Function("host", [self.x], [self.host_expr]),
                ca.Function("g", [self.x], [self.g_expr]))


def resolve_link(robot, ref, key: str) -> int:
    """A 1-based joint number or a link/joint name → 0-based link index."""
    if isinstance(ref, int):
        if not 1 <= ref <= robot.n:
            raise UserError(f"{key}: link {ref} does not exist; {robot.name} has links 1…{robot.n}")
        return ref - 1
    s = str(ref)
    if s.isdigit():
        return resolve_link(robot, int(s), key)
    for names in (robot.link_names, robot.joint_names):
        if s in names:
            return names.index(s)
    raise UserError(f"{key}: no link or joint named '{s}'; links are "
                    + ", ".join(f"{k + 1}={nm}" for k, nm in enumerate(robot.link_names)))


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
                            f"{bound:g}; free {'MX MY MZ'.split()[a]} or widen the box")
                    continue
                self.add(expr, Constraint(
                    f"link {lab} centre of mass {ax} {word} {bound:g} m", 0.0, np.inf,
                    f"widen {ls.key}.com_{'lower' if sign > 0 else 'upper'}[{a}]"))

    # ---------------------------------------------------------------- physical validity of hosts
    def host_validity(self) -> None:
        """Fixed values checked numerically; free links get the pseudo-inertia LMI (log-Cholesky)."""
        robot, host, names, x0 = self.robot, self.host, self.names, self.x0
        for j in sorted(self.modified - self.free_links):  # fixed values only: check numerically
            probs = P.consistency_problems(np.array(host[j], dtype=float))
            if probs:
                raise InconsistentInertiaError(
                    f"the fixed values of link {j + 1} make it physically inconsistent ({'; '.join(probs)}); "
                    f"change them or free the link's inertia (free = [\"inertia\"])")
        for j in sorted(self.free_links):
            start = np.array([x0[names.index(f"{pn}{j + 1}")] if isinstance(v, ca.SX) else float(v)
                              for pn, v in zip(P.PARAM_NAMES, host[j])])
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

    def position(self, name: str, position: tuple, start, suffix: str = "") -> list:
        """A point fixed (``at``), on a rail or in a box (m, link frame); free coordinates become
        variables ``<name>.s`` or ``<name>.x/.y/.z`` (``suffix`` is appended to the name)."""
        kind, data = position
        if kind == "at":
            return list(data)
        if kind == "rail":
            p0, p1 = np.array(data[0]), np.array(data[1])
            s = self.var(f"{name}.s{suffix}", 0.0, 1.0, start[0] if start else 0.5, "position")
            self.free_pos.append(len(self.names) - 1)
            return [p0[k] + s * (p1[k] - p0[k]) for k in range(3)]
        lo, hi = np.array(data[0]), np.array(data[1])
        p = []
        for k in range(3):
            if hi[k] > lo[k]:
                st = start[k] if start else 0.5 * (lo[k] + hi[k])
                p.append(self.var(f"{name}.{'xyz'[k]}{suffix}", lo[k], hi[k], st, "position"))
                self.free_pos.append(len(self.names) - 1)
            else:
                p.append(float(lo[k]))
        return p

    def add_to_link(self, j: int, params: list) -> None:
        self.pi_links[j] = [u + v for u, v in zip(self.pi_links[j], params)]
        self.modified.add(j)

    # ---------------------------------------------------------------- [constraints]
    def mass_constraints(self) -> None:
        """``total_added_mass`` over the bodies and ``link_mass`` per link."""
        spec, robot = self.spec, self.robot
        if spec.total_added_mass is not None:
            lo, hi = spec.total_added_mass
            tot = 0
            tlo = thi = 0.0
            for bd in self.bodies:
                tot = tot + bd["count"] * bd["mass"]
                tlo += bd["count"] * bd["spec"].mass[0]
                thi += bd["count"] * bd["spec"].mass[1]
            if not self.bodies:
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
            raise UserError(f"{spec.source}: the design has no free variable (every mass and position is fixed); "
                            "give a mass range, a rail or a box, or free link parameters")
        x = ca.vertcat(*self.syms)

        def to_sx(rows):
            return ca.vertcat(*[ca.SX(v) if isinstance(v, float) else v for r in rows for v in r])

        gs = self.gs
        g_expr = ca.vertcat(*[ca.SX(v) if isinstance(v, (int, float)) else v for v in gs]) if gs else ca.SX(0, 1)
        for w in self.warnings:
            warnings.warn(w, PhysicalConsistencyWarning, stacklevel=4)
        return DesignProblem(spec=spec, robot=robot, index=self.index, x=x, names=self.names,
                             lbx=np.array(self.lbx, dtype=float), ubx=np.array(self.ubx, dtype=float),
                             x0=np.array(self.x0, dtype=float), kinds=self.kinds,
                             pi_expr=to_sx(self.pi_links), host_expr=to_sx(self.host), g_expr=g_expr,
                             constraints=self.constraints, psd_rows=self.psd_rows, bodies=self.bodies,
                             free_position_vars=self.free_pos, pi_before=robot.pi.copy(),
                             thickness=self.thickness, warnings=self.warnings,
                             modified_links=sorted(self.modified), chol=self.chol)


def build_problem(spec: DesignSpec, robot, index, thickness: float = V.DEFAULT_THICKNESS,
                  chol: str = "exp") -> DesignProblem:
    """Turn a validated specification into symbols, bounds and constraints, one step per
    table of the specification: ``[[links]]`` → physical validity of the links → ``[[bodies]]``
    → ``[constraints]``.

    ``chol``: ``"exp"`` (log-Cholesky diagonal, the default) or ``"bound"`` (diagonal ≥ 0, used
    to polish a solution that lies on the boundary of the physically valid set).

    Raises :class:`InfeasibleDesignError` for contradictions visible before solving and
    :class:`InconsistentInertiaError` for bodies bolted onto a physically inconsistent link
    whose own parameters are not free (the result could not be a real body)."""
    b = _Builder(spec, robot, index, thickness, chol)
    b.link_parameters()
    b.host_validity()
    b.bolt_on_bodies()
    b.mass_constraints()
    return b.finish()
