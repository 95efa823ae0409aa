"""Mounting drawings: one PNG per link that carries a mounting point of a designed spring
(docs/springs.md, "Mounting drawings").

Each drawing shows two orthographic views of the link in its URDF frame (the two principal
planes that contain the link's long axis, the axis along which the link and its points extend
most): the link's collision mesh (its projected triangles filled light grey; the convex hull
where the link has no mesh), and, for every spring of the bill of materials, the hook H, the
pulley P (the projected circle of its radius: a circle in the view its axis is normal to), the
anchor A, the bracket from the link's surface to each point (the nearest point of the mesh), the
spring body (a capsule of the part's outer diameter from H towards P, at its longest stretch)
and the cable (from the body's end round the pulley towards A, at the region's centre).  A
direct-mounted or ideal designed spring shows its two points and its line.  Every point is
dimensioned in mm from the link frame's origin along the view's axes (baseline dimension lines
with arrows), tagged (H1, P1, A1, …: the spring's number in the bill of materials) and listed
with its three coordinates and bracket length under the views; a scale bar gives the size.

Presentation only: :func:`link_drawings` turns the robot, the ``bom`` entries of
``report.json`` and the other designed springs into :class:`LinkDrawing` data (forward
kinematics at one configuration, the collision model's nearest surface points: no solving),
which :func:`draw_link` draws (matplotlib, Agg, no pyplot) and which a
:class:`~linearity.present.plot_worker.FigureWorker` child can draw from a pickle.
"""
from __future__ import annotations

import math
import re
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

AXES = "xyz"
#: colours: link, bracket, spring body, cable, pulley, points
COLOURS = {"link": "#d4d6db", "link_edge": "#9a9ea8", "bracket": "#4a4a4a", "body": "#f2a65a",
           "body_edge": "#b8641c", "cable": "#1f5fbf", "pulley": "#2a8c4a", "point": "#c0262d",
           "dim": "#30343c", "spring": "#2a9d3a"}
#: what each tag letter names
TAGS = {"H": "hook", "P": "pulley", "A": "anchor", "D": "spring point"}


@dataclass
class MountPoint:
    """A mounting point on a link (m, the link's URDF frame): ``tag`` (``H1``, ``P1``, ``A1``,
    ``D1``: kind and the spring's number), ``spring`` name, ``point``, ``foot`` (the bracket's
    foot, the nearest point of the link's surface; None when the point is on or in the link)
    and ``bracket`` (its length, m)."""

    tag: str
    spring: str
    point: np.ndarray
    foot: np.ndarray | None
    bracket: float

    @property
    def kind(self) -> str:
        return TAGS[self.tag[0]]


@dataclass
class Pulley:
    """A pulley: centre (m), unit axis, radius (m), its spring's number."""

    centre: np.ndarray
    axis: np.ndarray
    radius: float
    number: int


@dataclass
class Body:
    """A spring body: a capsule from ``start`` to ``end`` (m) of ``diameter`` (m), ``label``."""

    start: np.ndarray
    end: np.ndarray
    diameter: float
    label: str


@dataclass
class LinkDrawing:
    """Everything a mounting drawing shows of one link, in its URDF frame (m): the collision
    surface ``mesh`` ``(vertices, triangles)`` (None: ``hull`` only), the ``points``,
    ``pulleys``, ``bodies``, ``cables`` (polylines (k, 3); ``cable_labels``), thin spring
    ``lines`` of direct or ideal springs, ``ghosts`` (the pulleys of other links that this
    link's cables run to, where they are at the region's centre), the two ``views`` (``(h, v)`` axis indices each)
    and the PNG's ``file`` name."""

    link: int
    name: str
    title: str
    mesh: tuple[np.ndarray, np.ndarray] | None
    hull: tuple[np.ndarray, np.ndarray]
    source: str
    points: list[MountPoint] = field(default_factory=list)
    pulleys: list[Pulley] = field(default_factory=list)
    bodies: list[Body] = field(default_factory=list)
    cables: list[np.ndarray] = field(default_factory=list)
    cable_labels: list[str] = field(default_factory=list)
    lines: list[tuple[np.ndarray, np.ndarray, float, str]] = field(default_factory=list)
    ghosts: list[Pulley] = field(default_factory=list)
    views: tuple[tuple[int, int], tuple[int, int]] = ((0, 2), (1, 2))
    file: str = ""
    notes: list[str] = field(default_factory=list)


