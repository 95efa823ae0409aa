"""Geometry limits of designed springs: ``min_length``, ``max_offset``, ``clearance``/``radius``.

The links' collision geometry is one convex hull per link (:mod:`linearity.model.collision`).

* ``max_offset`` (exact, convex): each free attachment point ``a`` (in ``B_i``) gets a bracket
  foot ``y`` (three variables ``<spring>.from.foot.x`` …) with ``A_i y + b_i ≤ 0`` (``y`` on
  its link's hull, in the same frame, so independent of q) and ``|a − y|² ≤ max_offset²``.
* ``clearance`` (numerical): at sample configurations (a seeded Sobol set over the whole region,
  plus the worst configurations added by the exchange step) the spring segment ``A(q)D(q)`` is
  kept on the far side of the separating plane of every other link's hull, computed with
  ``coal`` at the current design: ``m·(A(q) − p) ≥ c + r`` and ``m·(D(q) − p) ≥ c + r`` (``p``
  the witness on the hull, ``m`` the unit normal towards the spring).  Both ends beyond the
  plane put the whole capsule at least ``c`` from the hull: each row is sufficient at its
  sample, and linear in the points.  Each point keeps ``c`` from the other attached link the
  same way.  The planes are refreshed at each exchange round (sequential linearisation).
* ``min_length``: ``l(q)² ≥ L²`` at the spring's sample grid (nonlinear, as for max_length),
  plus the exchange's worst configurations; fixed points are checked once over the region.

:func:`geometry_check` searches the region (Sobol points, then a bounded local polish) for
the shortest length and the smallest distances; the exchange step and the spec sheet use it.
"""
from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ..model.collision import CollisionModel, load_collision, point_distance, segment_distance

#: Sobol sample configurations (whole region) where the clearance rows are imposed
CLEARANCE_SAMPLES = 128
#: planes farther than this beyond the limit (m) at the linearisation point are left out
PLANE_BAND = 0.3
#: configurations of the search in :func:`geometry_check`
SEARCH_POINTS = 1024
#: tolerance (m) of the geometry limits at the final check
GEOMETRY_TOL = 1e-6


def sobol(region: np.ndarray, count: int, seed: int = 0) -> np.ndarray:
    """``count`` scrambled Sobol configurations in the box ``region`` ((N, 2), rad or m)."""
    from scipy.stats import qmc
    region = np.asarray(region, float)
    m = int(np.ceil(np.log2(max(count, 2))))
    u = qmc.Sobol(len(region), scramble=True, seed=seed).random_base2(m)[:count]
    return region[:, 0] + u * (region[:, 1] - region[:, 0])


def _world(pose, p) -> list:
    """A point ``p`` of a link (numbers or SX) at ``pose`` = (R, t), in the base frame."""
    R, t = pose
    return [t[m] + sum(R[m, c] * p[c] for c in range(3)) for m in range(3)]


def _numeric(p) -> np.ndarray:
    return np.array([float(v) for v in p])


def other_links(cm: CollisionModel, i: int, j: int) -> list[int]:
    """Links whose geometry a spring from link ``i`` to ``j`` must keep clear of."""
    return [h.link for h in cm.hulls if h.link not in (i, j)]


def add_offset_limit(b, sp, end: str, point: list, link: int, cm: CollisionModel, start) -> None:
    """``max_offset`` for one attachment point: a fixed point is checked, a free one gets a
    bracket foot on its link's hull (exact, convex)."""
    from .._util.errors import InfeasibleDesignError
    from .variables import Constraint
    hull = cm.hulls[link]
    if all(isinstance(v, float) for v in point):
        off = max(point_distance(hull, (np.eye(3), np.zeros(3)), _numeric(point))[0], 0.0)
        if off > sp.max_offset + 1e-9:
            raise InfeasibleDesignError(
                f"{sp.label}: its fixed point on link {link} ({hull.name}) lies {off:.4g} m from the link's "
                f"collision geometry, beyond max_offset = {sp.max_offset:g} m; move the point or raise max_offset")
        return
    d0, w, _ = point_distance(hull, (np.eye(3), np.zeros(3)), np.asarray(start, float))
    y0 = np.asarray(start, float) if d0 <= 0 else w
    y = [b.var(f"{sp.name}.{end}.foot.{'xyz'[k]}", -np.inf, np.inf, y0[k], "foot") for k in range(3)]
    for r in range(len(hull.b)):
        b.add(sum(hull.A[r, c] * y[c] for c in range(3)) + hull.b[r], Constraint(
            f"spring {sp.name} bracket foot on link {link} ({hull.name}), face {r + 1}", -np.inf, 0.0,
            f"raise {sp.key}.max_offset or move the {end} attachment box nearer the link", kind="geometry"))
    v = [point[k] - y[k] for k in range(3)]
    b.add(v[0] * v[0] + v[1] * v[1] + v[2] * v[2], Constraint(
        f"spring {sp.name} {end} point within max_offset = {sp.max_offset:g} m of link {link} ({hull.name})",
        -np.inf, sp.max_offset ** 2, f"raise {sp.key}.max_offset or move the {end} attachment box nearer the link",
        kind="geometry"))


