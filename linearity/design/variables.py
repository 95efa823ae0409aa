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


def build_problem(spec: DesignSpec, robot, index, thickness: float = V.DEFAULT_THICKNESS,
                  chol: str = "exp") -> DesignProblem:
    """Turn a validated specification into symbols, bounds and constraints.

    ``chol``: ``"exp"`` (log-Cholesky diagonal, the default) or ``"bound"`` (diagonal ≥ 0, used
    to polish a solution that lies on the boundary of the physically valid set).

    Raises :class:`InfeasibleDesignError` for contradictions visible before solving and
    :class:`InconsistentInertiaError` for bodies bolted onto a physically inconsistent link
    whose own parameters are not free (the result could not be a real body)."""
    n = robot.n
    pi0 = robot.pi.reshape(n, 10).copy()
    names: list[str] = []
    lbx: list[float] = []
    ubx: list[float] = []
    x0: list[float] = []
    kinds: list[str] = []
    syms: list[ca.SX] = []
    problem_warnings: list[str] = []

    def var(name: str, lo: float, hi: float, start: float, kind: str) -> ca.SX:
        s = ca.SX.sym(name)
        syms.append(s)
        names.append(name)
        lbx.append(lo)
        ubx.append(hi)
        x0.append(float(np.clip(start, lo, hi)))
        kinds.append(kind)
        return s

    host: list[list] = [list(map(float, pi0[j])) for j in range(n)]
    constraints: list[Constraint] = []
    gs: list = []
    psd_rows: dict[int, list[int]] = {}
    seen: dict[int, str] = {}
    free_links: set[int] = set()
    modified: set[int] = set()

    def add(expr, c: Constraint) -> int:
        gs.append(expr)
        constraints.append(c)
        return len(gs) - 1

    # ---------------------------------------------------------------- link parameters
    for ls in spec.links:
        j = resolve_link(robot, ls.link, f"{ls.key}.link")
        if j in seen:
            raise UserError(f"{ls.key}.link: link {j + 1} is already described by {seen[j]}; merge them")
        seen[j] = ls.key
        lab = j + 1
        for pn, v in ls.fixed.items():
            host[j][P.PARAM_NAMES.index(pn)] = v
            modified.add(j)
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
            host[j][k] = var(f"{pn}{lab}", lo, hi, pi0[j, k], "param")
        if ls.free:
            free_links.add(j)
            modified.add(j)
        if ls.com_lower is not None:
            m = host[j][9]
            for a in range(3):
                h = host[j][6 + a]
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
                    add(expr, Constraint(
                        f"link {lab} centre of mass {ax} {word} {bound:g} m", 0.0, np.inf,
                        f"widen {ls.key}.com_{'lower' if sign > 0 else 'upper'}[{a}]"))

    # ---------------------------------------------------------------- consistency of hosts
    published_bad = {j: P.consistency_problems(pi0[j]) for j in range(n)}
    for j in sorted(modified - free_links):  # fixed values only: check numerically
        probs = P.consistency_problems(np.array(host[j], dtype=float))
        if probs:
            raise InconsistentInertiaError(
                f"the fixed values of link {j + 1} make it physically inconsistent ({'; '.join(probs)}); "
                f"change them or free the link's inertia (free = [\"inertia\"])")
    for j in sorted(free_links):
        start = np.array([x0[names.index(f"{pn}{j + 1}")] if isinstance(v, ca.SX) else float(v)
                          for pn, v in zip(P.PARAM_NAMES, host[j])])
        lvec0 = V.initial_factor(start, thickness)
        lv = []
        for k in range(10):
            a, b = [(a, b) for a in range(4) for b in range(a + 1)][k]
            if a != b:
                lv.append(var(f"L{j + 1}[{a},{b}]", -np.inf, np.inf, lvec0[k], "chol"))
            elif chol == "exp":  # log-Cholesky: L_aa = exp(θ_aa) > 0, no bound, no boundary saddles
                lv.append(ca.exp(var(f"logL{j + 1}[{a},{a}]", -np.inf, np.inf,
                                     np.log(max(lvec0[k], 1e-150)), "chol")))
            else:  # L_aa ≥ 0: reaches the boundary of the cone exactly (polishing)
                lv.append(var(f"L{j + 1}[{a},{a}]", 0.0, np.inf, lvec0[k], "chol"))
        res = V.psd_residuals(host[j], lv, thickness)
        rows = []
        for (a, b), r in zip(V.TRI, res):
            rows.append(add(r, Constraint(
                f"link {j + 1} pseudo-inertia J[{a},{b}] = (L Lᵀ)[{a},{b}]", 0.0, 0.0,
                f"free more parameters of link {j + 1} (e.g. its inertia) or widen its mass/centre-of-mass bounds",
                kind="psd", link=j)))
        psd_rows[j] = rows
        if published_bad[j]:
            problem_warnings.append(
                f"link {j + 1} ({robot.link_names[j]}) is physically inconsistent as published "
                f"({'; '.join(published_bad[j])}); the design constrains it to be consistent")
    for j in range(n):
        if published_bad[j] and j not in modified:
            msg = (f"link {j + 1} ({robot.link_names[j]}) is physically inconsistent as published "
                   f"({'; '.join(published_bad[j])}); the design leaves it unchanged")
            problem_warnings.append(msg)

    # ---------------------------------------------------------------- bolt-on bodies
    pi_links = [list(h) for h in host]
    bodies: list[dict] = []
    free_pos: list[int] = []
    for b in spec.bodies:
        j = resolve_link(robot, b.link, f"{b.key}.link")
        if published_bad[j] and j not in free_links:
            raise InconsistentInertiaError(
                f"{b.key}: link {j + 1} ({robot.link_names[j]}) is physically inconsistent as published "
                f"({'; '.join(published_bad[j])}), so adding '{b.name}' would give an inconsistent "
                f"design; free its parameters ([[links]] link = {j + 1}, free = [\"all\"]) or fix the model")
        U = unit_inertia(b.shape, b.radius, b.length, b.size, b.axis)
        mlo, mhi = b.mass
        m = var(f"{b.name}.m", mlo, mhi, 0.5 * (mlo + mhi), "mass") if mhi > mlo else mlo
        kind, data = b.position
        if kind == "at":
            p = list(data)
        elif kind == "rail":
            p0, p1 = np.array(data[0]), np.array(data[1])
            s = var(f"{b.name}.s", 0.0, 1.0, b.start[0] if b.start else 0.5, "position")
            free_pos.append(len(names) - 1)
            p = [p0[k] + s * (p1[k] - p0[k]) for k in range(3)]
        else:
            lo, hi = np.array(data[0]), np.array(data[1])
            p = []
            for k in range(3):
                if hi[k] > lo[k]:
                    st = b.start[k] if b.start else 0.5 * (lo[k] + hi[k])
                    p.append(var(f"{b.name}.{'xyz'[k]}", lo[k], hi[k], st, "position"))
                    free_pos.append(len(names) - 1)
                else:
                    p.append(float(lo[k]))
        add_p = pair_params(m, p, U, b.mirror)
        pi_links[j] = [u + v for u, v in zip(pi_links[j], add_p)]
        modified.add(j)
        bodies.append({"spec": b, "link": j, "mass": m, "position": p, "count": b.count, "U": U})

    # ---------------------------------------------------------------- mass constraints
    if spec.total_added_mass is not None:
        lo, hi = spec.total_added_mass
        tot = 0
        tlo = thi = 0.0
        for bd in bodies:
            tot = tot + bd["count"] * bd["mass"]
            tlo += bd["count"] * bd["spec"].mass[0]
            thi += bd["count"] * bd["spec"].mass[1]
        if not bodies:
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
            add(tot, Constraint(f"total added mass in [{lo:g}, {hi:g}] kg", lo, hi,
                                "change constraints.total_added_mass", kind="mass"))
    for ref, (lo, hi) in spec.link_mass.items():
        j = resolve_link(robot, ref, f"constraints.link_mass.{ref}")
        expr = pi_links[j][9]
        if isinstance(expr, float):
            if not lo - 1e-12 <= expr <= hi + 1e-12:
                raise InfeasibleDesignError(
                    f"constraints.link_mass.{ref}: link {j + 1} has the fixed mass {expr:g} kg, outside "
                    f"[{lo:g}, {hi:g}]; free its mass or add bodies")
            continue
        add(expr, Constraint(f"link {j + 1} total mass in [{lo:g}, {hi:g}] kg", lo, hi,
                             f"change constraints.link_mass.{ref} or the mass bounds on link {j + 1}",
                             kind="mass"))

    x = ca.vertcat(*syms) if syms else ca.SX(0, 1)
    if not syms:
        raise UserError(f"{spec.source}: the design has no free variable (every mass and position is fixed); "
                        "give a mass range, a rail or a box, or free link parameters")

    def to_sx(rows):
        return ca.vertcat(*[ca.SX(v) if isinstance(v, float) else v for r in rows for v in r])

    pi_expr = to_sx(pi_links)
    host_expr = to_sx(host)
    g_expr = ca.vertcat(*[ca.SX(v) if isinstance(v, (int, float)) else v for v in gs]) if gs else ca.SX(0, 1)
    for w in problem_warnings:
        warnings.warn(w, PhysicalConsistencyWarning, stacklevel=3)
    return DesignProblem(spec=spec, robot=robot, index=index, x=x, names=names,
                         lbx=np.array(lbx, dtype=float), ubx=np.array(ubx, dtype=float),
                         x0=np.array(x0, dtype=float), kinds=kinds, pi_expr=pi_expr,
                         host_expr=host_expr, g_expr=g_expr, constraints=constraints,
                         psd_rows=psd_rows, bodies=bodies, free_position_vars=free_pos,
                         pi_before=robot.pi.copy(), thickness=thickness, warnings=problem_warnings,
                         modified_links=sorted(modified), chol=chol)
