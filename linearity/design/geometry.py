"""Geometry limits of designed springs: ``min_length``, ``max_offset``, ``clearance``/``radius``.

The links' collision geometry (:mod:`linearity.model.collision`): one convex hull per link for
the clearances (conservative: the hull contains the link), the collision mesh itself for the
brackets.

* ``max_offset``: each free attachment point ``a`` (in ``B_i``) gets a bracket foot ``y``
  (three variables ``<spring>.from.foot.x`` …) on the link's collision-mesh triangle nearest to
  the linearisation point (in its plane, inside its edges: linear rows) with
  ``|a − y|² ≤ max_offset²``; the exchange step moves the foot to the nearest triangle of the
  design found.  The check measures the distance to the mesh surface itself (0 inside).
* ``clearance`` (numerical): at sample configurations (a seeded Sobol set over the whole region,
  plus the worst configurations added by the exchange step) the spring capsule keeps
  ``clearance`` from every link: the whole segment ``A(q)D(q)`` from every other link's hull,
  and from its own two links all but the bracket stretch, the ``max_offset`` next to each
  anchor, measured along the segment (:func:`key_segment`).  Rows: both ends of the measured
  part on the far side of the separating plane computed with ``coal`` at the current design,
  ``m·(X(q) − p) ≥ c + r`` (``p`` the witness on the hull, ``m`` the unit normal towards the
  spring): each row is sufficient at its sample, and linear in the points (the fraction along
  the segment frozen at the linearisation point).  Springs keep ``clearance`` from each other
  the same way (:func:`add_pair_rows`: the plane through the middle of the two segments'
  closest points).  The planes are refreshed at each exchange round (sequential linearisation).
* ``min_length``: ``l(q)² ≥ L²`` at the spring's sample grid (nonlinear, as for max_length),
  plus the exchange's worst configurations; fixed points are checked once over the region.

:func:`spring_check` and :func:`pair_check` search the region for the shortest length and the
smallest distances: the exchange step's quick search (:data:`SEARCH_POINTS` Sobol points, one
polish) and the final check (:data:`FINAL_POINTS` Sobol points plus the region's corners, each
distance polished from its :data:`POLISH_STARTS` worst).  Coal is screened by a bound from the
hull's faces (:func:`~linearity.model.collision.segment_lower_bound`): it is called only where
the bound does not already show a distance larger than the smallest found, which gives the
same minima; spring-to-spring distances are exact closed forms.  The rows ask
:data:`ROW_MARGIN` beyond the limit; :func:`limits_verdict` says whether every limit holds at
the end by the final check, which does not by how much, and the smallest margin and where.
"""
from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from ..model.collision import CollisionModel, load_collision, point_distance, segment_distance, segment_lower_bound
from .constraints import Constraint
from .loads import joint_load_violations
from .realised import realise_springs

#: Sobol sample configurations (whole region) where the clearance rows are imposed
CLEARANCE_SAMPLES = 128
#: planes farther than this beyond the limit (m) at the linearisation point are left out
PLANE_BAND = 0.3
#: the clearance rows ask this much (m) more than the limit, so that the region between the
#: samples keeps the limit too (the checks use the limit itself)
ROW_MARGIN = 5e-4
#: configurations of the exchange step's quick search in :func:`spring_check`
SEARCH_POINTS = 1024
#: configurations (Sobol, plus the region's corners) of the final check in :func:`spring_check`
FINAL_POINTS = 16384
#: the final check polishes each distance from this many of its worst search points
POLISH_STARTS = 4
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


def _numeric(p) -> np.ndarray:
    return np.array([float(v) for v in p])


def other_links(cm: CollisionModel, i: int, j: int) -> list[int]:
    """Links whose geometry a spring from link ``i`` to ``j`` must keep clear of."""
    return [h.link for h in cm.hulls if h.link not in (i, j)]


def add_offset_limit(b, sp, end: str, point: list, link: int, cm: CollisionModel, start) -> None:
    """``max_offset`` for one attachment point: a fixed point is checked against the link's
    collision surface; a free one gets a bracket foot ``y`` with ``|a − y| ≤ max_offset``, on
    the link's hull (convex: the foot slides freely), or, once the check has found the point
    farther than ``max_offset`` from the mesh surface itself (a concave pocket of the mesh; the
    exchange state's ``mesh_feet``), on the surface triangle nearest to the linearisation point
    ``start`` (in its plane and inside its edges: linear rows, re-chosen every round)."""
    from .._util.errors import InfeasibleDesignError
    from ..model.collision import closest_on_triangles, nearest_triangle, surface_distance
    hull = cm.hulls[link]
    if all(isinstance(v, float) for v in point):
        off = surface_distance(hull, _numeric(point))
        if off > sp.max_offset + 1e-9:
            raise InfeasibleDesignError(
                f"{sp.label}: its fixed point on link {link} ({hull.name}) lies {off:.4g} m from the link's "
                f"collision geometry, beyond max_offset = {sp.max_offset:g} m; move the point or raise max_offset")
        return
    p0 = np.asarray(start, float)
    on_mesh = f"{sp.name}.{end}" in (getattr(b, "geometry", {}).get("mesh_feet") or ())
    tri = nearest_triangle(hull, p0) if on_mesh else None
    hint = f"raise {sp.key}.max_offset or move the {end} attachment box nearer the link"
    if tri is None:
        d0, w, _ = point_distance(hull, (np.eye(3), np.zeros(3)), p0)
        A_f, b_f, y0, eq = hull.A, hull.b, (p0 if d0 <= 0 else w), None
    else:
        n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
        n = n / max(np.linalg.norm(n), 1e-300)
        rows = []
        for k in range(3):
            vi, vj, vk = tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]
            e = np.cross(n, vj - vi)
            e = -e if e @ (vk - vi) > 0 else e
            e = e / max(np.linalg.norm(e), 1e-300)
            rows.append((e, -float(e @ vi)))
        A_f, b_f = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
        y0, eq = closest_on_triangles(p0, tri, np.array([[0, 1, 2]]))[0][0], (n, -float(n @ tri[0]))
    y = [b.var(f"{sp.name}.{end}.foot.{'xyz'[k]}", -np.inf, np.inf, y0[k], "foot") for k in range(3)]
    b.feet.append(([f"{sp.name}.{end}.foot.{'xyz'[k]}" for k in range(3)], link))
    yv = ca.vertcat(*y)
    faces = ca.mtimes(ca.DM(A_f), yv) + ca.DM(b_f)   # every face or edge: one product
    what = "face" if tri is None else "surface triangle edge"
    for r in range(len(b_f)):
        b.add(faces[r], Constraint(f"spring {sp.name} bracket foot on link {link} ({hull.name}), {what} {r + 1}",
                                   -np.inf, 0.0, hint, kind="geometry"))
    if eq is not None:
        b.add(ca.dot(ca.DM(eq[0]), yv) + eq[1], Constraint(
            f"spring {sp.name} bracket foot on link {link} ({hull.name}), surface triangle plane", 0.0, 0.0, hint,
            kind="geometry"))
    v = [point[k] - y[k] for k in range(3)]
    b.add(v[0] * v[0] + v[1] * v[1] + v[2] * v[2], Constraint(
        f"spring {sp.name} {end} point within max_offset = {sp.max_offset:g} m of link {link} ({hull.name})",
        -np.inf, sp.max_offset ** 2, hint, kind="geometry"))


