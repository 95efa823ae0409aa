"""``[constraints] max_joint_load`` as a constraint of the design (docs/springs.md, "Loads on
the arm").

A spring from link i to link j pulls its two links together with its pull ``T(l) (A − D)/l``
(``A`` on link i, ``D`` on link j, world frame); for a designed (zero-free-length) spring, as
for a catalogue part behind its pulley, that is ``k (A − D)``, which the joints of its path
carry.  The force on joint m is the sum of the pulls of every spring whose path holds m (the
robot's own springs included, with their own force law), as
:func:`linearity.design.parts.joint_loads` adds it.  Rows (:func:`add_joint_load_rows`):
``|F_m(q)|² ≤ ((1 − JOINT_ROW_MARGIN) · max_joint_load)²`` at :data:`JOINT_LOAD_SAMPLES` Sobol
configurations of the region and at the exchange step's worst configurations, at every distinct
payload level (quadratic in the points for fixed rates and in the rates for fixed points, as
``k·l ≤ max_force``).  The final check (:func:`joint_load_maxima`) searches
:data:`JOINT_LOAD_CHECK` random configurations and the region's corners and polishes the worst
locally: it decides the verdict (:func:`joint_load_violations`).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from .constraints import Constraint
from .torques import torque_configurations

#: Sobol configurations of the region where the joint-load rows are imposed
JOINT_LOAD_SAMPLES = 128
#: random configurations (plus the region's corners) of the final check
JOINT_LOAD_CHECK = 4096
#: the rows ask this much (relative) below the limit, so that the region between the samples
#: keeps the limit too (the check uses the limit itself)
JOINT_ROW_MARGIN = 5e-4
#: relative tolerance of the limit at the final check
JOINT_LOAD_RTOL = 1e-6
#: the kind of the rows (:class:`~linearity.design.constraints.Constraint`)
KIND = "joint_load"


def crossing(robot, links: list[tuple[int, int]]) -> dict[int, list[int]]:
    """Joint m (1-based) → the springs (indices into ``links``, ``(from, to)``) whose path holds it."""
    from ..model.springs import path_joints
    out: dict[int, list[int]] = {}
    for s, (i, j) in enumerate(links):
        for m in path_joints(robot, i, j):
            out.setdefault(m, []).append(s)
    return out


def _world(robot, link: int, point, Q: np.ndarray) -> np.ndarray:
    """A point of ``link`` (in ``B_link``; 0 = the base) in the base frame at the rows of ``Q``."""
    from ..model.springs import points_in_from_frame
    if link == 0:
        return np.tile(np.asarray(point, float), (len(Q), 1))
    return points_in_from_frame(robot, 0, link, np.asarray(point, float), Q)


def _pulls(robot, springs: list, Q: np.ndarray) -> list[np.ndarray]:
    """Each spring's pull on its distal side, ``T(l) (A − D)/l`` (S, 3), base frame."""
    from ..model.springs import proximal_link
    out = []
    for s in springs:
        A = _world(robot, proximal_link(robot, s), s.point_prev, Q)
        D = _world(robot, s.link, s.point, Q)
        v = A - D
        l = np.linalg.norm(v, axis=1)
        t = np.asarray(s.tension(l), float) * np.ones(len(Q))
        out.append(np.where(l[:, None] > 0, (t / np.where(l > 0, l, 1.0))[:, None] * v, 0.0))
    return out


def sample_set(region: np.ndarray, extra) -> np.ndarray:
    """The configurations of the rows: a seeded scrambled Sobol set over ``region`` and ``extra``."""
    from scipy.stats import qmc
    region = np.asarray(region, float)
    extra = np.asarray(extra if extra is not None else [], float).reshape(-1, len(region))
    m = int(np.ceil(np.log2(max(JOINT_LOAD_SAMPLES, 2))))
    u = qmc.Sobol(len(region), scramble=True, seed=2929).random_base2(m)[:JOINT_LOAD_SAMPLES]
    return np.vstack([region[:, 0] + u * (region[:, 1] - region[:, 0]), extra])