def add_clearance_rows(b, sp, rec: dict, a0: np.ndarray, d0: np.ndarray, Q: np.ndarray,
                       cm: CollisionModel) -> int:
    """Linearised clearance rows at the configurations ``Q``, planes computed with coal at the
    points ``a0``/``d0``; returns the number of rows."""
    from .variables import Constraint
    i, j, a, d = rec["from"], rec["to"], rec["a"], rec["d"]
    c, r = sp.clearance, sp.radius
    rows = 0
    for s, q in enumerate(Q):
        P = cm.placements(b.robot, q)
        A_num, D_num = _world(P[i], a0), _world(P[j], d0)
        A_sx, D_sx = _world(P[i], a), _world(P[j], d)
        tests: list[tuple[int, float, tuple, tuple]] = [
            (g, c + r, (A_sx, D_sx), segment_distance(cm.hulls[g], P[g], A_num, D_num, 0.0))
            for g in other_links(cm, i, j)]
        tests += [(j, c, (A_sx,), point_distance(cm.hulls[j], P[j], A_num)),
                  (i, c, (D_sx,), point_distance(cm.hulls[i], P[i], D_num))]
        for g, need, ends, (dist, p, m) in tests:
            if dist > need + PLANE_BAND or not np.any(m):
                continue
            what = "spring" if len(ends) == 2 else ("from point" if ends[0] is A_sx else "to point")
            for e in ends:
                expr = sum(m[k] * (e[k] - p[k]) for k in range(3))
                if isinstance(expr, float):
                    continue
                b.add(expr, Constraint(
                    f"spring {sp.name} {what} clearance ≥ {c:g} m from link {g} ({cm.hulls[g].name}) at "
                    f"geometry sample {s + 1}", need, np.inf,
                    f"lower {sp.key}.clearance or widen the attachment boxes", kind="geometry"))
                rows += 1
    return rows


def add_min_length_rows(b, sp, rec: dict, Q: np.ndarray) -> None:
    """``l(q)² ≥ min_length²`` at the configurations ``Q`` (free points)."""
    from ..model.springs import relative_transform
    from .variables import Constraint
    i, j, a, d = rec["from"], rec["to"], rec["a"], rec["d"]
    for s, q in enumerate(Q):
        R, p = relative_transform(b.robot, i, j, q)
        v = [a[m] - p[m] - sum(R[m, c] * d[c] for c in range(3)) for m in range(3)]
        b.add(v[0] * v[0] + v[1] * v[1] + v[2] * v[2], Constraint(
            f"spring {sp.name} length ≥ {sp.min_length:g} m at sample {s + 1}", sp.min_length ** 2, np.inf,
            f"lower {sp.key}.min_length or widen the attachment boxes", kind="spring"))


def start_point(b, point: list, lin: dict[str, float] | None) -> np.ndarray:
    """The numeric value of an attachment point (SX or numbers) at the linearisation point:
    the variables' values in ``lin`` (by name), else their starts."""
    if all(isinstance(v, float) for v in point):
        return _numeric(point)
    x = ca.vertcat(*b.syms)
    vals = [(lin or {}).get(nm, x0) for nm, x0 in zip(b.names, b.x0)]
    f = ca.Function("p", [x], [ca.vertcat(*[ca.SX(v) if isinstance(v, float) else v for v in point])])
    return np.asarray(f(np.array(vals, float))).reshape(-1)


