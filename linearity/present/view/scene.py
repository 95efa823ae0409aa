"""What the 3D view draws, as data in the joint frames: the kinematic tree (so that any
renderer can pose it at any q), link meshes (URDF visuals or capsules), joint axes, centres of
mass before/after, bolt-on bodies with their mirror twins, rails and boxes, springs.

Frames: everything attached to joint ``j`` is in ``B_j`` (Pinocchio's joint frame, 1-based;
``0`` = base); lengths in metres.  ``Scene.world(q)`` gives the base-frame transform of each
joint frame (the same forward kinematics as Pinocchio: ``T_j = T_parent · placement_j ·
motion_j(q_j)``), which the HTML page repeats in JavaScript.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .meshes import (
    Mesh,
    MeshUnavailable,
    box,
    cylinder,
    limit_faces,
    segment_cylinder,
    sphere,
    urdf_visual_meshes,
)

#: Steel, for the radius of point masses drawn as spheres (kg/m³).
POINT_DENSITY = 7850.0
BODY_RGBA = (0.95, 0.55, 0.1, 1.0)
TWIN_RGBA = (0.95, 0.7, 0.3, 1.0)
CAPSULE_RGBA = (0.62, 0.68, 0.78, 1.0)
COLLISION_RGBA = (0.55, 0.8, 0.95, 1.0)
#: bolt-on bodies lighter than this (kg, each) are solver noise, not a body: not drawn
MIN_DRAWN_MASS = 1e-6


@dataclass
class Line:
    """A segment from point ``a`` in frame ``fa`` to ``b`` in frame ``fb``."""

    fa: int
    a: np.ndarray
    fb: int
    b: np.ndarray
    rgba: tuple
    width: float = 1.5
    label: str = ""
    group: str = "axis"       # axis | rail | box | spring
    #: drawn as a capsule of this radius (m) when > 0 (a designed spring with its radius)
    radius: float = 0.0
    #: payload level (1-based) this line belongs to: drawn only when that level is shown (0: always)
    level: int = 0


@dataclass
class Marker:
    """A point (CoM) in frame ``frame``."""

    frame: int
    p: np.ndarray
    rgba: tuple
    size: float = 6.0
    label: str = ""
    group: str = "com_after"  # com_before | com_after


@dataclass
class Scene:
    name: str
    joint_names: list[str]
    parents: list[int]                 # parent frame of joint j (index j-1)
    placements: list[np.ndarray]       # 4×4 placement of B_j in B_parent
    axes: list[np.ndarray]             # unit axis in B_j
    kinds: list[str]                   # revolute | prismatic
    lower: np.ndarray
    upper: np.ndarray
    q: np.ndarray                      # the configuration to show first
    meshes: list[Mesh] = field(default_factory=list)
    lines: list[Line] = field(default_factory=list)
    markers: list[Marker] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    mesh_source: str = "capsules"      # "URDF visuals" | "capsules"
    #: tables shown beside the view (not drawn): ``{"id", "title", "headers", "rows", "numeric", "note"}``
    tables: list[dict] = field(default_factory=list)
    #: payload levels the view can show (labels; empty: one set of springs), level 1 first
    levels: list[str] = field(default_factory=list)

    @property
    def n(self) -> int:
        return len(self.joint_names)

    def world(self, q) -> list[np.ndarray]:
        """Base-frame 4×4 transforms of frames 0…N at ``q``."""
        q = np.asarray(q, dtype=float).reshape(-1)
        T = [np.eye(4)]
        for j in range(self.n):
            M = np.eye(4)
            a = self.axes[j]
            if self.kinds[j] == "revolute":
                M[:3, :3] = _rot(a, q[j])
            else:
                M[:3, 3] = a * q[j]
            T.append(T[self.parents[j]] @ self.placements[j] @ M)
        return T

    def without(self, *groups: str) -> Scene:
        """A copy without the items of the given groups (``body``, ``rail``, ``spring`` …)."""
        import copy
        s = copy.copy(self)
        s.meshes = [m for m in self.meshes if m.group not in groups]
        s.lines = [ln for ln in self.lines if ln.group not in groups]
        s.markers = [mk for mk in self.markers if mk.group not in groups]
        return s


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.asarray(axis, float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _coms(robot) -> list[np.ndarray]:
    pi = robot.pi.reshape(robot.n, 10)
    return [pi[j, 6:9] / pi[j, 9] if pi[j, 9] > 0 else np.zeros(3) for j in range(robot.n)]


def _scale(robot) -> float:
    """A length for drawing (m): the largest joint-to-joint distance, at least 0.1."""
    d = [float(np.linalg.norm(robot.model.jointPlacements[j].translation)) for j in range(1, robot.model.njoints)]
    return max([0.1] + d)


def capsule_meshes(robot, radius: float) -> list[Mesh]:
    """Links as cylinders between joint origins with spheres at the joints; a leaf link
    reaches towards its centre of mass."""
    model = robot.model
    out: list[Mesh] = []
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(int(model.parents[j]), []).append(j)
    coms = _coms(robot)
    for f in range(model.njoints):
        ends = [np.asarray(model.jointPlacements[c].translation) for c in children.get(f, [])]
        if f > 0 and not children.get(f):
            c = coms[f - 1]
            if np.linalg.norm(c) > 2 * radius:
                ends = [2 * c]
        for e in ends:
            if np.linalg.norm(e) > 1e-6:
                V, F = segment_cylinder(np.zeros(3), e, radius)
                out.append(Mesh(f, V, F, CAPSULE_RGBA, f"link {f}", "link"))
        if f > 0:
            V, F = sphere(radius * 1.25, 6)
            out.append(Mesh(f, V, F, CAPSULE_RGBA, f"joint {f}", "link"))
    return out


def _body_mesh(shape: str, dims: dict | None, mass: float, mirror: str | None) -> tuple[np.ndarray, np.ndarray]:
    if dims and shape == "cylinder" and dims.get("radius", 0) > 0:
        return cylinder(dims["radius"], max(dims.get("length", 0), 1e-3), dims.get("axis", "x"))
    if dims and shape == "box" and min(dims.get("size", (0, 0, 0))) > 0:
        return box(dims["size"])
    r = (3 * max(mass, 1e-3) / (4 * math.pi * POINT_DENSITY)) ** (1 / 3)
    return sphere(max(r, 0.01), 6)


def body_items(report: dict, spec=None) -> tuple[list[Mesh], list[Line]]:
    """Bolt-on bodies (and mirror twins) at their optimised positions, rails and boxes."""
    shapes = {}
    ranges = {}
    if spec is not None:
        for b in spec.bodies:
            shapes[b.name] = {"radius": b.radius, "length": b.length, "axis": b.axis, "size": tuple(b.size)}
            ranges[b.name] = (b.position, b.mirror)
    meshes: list[Mesh] = []
    lines: list[Line] = []
    for b in report.get("bodies") or []:
        link = int(b["link"])
        m = float(b.get("mass_each", 0.0))
        if m < MIN_DRAWN_MASS:
            continue
        dims = shapes.get(b["name"])
        if dims is None and any(k in b for k in ("radius", "size")):  # geometry in the report itself
            dims = {"radius": float(b.get("radius", 0.0)), "length": float(b.get("length", 0.0)),
                    "axis": b.get("axis", "x"), "size": tuple(b.get("size", (0.0, 0.0, 0.0)))}
        if b["name"] not in ranges:
            for kind in ("rail", "box"):
                if b.get(kind) is not None:
                    ranges[b["name"]] = ((kind, b[kind]), b.get("mirror"))
        V, F = _body_mesh(b.get("shape", "point"), dims, m, b.get("mirror"))
        p = np.asarray(b["position"], float)
        label = f"{b['name']}: {m:.4g} kg at ({', '.join(f'{v:.4g}' for v in p)}) m in B{link}"
        meshes.append(Mesh(link, V + p, F, BODY_RGBA, label, "body"))
        if b.get("mirror") and b.get("mirror_position") is not None:
            from ...design.bodies import mirror_matrix
            S = mirror_matrix(b["mirror"])
            Vt = V @ S.T  # the mirrored shape (axis-aligned shapes are their own mirror images)
            meshes.append(Mesh(link, Vt + np.asarray(b["mirror_position"], float), F[:, ::-1], TWIN_RGBA,
                               label + f" (mirror twin, {b['mirror']} plane)", "body"))
        if b["name"] in ranges:
            (kind, where), mirror = ranges[b["name"]]
            sets = [np.eye(3)]
            if mirror:
                from ...design.bodies import mirror_matrix
                sets.append(mirror_matrix(mirror))
            for S in sets:
                if kind == "rail":
                    p0, p1 = (S @ np.asarray(w, float) for w in where)
                    lines.append(Line(link, p0, link, p1, (0.2, 0.2, 0.2, 1.0), 2.0, f"rail of {b['name']}", "rail"))
                elif kind == "box":
                    lo, hi = np.asarray(where[0], float), np.asarray(where[1], float)
                    for a, c in _box_edges(lo, hi):
                        lines.append(Line(link, S @ a, link, S @ c, (0.3, 0.3, 0.3, 1.0), 1.0,
                                          f"box of {b['name']}", "box"))
    return meshes, lines


def _box_edges(lo: np.ndarray, hi: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    out = []
    corners = [np.array([x, y, z]) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    for i in range(8):
        for k in range(i + 1, 8):
            if int(np.sum(corners[i] != corners[k])) == 1:
                out.append((corners[i], corners[k]))
    return out


def build_scene(robot, folder=None, q=None, meshes: bool = True, face_budget: int = 6000,
                report: dict | None = None, spec=None, robot_before=None, collision: bool | None = None) -> Scene:
    """The scene of ``robot`` at ``q`` (default: mid-range for bounded joints, 0 for full turns).

    A design (``folder``, a :class:`~linearity.design.folder.DesignFolder`, or ``report`` — the
    design report dict — with ``spec`` and ``robot_before``) adds its bodies, rails and boxes
    and the CoMs before and after; ``robot.springs`` are drawn as lines, designed springs with a
    ``radius`` (the report's spring spec sheets) as capsules.  ``collision``: add the links'
    collision geometry (convex hulls, :mod:`linearity.model.collision`, group "collision");
    default: when the design has geometry limits."""
    from ...model.springs import joint_axis

    if folder is not None:
        report, spec, robot_before = folder.report, folder.spec, folder.robot_before

    model = robot.model
    n = robot.n
    if q is None:
        q = np.where(np.asarray(robot.continuous) | (robot.upper - robot.lower > 2 * math.pi - 1e-9),
                     0.0, 0.5 * (robot.lower + robot.upper))
        q = np.clip(q, robot.lower, robot.upper)
    q = robot.check_q(q, "--q")
    axes, kinds = [], []
    for j in range(1, n + 1):
        kind, a = joint_axis(model, j)
        axes.append(np.asarray(a, float))
        kinds.append(kind)
    sc = Scene(name=robot.name, joint_names=list(robot.joint_names),
               parents=[int(model.parents[j]) for j in range(1, n + 1)],
               placements=[np.asarray(model.jointPlacements[j].homogeneous) for j in range(1, n + 1)],
               axes=axes, kinds=kinds, lower=np.asarray(robot.lower, float), upper=np.asarray(robot.upper, float),
               q=q)
    L = _scale(robot)
    radius = 0.04 * L
    link_meshes: list[Mesh] = []
    same = robot_before is not None and robot_before.n == n and list(robot_before.link_names) == list(robot.link_names)
    if meshes:
        try:
            try:
                link_meshes = urdf_visual_meshes(robot)
            except MeshUnavailable:
                if not same:
                    raise
                # a design folder's URDF names the model's package:// meshes: they are the model's
                link_meshes = urdf_visual_meshes(robot_before)
        except MeshUnavailable as e:
            import warnings

            from .meshes import MeshWarning
            note = f"URDF visual meshes not used ({e}); links drawn as capsules"
            sc.notes.append(note)
            warnings.warn(f"{robot.name}: {note} (--package-path DIR finds package:// files)", MeshWarning,
                          stacklevel=2)
    if link_meshes:
        sc.mesh_source = "URDF visuals"
        sc.meshes += limit_faces(link_meshes, face_budget)
    else:
        sc.meshes += capsule_meshes(robot, radius)
    # joint axes: a segment through the joint origin along the axis
    for j in range(n):
        a = axes[j] * 0.18 * L
        sc.lines.append(Line(j + 1, -a, j + 1, a, (0.1, 0.35, 0.9, 1.0), 2.0,
                             f"axis of {robot.joint_names[j]}", "axis"))
    # centres of mass
    after = _coms(robot)
    before = _coms(robot_before) if robot_before is not None and robot_before.n == n else None
    for j in range(n):
        if before is not None:
            xyz = ", ".join(f"{v:.4g}" for v in before[j])
            sc.markers.append(Marker(j + 1, before[j], (0.45, 0.45, 0.45, 1.0), 7.0,
                                     f"CoM {j + 1} before: ({xyz}) m", "com_before"))
        sc.markers.append(Marker(j + 1, after[j], (0.85, 0.1, 0.1, 1.0), 8.0,
                                 f"CoM {j + 1}{' after' if before is not None else ''}: "
                                 f"({', '.join(f'{v:.4g}' for v in after[j])}) m", "com_after"))
    _design_items(sc, robot, report, spec, collision, robot_before if same else None)
    return sc


def _design_items(sc: Scene, robot, report: dict | None, spec, collision: bool | None, model=None) -> None:
    """A design's bodies (those of at least :data:`MIN_DRAWN_MASS`), rails, boxes, the payload
    table, the springs and (``collision``, default: with geometry limits) the collision hulls
    (``model``: the robot as loaded, whose collision meshes the design's URDF names)."""
    if report is not None:
        bm, bl = body_items(report, spec)
        sc.meshes += bm
        sc.lines += bl
        light = [b["name"] for b in report.get("bodies") or [] if float(b.get("mass_each", 0.0)) < MIN_DRAWN_MASS]
        if light:
            sc.notes.append(f"bolt-on bodies below {MIN_DRAWN_MASS:g} kg not drawn: {', '.join(light)}")
        if spec is None and report.get("bodies") and not any(k in report["bodies"][0] for k in ("radius", "size")):
            sc.notes.append("the design specification was not found: bodies drawn as spheres, no rails or boxes")
        if report.get("payload"):
            sc.tables.append(payload_table(report["payload"]))
    sheets = (report or {}).get("spring_spec_sheets") or []
    sc.lines += _spring_lines(robot, sheets)
    _level_springs(sc, (report or {}).get("payload") or {}, [s.get("used", True) for s in (report or {}).get(
        "springs") or []])
    if collision is None:
        collision = any("distances" in sh for sh in sheets)
    if collision:
        from ..._util.errors import UserError
        try:
            sc.meshes += collision_meshes(robot)
        except UserError:
            if model is None:
                raise
            sc.meshes += collision_meshes(model)   # the same links, found beside the model's URDF


def payload_table(pl: dict) -> dict:
    """The per-payload table of a design (``report["payload"]``) as a scene table."""
    from ..design_text import PAYLOAD_HEADERS, payload_rows, payload_summary
    return {"id": "payload-levels", "title": "Payload levels", "headers": PAYLOAD_HEADERS,
            "rows": payload_rows(pl), "numeric": [1, 2, 3, 4],
            "note": payload_summary(pl) + ("; the springs drawn are those of the level chosen beside the view"
                                           if pl.get("spec_envelope") else "")}


def _spring_lines(robot, sheets: list[dict]) -> list[Line]:
    """``robot.springs`` as lines (capsules of their radius when the spec sheets give one)."""
    out = []
    for i, s in enumerate(robot.springs):
        fl = getattr(s, "from_link", None)
        frm = int(robot.model.parents[s.link]) if fl is None else int(fl)
        r = _spring_radius(sheets, frm, s)
        out.append(Line(frm, np.asarray(s.point_prev, float), s.link, np.asarray(s.point, float),
                        (0.1, 0.65, 0.2, 1.0), 3.0, f"spring {i + 1}: k = {s.stiffness:g} N/m, "
                        f"link {frm} → {s.link}" + (f", capsule r = {r:g} m" if r else ""), "spring", radius=r))
    return out


def _level_springs(sc: Scene, pl: dict, used: list[bool]) -> None:
    """An adjustable design: the (used) springs that move between payload levels, once per
    level (``Line.level``), from each level's spec sheets; the level-1 lines of those springs
    are tagged level 1, so the view shows one level at a time (:attr:`Scene.levels`)."""
    levels = [lv.get("spring_spec_sheets") for lv in pl.get("levels") or []]
    if len(levels) < 2 or not all(levels):
        return
    moved = {i for i, sh in enumerate(levels[0]) if (i >= len(used) or used[i]) and any(
        not (np.allclose(lv[i]["point_from"], sh["point_from"], atol=1e-9)
             and np.allclose(lv[i]["point_to"], sh["point_to"], atol=1e-9)) for lv in levels[1:])}
    if not moved:
        return
    first = {(sh["from"], sh["to"], *np.round(sh["point_from"], 9), *np.round(sh["point_to"], 9)): i
             for i, sh in enumerate(levels[0]) if i in moved}
    for ln in sc.lines:
        if ln.group == "spring" and (ln.fa, ln.fb, *np.round(ln.a, 9), *np.round(ln.b, 9)) in first:
            ln.level = 1
    for lev, sheets in enumerate(levels[1:], start=2):
        for i in sorted(moved):
            sh = sheets[i]
            sc.lines.append(Line(sh["from"], np.asarray(sh["point_from"], float), sh["to"],
                                 np.asarray(sh["point_to"], float), (0.1, 0.65, 0.2, 1.0), 3.0,
                                 f"spring {sh['name']} at payload level {lev}: k = {sh['rate']:g} N/m, "
                                 f"link {sh['from']} → {sh['to']}", "spring", radius=float(sh.get("radius") or 0.0),
                                 level=lev))
    sc.levels = [f"level {i + 1}: {float(lv['mass']):g} kg" for i, lv in enumerate(pl["levels"])]


def _spring_radius(sheets: list[dict], frm: int, s) -> float:
    """The capsule radius (m) of spring ``s`` in the report's spec sheets (0 if not there)."""
    for sh in sheets:
        if (sh["from"], sh["to"]) == (frm, s.link) and np.allclose(sh["point_from"], s.point_prev, atol=1e-12) \
                and np.allclose(sh["point_to"], s.point, atol=1e-12):
            return float(sh.get("radius") or 0.0)
    return 0.0


def collision_meshes(robot) -> list[Mesh]:
    """The links' collision geometry as drawn meshes: one convex hull per link (group
    "collision"; the base is frame 0)."""
    import warnings

    from ...model.collision import load_collision
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cm = load_collision(robot)
    return [Mesh(h.link, h.vertices, h.faces, COLLISION_RGBA,
                 f"collision hull of link {h.link} ({h.name}, {h.source})", "collision") for h in cm.hulls]