# ---------------------------------------------------------------------- geometry (no drawing)
def project(points, view: tuple[int, int]) -> np.ndarray:
    """The orthographic projection of ``points`` (..., 3) onto ``view`` = ``(h, v)``: the
    components h and v (horizontal, vertical), (..., 2)."""
    p = np.asarray(points, float)
    return p[..., list(view)]


def view_name(view: tuple[int, int]) -> str:
    """``"x-z view, seen from −y"``: the axes drawn (horizontal-vertical) and where the eye is
    (the side ``e_h × e_v`` points to)."""
    h, v = view
    normal = np.cross(np.eye(3)[h], np.eye(3)[v])
    k = int(np.argmax(np.abs(normal)))
    return f"{AXES[h]}-{AXES[v]} view, seen from {'+' if normal[k] > 0 else '−'}{AXES[k]}"


def choose_views(points) -> tuple[tuple[int, int], tuple[int, int]]:
    """The two principal planes of the link frame that contain the long axis (the axis of the
    largest extent of ``points``), each as ``(h, v)`` in axis order (x before y before z)."""
    p = np.asarray(points, float).reshape(-1, 3)
    ext = p.max(axis=0) - p.min(axis=0) if len(p) else np.ones(3)
    long = int(np.argmax(ext))
    others = [k for k in range(3) if k != long]
    others.sort(key=lambda k: -ext[k])       # the wider plane first
    return tuple(tuple(sorted((long, k))) for k in others)  # type: ignore[return-value]


def point_label(p: MountPoint) -> str:
    """``"H1 (x, y, z) mm"``: the tag and the point's coordinates in mm from the link frame's
    origin (0.1 mm)."""
    x, y, z = (1000.0 * np.asarray(p.point, float)).tolist()
    return f"{p.tag} ({x:.1f}, {y:.1f}, {z:.1f}) mm"


def labels(d: LinkDrawing) -> list[dict]:
    """The table under the views: per point its tag, spring, kind, coordinates (mm, unrounded),
    bracket (mm) and the label text (:func:`point_label`)."""
    return [{"tag": p.tag, "spring": p.spring, "kind": p.kind, "mm": (1000.0 * np.asarray(p.point, float)).tolist(),
             "bracket_mm": 1000.0 * p.bracket, "text": point_label(p)} for p in d.points]


def _bracket(hull, point: np.ndarray) -> tuple[np.ndarray | None, float]:
    """The bracket's foot (the nearest point of the link's collision surface) and length (m);
    ``(None, 0)`` for a point on or inside the link."""
    from ..model.collision import closest_on_triangles, point_distance, winding_number
    if hull.mesh is not None:
        V, F = hull.mesh
        if winding_number(point, V, F) > 0.5:
            return None, 0.0
        pts, dist = closest_on_triangles(point, V, F)
        k = int(np.argmin(dist))
        return (pts[k], float(dist[k])) if dist[k] > 1e-9 else (None, 0.0)
    gap, witness, _ = point_distance(hull, (np.eye(3), np.zeros(3)), point)
    return (np.asarray(witness, float), float(gap)) if gap > 1e-9 else (None, 0.0)


def _in_frame(robot, q, frm: int, to: int, x: np.ndarray) -> np.ndarray:
    """The point ``x`` of link ``frm`` in link ``to``'s frame at ``q`` (links on one branch)."""
    from ..model.springs import relative_transform
    if frm == to:
        return np.asarray(x, float)
    if frm in [int(k) for k in robot.model.supports[to]]:          # to is distal: x in B_frm
        R, p = relative_transform(robot, frm, to, q)
        return R.T @ (np.asarray(x, float) - p)
    R, p = relative_transform(robot, to, frm, q)
    return R @ np.asarray(x, float) + p