def add_joint_load_rows(b, limit: float, extra) -> int:
    """The rows of ``max_joint_load = limit`` (N) on the builder ``b`` (after its springs):
    per distinct payload level, per joint that a designed spring spans, per sample
    configuration; returns how many.  A joint whose load does not depend on any variable is
    checked at once (:class:`~linearity._util.errors.InfeasibleDesignError` above the limit)."""
    import casadi as ca

    from .._util.errors import InfeasibleDesignError
    robot, recs = b.robot, b.springs
    if not recs:
        return 0
    cross = crossing(robot, [(rec["from"], rec["to"]) for rec in recs])
    own = list(robot.springs)
    own_cross = crossing(robot, [(_proximal(robot, s), s.link) for s in own]) if own else {}
    Q = sample_set(b.index.region, extra)
    own_pull = _pulls(robot, own, Q)
    n_lev = max((len(rec["levels"]) for rec in recs if rec["levels"]), default=1)
    levels = [[rec["levels"][lev] if rec["levels"] else (rec["k"], rec["a"], rec["d"]) for rec in recs]
              for lev in range(n_lev)]
    # A − D per spring as affine maps of its points at every sample: A = R_i a + t_i
    poses: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for link in {rec["from"] for rec in recs} | {rec["to"] for rec in recs}:
        t = _world(robot, link, np.zeros(3), Q)
        R = np.stack([_world(robot, link, e, Q) - t for e in np.eye(3)], axis=2)   # columns R e_c
        poses[link] = (R, t)
    bound = ((1.0 - JOINT_ROW_MARGIN) * limit) ** 2
    hint = ("raise constraints.max_joint_load, lower the springs' stiffness bounds or move their attachment "
            "points nearer the joints")
    count = 0
    names = robot.joint_names
    for lev, ks in enumerate(levels):
        for m, idx in sorted(cross.items()):
            over: list[tuple[float, int]] = []     # constant rows above the limit
            for s in range(len(Q)):
                F: list[Any] = [0.0, 0.0, 0.0]
                for o in own_cross.get(m, []):
                    F = [F[c] + float(own_pull[o][s, c]) for c in range(3)]
                for r in idx:
                    k, a, d = ks[r]
                    Ri, ti = poses[recs[r]["from"]]
                    Rj, tj = poses[recs[r]["to"]]
                    for c in range(3):
                        v = float(ti[s, c] - tj[s, c]) + sum(float(Ri[s, c, e]) * a[e] - float(Rj[s, c, e]) * d[e]
                                                             for e in range(3))
                        F[c] = F[c] + k * v
                expr = F[0] * F[0] + F[1] * F[1] + F[2] * F[2]
                lvl = f" at level {lev + 1}" if n_lev > 1 else ""
                if isinstance(expr, float) or (isinstance(expr, ca.SX) and expr.is_constant()):
                    val = math.sqrt(float(expr))
                    if val > limit * (1 + JOINT_LOAD_RTOL):
                        over.append((val, s))
                    continue
                b.add(expr, Constraint(f"joint {m} ({names[m - 1]}) spring load |F|² ≤ ({limit:g} N)²{lvl} at "
                                       f"sample {s + 1}", -np.inf, bound, hint, kind=KIND))
                count += 1
            if over:
                val, s = max(over)
                raise InfeasibleDesignError(
                    f"constraints.max_joint_load = {limit:g} N: joint {m} ({names[m - 1]}) carries up to {val:.4g} N "
                    f"from the springs{lvl} (at q = [{', '.join(f'{v:.3g}' for v in Q[s])}]) with their fixed rates "
                    "and points; " + hint)
        if not any(rec["levels"] for rec in recs):
            break
    if count:
        b.nonlinear = True
    return count


def _proximal(robot, s) -> int:
    from ..model.springs import proximal_link
    return proximal_link(robot, s)


def _load_fun(robot, springs: list, joint_springs: list[int]):
    """``Q → |Σ pulls|`` (S,) of the springs ``joint_springs`` (indices into ``springs``)."""
    sel = [springs[k] for k in joint_springs]

    def f(Q: np.ndarray) -> np.ndarray:
        Q = np.atleast_2d(Q)
        return np.linalg.norm(np.sum(_pulls(robot, sel, Q), axis=0), axis=1)
    return f