#: sets of at least this many configurations keep their poses on the collision model (the
#: region searches of every spring and pair run over the same set)
POSE_CACHE_ROWS = 64
#: sets whose poses are kept (the most recent)
POSE_CACHE_SIZE = 6


def poses(robot, cm: CollisionModel, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every link's pose at every row of ``Q``: ``R`` (N+1, S, 3, 3) and ``p`` (N+1, S, 3), base
    frame.  A large set (:data:`POSE_CACHE_ROWS`) is kept on ``cm`` (read-only arrays)."""
    Q = np.asarray(Q, float).reshape(-1, robot.n)
    if len(Q) < POSE_CACHE_ROWS:
        return _poses(robot, cm, Q)
    store = cm.__dict__.setdefault("_poses", {})
    key = (id(robot.model), Q.shape, np.ascontiguousarray(Q).tobytes())
    if key not in store:
        R, p = _poses(robot, cm, Q)
        R.flags.writeable = p.flags.writeable = False
        while len(store) >= POSE_CACHE_SIZE:
            store.pop(next(iter(store)))
        store[key] = (R, p)
    return store[key]


def _poses(robot, cm: CollisionModel, Q: np.ndarray, links=None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`poses`, computed; ``links``: only those links' rows are filled (the others are
    left undefined: for a caller that reads no other, as the local polish of one distance)."""
    if links is None:
        n = robot.model.njoints
        R, p = np.empty((n, len(Q), 3, 3)), np.empty((n, len(Q), 3))
        for s, q in enumerate(Q):
            for k, (Rk, pk) in enumerate(cm.placements(robot, q)):
                R[k, s], p[k, s] = Rk, pk
        return R, p
    import pinocchio as pin
    model = robot.model
    data = cm.__dict__.get("_pose_data")
    if data is None or cm.__dict__.get("_pose_model") is not model:
        data = model.createData()
        cm.__dict__["_pose_data"], cm.__dict__["_pose_model"] = data, model
    R, p = np.empty((model.njoints, len(Q), 3, 3)), np.empty((model.njoints, len(Q), 3))
    ks = sorted(set(links))
    for s, q in enumerate(Q):
        pin.forwardKinematics(model, data, np.asarray(q, float))
        for k in ks:
            M = data.oMi[k]
            R[k, s], p[k, s] = M.rotation, M.translation
    return R, p


def _world_many(R: np.ndarray, p: np.ndarray, point) -> np.ndarray:
    """A point of a link (numbers, in ``B_link``) at the poses ``R`` (S, 3, 3), ``p`` (S, 3)."""
    return np.einsum("sij,j->si", R, _numeric(point)) + p


def bracket_stretch(sp) -> float:
    """The stretch (m) of a spring next to each anchor that is its bracket, left out of the
    clearance to its own link: ``max_offset`` (0 without one: the whole spring keeps clear)."""
    return float(sp.max_offset or 0.0)


def key_segment(g: int, A: np.ndarray, D: np.ndarray, trim: float) -> tuple[np.ndarray, np.ndarray]:
    """The part of the spring segment ``A``→``D`` (base frame, (S, 3) or (3,)) that distance key
    ``g`` measures: the whole segment against another link (``g ≥ 0``); against its own link j
    (``g = −1``) all but the last ``trim`` m (the to bracket); against its own link i (``g = −2``)
    all but the first ``trim`` m (the from bracket), measured along the segment; a spring
    shorter than ``trim`` leaves its other anchor point."""
    if g >= 0:
        return A, D
    v = D - A
    L = np.linalg.norm(v, axis=-1, keepdims=True)
    t = np.minimum(trim / np.maximum(L, 1e-15), 1.0)
    return (A, A + (1.0 - t) * v) if g == -1 else (A + t * v, D)


def _clearance_tests(cm: CollisionModel, i: int, j: int) -> list[int]:
    """The distance keys of a spring's clearance limits: every other link (the whole segment),
    and its own links j (``-1``) and i (``-2``) beyond the brackets (:func:`key_segment`)."""
    return other_links(cm, i, j) + [-1, -2]


def _row_terms(alpha: float, Ri, ti, Rj, tj, m, p) -> tuple[np.ndarray, np.ndarray, float]:
    """``m·(X − p)`` for ``X = (1 − α) A + α D`` (A = Ri a + ti, D = Rj d + tj) as
    ``ca·a + cd·d + c0``."""
    return (1 - alpha) * (Ri.T @ m), alpha * (Rj.T @ m), float(m @ ((1 - alpha) * ti + alpha * tj - p))


def add_clearance_rows(b, sp, rec: dict, a0: np.ndarray, d0: np.ndarray, Q: np.ndarray,
                       cm: CollisionModel, band: np.ndarray | None = None) -> int:
    """Linearised clearance rows at the configurations ``Q``, planes computed with coal at the
    points ``a0``/``d0``; returns the number of rows.  Per distance key, both ends ``X``, ``Y`` of
    the measured part (:func:`key_segment`, the fraction along the segment frozen at the
    linearisation point) keep ``clearance + radius`` beyond the plane.  Planes farther than
    ``band`` (m, per row of Q; default :data:`PLANE_BAND`) beyond the limit are left out; the
    face bound (:func:`~linearity.model.collision.segment_lower_bound`) skips coal where it
    shows that."""
    i, j = rec["from"], rec["to"]
    R, t = poses(b.robot, cm, Q)
    A0, D0 = _world_many(R[i], t[i], a0), _world_many(R[j], t[j], d0)
    L0 = np.maximum(np.linalg.norm(D0 - A0, axis=1), 1e-15)
    trim = bracket_stretch(sp)
    band = np.full(len(Q), PLANE_BAND) if band is None else np.asarray(band, float)
    need = sp.clearance + sp.radius
    items = []
    for g in _clearance_tests(cm, i, j):
        h = _key_link(g, i, j)
        X, Y = key_segment(g, A0, D0, trim)
        lb = segment_lower_bound(cm.hulls[h], R[h], t[h], X, Y)
        tt = np.minimum(trim / L0, 1.0)
        what = "spring" if g >= 0 else ("spring beyond its brackets")
        for s in np.nonzero(lb <= need + band + 1e-9)[0]:
            dist, p, m = segment_distance(cm.hulls[h], (R[h][s], t[h][s]), X[s], Y[s], 0.0)
            if dist > need + band[s] or not np.any(m):
                continue
            ends = (0.0, 1.0) if g >= 0 else ((0.0, 1.0 - tt[s]) if g == -1 else (tt[s], 1.0))
            for alpha in ends:
                items.append((*_row_terms(alpha, R[i][s], t[i][s], R[j][s], t[j][s], m, p), need + ROW_MARGIN,
                              f"spring {sp.name} {what} clearance ≥ {sp.clearance:g} m from link {h} "
                              f"({cm.hulls[h].name}) at geometry sample {s + 1}"))
    return add_point_rows(b, [rec["a"], rec["d"]], [(it[:2], it[2], it[3], it[4]) for it in items],
                          f"lower {sp.key}.clearance or widen the attachment boxes")


def add_point_rows(b, points: list, items: list, hint: str) -> int:
    """Rows ``Σ_k c_k·points[k] + c0 ≥ need`` (``items``: ``(coefficients per point, c0, need,
    name)``; points: lists of numbers or SX); rows that depend on no variable are left out."""
    if not items:
        return 0
    x = ca.vertcat(*[ca.SX(v) if isinstance(v, float) else v for pt in points for v in pt])
    C = np.array([np.concatenate(it[0]) for it in items])
    expr = ca.mtimes(ca.DM(C), x) + ca.DM([it[1] for it in items])
    count = 0
    for k, (_, _, need, name) in enumerate(items):
        if expr[k].is_constant():
            continue
        b.add(expr[k], Constraint(name, need, np.inf, hint, kind="geometry"))
        count += 1
    return count


def add_min_length_rows(b, sp, rec: dict, Q: np.ndarray) -> None:
    """``l(q)² ≥ min_length²`` at the configurations ``Q`` (free points)."""
    from ..model.springs import relative_transform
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
               only: int | None = None, trim: float = 0.0) -> dict[int, np.ndarray]:
    """Per link g ≠ i, j: the spring capsule's distance (m) to g's hull at each row of Q; and
    under keys ``-1``/``-2`` the capsule's distance to its own link j/i beyond the bracket
    stretch ``trim`` (m) next to that link's anchor (:func:`key_segment`; ``only``: that key)."""
    keys = other_links(cm, i, j) + [-1, -2] if only is None else [only]
    if only is None or len(Q) >= POSE_CACHE_ROWS:
        R, t = poses(robot, cm, Q)
    else:   # one distance (the local polish): the three links it reads
        R, t = _poses(robot, cm, np.asarray(Q, float).reshape(-1, robot.n), (i, j, _key_link(only, i, j)))
    A, D = _world_many(R[i], t[i], a), _world_many(R[j], t[j], d)
    out: dict[int, np.ndarray] = {}
    for g in keys:
        h = _key_link(g, i, j)
        X, Y = key_segment(g, A, D, trim)
        out[g] = np.array([segment_distance(cm.hulls[h], (R[h][s], t[h][s]), X[s], Y[s], radius)[0]
                           for s in range(len(Q))])
    return out