def add_geometry_limits(b, sp, rec: dict, s_idx: int, state: dict | None) -> None:
    """All geometry limits of one designed spring (``rec`` from the builder); ``state``: the
    exchange state ``{"lin": {name: value}, "samples": {s_idx: [q, …]}}``."""
    from .._util.errors import InfeasibleDesignError, UserError
    if getattr(b.spec, "lengths", None):
        raise UserError(f"{sp.label}: geometry limits (min_length, max_offset, clearance) with [[lengths]] are "
                        "not supported yet (the links' geometry would move); drop one of them")
    state = state or {}
    extra = np.asarray(state.get("samples", {}).get(s_idx, []), float).reshape(-1, b.robot.n)
    a, d, i, j = rec["a"], rec["d"], rec["from"], rec["to"]
    a0, d0 = start_point(b, a, state.get("lin")), start_point(b, d, state.get("lin"))
    if sp.min_length is not None:
        if not rec["free_points"]:
            from ..model.springs import length_min
            lmin, q = length_min(b.robot, i, j, a0, d0, np.asarray(b.index.region, float))
            if lmin < sp.min_length * (1 - 1e-12):
                raise InfeasibleDesignError(
                    f"{sp.label}: with its fixed points the spring shortens to {lmin:.4g} m over the region, "
                    f"below min_length = {sp.min_length:g} m; move the points or lower min_length")
        else:
            from ..model.springs import sample_configurations
            add_min_length_rows(b, sp, rec, np.vstack([sample_configurations(
                b.robot, i, j, np.asarray(b.index.region, float)), extra]))
            b.nonlinear = True
    if not sp.geometric:
        return
    cm = load_collision(b.robot)
    if sp.max_offset is not None:
        for end, point, link, p0 in (("from", a, i, a0), ("to", d, j, d0)):
            add_offset_limit(b, sp, end, point, link, cm, p0)
        b.nonlinear = True
    if sp.clearance is not None:
        if not rec["free_points"]:
            chk = spring_check(b.robot, cm, sp, i, j, a0, d0, np.asarray(b.index.region, float))
            if chk["clearance_violation"] > GEOMETRY_TOL:
                raise InfeasibleDesignError(
                    f"{sp.label}: with its fixed points the spring comes {chk['clearance_worst']:.4g} m from "
                    f"link {chk['clearance_link']}, below clearance = {sp.clearance:g} m; move the points or "
                    "lower clearance")
            return
        Q = np.vstack([sobol(np.asarray(b.index.region, float), CLEARANCE_SAMPLES, seed=s_idx), extra])
        rec["geometry_rows"] = add_clearance_rows(b, sp, rec, a0, d0, Q, cm)


# ---------------------------------------------------------------------------- checking
def _distances(robot, cm: CollisionModel, i: int, j: int, a, d, radius: float, Q: np.ndarray,
               only: int | None = None) -> dict[int, np.ndarray]:
    """Per link g ≠ i, j: the spring capsule's distance (m) to g's hull at each row of Q; and
    under keys ``-1``/``-2`` the from/to point's distance to link j/i (``only``: that key)."""
    keys = other_links(cm, i, j) + [-1, -2] if only is None else [only]
    out: dict[int, np.ndarray] = {g: np.empty(len(Q)) for g in keys}
    for s, q in enumerate(Q):
        P = cm.placements(robot, q)
        A, D = np.array(_world(P[i], a)), np.array(_world(P[j], d))
        for g in keys:
            if g >= 0:
                out[g][s] = segment_distance(cm.hulls[g], P[g], A, D, radius)[0]
            elif g == -1:
                out[g][s] = point_distance(cm.hulls[j], P[j], A)[0]
            else:
                out[g][s] = point_distance(cm.hulls[i], P[i], D)[0]
    return out


def _polish(fun, q0: np.ndarray, region: np.ndarray) -> tuple[float, np.ndarray]:
    """Bounded local minimisation of a (non-smooth) distance from ``q0`` (Powell)."""
    from scipy.optimize import minimize
    r = minimize(lambda q: float(fun(np.atleast_2d(q))[0]), q0, method="Powell",
                 bounds=[tuple(b) for b in region], options={"maxfev": 300, "xtol": 1e-4})
    return (float(r.fun), np.asarray(r.x)) if r.fun < fun(q0[None])[0] else (float(fun(q0[None])[0]), q0)