def _cable_path(c: np.ndarray, n: np.ndarray, rho: float, start: np.ndarray, anchor: np.ndarray) -> np.ndarray:
    """The cable from ``start`` (the body's end, on the mount line) round the pulley (centre
    ``c``, unit axis ``n``, radius ``rho``; counter-clockwise about ``n``, as
    :func:`linearity.model.pulley.path_length`) to ``anchor``: tangent, arc, tangent, in the
    pulley's plane (the axial offset left out); a straight line where it misses the pulley."""
    hp = start - c
    hp = hp - (hp @ n) * n
    ap = anchor - c
    ap = ap - (ap @ n) * n
    h, dd = float(np.linalg.norm(hp)), float(np.linalg.norm(ap))
    if h <= rho * (1 + 1e-9) or dd <= rho * (1 + 1e-9):
        return np.array([start, anchor])
    e1 = hp / h
    e2 = np.cross(n, e1)
    psi = math.atan2(float(ap @ e2), float(ap @ e1))
    t_h, t_a = math.acos(rho / h), psi - math.acos(rho / dd)
    arc = (t_a - t_h + 0.5 * math.pi) % (2 * math.pi) - 0.5 * math.pi
    if arc < 0:
        return np.array([start, anchor])
    ts = np.linspace(t_h, t_h + arc, max(2, int(arc / 0.1) + 2))
    wrap = c + rho * (np.cos(ts)[:, None] * e1 + np.sin(ts)[:, None] * e2)
    return np.vstack([start, wrap, anchor])


def _circle(c: np.ndarray, n: np.ndarray, r: float, k: int = 73) -> np.ndarray:
    """Points (k, 3) of the circle of radius ``r`` about ``c`` normal to ``n``."""
    n = n / np.linalg.norm(n)
    t = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(n, t)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    a = np.linspace(0, 2 * math.pi, k)
    return c + r * (np.cos(a)[:, None] * e1 + np.sin(a)[:, None] * e2)


def file_name(link: int, name: str) -> str:
    """The drawing's file name, ``drawing_<link name>.png`` (characters other than letters,
    digits, ``.``, ``_`` and ``-`` replaced by ``_``)."""
    safe = re.sub(r"[^A-Za-z0-9._-]", "_", name).lstrip(".") or f"link{link}"
    return f"drawing_{safe}.png"


def link_drawings(robot, bom: Sequence[dict], springs: Sequence[tuple[str, Any]] = (), region=None,
                  title: str = "") -> list[LinkDrawing]:
    """The :class:`LinkDrawing` of every link carrying a point of a ``bom`` entry (pulley
    mounts: hook, pulley, anchor; ``report.json``'s keys) or of one of ``springs``
    (``(name, Spring)``: direct-mounted or ideal designed springs, their two points), in link
    order.  The cables and spring lines are drawn at the centre of ``region`` (default the
    joint limits); the spring bodies at their longest stretch (``details.body_length_range``)."""
    from ..model.collision import load_collision
    from ..model.springs import proximal_link
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cm = load_collision(robot)
    if region is None:
        region = np.column_stack([np.clip(robot.lower, -math.pi, math.pi), np.clip(robot.upper, -math.pi, math.pi)])
    region = np.asarray(region, float)
    q = 0.5 * (region[:, 0] + region[:, 1])
    per: dict[int, LinkDrawing] = {}

    def drawing(k: int) -> LinkDrawing:
        if k not in per:
            hull = cm.hulls[k]
            per[k] = LinkDrawing(link=k, name=hull.name, title=title, mesh=hull.mesh,
                                 hull=(np.asarray(hull.vertices, float), np.asarray(hull.faces, int)),
                                 source=hull.source, file=file_name(k, hull.name))
            if hull.source == "capsules":
                per[k].notes.append("no collision geometry in the URDF: capsules between the joint origins stand in")
        return per[k]

    def add_point(k: int, tag: str, spring: str, x) -> None:
        x = np.asarray(x, float)
        foot, length = _bracket(cm.hulls[k], x)
        drawing(k).points.append(MountPoint(tag, spring, x, foot, length))

    for i, e in enumerate(bom, start=1):
        b, a = int(e["body_link"]), int(e["anchor_link"])
        H, P, A = (np.asarray(e[key], float) for key in ("hook", "pulley", "anchor"))
        det = e.get("details") or {}
        axis = np.asarray((det.get("pulley") or {}).get("axis") or _fallback_axis(H - P), float)
        axis = axis / np.linalg.norm(axis)
        rho = float(e["pulley_radius"])
        add_point(b, f"H{i}", e["spring"], H)
        add_point(b, f"P{i}", e["spring"], P)
        add_point(a, f"A{i}", e["spring"], A)
        db = drawing(b)
        db.pulleys.append(Pulley(P, axis, rho, i))
        u = (P - H) / np.linalg.norm(P - H)
        longest = float((det.get("body_length_range") or [np.linalg.norm(P - H) - rho] * 2)[1])
        longest = min(longest, float(np.linalg.norm(P - H)) - rho)
        end = H + longest * u
        od = float(e.get("outer_diameter") or 0.0)
        count = f" × {e['count']}" if e.get("count", 1) != 1 else ""
        db.bodies.append(Body(H, end, od, f"{i} {e['spring']}: {e['part']}{count}, Ø{1000 * od:.1f} mm, "
                                          f"{1000 * longest:.0f} mm at its longest"))
        A_b = _in_frame(robot, q, a, b, A)
        path = _cable_path(P, axis, rho, end, A_b)
        db.cables.append(path)
        db.cable_labels.append(f"cable {i} to A{i}" + (f" (ratio {e['ratio']:g})" if e.get("ratio", 1) != 1 else ""))
        da = drawing(a)          # the cable's last tangent, and the pulley where it is at the region's centre
        da.cables.append(np.array([_in_frame(robot, q, b, a, x) for x in path[:-3:-1]]))
        da.cable_labels.append(f"cable {i} to P{i}")
        da.ghosts.append(Pulley(_in_frame(robot, q, b, a, P), _in_frame(robot, q, b, a, P + axis)
                                - _in_frame(robot, q, b, a, P), rho, i))
    for j, (name, s) in enumerate(springs, start=len(bom) + 1):
        i0, i1 = proximal_link(robot, s), int(s.link)
        x0, x1 = np.asarray(s.point_prev, float), np.asarray(s.point, float)
        add_point(i0, f"D{j}", name, x0)
        add_point(i1, f"D{j}", name, x1)
        od = float(getattr(s, "outer_diameter", None) or 0.0)
        kind = "direct" if getattr(s, "mount", "") == "direct" else "ideal"
        drawing(i0).lines.append((x0, _in_frame(robot, q, i1, i0, x1), od, f"spring {j} {name} ({kind})"))
        drawing(i1).lines.append((x1, _in_frame(robot, q, i0, i1, x0), od, f"spring {j} {name} ({kind})"))
    out = [per[k] for k in sorted(per)]
    names = [d.file for d in out]
    for d in out:
        if names.count(d.file) > 1:        # two names that differ only in replaced characters
            d.file = d.file[:-4] + f"_{d.link}.png"
        d.views = choose_views(_extent_points(d))
    return out


