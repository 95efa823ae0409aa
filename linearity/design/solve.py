"""Solve a design with CasADi ``nlpsol``/IPOPT (exact first and second derivatives).

``minimise LE(π(x)) = π(x)ᵀQπ(x) + 2bᵀπ(x) + c`` (docs/method.md §5.5, report eq. 2.40) subject to the
bounds and constraints of :mod:`linearity.design.variables`.  Q is built once by the index;
CasADi differentiates the SX graph exactly (IPOPT gets the exact Hessian of the Lagrangian;
when every constraint is linear the Hessian is constant and IPOPT is told so).

* Convex case (no free body positions): π is affine in x, LE is convex (Q ⪰ 0) and the
  feasible set is convex (linear constraints and LMIs), so a KKT point is the global minimum.
  With pseudo-inertia LMIs the result carries a dual certificate
  (:func:`linearity.model.validity.dual_certificate`).
* Free positions (rails, boxes): non-convex; ``multistart`` starts (the first from the
  specification, the others uniformly random in the bounds, seeded) and the spread of the
  local minima is reported.

A failed or infeasible solve raises :class:`~linearity._util.errors.InfeasibleDesignError` naming
the most violated constraint and what to relax.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import casadi as ca
import numpy as np

from .._util import ipopt
from .._util.errors import InfeasibleDesignError
from .._util.result import Result
from ..model import params as P
from ..model import validity as V
from .bodies import mirror_matrix
from .lengths import length_rows
from .multistart import check_starts, run_starts
from .report import report_dict
from .robust import needs_objective, objective
from .variables import DesignProblem, build_problem

if TYPE_CHECKING:
    from ..index.le import LinearityIndex
    from ..index.lengths import LengthIndex
    from ..index.torque import TorqueIndex

OK_STATUS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
#: Feasibility tolerance at the solution (bounds, constraints, pseudo-inertia), SI units.
FEAS_TOL = 1e-9
#: A designed spring whose stiffness ends below this fraction of its upper bound is unused
#: (rounding noise of the solver, e.g. k = 9e-9 N/m for a bound of 5000): reported as such and
#: left out of ``springs.toml``.
UNUSED_SPRING = 1e-6


@dataclass
class StartOutcome:
    le: float
    status: str
    iterations: int
    time_s: float
    max_violation: float
    x: np.ndarray

    @property
    def ok(self) -> bool:
        return self.status in OK_STATUS and self.max_violation <= FEAS_TOL


@dataclass
class DesignResult(Result):
    """The answer: LE before/after, parameters, bodies, active constraints, solver facts."""

    text_renderer = "linearity.present.text:design_text"

    problem: DesignProblem
    x: np.ndarray
    pi_before: np.ndarray
    pi_after: np.ndarray
    le_before: float
    le_after: float
    status: str
    iterations: int
    time_s: float
    starts: list[StartOutcome]
    active: list[str]
    certificate: dict
    validity: list[dict]
    max_violation: float
    warnings: list[str] = field(default_factory=list)
    #: the designed springs' features at the optimum (16 per spring)
    sigma_after: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: the joint-origin offsets at the optimum (m, one per [[lengths]] table)
    lengths_after: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def index_after(self):
        """The exact index of the designed robot (moved joint origins, if any)."""
        ix = self.problem.index
        return _length_index(self.problem).at(self.lengths_after) if self.problem.lengths else ix

    def lengths(self) -> list[dict]:
        """Each [[lengths]] table: offset, origin before/after (parent frame, m), mass change."""
        pr = self.problem
        return length_rows(pr.lengths, [0.0] * len(pr.lengths), self.lengths_after)

    def total_length(self) -> dict:
        """Σ of the moved origins' norms before and after (m), and the bound."""
        rows = self.lengths()
        return {"before": sum(r["length_before"] for r in rows), "after": sum(r["length_after"] for r in rows),
                "bounds": None if self.problem.spec.total_length is None else list(self.problem.spec.total_length)}
    #: the minimised value: LE, or the expected LE with a payload or ``robust`` tolerances
    objective: float | None = None
    #: the exchange step of :func:`linearity.design.pipeline.solve`: rounds run, and why it stopped early
    exchange: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The JSON-ready design report (:func:`linearity.design.report.report_dict`)."""
        from .._util.jsonable import jsonable
        return jsonable(report_dict(self))

    @property
    def reduction_pct(self) -> float:
        return 100.0 * (1.0 - self.le_after / self.le_before) if self.le_before > 0 else 0.0

    @property
    def convex(self) -> bool:
        return self.problem.convex

    @property
    def variables(self) -> dict[str, float]:
        return {nm: float(v) for nm, v, kind in zip(self.problem.names, self.x, self.problem.kinds)
                if kind != "chol"}

    @property
    def robot_after(self):
        """The designed robot: π after, and its springs (the robot's own + the designed ones)."""
        base = self.problem.robot
        if self.problem.lengths:
            base = _length_index(self.problem).moved_robot(self.lengths_after)
        r = base.with_pi(self.pi_after, name=f"{self.problem.robot.name}_{self.problem.spec.name}")
        r.springs = list(self.problem.robot.springs) + self.spring_objects()
        return r

    def bodies(self) -> list[dict]:
        """Each bolt-on body (pair): link, shape, mass of each body (kg), position (m, link frame)."""
        out = []
        xs = {nm: v for nm, v in zip(self.problem.names, self.x)}
        for bd in self.problem.bodies:
            b = bd["spec"]
            m = _num(bd["mass"], xs, self.problem.x)
            p = [_num(c, xs, self.problem.x) for c in bd["position"]]
            item = {"name": b.name, "link": bd["link"] + 1, "shape": b.shape, "count": bd["count"],
                    "mass_each": m, "mass_total": m * bd["count"], "position": p,
                    "mirror": b.mirror}
            if b.position[0] == "rail":
                item["rail_s"] = float(xs[f"{b.name}.s"])
            if b.mirror:
                item["mirror_position"] = list(mirror_matrix(b.mirror) @ np.array(p))
            out.append(item)
        return out

    def spring_objects(self, level: int = 0) -> list:
        """The designed springs as :class:`linearity.model.springs.Spring` (the ``--springs`` file), at
        payload level ``level`` (0-based; the same at every level unless a spring is adjusted)."""
        from ..model.springs import Spring
        xs = {nm: v for nm, v in zip(self.problem.names, self.x)}
        out = []
        for rec in self.problem.springs:
            k, a, d = rec["levels"][level] if rec.get("levels") else (rec["k"], rec["a"], rec["d"])
            a = [_num(c, xs, self.problem.x) for c in a]
            d = [_num(c, xs, self.problem.x) for c in d]
            out.append(Spring(rec["to"], a, d, max(_num(k, xs, self.problem.x), 0.0),
                              from_link=rec["from"]))
        return out

    def springs(self, level: int = 0) -> list[dict]:
        """Each designed spring: links, points (m), stiffness (N/m), largest length (m) and
        force (N) over the region (:func:`linearity.model.springs.length_max`), active limits; at
        payload level ``level`` (0-based)."""
        from ..model.springs import length_max
        cached = self.__dict__.get(f"_springs{level}")
        if cached is not None:
            return [dict(s) for s in cached]
        region = np.asarray(self.problem.index.region, float)
        out = []
        for rec, s in zip(self.problem.springs, self.spring_objects(level)):
            sp = rec["spec"]
            robot = (_length_index(self.problem).moved_robot(self.lengths_after) if self.problem.lengths
                     else self.problem.robot)
            lmax, qmax = length_max(robot, s.from_link, s.link, s.point_prev, s.point, region)
            fmax = s.stiffness * lmax
            active = []
            lo, hi = sp.stiffness
            used = not (hi > 0 and s.stiffness < UNUSED_SPRING * hi)
            if not used:
                active.append(f"unused: k below {UNUSED_SPRING:g} of its upper bound (left out of springs.toml)")
            if _pinned(lo, hi):
                active.append(f"rate fixed by its catalogue part ({lo:g} N/m)")
            else:
                if hi > lo and abs(s.stiffness - hi) <= 1e-7 * (1 + hi):
                    active.append(f"stiffness at its upper bound {hi:g} N/m")
                if hi > lo and abs(s.stiffness - lo) <= 1e-7 * (1 + abs(lo)):
                    active.append(f"stiffness at its lower bound {lo:g} N/m")
            if sp.max_force is not None and fmax >= sp.max_force * (1 - 1e-6):
                active.append(f"max_force {sp.max_force:g} N")
            if sp.max_length is not None and lmax >= sp.max_length * (1 - 1e-6):
                active.append(f"max_length {sp.max_length:g} m")
            out.append({"name": sp.name, "from": s.from_link, "to": s.link,
                        "point_from": s.point_prev.tolist(), "point_to": s.point.tolist(),
                        "stiffness": s.stiffness, "used": used, "mass": sp.mass, "max_length": lmax, "max_force": fmax,
                        "q_at_max_length": qmax.tolist(), "limit_force": sp.max_force,
                        "limit_length": sp.max_length, "active": active,
                        "force_violation": max(0.0, fmax - sp.max_force) if sp.max_force else 0.0,
                        "length_violation": max(0.0, lmax - sp.max_length) if sp.max_length else 0.0})
        self.__dict__[f"_springs{level}"] = out
        return [dict(s) for s in out]

    @property
    def spread(self) -> dict:
        les = np.array([s.le for s in self.starts if s.ok])
        if les.size == 0:
            return {}
        best = float(les.min())
        tol = 1e-6 * max(abs(best), 1e-12) + 1e-12
        return {"starts": len(self.starts), "converged": int(les.size), "best": best,
                "worst": float(les.max()), "median": float(np.median(les)),
                "at_best": int(np.sum(les <= best + tol))}


def _length_index(problem: DesignProblem) -> LengthIndex:
    """The index of a design with [[lengths]] (a polynomial in the offsets)."""
    return cast("LengthIndex", problem.index)


def _num(v, xs: dict, xsym) -> float:
    if isinstance(v, (int, float)):
        return float(v)
    f = ca.Function("e", [xsym], [v])
    return float(f(np.array(list(xs.values()), dtype=float)))


class Solver:
    """An IPOPT solver built once for a problem; :meth:`run` solves from a start."""

    def __init__(self, problem: DesignProblem, options: dict | None = None):
        self.problem = problem
        pr = problem
        pi = pr.pi_expr
        #: x → the objective when it is not the nominal LE (payload, tolerances), else None
        self.objective_fun = None
        if needs_objective(pr):
            f = objective(pr)
            self.objective_fun = ca.Function("objective", [pr.x], [f])
        elif pr.lengths:              # joint-origin offsets: the index is a polynomial in them
            f = _length_index(pr).expression(pi, pr.sigma_expr, pr.length_expr)
        elif pr.sigma_expr.numel():   # designed springs: only the LE index has their columns σ
            f = cast("LinearityIndex", pr.index).expression(pi, pr.sigma_expr)
        else:
            ix = cast("LinearityIndex | TorqueIndex", pr.index)
            Q = ca.DM(0.5 * (np.asarray(ix.Q) + np.asarray(ix.Q).T))
            b = ca.DM(np.asarray(ix.b).reshape(-1))
            f = ca.mtimes([pi.T, Q, pi]) + 2 * ca.dot(b, pi) + float(ix.c)
        linear = pr.convex and not pr.psd_rows and not pr.nonlinear_constraints
        opts: dict[str, bool | float | str] = {
            "show_eval_warnings": False, "ipopt.tol": pr.spec.tol, "ipopt.acceptable_tol": max(pr.spec.tol * 100, 1e-9),
            "ipopt.constr_viol_tol": 1e-11, "ipopt.acceptable_constr_viol_tol": 1e-10,
            "ipopt.bound_relax_factor": 0.0, "ipopt.honor_original_bounds": "yes",
            "ipopt.max_iter": pr.spec.max_iter, "ipopt.mu_strategy": "adaptive"}
        if linear:
            opts.update({"ipopt.hessian_constant": "yes", "ipopt.jac_c_constant": "yes",
                         "ipopt.jac_d_constant": "yes"})
        opts.update(options or {})
        self.lbg = np.array([c.lb for c in pr.constraints], dtype=float)
        self.ubg = np.array([c.ub for c in pr.constraints], dtype=float)
        self.solver = ipopt.nlp_solver("design", pr.x, f, pr.g_expr, opts)
        self.pi_fun, self.host_fun, self.g_fun = pr.functions()
        self.sigma_fun = pr.sigma_function()
        self.length_fun = pr.length_function()

    def le(self, x: np.ndarray) -> float:
        """The objective at the design variables ``x``: LE (π and the springs' features σ), or
        the expected LE of a design with a payload or tolerances (:mod:`linearity.design.robust`)."""
        if self.objective_fun is not None:
            return max(float(self.objective_fun(x)), 0.0)
        return self.nominal_le(x)

    def nominal_le(self, x: np.ndarray) -> float:
        """LE at ``x`` (π, the springs' features σ, the offsets s) without payload, the springs at
        their nominal values (the first level)."""
        pr = self.problem
        pi = np.asarray(self.pi_fun(x)).reshape(-1)
        if pr.lengths:
            sig = np.asarray(self.sigma_fun(x)).reshape(-1) if pr.sigma_expr.numel() else None
            return _length_index(pr).value(pi, sig, np.asarray(self.length_fun(x)).reshape(-1))
        if not pr.sigma_expr.numel():
            return pr.index.value(pi)
        return cast("LinearityIndex", pr.index).value(pi, np.asarray(self.sigma_fun(x)).reshape(-1))

    def violation(self, x: np.ndarray) -> tuple[float, int | None]:
        """Largest violation of bounds/constraints at ``x``: (value, constraint row or −1−var,
        or None when nothing is violated)."""
        pr = self.problem
        worst: float = 0.0
        where: int | None = None
        vb = np.maximum(pr.lbx - x, x - pr.ubx)
        if vb.size and vb.max() > worst:
            worst, where = float(vb.max()), -1 - int(vb.argmax())
        if len(pr.constraints):
            g = np.asarray(self.g_fun(x)).reshape(-1)
            vg = np.maximum(self.lbg - g, g - self.ubg)
            if vg.max() > worst:
                worst, where = float(vg.max()), int(vg.argmax())
        return worst, where

    def run(self, x0: np.ndarray) -> tuple[StartOutcome, dict]:
        pr = self.problem
        sol, info = ipopt.run(self.solver, x0=x0, lbx=pr.lbx, ubx=pr.ubx, lbg=self.lbg, ubg=self.ubg)
        return self.outcome(sol, {"return_status": info.status, "iter_count": info.iterations}, info.seconds)

    def outcome(self, sol: dict, st: dict, dt: float) -> tuple[StartOutcome, dict]:
        """IPOPT's answer (``sol``, ``stats()``, seconds) → the start's outcome and duals."""
        pr = self.problem
        x = np.clip(np.asarray(sol["x"]).reshape(-1), pr.lbx, pr.ubx)
        viol, _ = self.violation(x)
        le = self.le(x)
        out = StartOutcome(le=le, status=st.get("return_status", "?"), iterations=int(st.get("iter_count", -1)),
                           time_s=dt, max_violation=viol, x=x)
        return out, {"lam_g": np.asarray(sol["lam_g"]).reshape(-1), "lam_x": np.asarray(sol["lam_x"]).reshape(-1)}


def _starts(problem: DesignProblem, count: int, seed: int) -> list[np.ndarray]:
    out = [problem.x0.copy()]
    if problem.convex:
        return out
    rng = np.random.default_rng(seed)
    for _ in range(max(count, 1) - 1):
        x = problem.x0.copy()
        for k, kind in enumerate(problem.kinds):
            if (kind in ("position", "mass", "stiffness", "length")
                    and np.isfinite(problem.lbx[k]) and np.isfinite(problem.ubx[k])):
                x[k] = rng.uniform(problem.lbx[k], problem.ubx[k])
        out.append(x)
    return out


def _explain(problem: DesignProblem, solver: Solver, x: np.ndarray, status: str) -> str:
    viol, where = solver.violation(x)
    if where is None:
        return (f"IPOPT ended with status {status} without a violated constraint; raise solve.max_iter "
                "or loosen solve.tol")
    if where < 0:
        k = -1 - where
        return (f"IPOPT ended with status {status}; the bound on {problem.names[k]} is violated by "
                f"{viol:.3g}; widen it")
    c = problem.constraints[where]
    return (f"IPOPT ended with status {status}; the most violated constraint is '{c.name}' "
            f"(by {viol:.3g}); to relax it: {c.hint}")


def _near_boundary(problem: DesignProblem, solver: Solver, x: np.ndarray) -> bool:
    host = np.asarray(solver.host_fun(x)).reshape(-1, 10)
    for j in problem.psd_rows:
        J = np.array(V.pseudo_inertia_expr(list(host[j])))
        scale = max(float(np.max(np.abs(np.diag(J)))), 1e-12)
        if V.min_eig_margin(host[j], problem.thickness) <= 1e-6 * scale:
            return True
    return False


def _polish(problem: DesignProblem, solver: Solver, outcomes: list, options):
    need = [k for k, o in enumerate(outcomes) if not o.ok or _near_boundary(problem, solver, o.x)]
    if not need:
        return None
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bp = build_problem(problem.spec, problem.robot, problem.index, problem.thickness, chol="bound",
                           spring_samples=problem.spring_samples, spring_scales=problem.spring_scales,
                           geometry_state=problem.geometry_state)
    bsolver = Solver(bp, options)
    diag = [k for k, nm in enumerate(problem.names) if nm.startswith("logL")]
    new_out, new_duals = [], []
    for k, o in enumerate(outcomes):
        x = o.x.copy()
        x[diag] = np.exp(x[diag])
        if k in need:
            o2, d2 = bsolver.run(x)
            if o2.ok and (not o.ok or o2.le <= o.le + 1e-12 * max(1.0, abs(o.le))):
                new_out.append(o2)
                new_duals.append(d2)
                continue
        # keep the log-Cholesky answer, expressed in the bounded variables
        new_out.append(StartOutcome(o.le, o.status, o.iterations, o.time_s, o.max_violation, x))
        new_duals.append({"lam_g": np.zeros(len(bp.constraints)), "lam_x": np.zeros(len(x))})
    return bp, bsolver, new_out, new_duals


def solve_design(problem: DesignProblem, multistart: int | None = None, seed: int | None = None,
                 options: dict | None = None, progress: Callable[[str], None] | None = None, *,
                 jobs: int | None = 1, scheduler=None, force: bool = False) -> DesignResult:
    """Solve ``problem`` (all starts) and return the best feasible local minimum.

    ``jobs``/``scheduler``: run the starts on local processes or a Dask cluster (same result,
    see :mod:`linearity.design.multistart`); ``force``: allow more than ``MAX_STARTS`` starts."""
    t_all = time.perf_counter()
    solver = Solver(problem, options)
    spec = problem.spec
    count = spec.multistart if multistart is None else multistart
    if not problem.convex:
        check_starts(solver, problem.x0, count, jobs=jobs, scheduler=scheduler, force=force)
    starts = _starts(problem, count, spec.seed if seed is None else seed)
    ran = run_starts(solver, starts, jobs=jobs, scheduler=scheduler, progress=progress)
    outcomes: list[StartOutcome] = [o for o, _ in ran]
    duals: list[dict] = [d for _, d in ran]
    good = [k for k, o in enumerate(outcomes) if o.ok]
    if problem.psd_rows and problem.chol == "exp":
        # The log-Cholesky form cannot reach the boundary of the valid set (a link at its
        # thickness margin): polish such starts with L_aa ≥ 0, warm-started.
        polished = _polish(problem, solver, outcomes, options)
        if polished is not None:
            problem, solver, outcomes, duals = polished
            good = [k for k, o in enumerate(outcomes) if o.ok]
    if not good:
        k = int(np.argmin([o.max_violation for o in outcomes]))
        err = InfeasibleDesignError(f"{spec.source}: no feasible design found "
                                    f"({len(outcomes)} start(s)): " + _explain(problem, solver, outcomes[k].x,
                                                                              outcomes[k].status))
        err.x = np.asarray(outcomes[k].x, float)   # type: ignore[attr-defined]  # IPOPT's least infeasible point
        raise err
    kbest = min(good, key=lambda k: outcomes[k].le)
    best = outcomes[kbest]
    pi_after = np.asarray(solver.pi_fun(best.x)).reshape(-1)
    host_after = np.asarray(solver.host_fun(best.x)).reshape(-1, 10)
    validity = _validity(problem, pi_after, host_after)
    x = best.x
    active = _active_constraints(problem, solver, x, host_after)
    cert = _certificate(problem, duals[kbest], len(outcomes))
    le_before = problem.index.value(problem.pi_before)
    sigma_after = np.asarray(solver.sigma_fun(best.x)).reshape(-1)
    lengths_after = np.asarray(solver.length_fun(best.x)).reshape(-1)
    return DesignResult(problem=problem, x=x, pi_before=problem.pi_before.copy(), pi_after=pi_after,
                        le_before=le_before, le_after=solver.nominal_le(best.x), status=best.status,
                        iterations=best.iterations, time_s=time.perf_counter() - t_all,
                        starts=outcomes, active=active, certificate=cert, validity=validity,
                        max_violation=best.max_violation, warnings=list(problem.warnings),
                        sigma_after=sigma_after, lengths_after=lengths_after, objective=best.le)


def _validity(problem: DesignProblem, pi_after: np.ndarray, host_after: np.ndarray) -> list[dict]:
    """Per link at the solution: mass, the smallest pseudo-inertia eigenvalue, the consistency
    problems, and for hosts of bodies the thickness margin."""
    n = problem.robot.n
    validity = []
    for j in range(n):
        p = pi_after[10 * j:10 * j + 10]
        entry: dict[str, Any] = {"link": j + 1, "name": problem.robot.link_names[j], "mass": float(p[9]),
                                 "pseudo_inertia_min_eig": V.min_eig_pseudo(p),
                                 "modified": j in problem.modified_links, "problems": P.consistency_problems(p)}
        if j in problem.psd_rows:
            entry["margin_min_eig"] = V.min_eig_margin(host_after[j], problem.thickness)
        validity.append(entry)
        if entry["modified"] and (entry["pseudo_inertia_min_eig"] < -FEAS_TOL or p[9] <= 0):
            raise InfeasibleDesignError(  # pragma: no cover - guarded by the constraints
                f"the design of link {j + 1} is not physically consistent at the solution "
                f"(min eig of J = {entry['pseudo_inertia_min_eig']:.3g}); report this as a bug")
    return validity


def _active_constraints(problem: DesignProblem, solver, x: np.ndarray, host_after: np.ndarray) -> list[str]:
    """The bounds and constraints active at ``x`` (within 1e-7 relative), as sentences."""
    active: list[str] = []
    for k, nm in enumerate(problem.names):
        if problem.kinds[k] == "chol":
            continue
        if _pinned(problem.lbx[k], problem.ubx[k]):   # a rate fixed by its catalogue part: not a limit
            active.append(f"{nm} fixed at {problem.lbx[k]:g} (its catalogue part's rate)")
            continue
        for bound, word in ((problem.lbx[k], "lower"), (problem.ubx[k], "upper")):
            if np.isfinite(bound) and abs(x[k] - bound) <= 1e-7 * (1 + abs(bound)):
                active.append(f"{nm} at its {word} bound {bound:g}")
    if problem.constraints:
        g = np.asarray(solver.g_fun(x)).reshape(-1)
        for c, gv in zip(problem.constraints, g):
            if c.kind == "psd" or c.lb == c.ub:
                continue
            for bound, word in ((c.lb, "lower"), (c.ub, "upper")):
                if np.isfinite(bound) and abs(gv - bound) <= 1e-7 * (1 + abs(bound)):
                    active.append(f"{c.name} (at {word} limit)")
    for j in problem.psd_rows:
        J = np.array(V.pseudo_inertia_expr(list(host_after[j])))
        scale = max(float(np.max(np.abs(np.diag(J)))), 1e-12)
        if V.min_eig_margin(host_after[j], problem.thickness) <= 1e-7 * scale:
            active.append(f"link {j + 1} physical validity (pseudo-inertia at its thickness margin)")
    return active


def _pinned(lo: float, hi: float) -> bool:
    """A variable whose bounds are one value but for rounding (``[k, k (1 + 1e-12)]``: the rate of
    a catalogue part, :func:`linearity.design.parts.fixed_rate_spec`)."""
    return bool(np.isfinite(lo) and np.isfinite(hi) and hi > lo and hi - lo <= 1e-9 * max(abs(hi), 1e-300))


def _certificate(problem: DesignProblem, duals: dict, n_starts: int) -> dict:
    """Global optimality: for a convex problem the LMI dual certificate of the best start."""
    cert: dict = {"convex": problem.convex}
    if problem.convex:
        zmin = []
        for rows in problem.psd_rows.values():
            Z = V.dual_certificate(duals["lam_g"][rows])
            zs = max(1.0, float(np.max(np.abs(Z))))
            zmin.append(float(np.linalg.eigvalsh(Z)[0]) / zs)
        cert["psd_dual_min_eig"] = min(zmin) if zmin else None
        cert["global"] = (min(zmin) >= -1e-6) if zmin else True
        cert["note"] = ("π" + (" and the spring features σ are" if problem.springs else " is")
                        + " affine in the variables, LE is convex (Q ⪰ 0) and the feasible set is "
                        "convex: the IPOPT result is the global minimum"
                        + (" (LMI dual certificate Z ⪰ 0 verified)" if zmin and cert["global"] else "")
                        + ("" if cert["global"] else
                           "; WARNING: the LMI dual certificate failed, the point may be a saddle of the "
                           "lifted problem"))
    else:
        cert["global"] = False
        cert["note"] = (f"free body positions, spring attachment points or lengths make the problem non-convex: "
                        f"best of {n_starts} starts (see the spread)")
    return cert