def spring_check(robot, cm: CollisionModel, sp, i: int, j: int, a, d, region: np.ndarray,
                 points: int = SEARCH_POINTS) -> dict[str, Any]:
    """Smallest distances of one spring over ``region``: to each other link (capsule of
    ``sp.radius``), of each point to the other attached link, the offsets of its points from
    their own links, and the worst clearance found (with its configuration).  Numerical: Sobol
    points, then a local polish of the worst of each."""
    a, d = _numeric(a), _numeric(d)
    Q = sobol(region, points, seed=12345)
    dist = _distances(robot, cm, i, j, a, d, sp.radius, Q)
    links: dict[int, dict] = {}
    for g, vals in dist.items():
        k = int(np.argmin(vals))

        def fun(qq, g=g):
            return _distances(robot, cm, i, j, a, d, sp.radius, qq, only=g)[g]
        val, q = _polish(fun, Q[k], region)
        links[g] = {"distance": val, "q": q.tolist()}
    lim = sp.clearance
    worst_g = min((g for g in links), key=lambda g: links[g]["distance"] - (0.0 if g >= 0 else sp.radius))
    viol = {g: (lim - v["distance"] if g >= 0 else lim - v["distance"]) for g, v in links.items()} \
        if lim is not None else {}
    vg = max(viol, key=lambda g: viol[g]) if viol else worst_g
    name = {g: cm.hulls[g].name for g in links if g >= 0} | {-1: f"point on {i} to link {j}",
                                                              -2: f"point on {j} to link {i}"}
    ident = np.eye(3), np.zeros(3)
    return {"links": {g: {**v, "name": name[g]} for g, v in links.items()},
            "offset_from": max(point_distance(cm.hulls[i], ident, a)[0], 0.0),
            "offset_to": max(point_distance(cm.hulls[j], ident, d)[0], 0.0),
            "clearance_violation": max(viol.values()) if viol else 0.0,
            "clearance_worst": links[vg]["distance"], "clearance_link": vg if vg >= 0 else (j if vg == -1 else i),
            "clearance_q": links[vg]["q"]}


def geometry_checks(res) -> list[dict]:
    """:func:`spring_check` of every designed spring of a design result that has geometry
    limits (None for the others), plus its shortest length; cached on the result."""
    cached = res.__dict__.get("_geometry_checks")
    if cached is not None:
        return cached
    from ..model.springs import length_min
    pr = res.problem
    region = np.asarray(pr.index.region, float)
    out: list[dict] = []
    for rec, s in zip(pr.springs, res.spring_objects()):
        sp = rec["spec"]
        lmin, qmin = length_min(pr.robot, s.from_link, s.link, s.point_prev, s.point, region)
        item: dict[str, Any] = {"min_length": lmin, "q_at_min_length": qmin.tolist()}
        if sp.geometric:
            cm = load_collision(pr.robot)
            item |= spring_check(pr.robot, cm, sp, s.from_link, s.link, s.point_prev, s.point, region)
        out.append(item)
    res.__dict__["_geometry_checks"] = out
    return out


def geometry_violations(res) -> list[tuple[int, list]]:
    """``(spring index, configuration)`` for every free-point spring whose min_length or
    clearance is not met over the region (by more than :data:`GEOMETRY_TOL`)."""
    out = []
    for s_idx, (rec, chk) in enumerate(zip(res.problem.springs, geometry_checks(res))):
        sp = rec["spec"]
        if not rec["free_points"]:
            continue
        if sp.min_length is not None and chk["min_length"] < sp.min_length - GEOMETRY_TOL:
            out.append((s_idx, chk["q_at_min_length"]))
        if sp.clearance is not None and chk.get("clearance_violation", 0.0) > GEOMETRY_TOL:
            out.append((s_idx, chk["clearance_q"]))
    return out


def spec_sheets(res) -> list[dict]:
    """The spec sheet of every designed spring: rate ``k`` (N/m), largest force (N), shortest
    and longest length and travel (m) over the region, the points (m, own link frames), and,
    for springs with geometry limits, the bracket lengths (m) and the smallest distance (m) to
    each other link (capsule of ``radius``) and of each point to the other attached link, each
    with a configuration where it occurs.  Numerical searches (:func:`spring_check`)."""
    out = []
    for s, chk in zip(res.springs(), geometry_checks(res)):
        sp = next(r["spec"] for r in res.problem.springs if r["spec"].name == s["name"])
        sheet: dict[str, Any] = {
            "name": s["name"], "from": s["from"], "to": s["to"], "rate": s["stiffness"],
            "force_max": s["max_force"], "length_min": chk["min_length"], "length_max": s["max_length"],
            "travel": s["max_length"] - chk["min_length"], "q_at_length_min": chk["q_at_min_length"],
            "point_from": s["point_from"], "point_to": s["point_to"], "radius": sp.radius,
            "limits": {"min_length": sp.min_length, "max_offset": sp.max_offset, "clearance": sp.clearance,
                       "max_force": sp.max_force, "max_length": sp.max_length},
            "method": "numerical: Sobol search over the region, polished locally (not a certificate)"}
        if "links" in chk:
            sheet["offset_from"], sheet["offset_to"] = chk["offset_from"], chk["offset_to"]
            sheet["distances"] = [{"link": g, "name": v["name"], "distance": v["distance"], "q": v["q"]}
                                  for g, v in sorted(chk["links"].items()) if g >= 0]
            sheet["point_from_to_link_to"] = chk["links"][-1]["distance"]
            sheet["point_to_to_link_from"] = chk["links"][-2]["distance"]
        out.append(sheet)
    return out
