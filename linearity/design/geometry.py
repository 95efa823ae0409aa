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

:func:`spring_check` searches the region (Sobol points, then a bounded local polish) for
the shortest length and the smallest distances; the exchange step and the spec sheet use it.
Coal is screened by a bound from the hull's faces
(:func:`~linearity.model.collision.segment_lower_bound`): it is called only where the bound
does not already show a distance larger than the smallest found, which gives the same minima.
The rows ask :data:`ROW_MARGIN` beyond the limit; :func:`limits_verdict` says whether every
limit holds at the end, and which does not, by how much.
"""
from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ..model.collision import CollisionModel, load_collision, point_distance, segment_distance, segment_lower_bound

#: Sobol sample configurations (whole region) where the clearance rows are imposed
CLEARANCE_SAMPLES = 128
#: planes farther than this beyond the limit (m) at the linearisation point are left out
PLANE_BAND = 0.3
#: the clearance rows ask this much (m) more than the limit, so that the region between the
#: samples keeps the limit too (the checks use the limit itself)
ROW_MARGIN = 5e-4
#: configurations of the search in :func:`spring_check`
SEARCH_POINTS = 1024
#: tolerance (m) of the geometry limits at the final check
GEOMETRY_TOL = 1e-6
#: in the exchange step, distances farther than this (m) beyond the clearance are not polished
EXCHANGE_POLISH_MARGIN = 0.02


_SOBOL: dict[tuple, np.ndarray] = {}   # (dimension, count, seed) → unit points, reused


def sobol(region: np.ndarray, count: int, seed: int = 0) -> np.ndarray:
    """``count`` scrambled Sobol configurations in the box ``region`` ((N, 2), rad or m)."""
    from scipy.stats import qmc
    region = np.asarray(region, float)
    key = (len(region), count, seed)
    if key not in _SOBOL:
        m = int(np.ceil(np.log2(max(count, 2))))
        _SOBOL[key] = qmc.Sobol(len(region), scramble=True, seed=seed).random_base2(m)[:count]
    return region[:, 0] + _SOBOL[key] * (region[:, 1] - region[:, 0])


def clearance_samples(region: np.ndarray, s_idx: int, extra) -> np.ndarray:
    """The configurations where spring ``s_idx``'s clearance rows are imposed: a seeded Sobol
    set over ``region`` and the exchange step's ``extra`` configurations."""
    region = np.asarray(region, float)
    extra = np.asarray(extra if extra is not None else [], float).reshape(-1, len(region))
    return np.vstack([sobol(region, CLEARANCE_SAMPLES, seed=s_idx), extra])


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
    b.feet.append(([f"{sp.name}.{end}.foot.{'xyz'[k]}" for k in range(3)], link))
    faces = ca.mtimes(ca.DM(hull.A), ca.vertcat(*y)) + ca.DM(hull.b)   # every face: one product
    for r in range(len(hull.b)):
        b.add(faces[r], Constraint(
            f"spring {sp.name} bracket foot on link {link} ({hull.name}), face {r + 1}", -np.inf, 0.0,
            f"raise {sp.key}.max_offset or move the {end} attachment box nearer the link", kind="geometry"))
    v = [point[k] - y[k] for k in range(3)]
    b.add(v[0] * v[0] + v[1] * v[1] + v[2] * v[2], Constraint(
        f"spring {sp.name} {end} point within max_offset = {sp.max_offset:g} m of link {link} ({hull.name})",
        -np.inf, sp.max_offset ** 2, f"raise {sp.key}.max_offset or move the {end} attachment box nearer the link",
        kind="geometry"))


