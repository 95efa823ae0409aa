"""Collision geometry of a robot's links, as convex hulls, and distances with ``coal``.

The URDF's ``<collision>`` elements are loaded with Pinocchio
(``pin.buildGeomFromUrdfString(model, urdf, GeometryType.COLLISION, package_dirs)``): meshes,
boxes, cylinders, spheres and capsules.  Every link ``k`` (0 = the base, k = joint k's body
``B_k``, with the links merged into it by fixed joints) gets ONE convex set: the convex hull of
all its geometry, in ``B_k`` (m).  A link with no collision geometry gets capsules between its
joint origin and its children's joint origins (radius :data:`DEFAULT_CAPSULE_RADIUS`), hulled
likewise, with a :class:`CollisionGeometryWarning` naming it.

The hull contains the link's real geometry, so a clearance to the hull is a clearance to the
link (conservative); a bracket foot on the hull may lie in a concave pocket of the mesh.
Distances are computed by ``coal`` (GJK/EPA: signed, negative inside).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._util.native import numpy_blas_threads

#: radius (m) of the capsules that stand in for a link without collision geometry
DEFAULT_CAPSULE_RADIUS = 0.03
#: points on a circle when a curved primitive is replaced by a polytope (circumscribed)
_CIRCLE = 24


class CollisionGeometryWarning(UserWarning):
    """A link has no collision geometry: capsules between joint origins stand in for it."""


@dataclass
class LinkHull:
    """The convex hull of link ``link``'s collision geometry in ``B_link`` (m).

    ``vertices``: (n, 3) hull vertices; ``faces``: (m, 3) triangles (indices into vertices);
    ``A``, ``b``: the hull as ``A y + b ≤ 0`` (unit outward normals); ``source``: "urdf" or
    "capsules"; ``shape``: the coal object (a ``ConvexBase``); ``mesh``: the link's collision
    surface itself, ``(vertices (n, 3), triangles (m, 3))`` in ``B_link`` (None for capsules)."""

    link: int
    name: str
    vertices: np.ndarray
    faces: np.ndarray
    A: np.ndarray
    b: np.ndarray
    source: str
    shape: Any
    mesh: tuple[np.ndarray, np.ndarray] | None = None


@dataclass
class CollisionModel:
    """One :class:`LinkHull` per link, ``hulls[k]`` for link k (0 = base, 1…N)."""

    hulls: list[LinkHull]
    warnings: list[str]

    def placements(self, robot, q) -> list[tuple[np.ndarray, np.ndarray]]:
        """``(R, p)`` of every ``B_k`` (k = 0…N) in the base frame at ``q``."""
        import pinocchio as pin
        model = robot.model
        data = self.__dict__.get("_data")
        if data is None or self.__dict__.get("_model") is not model:   # one Data per model, reused
            data = model.createData()
            self.__dict__["_data"], self.__dict__["_model"] = data, model
        pin.forwardKinematics(model, data, np.asarray(q, float))
        return [(np.asarray(data.oMi[k].rotation), np.asarray(data.oMi[k].translation))
                for k in range(model.njoints)]


def _package_dirs(source: str) -> list[str]:
    """Folders where ``package://`` mesh names may resolve: every ancestor of the URDF."""
    if not source:
        return []
    try:
        return [str(p) for p in Path(source).resolve().parents]
    except OSError:  # pragma: no cover - unreadable path
        return []


def _primitive_points(shape) -> np.ndarray:
    """Points (in the shape's frame) whose hull contains a coal primitive (m)."""
    kind = type(shape).__name__
    t = np.linspace(0, 2 * math.pi, _CIRCLE, endpoint=False)
    circ = np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], 1) / math.cos(math.pi / _CIRCLE)
    if kind == "Box":
        half = np.asarray(shape.halfSide, float)
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    if kind == "Sphere":
        return _ball_points(float(shape.radius))
    if kind in ("Cylinder", "Capsule"):
        r, h = float(shape.radius), float(shape.halfLength)
        pts = [circ * r + [0, 0, z] for z in (-h, h)]
        if kind == "Capsule":
            pts += [circ * r * math.cos(a) + [0, 0, s * (h + r * math.sin(a))]
                    for a in (0.5, 1.0) for s in (-1, 1)] + [np.array([[0, 0, h + r], [0, 0, -h - r]])]
        return np.vstack(pts) / (math.cos(0.25) if kind == "Capsule" else 1.0)
    raise ValueError(f"collision geometry of type {kind} is not supported")


