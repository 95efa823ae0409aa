"""Triangle meshes for the 3D view: a robot's URDF visuals (meshes and primitives) placed in
its joint frames, simple solids (capsules, cylinders, boxes, spheres), and a bounded-size
decimation (vertex clustering) so that pictures and pages stay small.

A mesh here is ``(V, F)``: vertices (n, 3) in metres in a joint frame ``B_j`` (``j = 0`` the
base), faces (m, 3) vertex indices, counter-clockwise seen from outside.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class MeshUnavailable(Exception):
    """A URDF visual mesh cannot be found or read (the view then draws capsules, with a note)."""


@dataclass
class Mesh:
    frame: int                # joint frame B_j (0 = base/world)
    V: np.ndarray             # (n, 3) m, in B_frame
    F: np.ndarray             # (m, 3) int
    rgba: tuple               # 0..1
    label: str = ""
    group: str = "link"       # link | body | marker


# ---------------------------------------------------------------------- primitives
def _transform(V: np.ndarray, T: np.ndarray) -> np.ndarray:
    return V @ T[:3, :3].T + T[:3, 3]


def box(size) -> tuple[np.ndarray, np.ndarray]:
    """Box centred at the origin with edges ``size`` along x, y, z."""
    h = 0.5 * np.asarray(size, dtype=float)
    V = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float) * h
    F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return V, F


def cylinder(radius: float, length: float, axis: str = "z", sides: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Closed cylinder centred at the origin along ``axis``."""
    a = np.linspace(0, 2 * math.pi, sides, endpoint=False)
    ring = np.column_stack([radius * np.cos(a), radius * np.sin(a)])
    z0, z1 = -0.5 * length, 0.5 * length
    V = np.vstack([np.column_stack([ring, np.full(sides, z0)]), np.column_stack([ring, np.full(sides, z1)]),
                   [[0, 0, z0], [0, 0, z1]]])
    F = []
    for i in range(sides):
        k = (i + 1) % sides
        F += [[i, k, sides + k], [i, sides + k, sides + i],
              [2 * sides, k, i], [2 * sides + 1, sides + i, sides + k]]
    V = _axis_from_z(V, axis)
    return V, np.array(F)


def _axis_from_z(V: np.ndarray, axis: str) -> np.ndarray:
    if axis == "x":
        return V[:, [2, 0, 1]]
    if axis == "y":
        return V[:, [1, 2, 0]]
    return V