def _fallback_axis(h: np.ndarray) -> np.ndarray:
    t = np.array([0.0, 1.0, 0.0]) if abs(h[1]) < 0.9 * np.linalg.norm(h) else np.array([1.0, 0.0, 0.0])
    return np.cross(h, t)


def _extent_points(d: LinkDrawing, cables: bool = False) -> np.ndarray:
    """The points a drawing must show: the link (mesh or hull), the mounting points, the
    bodies' ends and the pulleys' rims (``cables``: the cables too)."""
    pts = [d.mesh[0] if d.mesh is not None else d.hull[0]]
    pts += [np.array([p.point]) for p in d.points]
    pts += [np.array([b.start, b.end]) for b in d.bodies]
    pts += [_circle(p.centre, p.axis, p.radius, 9) for p in d.pulleys]
    if cables:
        pts += list(d.cables)
    return np.vstack(pts)


# ---------------------------------------------------------------------- drawing
def _nice(x: float) -> float:
    """A round length (1, 2 or 5 × 10^k) not above ``x`` (> 0)."""
    e = math.floor(math.log10(x))
    for m in (5.0, 2.0, 1.0):
        if m * 10 ** e <= x:
            return m * 10 ** e
    return 10.0 ** e   # pragma: no cover


def _stadium(a: np.ndarray, b: np.ndarray, r: float, k: int = 24) -> np.ndarray:
    """The outline (2-D) of a capsule's projection: segment ``a b`` widened by ``r``."""
    t = b - a
    L = float(np.linalg.norm(t))
    ang0 = math.atan2(t[1], t[0]) if L > 1e-12 else 0.0
    s1 = np.linspace(ang0 - 0.5 * math.pi, ang0 + 0.5 * math.pi, k)
    s0 = s1 + math.pi
    return np.vstack([b + r * np.column_stack([np.cos(s1), np.sin(s1)]),
                      a + r * np.column_stack([np.cos(s0), np.sin(s0)])])