def _geometry_mesh(geom) -> tuple[np.ndarray, np.ndarray]:
    """The surface of one ``pin.GeometryObject`` in its parent joint frame: ``(vertices (n, 3),
    triangles (m, 3))`` (m); a primitive's surface is the hull of its points (convex)."""
    from scipy.spatial import ConvexHull
    g = geom.geometry
    R, p = np.asarray(geom.placement.rotation), np.asarray(geom.placement.translation)
    if hasattr(g, "vertices") and hasattr(g, "num_tris") and g.num_tris > 0:
        V = np.asarray(g.vertices(), float).reshape(-1, 3)
        F = np.array([[int(v) for v in _triangle(g.tri_indices(k))] for k in range(g.num_tris)], dtype=int)
        return V @ R.T + p, F
    V = _geometry_points(geom)
    return V, np.asarray(ConvexHull(V).simplices, dtype=int)


def _triangle(t) -> tuple[int, int, int]:
    """The three vertex indices of a coal ``Triangle``."""
    return t[0], t[1], t[2]


def _merge_meshes(parts: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """One vertex array and one triangle array for several surfaces."""
    V, F, off = [], [], 0
    for v, f in parts:
        V.append(v)
        F.append(f + off)
        off += len(v)
    return np.vstack(V), np.vstack(F)


def _geometry_points(geom) -> np.ndarray:
    """Points of one ``pin.GeometryObject`` in its parent joint frame (m)."""
    g = geom.geometry
    pts = np.asarray(g.vertices(), float).reshape(-1, 3) if hasattr(g, "vertices") else _primitive_points(g)
    R, p = np.asarray(geom.placement.rotation), np.asarray(geom.placement.translation)
    return pts @ R.T + p


def _capsule_points(robot, k: int, radius: float) -> np.ndarray:
    """Capsules from joint k's origin to each child joint's origin, in ``B_k`` (a sphere if
    the link has no child)."""
    model = robot.model
    ends = [np.asarray(model.jointPlacements[c].translation) for c in range(1, model.njoints)
            if model.parents[c] == k]
    ends = ends or [np.zeros(3)]
    ball = _ball_points(radius)
    return np.vstack([ball + t * e for e in ends for t in (0.0, 1.0)])


def _ball_points(r: float) -> np.ndarray:
    """Points whose hull contains the ball of radius ``r`` about the origin (m)."""
    t = np.linspace(0, 2 * math.pi, _CIRCLE, endpoint=False)
    circ = np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], 1) / math.cos(math.pi / _CIRCLE)
    rings = [circ * r * math.cos(a) + [0, 0, r * math.sin(a)] for a in np.linspace(-1.2, 1.2, 7)]
    return np.vstack(rings + [np.array([[0, 0, r], [0, 0, -r]])]) / math.cos(0.2)


def hull_of(points: np.ndarray, link: int, name: str, source: str) -> LinkHull:
    """The :class:`LinkHull` of a point cloud (m, ``B_link``)."""
    import coal
    from scipy.spatial import ConvexHull
    pts = np.asarray(points, float)
    h = ConvexHull(pts)
    verts = pts[h.vertices]
    h2 = ConvexHull(verts)
    eq = np.round(h2.equations, 12)
    eq = np.unique(eq, axis=0)
    sv = coal.StdVec_Vec3s()
    for v in verts:
        sv.append(np.asarray(v, float))
    shape = coal.Convex.convexHull(sv, False, None)
    return LinkHull(link=link, name=name, vertices=verts, faces=np.asarray(h2.simplices), A=eq[:, :3],
                    b=eq[:, 3], source=source, shape=shape)