def _polish(fun, q0: np.ndarray, region: np.ndarray, tight: bool = False) -> tuple[float, np.ndarray]:
    """Bounded local minimisation of a (non-smooth) distance from ``q0`` (Powell; ``tight``:
    to 1e-7 rad, for the final check's distances near their limit)."""
    from scipy.optimize import minimize
    r = minimize(lambda q: float(fun(np.atleast_2d(q))[0]), q0, method="Powell",
                 bounds=[tuple(b) for b in region],
                 options={"maxfev": 3000, "xtol": 1e-7, "ftol": 1e-12} if tight else {"maxfev": 300, "xtol": 1e-4})
    return (float(r.fun), np.asarray(r.x)) if r.fun < fun(q0[None])[0] else (float(fun(q0[None])[0]), q0)


def _key_link(key: int, i: int, j: int) -> int:
    """The link whose hull a distance key measures against (``-1``: link j, ``-2``: link i)."""
    return key if key >= 0 else (j if key == -1 else i)


def screened_nearest(robot, cm: CollisionModel, i: int, j: int, a, d, radius: float, Q: np.ndarray,
                     k: int = 1, trim: float = 0.0, keys: list[int] | None = None
                     ) -> dict[int, list[tuple[float, int]]]:
    """Per distance key of :func:`_distances` (``keys``: only those): the ``k`` smallest
    distances (m) over the rows of ``Q`` with their rows, ascending, equal to those of coal's
    distances at every row: the face bound
    (:func:`~linearity.model.collision.segment_lower_bound`) orders the rows, and coal is called
    until the bound passes the k-th smallest distance found."""
    R, t = poses(robot, cm, Q)
    A, D = _world_many(R[i], t[i], a), _world_many(R[j], t[j], d)
    out: dict[int, list[tuple[float, int]]] = {}
    for g in (other_links(cm, i, j) + [-1, -2] if keys is None else keys):
        h = _key_link(g, i, j)
        X, Y = key_segment(g, A, D, trim)
        rad = radius
        lb = segment_lower_bound(cm.hulls[h], R[h], t[h], X, Y, rad)
        best: list[tuple[float, int]] = []
        for s in np.argsort(lb):
            if len(best) >= k and lb[s] > best[k - 1][0] + 1e-9:
                break
            best = sorted(best + [(segment_distance(cm.hulls[h], (R[h][s], t[h][s]), X[s], Y[s], rad)[0],
                                   int(s))])[:k]
        out[g] = [(float(v), s) for v, s in best]
    return out


def screened_minima(robot, cm: CollisionModel, i: int, j: int, a, d, radius: float, Q: np.ndarray,
                    trim: float = 0.0) -> dict[int, tuple[float, int]]:
    """Per distance key of :func:`_distances`: the smallest distance (m) over the rows of ``Q``
    and its row (:func:`screened_nearest`)."""
    return {g: v[0] for g, v in screened_nearest(robot, cm, i, j, a, d, radius, Q, trim=trim).items()}


def violated_rows(robot, cm: CollisionModel, i: int, j: int, a, d, radius: float, need: float,
                  Q: np.ndarray, most: int = 4, trim: float = 0.0) -> list[int]:
    """Rows of ``Q`` where some distance key is below ``need`` (m): per key the ``most`` worst
    (coal where the face bound does not already show the distance is enough)."""
    R, t = poses(robot, cm, Q)
    A, D = _world_many(R[i], t[i], a), _world_many(R[j], t[j], d)
    rows: set[int] = set()
    for g in other_links(cm, i, j) + [-1, -2]:
        h = _key_link(g, i, j)
        X, Y = key_segment(g, A, D, trim)
        rad = radius
        lb = segment_lower_bound(cm.hulls[h], R[h], t[h], X, Y, rad)
        cand = np.nonzero(lb < need)[0]
        vals = [(segment_distance(cm.hulls[h], (R[h][s], t[h][s]), X[s], Y[s], rad)[0], int(s)) for s in cand]
        rows |= {s for v, s in sorted(vals)[:most] if v < need}
    return sorted(rows)


def search_set(region: np.ndarray, points: int, final: bool = False) -> np.ndarray:
    """The configurations of a region search: ``points`` seeded Sobol points, and for the final
    check (``final``) the region's ``2^n`` corners too."""
    Q = sobol(region, points, seed=12345)
    if not final:
        return Q
    region = np.asarray(region, float)
    n = len(region)
    corners = np.array([[region[k, (c >> k) & 1] for k in range(n)] for c in range(2 ** n)]) if n <= 10 else \
        np.empty((0, n))
    return np.vstack([Q, corners])