def _clip_cable(path2: np.ndarray, limit_lo: np.ndarray, limit_hi: np.ndarray) -> np.ndarray:
    """The cable's polyline (2-D) up to where it leaves the box ``[limit_lo, limit_hi]``."""
    out = [path2[0]]
    for a, b in zip(path2[:-1], path2[1:]):
        inside = np.all((b >= limit_lo) & (b <= limit_hi))
        if inside:
            out.append(b)
            continue
        # the last point of a→b inside the box
        t_hi = 1.0
        d = b - a
        for ax in range(2):
            if d[ax] > 0:
                t_hi = min(t_hi, (limit_hi[ax] - a[ax]) / d[ax])
            elif d[ax] < 0:
                t_hi = min(t_hi, (limit_lo[ax] - a[ax]) / d[ax])
        out.append(a + max(t_hi, 0.0) * d)
        break
    return np.array(out)


def _dimension_values(d: LinkDrawing, view: tuple[int, int], axis: int) -> list[tuple[float, list[str]]]:
    """The distinct coordinates (mm, 0.1 mm) of the points along the view's ``axis`` (0: the
    horizontal one) with the tags that have them, nearest to the origin first; 0 left out (the
    origin's own line)."""
    vals: dict[float, list[str]] = {}
    for p in d.points:
        c = round(float(project(p.point, view)[axis]) * 1000.0, 1)
        if abs(c) >= 0.05:
            vals.setdefault(c, []).append(p.tag)
    return sorted(vals.items(), key=lambda kv: abs(kv[0]))


def _view_box(d: LinkDrawing, view: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, float]:
    """``(lower, upper, size)`` of a view (mm): the link, points, bodies and pulleys, the
    baseline dimensions left of and below them, a strip above for the scale bar."""
    ext = project(_extent_points(d), view) * 1000.0
    lo, hi = np.minimum(ext.min(axis=0), 0.0), np.maximum(ext.max(axis=0), 0.0)
    size = float(max(hi - lo)) or 1.0
    gap = DIM_GAP * size
    lo = lo - gap * np.array([len(_dimension_values(d, view, 1)), len(_dimension_values(d, view, 0))]) - 0.4 * gap
    return lo - 0.08 * size, hi + np.array([0.08, 0.14]) * size, size


#: the distance between baseline dimension lines, relative to the view's size
DIM_GAP = 0.07