def load_collision(robot, capsule_radius: float = DEFAULT_CAPSULE_RADIUS) -> CollisionModel:
    """The :class:`CollisionModel` of ``robot`` (its URDF's collision geometry, capsules where a
    link has none; one warning per such link).  Cached on the robot."""
    import pinocchio as pin

    from .prepare import _prepare_urdf
    cached = robot.__dict__.get("_collision")
    if cached is not None and cached[0] == capsule_radius:
        return cached[1]
    model = robot.model
    per_link: dict[int, list[np.ndarray]] = {k: [] for k in range(model.njoints)}
    meshes: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}
    if robot.urdf_text:
        text, _ = _prepare_urdf(robot.urdf_text, robot.source or "<urdf>", robot.locked)
        try:
            gm = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.COLLISION,
                                             package_dirs=_package_dirs(robot.source))
        except ValueError as e:   # a mesh that cannot be found or read
            from .._util.errors import UserError
            raise UserError(f"{robot.source}: cannot load the collision geometry: {e}; install the "
                            "robot's meshes beside its URDF or remove its <collision> elements") from None
        for g in gm.geometryObjects:
            per_link[int(g.parentJoint)].append(_geometry_points(g))
            meshes.setdefault(int(g.parentJoint), []).append(_geometry_mesh(g))
    hulls, notes = [], []
    for k in range(model.njoints):
        name = "base" if k == 0 else robot.link_names[k - 1]
        if per_link[k]:
            hulls.append(hull_of(np.vstack(per_link[k]), k, name, "urdf"))
            hulls[-1].mesh = _merge_meshes(meshes[k])
            continue
        msg = (f"link {k} ({name}) has no collision geometry: using capsules of radius {capsule_radius:g} m "
               "between its joint origins")
        notes.append(msg)
        warnings.warn(msg, CollisionGeometryWarning, stacklevel=2)
        hulls.append(hull_of(_capsule_points(robot, k, capsule_radius), k, name, "capsules"))
    out = CollisionModel(hulls=hulls, warnings=notes)
    robot.__dict__["_collision"] = (capsule_radius, out)
    return out


_REQUEST: list = []   # one coal.DistanceRequest, reused (it holds only options)