def _memo(cm: CollisionModel, key: tuple, compute) -> Any:
    """``compute()``, kept on the collision model under ``key`` (the check's every input, by
    value): the same search of the same spring, as in the re-solve with catalogue rates (the
    points and the region unchanged), is not repeated; a copy is returned, so that callers may
    edit it."""
    import copy
    store = cm.__dict__.setdefault("_checks", {})
    if key not in store:
        store[key] = compute()
    return copy.deepcopy(store[key])


def _region_key(region: np.ndarray) -> bytes:
    return np.ascontiguousarray(region, float).tobytes()


def spring_check(robot, cm: CollisionModel, sp, i: int, j: int, a, d, region: np.ndarray,
                 points: int = SEARCH_POINTS, polish_margin: float | None = None,
                 final: bool = False) -> dict[str, Any]:
    """Smallest distances of one spring over ``region``: to each other link (capsule of
    ``sp.radius``), to its own two links beyond the brackets (:func:`key_segment`), the offsets
    of its points from their own links, and the worst clearance found (with its configuration).
    Numerical: Sobol points (:func:`screened_nearest`), then a local polish of the worst of each
    (with ``polish_margin``, m: only of those within that of the clearance, as in the exchange
    step); ``final``: :data:`FINAL_POINTS` points plus the corners, each distance polished from
    its :data:`POLISH_STARTS` worst points.  Kept on ``cm`` by its inputs (:func:`_memo`)."""
    a, d = _numeric(a), _numeric(d)
    key = ("spring", id(robot.model), i, j, a.tobytes(), d.tobytes(), float(sp.radius), sp.clearance,
           bracket_stretch(sp), _region_key(region), points, polish_margin, final, FINAL_POINTS, POLISH_STARTS)
    return _memo(cm, key, lambda: _spring_check(robot, cm, sp, i, j, a, d, region, points, polish_margin, final))


def _spring_check(robot, cm: CollisionModel, sp, i: int, j: int, a: np.ndarray, d: np.ndarray,
                  region: np.ndarray, points: int, polish_margin: float | None, final: bool) -> dict[str, Any]:
    """:func:`spring_check`, computed."""
    if final:
        points = max(points, FINAL_POINTS)
    Q = search_set(region, points, final)
    trim = bracket_stretch(sp)
    links: dict[int, dict] = {}
    for g, best in screened_nearest(robot, cm, i, j, a, d, sp.radius, Q, k=POLISH_STARTS if final else 1,
                                    trim=trim).items():
        v0, k = best[0]
        if polish_margin is not None and v0 > (sp.clearance or 0.0) + polish_margin:
            links[g] = {"distance": v0, "q": Q[k].tolist()}
            continue

        def fun(qq, g=g):
            return _distances(robot, cm, i, j, a, d, sp.radius, qq, only=g, trim=trim)[g]
        tight = final and v0 < (sp.clearance or 0.0) + EXCHANGE_POLISH_MARGIN
        val, q = min((_polish(fun, Q[kk], region, tight) for _, kk in best), key=lambda r: r[0])
        links[g] = {"distance": val, "q": q.tolist()}
    lim = sp.clearance
    worst_g = min(links, key=lambda g: links[g]["distance"])
    viol = {g: lim - v["distance"] for g, v in links.items()} if lim is not None else {}
    vg = max(viol, key=lambda g: viol[g]) if viol else worst_g
    name = {g: cm.hulls[g].name for g in links if g >= 0} | {
        -1: f"{cm.hulls[j].name} (own link, beyond the bracket)",
        -2: f"{cm.hulls[i].name} (own link, beyond the bracket)"}
    return {"links": {g: {**v, "name": name[g]} for g, v in links.items()},
            "offset_from": bracket_length(cm.hulls[i], a),
            "offset_to": bracket_length(cm.hulls[j], d),
            "clearance_violation": max(viol.values()) if viol else 0.0,
            "clearance_worst": links[vg]["distance"], "clearance_link": _key_link(vg, i, j),
            "clearance_q": links[vg]["q"]}


def bracket_length(hull, point) -> float:
    """Distance (m) from an attachment point (in ``B_link``) to its link's collision surface
    (the mesh, not its hull; 0 inside the solid)."""
    from ..model.collision import surface_distance
    return surface_distance(hull, _numeric(point))


def _adjusts_points(sp) -> bool:
    return sp.adjust in ("from", "to")


def _levels(res) -> range:
    pr = res.problem
    return range(len(pr.level_sigma) if pr.adjusted else 1)


def geometry_checks(res, level: int = 0, full: bool = True) -> list[dict]:
    """:func:`spring_check` of every designed spring of a design result at payload level
    ``level`` (0-based) that has geometry limits, plus its shortest length; cached on the
    result.  ``full = False``: polish only the distances near their limit (the exchange step,
    which reads only the springs with free points: a spring with fixed points is not searched,
    its item says so)."""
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
        if not full and not rec["free_points"]:    # geometry_violations skips it: nothing to search
            out.append({"not_searched": "fixed points (the exchange step moves only free points)"})
            continue
        lmin, qmin = length_min(pr.robot, s.from_link, s.link, s.point_prev, s.point, region)
        item: dict[str, Any] = {"min_length": lmin, "q_at_min_length": qmin.tolist()}
        if sp.geometric:
            cm = load_collision(pr.robot)
            item |= spring_check(pr.robot, cm, sp, s.from_link, s.link, s.point_prev, s.point, region,
                                 polish_margin=None if full else EXCHANGE_POLISH_MARGIN, final=full)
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
                                         Q, trim=bracket_stretch(sp)).items():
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


def _bracket_violations(res, rec: dict, chk: dict, lev: int) -> list[tuple[str, None]]:
    """``("foot:<spring>.<end>", None)`` for each free point of a spring farther than
    ``max_offset`` from its link's mesh surface at level ``lev``: its foot moves to the mesh."""
    sp = rec["spec"]
    if sp.max_offset is None:
        return []
    name = sp.name if not lev or not _adjusts_points(sp) else f"{sp.name}@{lev + 1}"
    pts = rec["levels"][lev][1:] if rec.get("levels") else (rec["a"], rec["d"])
    out: list[tuple[str, None]] = []
    for end, pt in zip(("from", "to"), pts):
        if not all(isinstance(v, float) for v in pt) and chk.get(f"offset_{end}", 0.0) > sp.max_offset + GEOMETRY_TOL:
            out.append((f"foot:{name}.{end}", None))
    return out