def _draw_view(ax, d: LinkDrawing, view: tuple[int, int]) -> None:
    from matplotlib.collections import PolyCollection
    h, v = view
    mm = 1000.0
    # the link: projected triangles (the silhouette), the hull's outline
    if d.mesh is not None:
        V, F = d.mesh
        tris = project(V, view)[F] * mm
        ax.add_collection(PolyCollection(tris, facecolors=COLOURS["link"], edgecolors=COLOURS["link"],
                                         linewidths=0.3, zorder=1))
    hv, hf = d.hull
    if d.mesh is None:
        ax.add_collection(PolyCollection(project(hv, view)[hf] * mm, facecolors=COLOURS["link"],
                                         edgecolors=COLOURS["link"], linewidths=0.3, zorder=1))
    _outline(ax, project(hv, view) * mm, dashed=d.mesh is not None)
    box_lo, box_hi, size = _view_box(d, view)
    # the bodies, pulleys, cables, brackets, points
    for b in d.bodies:
        poly = _stadium(project(b.start, view) * mm, project(b.end, view) * mm, 0.5 * b.diameter * mm)
        ax.fill(poly[:, 0], poly[:, 1], facecolor=COLOURS["body"], edgecolor=COLOURS["body_edge"], lw=1.0,
                alpha=0.85, zorder=3)
        mid = (0.4 * project(b.start, view) + 0.6 * project(b.end, view)) * mm
        ax.text(*mid, b.label.split(" ")[0], fontsize=7, ha="center", va="center", zorder=6,
                color=COLOURS["body_edge"], fontweight="bold",
                bbox={"boxstyle": "circle,pad=0.15", "fc": "white", "ec": COLOURS["body_edge"], "lw": 0.6})
    for pl in d.pulleys:
        ring = project(_circle(pl.centre, pl.axis, pl.radius), view) * mm
        ax.fill(ring[:, 0], ring[:, 1], facecolor="#cfe9d6", edgecolor=COLOURS["pulley"], lw=1.2, zorder=4)
    for g in d.ghosts:
        ring = project(_circle(g.centre, g.axis, g.radius), view) * mm
        ax.plot(ring[:, 0], ring[:, 1], color=COLOURS["pulley"], lw=0.8, ls=(0, (2, 2)), zorder=4)
    for path in d.cables:
        c2 = _clip_cable(project(path, view) * mm, box_lo, box_hi)
        ax.plot(c2[:, 0], c2[:, 1], color=COLOURS["cable"], lw=1.0, zorder=5)
        if len(c2) >= 2 and float(np.linalg.norm(c2[-1] - c2[-2])) > 1e-6:
            ax.annotate("", c2[-1], c2[-2], arrowprops={"arrowstyle": "-|>", "color": COLOURS["cable"], "lw": 1.0},
                        zorder=5)
    for x0, x1, od, _label in d.lines:
        c2 = _clip_cable(np.array([project(x0, view), project(x1, view)]) * mm, box_lo, box_hi)
        ax.plot(c2[:, 0], c2[:, 1], color=COLOURS["spring"], lw=max(1.0, od * mm * 0.15), ls="--", zorder=5)
    for p in d.points:
        x = project(p.point, view) * mm
        if p.foot is not None:
            f = project(p.foot, view) * mm
            ax.plot([f[0], x[0]], [f[1], x[1]], color=COLOURS["bracket"], lw=2.6, solid_capstyle="butt", zorder=4)
            ax.plot([f[0]], [f[1]], marker="s", ms=4, color=COLOURS["bracket"], zorder=4)
        marker = "o" if p.tag[0] == "H" else "+" if p.tag[0] == "P" else "D"
        ax.plot([x[0]], [x[1]], marker=marker, ms=6, mfc="white" if marker != "+" else COLOURS["point"],
                mec=COLOURS["point"], mew=1.5, zorder=7)
    _tags(ax, d, view, size)
    lo = project(_extent_points(d), view).min(axis=0) * mm
    _dimensions(ax, d, view, np.minimum(lo, 0.0), size)
    # the frame's origin and axes
    arm = 0.1 * size
    for k, (dx, dy) in enumerate(((arm, 0.0), (0.0, arm))):
        ax.annotate("", (dx, dy), (0, 0), arrowprops={"arrowstyle": "-|>", "color": "k", "lw": 1.0,
                                                      "shrinkA": 0, "shrinkB": 0}, zorder=8)
        ax.text(dx + (0.03 * size if k == 0 else 0), dy + (0.03 * size if k else 0), AXES[view[k]], fontsize=8,
                ha="center", va="center", zorder=8)
    ax.set_xlim(box_lo[0], box_hi[0])
    ax.set_ylim(box_lo[1], box_hi[1])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"{AXES[h]} (mm)")
    ax.set_ylabel(f"{AXES[v]} (mm)")
    ax.grid(True, color="#eceef2", lw=0.5, zorder=0)
    ax.set_axisbelow(True)
    ax.set_title(f"link {d.link} ({d.name}): {view_name(view)}", fontsize=10)
    _scale_bar(ax, box_lo, box_hi)


def _outline(ax, pts2: np.ndarray, dashed: bool) -> None:
    """The 2-D convex hull of the projected hull vertices (the link's envelope in this view)."""
    from scipy.spatial import ConvexHull
    try:
        hv = ConvexHull(pts2)
    except Exception:   # noqa: BLE001  (a flat projection: no outline)
        return
    ring = pts2[np.append(hv.vertices, hv.vertices[0])]
    ax.plot(ring[:, 0], ring[:, 1], color=COLOURS["link_edge"], lw=0.7, ls=(0, (4, 3)) if dashed else "-", zorder=2)


def _tags(ax, d: LinkDrawing, view: tuple[int, int], size: float) -> None:
    """Leader labels: each point's tag, offset away from the drawing's centre."""
    pts = np.array([project(p.point, view) * 1000.0 for p in d.points]) if d.points else np.zeros((0, 2))
    centre = pts.mean(axis=0) if len(pts) else np.zeros(2)
    seen: list[np.ndarray] = []
    for p, x in zip(d.points, pts):
        away = x - centre
        n = float(np.linalg.norm(away))
        away = away / n if n > 1e-9 else np.array([0.7, 0.7])
        off = 22 * away + np.array([0.0, 8.0 * sum(float(np.linalg.norm(x - s)) < 0.04 * size for s in seen)])
        seen.append(x)
        ax.annotate(p.tag, x, xytext=tuple(off), textcoords="offset points", fontsize=8, fontweight="bold",
                    color=COLOURS["point"], ha="center", va="center", zorder=9,
                    arrowprops={"arrowstyle": "-", "color": COLOURS["point"], "lw": 0.6, "shrinkA": 0, "shrinkB": 3})