def segment_distance(hull: LinkHull, pose, A, D, radius: float = 0.0
                     ) -> tuple[float, np.ndarray, np.ndarray]:
    """Signed distance (m) from the capsule of ``radius`` between the points ``A`` and ``D``
    (base frame) to ``hull`` at ``pose`` = (R, p) of its link; and the witness point on the
    hull and the unit normal from the hull towards the capsule (base frame)."""
    import coal
    A, D = np.asarray(A, float), np.asarray(D, float)
    v = D - A
    L = math.sqrt(float(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
    if L < 1e-12:
        shape, R = coal.Sphere(radius), np.eye(3)
    else:
        shape, R = coal.Capsule(radius, L), _rotation_z_to(v, L)
    if not _REQUEST:
        _REQUEST.append(coal.DistanceRequest())
    res = coal.DistanceResult()
    d = coal.distance(shape, coal.Transform3s(R, 0.5 * (A + D)), hull.shape,
                      coal.Transform3s(np.asarray(pose[0], float), np.asarray(pose[1], float)), _REQUEST[0], res)
    n = -np.asarray(res.normal, float)
    nn = math.sqrt(float(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]))
    return float(d), np.asarray(res.getNearestPoint2(), float), n / nn if nn > 0 else n


def segment_lower_bound(hull: LinkHull, R: np.ndarray, p: np.ndarray, A: np.ndarray, D: np.ndarray,
                        radius: float = 0.0) -> np.ndarray:
    """A lower bound (m) on :func:`segment_distance` at many configurations at once, from the
    hull's faces ``A_h y + b_h ≤ 0`` (unit normals): ``max_r min(f_r(A), f_r(D)) − radius`` with
    ``f_r`` the signed distance to face r's plane.  ``R`` (S, 3, 3), ``p`` (S, 3): the link's
    poses; ``A``, ``D`` (S, 3): the segment ends (base frame).  Valid for the signed distance:
    outside, a face's plane separates at most as far as the hull; inside (or overlapping), the
    overlap along a face normal bounds the penetration depth.

    The same holds along any unit direction ``n``: ``min(n·A, n·D) − max_v n·v`` (``v`` the
    hull's vertices); with ``n`` from the hull's centre to the nearest point of the segment,
    this bounds a long segment passing beside the hull, whose ends straddle every face's
    plane (there the faces alone give nothing).  The larger of the two (less 1e-12 m for
    rounding) is returned; computed :data:`BOUND_ROWS` configurations at a time."""
    with numpy_blas_threads(1):   # the small products waited for NumPy's BLAS threads (see _util.native)
        return _lower_bound(hull, R, p, A, D, radius)


def _lower_bound(hull: LinkHull, R: np.ndarray, p: np.ndarray, A: np.ndarray, D: np.ndarray,
                 radius: float) -> np.ndarray:
    out = np.empty(len(A))
    V = np.asarray(hull.vertices, float)
    c = V.mean(axis=0)
    for s in range(0, len(A), BOUND_ROWS):
        sl = slice(s, s + BOUND_ROWS)
        a_loc = np.einsum("sji,sj->si", R[sl], A[sl] - p[sl])     # R^T (A - p): the ends in B_link
        d_loc = np.einsum("sji,sj->si", R[sl], D[sl] - p[sl])
        fa = a_loc @ hull.A.T + hull.b
        fd = d_loc @ hull.A.T + hull.b
        faces = np.max(np.minimum(fa, fd), axis=1)
        u = d_loc - a_loc
        uu = np.einsum("si,si->s", u, u)
        t = np.clip(np.einsum("si,si->s", c - a_loc, u) / np.where(uu > 0, uu, 1.0), 0.0, 1.0)
        n = a_loc + t[:, None] * u - c
        nn = np.linalg.norm(n, axis=1)
        ok = nn > 1e-9
        n = n / np.where(ok, nn, 1.0)[:, None]
        side = np.minimum(np.einsum("si,si->s", n, a_loc), np.einsum("si,si->s", n, d_loc)) - np.max(n @ V.T, axis=1)
        out[sl] = np.where(ok, np.maximum(faces, side - 1e-12), faces) - radius
    return out


#: configurations per block of :func:`segment_lower_bound`
BOUND_ROWS = 512


def point_distance(hull: LinkHull, pose, P) -> tuple[float, np.ndarray, np.ndarray]:
    """Signed distance (m) from the point ``P`` (base frame) to ``hull`` at ``pose``; witness
    on the hull and unit normal from the hull towards ``P``."""
    return segment_distance(hull, pose, P, P, 0.0)


def _rotation_z_to(v: np.ndarray, norm: float | None = None) -> np.ndarray:
    """A rotation taking the z axis to the direction of ``v`` (``norm``: ``|v|`` if known)."""
    n = math.sqrt(float(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])) if norm is None else norm
    z0, z1, z2 = float(v[0]) / n, float(v[1]) / n, float(v[2]) / n
    if abs(z0) < 0.9:     # x = e_x × z, normalised
        x0, x1, x2 = 0.0, -z2, z1
    else:                 # x = e_y × z
        x0, x1, x2 = z2, 0.0, -z0
    m = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    x0, x1, x2 = x0 / m, x1 / m, x2 / m
    y0, y1, y2 = z1 * x2 - z2 * x1, z2 * x0 - z0 * x2, z0 * x1 - z1 * x0
    return np.array([[x0, y0, z0], [x1, y1, z1], [x2, y2, z2]])


def offset_distance(hull: LinkHull, point) -> float:
    """Distance (m) from ``point`` (in ``B_link``) to the hull, 0 inside: the bracket length."""
    return max(point_distance(hull, (np.eye(3), np.zeros(3)), point)[0], 0.0)