def geometry_violations(res, full: bool = True) -> list[tuple[int | str, list | None]]:
    """``(spring index, configuration)`` for every free-point spring whose min_length or
    clearance is not met over the region (by more than :data:`GEOMETRY_TOL`), at every payload
    level: each violated distance's worst configuration (found by :func:`spring_check`), and
    ``(spring index, None)`` where a clearance sample itself is violated (its row joins when
    the planes are refreshed).  ``full = False``: the exchange step's quicker search
    (:func:`geometry_checks`)."""
    out: list[tuple[int | str, list | None]] = []
    for lev in _levels(res):
        for s_idx, (rec, chk) in enumerate(zip(res.problem.springs, geometry_checks(res, lev, full=full))):
            sp = rec["spec"]
            if not rec["free_points"] or (lev and not _adjusts_points(sp)):
                continue
            if sp.min_length is not None and chk["min_length"] < sp.min_length - GEOMETRY_TOL:
                out.append((s_idx, chk["q_at_min_length"]))
            out += _bracket_violations(res, rec, chk, lev)
            if sp.clearance is not None:
                bad = [(s_idx, v["q"]) for v in chk.get("links", {}).values()
                       if v["distance"] < sp.clearance - GEOMETRY_TOL]
                if bad:   # and the worst violated search points of each distance: fewer rounds
                    s = res.spring_objects(lev)[s_idx]
                    Q = sobol(np.asarray(res.problem.index.region, float), SEARCH_POINTS, seed=12345)
                    bad += [(s_idx, Q[k].tolist()) for k in violated_rows(
                        res.problem.robot, load_collision(res.problem.robot), s.from_link, s.link, s.point_prev,
                        s.point, sp.radius, sp.clearance - GEOMETRY_TOL, Q, trim=bracket_stretch(sp))]
                out += bad
        out += [(v["spring"], None) for v in sample_violations(res, lev)]
        out += pair_violations(res, lev, full)
    return out + [(-1, None) for _ in foot_violations(res)]


def spec_sheets(res) -> list[dict]:
    """The spec sheet of every designed spring: rate ``k`` (N/m), largest force (N), shortest
    and longest length and travel (m) over the region, the points (m, own link frames), and,
    for springs with geometry limits, the bracket lengths (m) and the smallest distance (m) of
    the capsule of ``radius`` to each other link and to its own two links beyond the brackets
    (``own_link_from``, ``own_link_to``), each with a configuration where it occurs.  Numerical
    searches (:func:`spring_check`)."""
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
            sheet["own_link_to"] = chk["links"][-1]["distance"]
            sheet["own_link_from"] = chk["links"][-2]["distance"]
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


def _pair_level_violations(res, lev: int) -> tuple[list[dict], list[tuple]]:
    """The springs' mutual clearance at one payload level: violations and margins."""
    pr = res.problem
    out, margins = [], []
    mass = pr.payload["levels"][lev] if pr.payload else None
    for item in pair_checks(res, lev):
        s1, s2 = item["springs"]
        sp1, sp2 = pr.springs[s1]["spec"], pr.springs[s2]["spec"]
        if lev and not (_adjusts_points(sp1) or _adjusts_points(sp2) or sp1.adjust or sp2.adjust):
            continue
        margins.append((item["distance"] - item["clearance"], sp1.name, f"spring {sp2.name}", lev, item["q"]))
        if item["distance"] < item["clearance"] - GEOMETRY_TOL:
            out.append(_violation(sp1, pr.springs[s1], lev, mass, "clearance", item["distance"], item["clearance"],
                                  what=f"spring to spring {sp2.name}", q=item["q"],
                                  hint=f"it needs {item['clearance'] - item['distance']:.4g} m more room from spring "
                                       f"{sp2.name}: move their attachment boxes apart"))
    return out, margins


def _verdict_sentence(ok: bool, out: list[dict], geometric: bool, pulleys: bool = False) -> str:
    """The verdict's one sentence (``pulleys``: the design has parts behind pulleys, whose
    cables, hooks and bodies were checked)."""
    if ok and geometric:
        return "buildable: every spring limit holds at every level (numerical check over the region)"
    if ok:
        return ("geometry not checked (no geometry limits given: min_length, max_offset, clearance); "
                "the force and length limits hold" + (", and every cable stays on its pulley with its body fitting "
                                                      "its mount line" if pulleys else ""))
    w = max(out, key=lambda v: v["by"] / max(abs(v["required"]), 1e-9))
    where = f" from link {w['link']} ({w['link_name']})" if w["link"] is not None else ""
    lvl = f" at level {w['level']} ({w['mass']:g} kg)" if w["mass"] is not None else ""
    return (f"NOT buildable: {len(out)} limit(s) violated; worst: spring {w['spring']} {w['what']} "
            f"{w['limit']}{where}{lvl}: {w['value']:.4g} against {w['required']:.4g} "
            f"(by {w['by']:.4g}); {w['hint']}")


def limits_verdict(res) -> dict | None:
    """Whether every limit of the designed springs holds — min_length, max_offset, clearance
    (from the other links, from its own links beyond the brackets, and from the other springs),
    max_force, max_length, and ``max_joint_load`` (:mod:`linearity.design.loads`) — at every
    payload level, by the final checks (numerical:
    :func:`spring_check` and :func:`pair_check` over the region, and the clearance samples
    themselves), and, when not, each violated limit: spring, level, link, value, required value,
    by how much, where, and what it would take; ``smallest_margin``: the smallest clearance
    margin found (m) and where.  None for a design without springs."""
    pr = res.problem
    if not pr.springs:
        return None
    cm = load_collision(pr.robot) if any(rec["spec"].geometric for rec in pr.springs) else None
    out: list[dict] = []
    margins: list[tuple] = []
    for lev in _levels(res):
        for s_idx, (rec, chk, spring) in enumerate(zip(pr.springs, geometry_checks(res, lev), res.springs(lev))):
            sp = rec["spec"]
            if lev and not sp.adjust:      # the same spring at every level
                continue
            out += _spring_level_violations(res, s_idx, lev, chk, spring, cm)
            if sp.clearance is not None:
                margins += [(v["distance"] - sp.clearance, sp.name, f"link {_key_link(g, rec['from'], rec['to'])} "
                             f"({v['name']})", lev, v["q"]) for g, v in chk.get("links", {}).items()]
        for v in sample_violations(res, lev):
            rec = pr.springs[v["spring"]]
            sp, link = rec["spec"], _key_link(v["key"], rec["from"], rec["to"])
            mass = pr.payload["levels"][lev] if pr.payload else None
            out.append(_violation(sp, rec, lev, mass, "clearance", v["distance"], sp.clearance, link=link,
                                  link_name=cm.hulls[link].name if cm else None, q=v["q"],
                                  what="at a clearance sample",
                                  hint="its linearised row held, the distance at the design found does not (the "
                                       "planes moved): more exchange rounds, or wider attachment boxes"))
        pv, pm = _pair_level_violations(res, lev)
        out, margins = out + pv, margins + pm
        if getattr(res, "parts", None):
            bv, bm = _part_level_violations(res, lev)
            out, margins = out + bv, margins + bm
    out += joint_load_violations(res)      # [constraints] max_joint_load, by its own final check
    ok = not out
    geometric = any(rec["spec"].geometric or rec["spec"].min_length is not None for rec in pr.springs)
    small = min(margins, key=lambda m: m[0]) if margins else None
    return {"all_hold": ok, "verdict": _verdict_sentence(ok, out, geometric, bool(getattr(res, "parts", None))),
            "violations": out,
            "geometry_checked": geometric,
            "smallest_clearance_margin": small[0] if small else None,
            "smallest_margin": {"margin": small[0], "spring": small[1], "against": small[2], "level": small[3] + 1,
                                "q": small[4]} if small else None,
            "exchange": dict(res.exchange),
            "method": (f"numerical: {FINAL_POINTS} Sobol configurations and the region's corners, each distance "
                       f"polished locally from its {POLISH_STARTS} worst, and the clearance samples (not a "
                       "certificate; tested against 20,000 random configurations)")}