def sphere(radius: float, n: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """UV sphere with ``n`` latitude bands and ``2n`` longitudes."""
    pts = [[0.0, 0.0, radius]]
    for i in range(1, n):
        th = math.pi * i / n
        for k in range(2 * n):
            ph = math.pi * k / n
            pts.append([radius * math.sin(th) * math.cos(ph), radius * math.sin(th) * math.sin(ph),
                        radius * math.cos(th)])
    pts.append([0.0, 0.0, -radius])
    V = np.array(pts)
    F = []
    m = 2 * n
    for k in range(m):
        F.append([0, 1 + k, 1 + (k + 1) % m])
    for i in range(n - 2):
        b = 1 + i * m
        for k in range(m):
            a0, a1 = b + k, b + (k + 1) % m
            F += [[a0, a0 + m, a1 + m], [a0, a1 + m, a1]]
    last = len(V) - 1
    b = 1 + (n - 2) * m
    for k in range(m):
        F.append([last, b + (k + 1) % m, b + k])
    return V, np.array(F)


def segment_cylinder(p0, p1, radius: float, sides: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A cylinder from ``p0`` to ``p1`` (a capsule without caps; spheres go at the joints)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    L = float(np.linalg.norm(d))
    V, F = cylinder(radius, L, "z", sides)
    z = d / L
    x = np.cross(z, [1.0, 0, 0] if abs(z[0]) < 0.9 else [0, 1.0, 0])
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = 0.5 * (p0 + p1)
    return _transform(V, T), F


# ---------------------------------------------------------------------- decimation
def decimate(V: np.ndarray, F: np.ndarray, max_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """At most ``max_faces`` faces by vertex clustering on a grid (coarser until it fits)."""
    if len(F) <= max_faces:
        return V, F
    lo, hi = V.min(axis=0), V.max(axis=0)
    diag = float(np.linalg.norm(hi - lo)) or 1.0
    res = max(4.0, math.sqrt(max_faces) * 1.5)
    Vn, Fn = V, F
    for _ in range(16):
        cell = diag / res
        k = np.floor((V - lo) / cell).astype(np.int64)
        n = int(k.max()) + 1
        key = (k[:, 0] * n + k[:, 1]) * n + k[:, 2]
        _, inv, cnt = np.unique(key, return_inverse=True, return_counts=True)
        inv = inv.reshape(-1)
        Vn = np.column_stack([np.bincount(inv, weights=V[:, c]) / cnt for c in range(3)])
        Fn = inv[F]
        Fn = Fn[(Fn[:, 0] != Fn[:, 1]) & (Fn[:, 1] != Fn[:, 2]) & (Fn[:, 0] != Fn[:, 2])]
        if len(Fn):  # drop duplicates, keep the orientation of the first
            S = np.sort(Fn, axis=1)
            m = len(Vn)
            _, idx = np.unique((S[:, 0] * m + S[:, 1]) * m + S[:, 2], return_index=True)
            Fn = Fn[np.sort(idx)]
        if len(Fn) <= max_faces:
            break
        res /= 1.25
    # keep only the vertices in use
    used = np.unique(Fn)
    remap = np.full(len(Vn), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return Vn[used], remap[Fn]


# ---------------------------------------------------------------------- URDF visuals
def _resolve_mesh(filename: str, urdf_path: Path, package_path=None) -> Path | None:
    """The mesh file a URDF names (``package://``, ``file://``, relative or absolute), through
    :func:`linearity.model.packages.resolve_uri`; ``None`` if it is not there."""
    from ...model.packages import resolve_uri
    return resolve_uri(filename, package_path, urdf_path)


class MeshWarning(UserWarning):
    """A mesh could not be found or read; capsules are drawn or exported instead."""


def _color(geom, default) -> tuple:
    vis = getattr(geom, "visual", None)
    try:
        if vis is not None and getattr(vis, "kind", None) == "texture" and vis.material is not None:
            c = np.asarray(vis.material.main_color, dtype=float)
        elif vis is not None and getattr(vis, "kind", None) in ("face", "vertex"):
            c = np.asarray(vis.main_color, dtype=float)
        else:
            return default
        return tuple(float(v) / 255.0 for v in c[:4])
    except (AttributeError, TypeError, ValueError, IndexError):  # trimesh materials vary
        return default


def _load_collada(path: Path, default_rgba) -> list[tuple[np.ndarray, np.ndarray, tuple]]:
    """COLLADA triangles straight from pycollada (several times faster than through trimesh),
    node transforms and the file's unit applied; [] if the file has none."""
    import warnings

    with warnings.catch_warnings():  # pycollada uses numpy.matrix
        warnings.simplefilter("ignore")
        return _collada_parts(path, default_rgba)


def _collada_parts(path: Path, default_rgba) -> list[tuple[np.ndarray, np.ndarray, tuple]]:
    import collada  # type: ignore[import-untyped]

    c = collada.Collada(str(path), ignore=[collada.common.DaeUnsupportedError,
                                           collada.common.DaeBrokenRefError])
    if c.scene is None:
        return []
    unit = float(getattr(c.assetInfo, "unitmeter", None) or 1.0)
    out = []
    for bg in c.scene.objects("geometry"):
        for prim in bg.primitives():
            if isinstance(prim, collada.polylist.BoundPolylist):
                prim = prim.triangleset()
            if not isinstance(prim, collada.triangleset.BoundTriangleSet) or prim.vertex is None:
                continue
            if len(prim.vertex_index) == 0:
                continue
            color = default_rgba
            eff = getattr(getattr(prim, "material", None), "effect", None)
            dif = getattr(eff, "diffuse", None)
            if isinstance(dif, tuple) and len(dif) >= 3:
                color = tuple(float(v) for v in (*dif[:3], dif[3] if len(dif) > 3 else 1.0))
            out.append((np.asarray(prim.vertex, float) * unit, np.asarray(prim.vertex_index, np.int64), color))
    return out


def _load_mesh_file(path: Path, scale, default_rgba) -> list[tuple[np.ndarray, np.ndarray, tuple]]:
    check_mesh_file(path)
    out = []
    if path.suffix.lower() == ".dae":
        try:
            out = _load_collada(path, default_rgba)
        except Exception:  # noqa: BLE001 - pycollada missing or a file it cannot parse: trimesh below
            out = []
    elif path.suffix.lower() == ".stl":
        out = [(V, F, default_rgba) for V, F in _read_stl(path)]
    if not out:
        out = _load_trimesh(path, default_rgba)
    if scale is not None:
        s = np.asarray(scale, dtype=float).reshape(-1)
        out = [(V * s, F, c) for V, F, c in out]
    return out


def _load_trimesh(path: Path, default_rgba) -> list[tuple[np.ndarray, np.ndarray, tuple]]:
    import trimesh

    obj = trimesh.load(str(path), process=False)
    out = []
    if isinstance(obj, trimesh.Scene):
        for node in obj.graph.nodes_geometry:
            T, gname = obj.graph[node]
            g = obj.geometry[gname]
            if not hasattr(g, "faces") or len(g.faces) == 0:
                continue
            out.append((_transform(np.asarray(g.vertices, float), np.asarray(T, float)),
                        np.asarray(g.faces), _color(g, default_rgba)))
    elif hasattr(obj, "faces") and len(obj.faces):
        out.append((np.asarray(obj.vertices, float), np.asarray(obj.faces), _color(obj, default_rgba)))  # type: ignore[attr-defined]
    return out


def _floats(text: str | None, n: int, default) -> np.ndarray:
    if text is None:
        return np.asarray(default, dtype=float)
    v = np.array([float(x) for x in text.split()], dtype=float)
    return v if v.size == n else np.asarray(default, dtype=float)


def _origin(el) -> np.ndarray:
    """4×4 transform of a URDF ``<origin xyz rpy>`` (fixed-axis roll-pitch-yaw)."""
    T = np.eye(4)
    if el is None:
        return T
    x, y, z = _floats(el.get("xyz"), 3, (0, 0, 0))
    r, p_, w = _floats(el.get("rpy"), 3, (0, 0, 0))
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p_), math.sin(p_), math.cos(w), math.sin(w)
    T[:3, :3] = np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                          [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                          [-sp, cp * sr, cp * cr]])
    T[:3, 3] = (x, y, z)
    return T


def _read_stl(path: Path) -> list[tuple[np.ndarray, np.ndarray]]:
    raw = path.read_bytes()
    if len(raw) >= 84:
        n = int(np.frombuffer(raw[80:84], dtype="<u4")[0])
        if 84 + 50 * n == len(raw):
            rec = np.frombuffer(raw[84:], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
            V = rec["v"].reshape(-1, 3).astype(float)
            return [(V, np.arange(len(V)).reshape(-1, 3))]
    txt = raw.decode("ascii", errors="ignore").split()
    pts = [[float(txt[k + 1]), float(txt[k + 2]), float(txt[k + 3])] for k, t in enumerate(txt) if t == "vertex"]
    if not pts:
        return []
    Va = np.array(pts)
    return [(Va, np.arange(len(Va)).reshape(-1, 3))]


def urdf_visual_meshes(robot, default_rgba=(0.75, 0.77, 0.8, 1.0)) -> list[Mesh]:
    """The URDF's visual geometry (meshes, boxes, cylinders, spheres) in the joint frames of
    ``robot`` (Pinocchio's BODY frames give each URDF link's joint and placement).  Empty when
    the URDF has no visuals; :class:`MeshUnavailable` when a mesh file cannot be found or read.

    The URDF is read with ElementTree (importing a URDF library costs more than the whole
    picture); COLLADA through pycollada, STL directly, other formats through trimesh."""
    import xml.etree.ElementTree as ET

    src = Path(robot.source) if robot.source else None
    if src is None or not src.is_file():
        return []
    try:
        root = ET.fromstring(robot.urdf_text or src.read_text(encoding="utf-8"))
    except (ET.ParseError, OSError, UnicodeDecodeError):
        return []
    named = {}
    for m in root.findall("material"):
        c = m.find("color")
        if m.get("name") and c is not None and c.get("rgba"):
            named[m.get("name")] = tuple(_floats(c.get("rgba"), 4, default_rgba))
    frames = {f.name: f for f in robot.model.frames if f.type == robot_body_type()}
    out: list[Mesh] = []
    for link in root.findall("link"):
        f = frames.get(link.get("name"))
        visuals = link.findall("visual")
        if f is None or not visuals:
            continue
        Tf = np.asarray(f.placement.homogeneous)
        for vis in visuals:
            T = Tf @ _origin(vis.find("origin"))
            color = default_rgba
            mat = vis.find("material")
            if mat is not None:
                c = mat.find("color")
                if c is not None and c.get("rgba"):
                    color = tuple(_floats(c.get("rgba"), 4, default_rgba))
                elif mat.get("name") in named:
                    color = named[mat.get("name")]
            g = vis.find("geometry")
            if g is None:
                continue
            parts: list = []
            mesh, bx, cyl, sph = g.find("mesh"), g.find("box"), g.find("cylinder"), g.find("sphere")
            if mesh is not None:
                path = _resolve_mesh(mesh.get("filename", ""), src, getattr(robot, "package_path", None))
                if path is None:
                    raise MeshUnavailable(f"mesh {mesh.get('filename', '')} of link {link.get('name')} not found")
                try:
                    parts = _load_mesh_file(path, _floats(mesh.get("scale"), 3, (1, 1, 1)), color)
                except Exception as e:  # noqa: BLE001 - mesh readers raise many types; reported
                    raise MeshUnavailable(f"cannot read mesh {path.name}: {type(e).__name__}: {e}") from None
            elif bx is not None:
                parts = [(*box(_floats(bx.get("size"), 3, (0, 0, 0))), color)]
            elif cyl is not None:
                parts = [(*cylinder(float(cyl.get("radius", 0)), float(cyl.get("length", 0)), "z"), color)]
            elif sph is not None:
                parts = [(*sphere(float(sph.get("radius", 0))), color)]
            what = (f"mesh {mesh.get('filename', '')}" if mesh is not None else
                    "box" if bx is not None else "cylinder" if cyl is not None else "sphere")
            for V, F, c in parts:
                Vt = _transform(V, T)
                if not _drawable(Vt, link.get("name") or "", what):
                    continue
                out.append(Mesh(int(f.parentJoint), Vt, np.asarray(F, dtype=np.int64),
                                tuple(c), link.get("name") or "", "link"))
    return out


#: Vertices farther than this from the base (m) are not drawn: a scale or size of 1e300.
MAX_DRAWN_COORD = 1e4
#: Mesh files larger than this (bytes) are not read without ``--force``.
MAX_MESH_BYTES = 200 * 1024 ** 2


def _drawable(V: np.ndarray, link: str, what: str) -> bool:
    """Whether the vertices ``V`` (m, base frame) are finite and within
    :data:`MAX_DRAWN_COORD`; otherwise a :class:`MeshWarning` names the link and the mesh."""
    import warnings

    from ..._util.text import printable
    V = np.asarray(V, dtype=float)
    if V.size and np.isfinite(V).all() and float(np.abs(V).max()) <= MAX_DRAWN_COORD:
        return True
    why = "non-finite vertices" if not np.isfinite(V).all() else f"vertices beyond {MAX_DRAWN_COORD:g} m"
    if V.size == 0:
        return False
    warnings.warn(f"link {printable(link)}: {printable(what)} has {why} (a NaN, inf or huge scale or size); "
                  "it is left out of the picture", MeshWarning, stacklevel=3)
    return False


def check_mesh_file(path: Path) -> None:
    """Refuse (:class:`~linearity._util.errors.UserError`) a mesh that is not a regular file (a
    FIFO is never opened) or is over :data:`MAX_MESH_BYTES` without ``--force``."""
    from ..._util.errors import UserError
    from ..._util.reading import check_input
    from ..._util.run import forced
    check_input(path, "mesh file")
    size = path.stat().st_size
    if size > MAX_MESH_BYTES and not forced():
        raise UserError(f"mesh file {path.name} is {size / 1024 ** 2:.0f} MB, over the cap of "
                        f"{MAX_MESH_BYTES // 1024 ** 2} MB; add --force to read it anyway")


def robot_body_type():
    from ..._util.pin import pin
    return pin.FrameType.BODY


def limit_faces(meshes: list[Mesh], budget: int) -> list[Mesh]:
    """Decimate link meshes so that their total face count is at most about ``budget``
    (each mesh gets a share proportional to its size, at least 24 faces)."""
    total = sum(len(m.F) for m in meshes if m.group == "link")
    if total <= budget:
        return meshes
    out = []
    for m in meshes:
        if m.group != "link":
            out.append(m)
            continue
        share = max(24, int(budget * len(m.F) / total))
        V, F = decimate(m.V, m.F, share)
        out.append(Mesh(m.frame, V, F, m.rgba, m.label, m.group))
    return out