def segment_segment(P0: np.ndarray, P1: np.ndarray, Q0: np.ndarray, Q1: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact distance (m) between the segments ``P0P1`` and ``Q0Q1`` (rows of (S, 3) arrays, or
    single points (3,)), and the closest points' parameters ``s``, ``t`` in [0, 1] (closed form:
    the clamped minimiser of ``|P(s) − Q(t)|²``, Ericson, Real-Time Collision Detection §5.1.9)."""
    P0, P1, Q0, Q1 = (np.atleast_2d(np.asarray(v, float)) for v in (P0, P1, Q0, Q1))
    d1, d2, r = P1 - P0, Q1 - Q0, P0 - Q0
    a, e = np.einsum("si,si->s", d1, d1), np.einsum("si,si->s", d2, d2)
    b, c, f = np.einsum("si,si->s", d1, d2), np.einsum("si,si->s", d1, r), np.einsum("si,si->s", d2, r)
    tiny = 1e-18
    pa, pe = a > tiny, e > tiny                     # segment, not a point
    sa, se = np.where(pa, a, 1.0), np.where(pe, e, 1.0)
    den = a * e - b * b
    s = np.where(den > 1e-12 * np.maximum(a * e, tiny), np.clip((b * f - c * e) / np.where(den > 0, den, 1.0), 0, 1),
                 0.0)
    t = (b * s + f) / se
    s = np.where(t < 0, np.clip(-c / sa, 0, 1), np.where(t > 1, np.clip((b - c) / sa, 0, 1), s))
    t = np.clip(t, 0, 1)
    # a point on either side
    s = np.where(pe, s, np.clip(-c / sa, 0, 1))
    t = np.where(pe, t, 0.0)
    s = np.where(pa, s, 0.0)
    t = np.where(pa, t, np.where(pe, np.clip(f / se, 0, 1), 0.0))
    gap = (P0 + s[:, None] * d1) - (Q0 + t[:, None] * d2)
    return np.sqrt(np.einsum("si,si->s", gap, gap)), s, t


def closest_on_triangles(p: np.ndarray, V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The closest point of each triangle ``V[F[k]]`` to the point ``p`` ((T, 3), m) and its
    distance ((T,), m); Ericson, Real-Time Collision Detection §5.1.5 (Voronoi regions)."""
    p = np.asarray(p, float)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.einsum("ti,ti->t", ab, ap), np.einsum("ti,ti->t", ac, ap)
    bp, cp = p - b, p - c
    d3, d4 = np.einsum("ti,ti->t", ab, bp), np.einsum("ti,ti->t", ac, bp)
    d5, d6 = np.einsum("ti,ti->t", ab, cp), np.einsum("ti,ti->t", ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2

    def safe(x):
        return np.where(np.abs(x) > 1e-300, x, 1e-300)
    den = safe(va + vb + vc)
    v, w = vb / den, vc / den
    out = a + v[:, None] * ab + w[:, None] * ac                                   # inside the face
    regions = [
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),                               # edge bc
         b + ((d4 - d3) / safe((d4 - d3) + (d5 - d6)))[:, None] * (c - b)),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + (d2 / safe(d2 - d6))[:, None] * ac),   # edge ac
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + (d1 / safe(d1 - d3))[:, None] * ab),   # edge ab
        ((d6 >= 0) & (d5 <= d6), c), ((d3 >= 0) & (d4 <= d3), b), ((d1 <= 0) & (d2 <= 0), a)]
    for mask, pt in regions:                        # the vertex regions last: they take precedence
        out = np.where(mask[:, None], pt, out)
    return out, np.linalg.norm(out - p, axis=1)


def winding_number(p: np.ndarray, V: np.ndarray, F: np.ndarray) -> float:
    """The generalized winding number of a closed triangle mesh about ``p`` (1 inside, 0
    outside): the sum of the triangles' signed solid angles / 4π (Van Oosterom–Strackee)."""
    a, b, c = V[F[:, 0]] - p, V[F[:, 1]] - p, V[F[:, 2]] - p
    la, lb, lc = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1), np.linalg.norm(c, axis=1)
    num = np.einsum("ti,ti->t", a, np.cross(b, c))
    den = (la * lb * lc + np.einsum("ti,ti->t", a, b) * lc + np.einsum("ti,ti->t", b, c) * la
           + np.einsum("ti,ti->t", c, a) * lb)
    return float(np.sum(2.0 * np.arctan2(num, den)) / (4.0 * math.pi))


def surface_distance(hull: LinkHull, point) -> float:
    """Distance (m) from ``point`` (in ``B_link``) to the link's collision surface (its mesh
    triangles; 0 inside the solid): the bracket length.  Links without triangles (capsules that
    stand in for missing geometry) use their hull."""
    if hull.mesh is None:
        return offset_distance(hull, point)
    V, F = hull.mesh
    p = np.asarray(point, float)
    if winding_number(p, V, F) > 0.5:
        return 0.0
    return float(np.min(closest_on_triangles(p, V, F)[1]))


def nearest_triangle(hull: LinkHull, point) -> np.ndarray | None:
    """The vertices (3, 3) of the collision-mesh triangle nearest to ``point`` (``B_link``)."""
    if hull.mesh is None:
        return None
    V, F = hull.mesh
    k = int(np.argmin(closest_on_triangles(np.asarray(point, float), V, F)[1]))
    return V[F[k]]