def poses(robot, cm: CollisionModel, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every link's pose at every row of ``Q``: ``R`` (N+1, S, 3, 3) and ``p`` (N+1, S, 3), base frame."""
    Q = np.asarray(Q, float).reshape(-1, robot.n)
    n = robot.model.njoints
    R, p = np.empty((n, len(Q), 3, 3)), np.empty((n, len(Q), 3))
    for s, q in enumerate(Q):
        for k, (Rk, pk) in enumerate(cm.placements(robot, q)):
            R[k, s], p[k, s] = Rk, pk
    return R, p


def _world_many(R: np.ndarray, p: np.ndarray, point) -> np.ndarray:
    """A point of a link (numbers, in ``B_link``) at the poses ``R`` (S, 3, 3), ``p`` (S, 3)."""
    return np.einsum("sij,j->si", R, _numeric(point)) + p


def _clearance_tests(cm: CollisionModel, i: int, j: int, c: float, r: float) -> list[tuple[int, float, str]]:
    """``(link, distance needed, ends)`` of a spring's clearance limits: the segment (ends
    ``"ad"``) from every other link, each point from the other attached link."""
    return [(g, c + r, "ad") for g in other_links(cm, i, j)] + [(j, c, "a"), (i, c, "d")]


def add_clearance_rows(b, sp, rec: dict, a0: np.ndarray, d0: np.ndarray, Q: np.ndarray,
                       cm: CollisionModel, band: np.ndarray | None = None) -> int:
    """Linearised clearance rows at the configurations ``Q``, planes computed with coal at the
    points ``a0``/``d0``; returns the number of rows.  Planes farther than ``band`` (m, per row
    of Q; default :data:`PLANE_BAND`) beyond the limit are left out; the face bound
    (:func:`~linearity.model.collision.segment_lower_bound`) skips coal where it shows that."""
    from .variables import Constraint
    i, j, a, d = rec["from"], rec["to"], rec["a"], rec["d"]
    R, t = poses(b.robot, cm, Q)
    ends = {"a": (a, R[i], t[i], _world_many(R[i], t[i], a0)), "d": (d, R[j], t[j], _world_many(R[j], t[j], d0))}
    rows: dict[str, list] = {"a": [], "d": []}
    band = np.full(len(Q), PLANE_BAND) if band is None else np.asarray(band, float)
    for g, need, which in _clearance_tests(cm, i, j, sp.clearance, sp.radius):
        A_num, D_num = ends[which[0]][3], ends[which[-1]][3]
        lb = segment_lower_bound(cm.hulls[g], R[g], t[g], A_num, D_num)
        what = "spring" if len(which) == 2 else ("from point" if which == "a" else "to point")
        for s in np.nonzero(lb <= need + band + 1e-9)[0]:
            dist, p, m = segment_distance(cm.hulls[g], (R[g][s], t[g][s]), A_num[s], D_num[s], 0.0)
            if dist > need + band[s] or not np.any(m):
                continue
            for e in which:
                Re, te = ends[e][1][s], ends[e][2][s]   # m·(R e + t − p) = (Rᵀm)·e + m·(t − p)
                rows[e].append((Re.T @ m, float(m @ (te - p)), need + ROW_MARGIN,
                                f"spring {sp.name} {what} clearance ≥ {sp.clearance:g} m from link {g} "
                                f"({cm.hulls[g].name}) at geometry sample {s + 1}"))
    count = 0
    for e, items in rows.items():
        point = ends[e][0]
        if not items or all(isinstance(v, float) for v in point):
            continue
        x = ca.vertcat(*[ca.SX(v) if isinstance(v, float) else v for v in point])
        expr = ca.mtimes(ca.DM(np.array([it[0] for it in items])), x) + ca.DM([it[1] for it in items])
        for k, (_, _, need, name) in enumerate(items):
            b.add(expr[k], Constraint(name, need, np.inf, f"lower {sp.key}.clearance or widen the attachment boxes",
                                      kind="geometry"))
            count += 1
    return count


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
        Q = clearance_samples(b.index.region, s_idx, extra)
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


def _key_link(key: int, i: int, j: int) -> int:
    """The link whose hull a distance key measures against (``-1``: link j, ``-2``: link i)."""
    return key if key >= 0 else (j if key == -1 else i)


def screened_nearest(robot, cm: CollisionModel, i: int, j: int, a, d, radius: float, Q: np.ndarray,
                     k: int = 1) -> dict[int, list[tuple[float, int]]]:
    """Per distance key of :func:`_distances`: the ``k`` smallest distances (m) over the rows of
    ``Q`` with their rows, ascending, equal to those of coal's distances at every row: the face
    bound (:func:`~linearity.model.collision.segment_lower_bound`) orders the rows, and coal is
    called until the bound passes the k-th smallest distance found."""
    R, t = poses(robot, cm, Q)
    A, D = _world_many(R[i], t[i], a), _world_many(R[j], t[j], d)
    out: dict[int, list[tuple[float, int]]] = {}
    for g in other_links(cm, i, j) + [-1, -2]:
        h = _key_link(g, i, j)
        X, Y, rad = (A, D, radius) if g >= 0 else ((A, A, 0.0) if g == -1 else (D, D, 0.0))
        lb = segment_lower_bound(cm.hulls[h], R[h], t[h], X, Y, rad)
        best: list[tuple[float, int]] = []
        for s in np.argsort(lb):
            if len(best) >= k and lb[s] > best[k - 1][0] + 1e-9:
                break
            best = sorted(best + [(segment_distance(cm.hulls[h], (R[h][s], t[h][s]), X[s], Y[s], rad)[0],
                                   int(s))])[:k]
        out[g] = [(float(v), s) for v, s in best]
    return out


def screened_minima(robot, cm: CollisionModel, i: int, j: int, a, d, radius: float, Q: np.ndarray
                    ) -> dict[int, tuple[float, int]]:
    """Per distance key of :func:`_distances`: the smallest distance (m) over the rows of ``Q``
    and its row (:func:`screened_nearest`)."""
    return {g: v[0] for g, v in screened_nearest(robot, cm, i, j, a, d, radius, Q).items()}


def violated_rows(robot, cm: CollisionModel, i: int, j: int, a, d, radius: float, need: float,
                  Q: np.ndarray, most: int = 4) -> list[int]:
    """Rows of ``Q`` where some distance key is below ``need`` (m): per key the ``most`` worst
    (coal where the face bound does not already show the distance is enough)."""
    R, t = poses(robot, cm, Q)
    A, D = _world_many(R[i], t[i], a), _world_many(R[j], t[j], d)
    rows: set[int] = set()
    for g in other_links(cm, i, j) + [-1, -2]:
        h = _key_link(g, i, j)
        X, Y, rad = (A, D, radius) if g >= 0 else ((A, A, 0.0) if g == -1 else (D, D, 0.0))
        lb = segment_lower_bound(cm.hulls[h], R[h], t[h], X, Y, rad)
        cand = np.nonzero(lb < need)[0]
        vals = [(segment_distance(cm.hulls[h], (R[h][s], t[h][s]), X[s], Y[s], rad)[0], int(s)) for s in cand]
        rows |= {s for v, s in sorted(vals)[:most] if v < need}
    return sorted(rows)


def spring_check(robot, cm: CollisionModel, sp, i: int, j: int, a, d, region: np.ndarray,
                 points: int = SEARCH_POINTS, polish_margin: float | None = None) -> dict[str, Any]:
    """Smallest distances of one spring over ``region``: to each other link (capsule of
    ``sp.radius``), of each point to the other attached link, the offsets of its points from
    their own links, and the worst clearance found (with its configuration).  Numerical: Sobol
    points (:func:`screened_minima`), then a local polish of the worst of each (with
    ``polish_margin``, m: only of those within that of the clearance, as in the exchange step)."""
    a, d = _numeric(a), _numeric(d)
    Q = sobol(region, points, seed=12345)
    links: dict[int, dict] = {}
    for g, (v0, k) in screened_minima(robot, cm, i, j, a, d, sp.radius, Q).items():
        if polish_margin is not None and v0 > (sp.clearance or 0.0) + polish_margin:
            links[g] = {"distance": v0, "q": Q[k].tolist()}
            continue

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


def _adjusts_points(sp) -> bool:
    return sp.adjust in ("from", "to")


def _levels(res) -> range:
    pr = res.problem
    return range(len(pr.level_sigma) if pr.adjusted else 1)


def geometry_checks(res, level: int = 0, full: bool = True) -> list[dict]:
    """:func:`spring_check` of every designed spring of a design result at payload level
    ``level`` (0-based) that has geometry limits, plus its shortest length; cached on the
    result.  ``full = False``: polish only the distances near their limit (the exchange step)."""
    key = f"_geometry_checks{level}"
    cached = res.__dict__.get(key) or (None if full else res.__dict__.get(key + "q"))
    if cached is not None:
        return cached
    from ..model.springs import length_min
    pr = res.problem
    region = np.asarray(pr.index.region, float)
    base = geometry_checks(res, 0, full) if level else None
    out: list[dict] = []
    for s_idx, (rec, s) in enumerate(zip(pr.springs, res.spring_objects(level))):
        sp = rec["spec"]
        if base is not None and not _adjusts_points(sp):   # the same points at every level
            out.append(base[s_idx])
            continue
        lmin, qmin = length_min(pr.robot, s.from_link, s.link, s.point_prev, s.point, region)
        item: dict[str, Any] = {"min_length": lmin, "q_at_min_length": qmin.tolist()}
        if sp.geometric:
            cm = load_collision(pr.robot)
            item |= spring_check(pr.robot, cm, sp, s.from_link, s.link, s.point_prev, s.point, region,
                                 polish_margin=None if full else EXCHANGE_POLISH_MARGIN)
        out.append(item)
    res.__dict__[key if full else key + "q"] = out
    return out


def sample_violations(res, level: int = 0) -> list[dict]:
    """Clearance limits violated (by more than :data:`GEOMETRY_TOL`) at the clearance sample
    configurations themselves (rows left out by :data:`PLANE_BAND`): per spring and distance
    key the worst, ``{"spring": s_idx, "key", "distance", "q"}``."""
    pr = res.problem
    out = []
    cm = None
    for s_idx, (rec, s) in enumerate(zip(pr.springs, res.spring_objects(level))):
        sp = rec["spec"]
        if sp.clearance is None or not rec["free_points"] or (level and not _adjusts_points(sp)):
            continue
        cm = cm or load_collision(pr.robot)
        Q = clearance_samples(pr.index.region, s_idx, (pr.geometry_state.get("samples") or {}).get(s_idx))
        for g, (v, k) in screened_minima(pr.robot, cm, s.from_link, s.link, s.point_prev, s.point, sp.radius,
                                         Q).items():
            if v < sp.clearance - GEOMETRY_TOL:
                out.append({"spring": s_idx, "key": g, "distance": v, "q": Q[k].tolist()})
    return out


def foot_violations(res) -> list[tuple[str, int, float]]:
    """Bracket feet outside their link's hull (by more than :data:`GEOMETRY_TOL`; a guard, the
    faces are rows): ``(first variable name, link, distance outside in m)``."""
    xs = res.variables
    cm = None
    out = []
    for names, link in res.problem.feet:
        cm = cm or load_collision(res.problem.robot)
        h = cm.hulls[link]
        y = np.array([xs[nm] for nm in names])
        worst = float(np.max(h.A @ y + h.b))
        if worst > GEOMETRY_TOL:
            out.append((names[0], link, worst))
    return out


def geometry_violations(res, full: bool = True) -> list[tuple[int, list | None]]:
    """``(spring index, configuration)`` for every free-point spring whose min_length or
    clearance is not met over the region (by more than :data:`GEOMETRY_TOL`), at every payload
    level: each violated distance's worst configuration (found by :func:`spring_check`), and
    ``(spring index, None)`` where a clearance sample itself is violated (its row joins when
    the planes are refreshed).  ``full = False``: the exchange step's quicker search
    (:func:`geometry_checks`)."""
    out: list[tuple[int, list | None]] = []
    for lev in _levels(res):
        for s_idx, (rec, chk) in enumerate(zip(res.problem.springs, geometry_checks(res, lev, full=full))):
            sp = rec["spec"]
            if not rec["free_points"] or (lev and not _adjusts_points(sp)):
                continue
            if sp.min_length is not None and chk["min_length"] < sp.min_length - GEOMETRY_TOL:
                out.append((s_idx, chk["q_at_min_length"]))
            if sp.clearance is not None:
                bad = [(s_idx, v["q"]) for v in chk.get("links", {}).values()
                       if v["distance"] < sp.clearance - GEOMETRY_TOL]
                if bad:   # and the worst violated search points of each distance: fewer rounds
                    s = res.spring_objects(lev)[s_idx]
                    Q = sobol(np.asarray(res.problem.index.region, float), SEARCH_POINTS, seed=12345)
                    bad += [(s_idx, Q[k].tolist()) for k in violated_rows(
                        res.problem.robot, load_collision(res.problem.robot), s.from_link, s.link, s.point_prev,
                        s.point, sp.radius, sp.clearance - GEOMETRY_TOL, Q)]
                out += bad
        out += [(v["spring"], None) for v in sample_violations(res, lev)]
    return out + [(-1, None) for _ in foot_violations(res)]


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


def _violation(sp, rec: dict, level: int, mass, limit: str, value: float, required: float, *,
               link: int | None = None, link_name: str | None = None, what: str = "spring",
               q=None, hint: str) -> dict:
    by = abs(value - required)
    return {"spring": sp.name, "from": rec["from"], "to": rec["to"], "level": level + 1, "mass": mass,
            "limit": limit, "what": what, "link": link, "link_name": link_name, "value": value,
            "required": required, "by": by, "q": q, "hint": hint}


def _clearance_violations(sp, rec: dict, chk: dict, lev: int, mass, cm: CollisionModel) -> list[dict]:
    """The clearance distances of one spring's check that are below the limit."""
    out = []
    i, j = rec["from"], rec["to"]
    for g, v in sorted(chk.get("links", {}).items()):
        if sp.clearance is None or v["distance"] >= sp.clearance - GEOMETRY_TOL:
            continue
        link = _key_link(g, i, j)
        what = "spring" if g >= 0 else ("from point" if g == -1 else "to point")
        out.append(_violation(
            sp, rec, lev, mass, "clearance", v["distance"], sp.clearance, link=link,
            link_name=cm.hulls[link].name, what=what, q=v["q"],
            hint=f"it needs {sp.clearance - v['distance']:.4g} m more room from link {link} "
                 f"({cm.hulls[link].name}): move or shrink the attachment boxes away from it, or lower "
                 f"clearance to {max(v['distance'], 0.0):.4g} m"))
    return out


def _spring_level_violations(res, s_idx: int, lev: int, chk: dict, spring: dict, cm) -> list[dict]:
    """Every limit of one designed spring at one payload level that the checks find violated."""
    rec = res.problem.springs[s_idx]
    sp = rec["spec"]
    pl = res.problem.payload
    mass = pl["levels"][lev] if pl else None
    out = []
    if sp.min_length is not None and chk["min_length"] < sp.min_length - GEOMETRY_TOL:
        out.append(_violation(sp, rec, lev, mass, "min_length", chk["min_length"], sp.min_length,
                              q=chk["q_at_min_length"], what="length",
                              hint="widen the attachment boxes apart or lower min_length to "
                                   f"{chk['min_length']:.4g} m"))
    out += _clearance_violations(sp, rec, chk, lev, mass, cm)
    for end, link in (("from", rec["from"]), ("to", rec["to"])):
        off = chk.get(f"offset_{end}")
        if sp.max_offset is not None and off is not None and off > sp.max_offset + GEOMETRY_TOL:
            out.append(_violation(sp, rec, lev, mass, "max_offset", off, sp.max_offset, link=link,
                                  link_name=cm.hulls[link].name, what=f"{end} point",
                                  hint=f"a bracket of {off:.4g} m: raise max_offset or move the {end} box"))
    for lim, key, unit in (("max_force", "force", "N"), ("max_length", "length", "m")):
        viol = spring.get(f"{key}_violation", 0.0)
        bound = spring.get(f"limit_{key}")
        if bound and viol > 1e-6 * bound:
            out.append(_violation(sp, rec, lev, mass, lim, bound + viol, bound, what=key,
                                  q=spring.get("q_at_max_length"),
                                  hint=f"raise {lim} to {bound + viol:.4g} {unit} or lower the stiffness bound"))
    return out


def limits_verdict(res) -> dict | None:
    """Whether every limit of the designed springs holds — min_length, max_offset, clearance,
    max_force, max_length — at every payload level, by the final checks (numerical:
    :func:`spring_check` over the region, and the clearance samples themselves), and, when not,
    each violated limit: spring, level, link, value, required value, by how much, where, and
    what it would take.  None for a design without springs."""
    pr = res.problem
    if not pr.springs:
        return None
    cm = load_collision(pr.robot) if any(rec["spec"].geometric for rec in pr.springs) else None
    out: list[dict] = []
    margins = []
    for lev in _levels(res):
        for s_idx, (rec, chk, spring) in enumerate(zip(pr.springs, geometry_checks(res, lev), res.springs(lev))):
            sp = rec["spec"]
            if lev and not sp.adjust:      # the same spring at every level
                continue
            out += _spring_level_violations(res, s_idx, lev, chk, spring, cm)
            if sp.clearance is not None:
                margins += [v["distance"] - sp.clearance for v in chk.get("links", {}).values()]
        for v in sample_violations(res, lev):
            rec = pr.springs[v["spring"]]
            sp, link = rec["spec"], _key_link(v["key"], rec["from"], rec["to"])
            mass = pr.payload["levels"][lev] if pr.payload else None
            out.append(_violation(sp, rec, lev, mass, "clearance", v["distance"], sp.clearance, link=link,
                                  link_name=cm.hulls[link].name if cm else None, q=v["q"],
                                  what="at a clearance sample", hint="a bug: the sampled rows should hold"))
    ok = not out
    if ok and any(rec["spec"].geometric or rec["spec"].min_length is not None for rec in pr.springs):
        verdict = "buildable: every spring limit holds at every level (numerical check over the region)"
    elif ok:
        verdict = "every spring limit holds (no geometry limits given: min_length, max_offset, clearance)"
    else:
        w = max(out, key=lambda v: v["by"] / max(abs(v["required"]), 1e-9))
        where = f" from link {w['link']} ({w['link_name']})" if w["link"] is not None else ""
        lvl = f" at level {w['level']} ({w['mass']:g} kg)" if w["mass"] is not None else ""
        verdict = (f"NOT buildable: {len(out)} limit(s) violated; worst: spring {w['spring']} {w['what']} "
                   f"{w['limit']}{where}{lvl}: {w['value']:.4g} against {w['required']:.4g} "
                   f"(by {w['by']:.4g}); {w['hint']}")
    return {"all_hold": ok, "verdict": verdict, "violations": out,
            "smallest_clearance_margin": min(margins) if margins else None,
            "exchange": dict(res.exchange),
            "method": "numerical: Sobol search over the region polished locally, and the clearance samples "
                      "(not a certificate)"}