def _dimensions(ax, d: LinkDrawing, view: tuple[int, int], lo: np.ndarray, size: float) -> None:
    """Baseline dimensions from the frame's origin: the points' horizontal coordinates below
    the drawing, their vertical coordinates left of it (mm, 0.1 mm; equal values once, 0 left
    out: it is the origin's own line)."""
    gap = DIM_GAP * size
    for axis in (0, 1):
        for k, (c, tags) in enumerate(_dimension_values(d, view, axis)):
            pt = next(project(p.point, view) * 1000.0 for p in d.points if p.tag == tags[0])
            if axis == 0:
                y = lo[1] - gap * (k + 1.0)
                a, b = (0.0, y), (c, y)
                ext = [((0.0, 0.0), (0.0, y)), ((c, pt[1]), (c, y))]
                txt, rot = (0.5 * c, y), 0
            else:
                x = lo[0] - gap * (k + 1.0)
                a, b = (x, 0.0), (x, c)
                ext = [((0.0, 0.0), (x, 0.0)), ((pt[0], c), (x, c))]
                txt, rot = (x, 0.5 * c), 90
            for (x0, y0), (x1, y1) in ext:
                ax.plot([x0, x1], [y0, y1], color="#8a8f99", lw=0.4, zorder=2)
            ax.annotate("", b, a, arrowprops={"arrowstyle": "<|-|>", "color": COLOURS["dim"], "lw": 0.7,
                                              "shrinkA": 0, "shrinkB": 0, "mutation_scale": 7}, zorder=6)
            ax.text(*txt, f"{c:.1f}", fontsize=7, rotation=rot, ha="center", va="center", color=COLOURS["dim"],
                    zorder=6, bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.9})


def _scale_bar(ax, lo: np.ndarray, hi: np.ndarray) -> None:
    """A bar of a round length in the strip at the top right of the view."""
    w, ht = hi - lo
    L = _nice(0.25 * w)
    bx, by = hi[0] - 0.03 * w - L, hi[1] - 0.07 * ht
    ax.plot([bx, bx + L], [by, by], color="k", lw=3, solid_capstyle="butt", zorder=9)
    ax.text(bx + 0.5 * L, by + 0.015 * ht, f"{L:g} mm", ha="center", va="bottom", fontsize=8, zorder=9)


def _arrangement(d: LinkDrawing, width: float = 13.0) -> tuple[bool, list[float]]:
    """Side by side (True) or one above the other, whichever leaves the views larger, and the
    views' heights (in) at ``width``."""
    aspects = []
    for view in d.views:
        lo, hi, _ = _view_box(d, view)
        w, h = hi - lo
        aspects.append(float(h / w) if w > 0 else 1.0)
    side = [min(a * 0.5 * width, 9.0) for a in aspects]
    stack = [min(a * width, 6.5) for a in aspects]
    scale_side = min(1.0, 9.0 / max(a * 0.5 * width for a in aspects))   # how large each view can be drawn
    scale_stack = min(1.0, 6.5 / max(a * width for a in aspects))
    if scale_side * 0.5 >= scale_stack:
        return True, [max(side)] * 2
    return False, [max(x, 1.5) for x in stack]