# ---------------------------------------------------------------------------- spring bodies
def own_body_segment(H, E, P, trim: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The part of a spring body ``H → E`` (its link's frame) that keeps clear of its own link:
    all but the hook bracket's ``trim`` (m) next to H and the pulley bracket's ``trim`` next to
    the pulley P, measured along the mount line (None: nothing left)."""
    H, E, P = (np.asarray(v, float) for v in (H, E, P))
    L = float(np.linalg.norm(P - H))
    u = (P - H) / max(L, 1e-15)
    t1 = min(float(np.linalg.norm(E - H)), L - trim)
    if t1 <= trim:
        return None
    return H + trim * u, H + t1 * u


def body_distances(robot, cm: CollisionModel, link: int, H, E, P, radius: float, trim: float, Q: np.ndarray,
                   others: list[tuple]) -> list[tuple[str, float, list | None]]:
    """The smallest distance (m) of a spring body (the capsule ``H → E`` of ``radius`` fixed on
    ``link``, its frame) over the configurations ``Q``: to its own link beyond the brackets
    (:func:`own_body_segment`; static), to every other link's hull (screened as the springs'
    clearances, :func:`screened_minima`), and to each of ``others`` (``(from link, to link,
    point, point, radius, name)``: the other springs' lines and bodies; closed form).  Returns
    ``(what, distance, q)`` per item (q None for the static one)."""
    from ..model.collision import segment_distance as seg_dist
    out: list[tuple[str, float, list | None]] = []
    own = own_body_segment(H, E, P, trim)
    if own is not None:
        d0 = seg_dist(cm.hulls[link], (np.eye(3), np.zeros(3)), own[0], own[1], radius)[0]
        out.append((f"link {link} ({cm.hulls[link].name}, own link, beyond the brackets)", float(d0), None))
    keys = [g for g in range(len(cm.hulls)) if g != link]
    for g, (v, k) in {g: b[0] for g, b in screened_nearest(robot, cm, link, link, H, E, radius, Q,
                                                             keys=keys).items()}.items():
        out.append((f"link {g} ({cm.hulls[g].name})", float(v), Q[k].tolist()))
    for fl, tl, a, d, r2, name in others:
        pd = pair_distances(robot, cm, (link, link, _numeric(H), _numeric(E)), (fl, tl, _numeric(a), _numeric(d)),
                            radius, r2, Q)
        k = int(np.argmin(pd))
        out.append((name, float(pd[k]), Q[k].tolist()))
    return out


def body_check(robot, cm: CollisionModel, link: int, H, E, P, radius: float, trim: float, region: np.ndarray,
               others: list[tuple], clearance: float) -> list[dict]:
    """:func:`body_distances` by the final check: :data:`FINAL_POINTS` Sobol configurations and
    the region's corners, each distance polished locally from its :data:`POLISH_STARTS` worst
    (as :func:`spring_check`); ``[{"against", "distance", "q"}]``."""
    from ..model.collision import segment_distance as seg_dist
    Q = search_set(region, FINAL_POINTS, True)
    out = []
    own = own_body_segment(H, E, P, trim)
    if own is not None:
        out.append({"against": f"link {link} ({cm.hulls[link].name}, own link, beyond the brackets)",
                    "link": link, "distance": float(seg_dist(cm.hulls[link], (np.eye(3), np.zeros(3)), own[0],
                                                             own[1], radius)[0]), "q": None})
    a, d = _numeric(H), _numeric(E)
    keys = [g for g in range(len(cm.hulls)) if g != link]
    for g, best in screened_nearest(robot, cm, link, link, a, d, radius, Q, k=POLISH_STARTS, keys=keys).items():
        def fun(qq, g=g):
            return _distances(robot, cm, link, link, a, d, radius, qq, only=g)[g]
        tight = best[0][0] < clearance + EXCHANGE_POLISH_MARGIN
        val, q = min((_polish(fun, Q[kk], region, tight) for _, kk in best), key=lambda r: r[0])
        out.append({"against": f"link {g} ({cm.hulls[g].name})", "link": g, "distance": val, "q": q.tolist()})
    for fl, tl, pa, pd, r2, name in others:
        chk = pair_check(robot, cm, (link, link, a, d), (fl, tl, _numeric(pa), _numeric(pd)), radius, r2, region,
                         final=True, clearance=clearance)
        out.append({"against": name, "link": None, **chk})
    return out


def part_checks(res, level: int = 0) -> list[dict]:
    """The final check of every catalogue part behind a pulley at payload level ``level``
    (0-based; cached on the result): the cable's wrap arc and fleet angle over
    :data:`FINAL_POINTS` Sobol configurations and the region's corners, the wrap arc's extremes
    polished locally (:func:`linearity.model.pulley.wrap_summary`); the body's fit on its mount
    line, its hook bracket, and the body's clearance (:func:`body_check`) from its own link
    beyond the brackets, every other link and the other springs' lines and bodies."""
    key = f"_part_checks{level}"
    if key in res.__dict__:
        return res.__dict__[key]
    if level and not any(_adjusts_points(rec["spec"]) for rec in res.problem.springs):
        return part_checks(res, 0)        # the same points at every level
    from ..model.pulley import body_link, bundle_radius, cable_angles, wrap_summary
    from ..model.springs import length_max
    pr = res.problem
    region = np.asarray(pr.index.region, float)
    choices = getattr(res, "parts", None) or []
    springs = realise_springs(res, level)
    info = res.springs(level)
    cm = load_collision(pr.robot) if any(pr.springs[c.index]["spec"].geometric for c in choices) else None
    Q = search_set(region, FINAL_POINTS, True)
    bodies = {}
    for ch in choices:
        s = springs[ch.index]
        d_hi = float(length_max(pr.robot, s.from_link, s.link, s.point_prev, s.point, region)[0])
        u = (s.pulley - s.hook) / np.linalg.norm(s.pulley - s.hook)
        longest = s.free_length + float(s.extension(d_hi))
        bodies[ch.index] = (body_link(pr.robot, s), s.hook, s.hook + longest * u,
                            bundle_radius(s.outer_diameter or 0.0, s.count), longest)
    out = []
    for ch in choices:
        s, sp = springs[ch.index], pr.springs[ch.index]["spec"]
        link, H, E, radius, longest = bodies[ch.index]
        wrap = wrap_summary(pr.robot, s, Q)

        def arc_at(qq, sign, s=s):        # the wrap arc (fixed) or the deflection θ (swivel)
            return sign * cable_angles(pr.robot, s, qq)
        lo, hi = wrap["arc_range"]
        arcs = arc_at(Q, 1.0)
        where = []
        for sign, k in ((1.0, int(np.argmin(arcs))), (-1.0, int(np.argmax(arcs)))):
            val, qx = _polish(lambda qq, sign=sign: arc_at(qq, sign), Q[k], region)
            lo, hi = (min(lo, val), hi) if sign > 0 else (lo, max(hi, -val))
            where.append(np.asarray(qx, float).tolist())
        from ..model.pulley import WRAP_MARGIN
        wrap["arc_range"] = [lo, hi]
        wrap["q_extremes"] = where          # where the smallest and the largest arc were found
        wrap["wrap_margin"] = float(min(lo - WRAP_MARGIN, math.pi - WRAP_MARGIN - hi))
        item: dict[str, Any] = {"spring": ch.index, "name": sp.name, "wrap": wrap,
                                "mount_line": float(np.linalg.norm(s.pulley - s.hook)), "body_longest": longest,
                                "fit": float(np.linalg.norm(s.pulley - s.hook)) - s.pulley_radius - longest,
                                "body_radius": radius, "body_link": link}
        if cm is not None and sp.max_offset is not None:
            item["hook_bracket"] = bracket_length(cm.hulls[link], H)
        if cm is not None and sp.clearance is not None:
            others = [(o.from_link, o.link, o.point_prev, o.point, pr.springs[k]["spec"].radius,
                       f"spring {pr.springs[k]['spec'].name}")
                      for k, (o, d) in enumerate(zip(springs, info)) if k != ch.index and d["used"]]
            others += [(b[0], b[0], b[1], b[2], b[3], f"spring {pr.springs[k]['spec'].name}'s body")
                       for k, b in bodies.items() if k != ch.index]
            item["body"] = body_check(pr.robot, cm, link, H, E, s.pulley, radius, float(sp.max_offset or 0.0),
                                      region, others, sp.clearance)
        out.append(item)
    res.__dict__[key] = out
    return out


def _part_level_violations(res, lev: int) -> tuple[list[dict], list[tuple]]:
    """The limits of the catalogue parts behind pulleys (:func:`part_checks`) at one level:
    violations and the bodies' clearance margins."""
    from ..model.pulley import FLEET_LIMIT, WRAP_MARGIN
    pr = res.problem
    out, margins = [], []
    mass = pr.payload["levels"][lev] if pr.payload else None
    for item in part_checks(res, lev):
        rec = pr.springs[item["spring"]]
        sp = rec["spec"]
        if lev and not (_adjusts_points(sp) or sp.adjust):
            continue
        w = item["wrap"]
        lo, hi = w["arc_range"]
        ch = next(c for c in res.parts if c.index == item["spring"])
        advice = (getattr(ch.hook_fit, "advice", None)
                  or "move the hook (box_hook / rail_hook lets the design choose it)")
        if w["wrap_margin"] < -GEOMETRY_TOL:
            low = lo - WRAP_MARGIN < math.pi - WRAP_MARGIN - hi
            value, req = (lo, WRAP_MARGIN) if low else (hi, math.pi - WRAP_MARGIN)
            angle = ("swivel pulley's cable deflection" if w.get("angle") == "deflection"
                     else "cable wrap arc on its pulley")
            out.append(_violation(sp, rec, lev, mass, "wrap", value, req, what=(
                f"{angle} ({lo:.3g}…{hi:.3g} rad; off the pulley in {w['cable_off_pulley']} of "
                f"{w['samples']} configurations)"), hint=advice))
        fl = max(w["fleet_angle"], w["hook_out_of_plane"])
        if fl > FLEET_LIMIT + 1e-9:
            out.append(_violation(sp, rec, lev, mass, "fleet_angle", fl, FLEET_LIMIT, what="cable or hook out of the "
                                  "pulley's plane (rad)", hint="put the hook and the anchor in the pulley's plane"))
        if item["fit"] < -GEOMETRY_TOL:
            out.append(_violation(sp, rec, lev, mass, "body_fit", item["body_longest"],
                                  item["mount_line"] - rec["spec"].pulley_radius, what="stretched body (m)",
                                  hint="a longer mount line: move the hook farther from the pulley"))
        if sp.max_offset is not None and item.get("hook_bracket", 0.0) > sp.max_offset + GEOMETRY_TOL:
            out.append(_violation(sp, rec, lev, mass, "max_offset", item["hook_bracket"], sp.max_offset,
                                  what="hook bracket", hint="move the hook (box) nearer its link"))
        for b in item.get("body", []):
            margins.append((b["distance"] - sp.clearance, sp.name + " body", b["against"], lev, b["q"]))
            if b["distance"] < sp.clearance - GEOMETRY_TOL:
                out.append(_violation(sp, rec, lev, mass, "clearance", b["distance"], sp.clearance,
                                      what=f"spring body from {b['against']}",
                                      q=b["q"], hint=f"it needs {sp.clearance - b['distance']:.4g} m more room: "
                                                     "move the hook box, or a slimmer part"))
    return out, margins


# ---------------------------------------------------------------------------- spring ↔ spring
def spring_pairs(specs: list) -> list[tuple[int, int, float]]:
    """``(s1, s2, clearance)`` for every two designed springs that must keep clear of each
    other: each pair where either has a ``clearance`` (m; the larger of the two)."""
    out = []
    for s1 in range(len(specs)):
        for s2 in range(s1 + 1, len(specs)):
            cs = [c for c in (specs[s1].clearance, specs[s2].clearance) if c is not None]
            if cs:
                out.append((s1, s2, max(cs)))
    return out


def pair_key(s1: int, s2: int) -> str:
    """The exchange state's key of the samples of a pair of springs."""
    return f"pair{s1}-{s2}"


def _ends(R, t, spring) -> tuple[np.ndarray, np.ndarray]:
    """A spring's end points (base frame, (S, 3)) at the poses ``R``, ``t``; ``spring`` =
    ``(from link, to link, point on from, point on to)``."""
    i, j, a, d = spring
    return _world_many(R[i], t[i], a), _world_many(R[j], t[j], d)


def pair_distances(robot, cm: CollisionModel, sp1, sp2, r1: float, r2: float, Q: np.ndarray) -> np.ndarray:
    """Distance (m) between the capsules of two springs (radii ``r1``, ``r2``) at each row of
    ``Q``; a spring is ``(from link, to link, point on from, point on to)`` (exact closed form,
    :func:`~linearity.model.collision.segment_segment`)."""
    from ..model.collision import segment_segment
    R, t = poses(robot, cm, Q)
    A1, D1 = _ends(R, t, sp1)
    A2, D2 = _ends(R, t, sp2)
    return segment_segment(A1, D1, A2, D2)[0] - r1 - r2


def pair_check(robot, cm: CollisionModel, sp1, sp2, r1: float, r2: float, region: np.ndarray,
               points: int = SEARCH_POINTS, final: bool = False, clearance: float = 0.0) -> dict[str, Any]:
    """The smallest distance (m) between two springs' capsules over ``region`` and a
    configuration where it occurs: every search point (:func:`search_set`), then a local polish
    from the worst (``final``: :data:`POLISH_STARTS` of them, tight within
    :data:`EXCHANGE_POLISH_MARGIN` of ``clearance``).  Kept on ``cm`` by its inputs (:func:`_memo`)."""
    def tup(spring) -> tuple:
        i, j, a, d = spring
        return int(i), int(j), _numeric(a).tobytes(), _numeric(d).tobytes()
    key = ("pair", id(robot.model), tup(sp1), tup(sp2), float(r1), float(r2), _region_key(region), points, final,
           float(clearance), FINAL_POINTS, POLISH_STARTS)
    return _memo(cm, key, lambda: _pair_check(robot, cm, sp1, sp2, r1, r2, region, points, final, clearance))


def _pair_check(robot, cm: CollisionModel, sp1, sp2, r1: float, r2: float, region: np.ndarray,
                points: int, final: bool, clearance: float) -> dict[str, Any]:
    """:func:`pair_check`, computed."""
    Q = search_set(region, max(points, FINAL_POINTS) if final else points, final)
    v = pair_distances(robot, cm, sp1, sp2, r1, r2, Q)
    order = np.argsort(v)[:POLISH_STARTS if final else 1]

    def fun(qq):
        return pair_distances(robot, cm, sp1, sp2, r1, r2, qq)
    tight = final and float(v[order[0]]) < clearance + EXCHANGE_POLISH_MARGIN
    val, q = min((_polish(fun, Q[k], region, tight) for k in order), key=lambda r: r[0])
    return {"distance": val, "q": q.tolist()}


def add_pair_rows(b, recs: list[dict], state: dict | None) -> None:
    """Clearance rows between designed springs (:func:`spring_pairs`) at the configurations of
    each pair's sample set (Sobol and the exchange's), at every distinct payload level: at the
    linearisation point the closest points ``u``, ``w`` of the two segments give the plane
    through their middle, normal ``n = (u − w)/|u − w|``; both ends of spring 1 keep half the
    needed distance (``clearance + r1 + r2``, plus :data:`ROW_MARGIN`) on its side and both ends
    of spring 2 on the other (sufficient: the segments are then that far apart)."""
    from ..model.collision import segment_segment
    state = state or {}
    region = np.asarray(b.index.region, float)
    specs = [rec["spec"] for rec in recs]
    for s1, s2, c in spring_pairs(specs):
        r1, r2 = recs[s1], recs[s2]
        if not (r1["free_points"] or r2["free_points"]):
            continue
        key = pair_key(s1, s2)
        Q = np.vstack([sobol(region, CLEARANCE_SAMPLES, seed=1000 + 31 * s1 + s2),
                       np.asarray(state.get("samples", {}).get(key, []), float).reshape(-1, b.robot.n)])
        R, t = poses(b.robot, load_collision(b.robot), Q)
        need = c + specs[s1].radius + specs[s2].radius
        n_lev = len(r1["levels"] or r2["levels"] or [None])
        for lev in range(n_lev):
            if lev and not (_adjusts_points(specs[s1]) or _adjusts_points(specs[s2])):
                break
            pts = [(rec["levels"][lev][1], rec["levels"][lev][2]) if rec["levels"] else (rec["a"], rec["d"])
                   for rec in (r1, r2)]
            num = [tuple(start_point(b, p, state.get("lin")) for p in pp) for pp in pts]
            A1, D1 = _ends(R, t, (r1["from"], r1["to"], *num[0]))
            A2, D2 = _ends(R, t, (r2["from"], r2["to"], *num[1]))
            dist, u, w = segment_segment(A1, D1, A2, D2)
            items = []
            for s in np.nonzero(dist <= need + PLANE_BAND)[0]:
                P1, P2 = A1[s] + u[s] * (D1[s] - A1[s]), A2[s] + w[s] * (D2[s] - A2[s])
                n = P1 - P2 if dist[s] > 1e-9 else np.cross(D1[s] - A1[s], D2[s] - A2[s])
                if not np.linalg.norm(n) > 1e-12:
                    continue
                n = n / np.linalg.norm(n)
                mid = 0.5 * (P1 + P2)
                name = (f"springs {specs[s1].name} and {specs[s2].name} clearance ≥ {c:g} m"
                        f"{f' at level {lev + 1}' if lev else ''} at geometry sample {s + 1}")
                for k, (rec, sign) in enumerate(((r1, 1.0), (r2, -1.0))):
                    for e, link in ((0, rec["from"]), (1, rec["to"])):
                        coef = [np.zeros(3)] * 4
                        coef[2 * k + e] = sign * (R[link][s].T @ n)
                        items.append((coef, float(sign * n @ (t[link][s] - mid)), 0.5 * (need + ROW_MARGIN),
                                      name))
            add_point_rows(b, [*pts[0], *pts[1]], items,
                           f"lower {specs[s1].key}.clearance or move the two springs' attachment boxes apart")
            b.nonlinear = True


def _spring_tuple(s) -> tuple:
    """``(from link, to link, point on from, point on to)`` of a :class:`~linearity.model.springs.Spring`."""
    return s.from_link, s.link, _numeric(s.point_prev), _numeric(s.point)


def pair_checks(res, level: int = 0, full: bool = True) -> list[dict]:
    """:func:`pair_check` of every pair of designed springs that keep clear of each other
    (:func:`spring_pairs`) at payload level ``level`` (0-based): ``{"springs": (s1, s2),
    "clearance", "distance", "q"}``; cached on the result.  Springs left unused (k ≈ 0, not
    built) are left out."""
    key = f"_pair_checks{level}{'' if full else 'q'}"
    if key in res.__dict__:
        return res.__dict__[key]
    pr = res.problem
    specs = [rec["spec"] for rec in pr.springs]
    pairs = spring_pairs(specs)
    out: list[dict] = []
    if pairs:
        objs, info = res.spring_objects(level), res.springs(level)
        region = np.asarray(pr.index.region, float)
        cm = load_collision(pr.robot)
        for s1, s2, c in pairs:
            if not (info[s1]["used"] and info[s2]["used"]):
                continue
            chk = pair_check(pr.robot, cm, _spring_tuple(objs[s1]), _spring_tuple(objs[s2]), specs[s1].radius,
                             specs[s2].radius, region, final=full, clearance=c)
            out.append({"springs": (s1, s2), "clearance": c, **chk})
    res.__dict__[key] = out
    return out


def pair_violations(res, level: int, full: bool = True) -> list[tuple[str, list | None]]:
    """The exchange step's configurations for the springs' mutual clearance at ``level``: the
    worst of each violated pair (and of its sample set: ``None``, the planes are refreshed)."""
    pr = res.problem
    out: list[tuple[str, list | None]] = []
    for item in pair_checks(res, level, full):
        s1, s2 = item["springs"]
        if level and not (_adjusts_points(pr.springs[s1]["spec"]) or _adjusts_points(pr.springs[s2]["spec"])):
            continue
        if item["distance"] < item["clearance"] - GEOMETRY_TOL:
            out.append((pair_key(s1, s2), item["q"]))
    return out