def joint_load_maxima(robot, springs: list, region, points: int = JOINT_LOAD_CHECK, polish: int = 2) -> list[dict]:
    """Per joint that ``springs`` (:class:`~linearity.model.springs.Spring`, own and designed)
    span: the largest force (N) they add over ``region`` and where: :data:`JOINT_LOAD_CHECK`
    seeded random configurations and the corners, then a bounded local search from the
    ``polish`` worst (numerical, not a certificate)."""
    from scipy.optimize import minimize

    region = np.asarray(region, float)
    Q = torque_configurations(region, points)
    cross = crossing(robot, [(_proximal(robot, s), s.link) for s in springs])
    out = []
    for m, idx in sorted(cross.items()):
        f = _load_fun(robot, springs, idx)
        v = f(Q)
        best, qb = float(v.max()), Q[int(np.argmax(v))]
        for k in np.argsort(-v)[:polish]:
            r = minimize(lambda q, f=f: -float(f(q)[0]), Q[k], method="L-BFGS-B",
                         bounds=[tuple(x) for x in region], options={"maxiter": 200})
            if -r.fun > best:
                best, qb = float(-r.fun), np.asarray(r.x)
        out.append({"joint": m, "name": robot.joint_names[m - 1], "max_force": best, "q": qb.tolist(),
                    "springs": list(idx)})
    return out


def _levels(res) -> range:
    pr = res.problem
    return range(len(pr.level_sigma) if pr.adjusted else 1)


def level_maxima(res, lev: int) -> list[dict]:
    """:func:`joint_load_maxima` of the design's springs (own and designed) at payload level
    ``lev`` (0-based); cached on the result."""
    key = f"_joint_load_maxima{lev}"
    if key not in res.__dict__:
        pr = res.problem
        designed = res.spring_objects(lev)
        names = [rec["spec"].name for rec in pr.springs]
        out = joint_load_maxima(pr.robot, list(pr.robot.springs) + list(designed), pr.index.region)
        own = len(pr.robot.springs)
        for item in out:     # the robot's own springs by label, the designed ones by their names
            item["springs"] = [pr.robot.springs[k].label if k < own else names[k - own] for k in item["springs"]]
        res.__dict__[key] = out
    return res.__dict__[key]


def exchange_configurations(res) -> list[list[float]]:
    """The exchange step's configurations: per payload level and joint above ``max_joint_load``
    (by more than :data:`JOINT_LOAD_RTOL`), the worst one found."""
    lim = getattr(res.problem.spec, "max_joint_load", None)
    if lim is None or not res.problem.springs:
        return []
    return [item["q"] for lev in _levels(res) for item in level_maxima(res, lev)
            if item["max_force"] > lim * (1 + JOINT_LOAD_RTOL)]


def joint_load_violations(res) -> list[dict]:
    """The verdict's violations of ``max_joint_load`` (:func:`level_maxima`), in the form of
    :func:`linearity.design.geometry.limits_verdict`'s."""
    pr = res.problem
    lim = getattr(pr.spec, "max_joint_load", None)
    if lim is None or not pr.springs:
        return []
    out = []
    for lev in _levels(res):
        mass = pr.payload["levels"][lev] if pr.payload else None
        for item in level_maxima(res, lev):
            if item["max_force"] <= lim * (1 + JOINT_LOAD_RTOL):
                continue
            out.append({"spring": "+".join(str(s) for s in item["springs"]), "from": None, "to": None,
                        "level": lev + 1, "mass": mass, "limit": "max_joint_load",
                        "what": f"load on joint {item['joint']} ({item['name']})", "link": None, "link_name": None,
                        "value": item["max_force"], "required": lim, "by": item["max_force"] - lim, "q": item["q"],
                        "hint": f"raise constraints.max_joint_load to {item['max_force']:.4g} N, or more exchange "
                                "rounds (the rows hold at their samples)"})
    return out