def draw_link(d: LinkDrawing, path: str | Path) -> Path:
    """Draw the mounting drawing of one link (two views and the table of its points) to
    ``path`` (PNG, atomically); the path written."""
    from .figures import figure, save_figure
    rows = labels(d)
    text_h = 0.45 + 0.15 * (len(rows) + len(d.bodies) + len(d.lines) + len(d.notes) + 1)
    side, heights = _arrangement(d)
    views_h = heights[0] if side else sum(heights) + 0.6
    fig = figure((13.0, views_h + text_h + 1.2))
    if side:
        gs = fig.add_gridspec(2, 2, height_ratios=[views_h, text_h], hspace=0.15, wspace=0.15)
        axes = [fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1])]
        tx = fig.add_subplot(gs[1, :])
    else:
        gs = fig.add_gridspec(3, 1, height_ratios=[*heights, text_h], hspace=0.3)
        axes = [fig.add_subplot(gs[0]), fig.add_subplot(gs[1])]
        tx = fig.add_subplot(gs[2])
    for ax, view in zip(axes, d.views):
        _draw_view(ax, d, view)
    tx.axis("off")
    lines = [f"{'point':<5} {'spring':<14} {'what':<12} {'x, y, z from the link frame origin (mm)':<42} bracket (mm)"]
    for r in rows:
        x, y, z = r["mm"]
        lines.append(f"{r['tag']:<5} {r['spring'][:14]:<14} {r['kind']:<12} "
                     f"{f'({x:.1f}, {y:.1f}, {z:.1f})':<42} {r['bracket_mm']:.1f}")
    lines += [f"body {b.label}" for b in d.bodies]
    lines += [f"line {ln[3]} (dashed green, towards its other point at the region's centre)" for ln in d.lines]
    lines += [f"note: {n}" for n in d.notes]
    tx.text(0.0, 1.0, "\n".join(lines), family="monospace", fontsize=8, va="top", ha="left", transform=tx.transAxes)
    fig.suptitle(f"Mounting drawing: link {d.link} ({d.name}){' of ' + d.title if d.title else ''}; in the link's "
                 "URDF frame, mm\ngrey: collision mesh; orange: spring body at its longest; blue: cable (at the "
                 "region's centre); green: pulley (dashed: on the other link); dark: brackets from the link's surface",
                 fontsize=9)
    return save_figure(fig, path, dpi=100)


def write_drawings(drawings: Sequence[LinkDrawing], path_of: Callable[[str], Path]) -> list[Path]:
    """Draw every drawing to ``path_of(d.file)``; the paths written."""
    return [draw_link(d, path_of(d.file)) for d in drawings]


def design_drawings(res, rep: dict) -> list[LinkDrawing]:
    """The drawings of a design with catalogue parts (``rep["bom"]``; none without): the bom's
    pulley mounts and the other designed springs in use, at payload level 1, and an adjustable
    design's points of the other levels where they move (:func:`add_level_points`).  Records the file
    names in ``rep["drawings"]`` (relative to the design folder)."""
    from ..design.parts import realise_springs
    bom = rep.get("bom") or []
    if not bom:
        return []
    pr = res.problem
    chosen = {ch.index for ch in getattr(res, "parts", None) or []}
    others = [(d["name"], s) for i, (s, d) in enumerate(zip(realise_springs(res), res.springs()))
              if d["used"] and i not in chosen]
    out = link_drawings(pr.robot, bom, others, region=np.asarray(pr.index.region, float),
                        title=f"{rep.get('model', pr.robot.name)}, design '{rep.get('design', '')}'")
    if getattr(pr, "adjusted", False):
        moved = add_level_points(out, pr.robot, [lv.get("bom") or [] for lv in (rep.get("payload") or {}).get(
            "levels", [])])
        note = ("the cables and bodies at payload level 1; an adjusted point at level k is drawn and listed as "
                "its tag with 'Lk'" if moved else "every level's points coincide with level 1's")
        for d in out:
            d.notes.append(note)
    rep["drawings"] = [d.file for d in out]
    return out


def add_level_points(drawings: list[LinkDrawing], robot, level_boms: Sequence[Sequence[dict]],
                     tol: float = 1e-4) -> int:
    """Add to ``drawings`` (from :func:`link_drawings` on level 1's bom) every hook, pulley and
    anchor of levels 2, 3, … (``level_boms[k]``, the bom of level k + 1) that lies more than
    ``tol`` m from level 1's, tagged ``A1 L3`` and the like, with its bracket; the count added."""
    from ..model.collision import load_collision
    if len(level_boms) < 2:
        return 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cm = load_collision(robot)
    by_link = {d.link: d for d in drawings}
    added = 0
    for lev, bom in enumerate(level_boms[1:], start=2):
        for i, (e, e1) in enumerate(zip(bom, level_boms[0]), start=1):
            for tag, key, link in (("H", "hook", "body_link"), ("P", "pulley", "body_link"),
                                   ("A", "anchor", "anchor_link")):
                x = np.asarray(e[key], float)
                d = by_link.get(int(e[link]))
                if d is None or np.linalg.norm(x - np.asarray(e1[key], float)) <= tol:
                    continue
                foot, length = _bracket(cm.hulls[d.link], x)
                d.points.append(MountPoint(f"{tag}{i} L{lev}", e["spring"], x, foot, length))
                added += 1
    return added
