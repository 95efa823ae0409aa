"""URDF visual and collision geometry for the MuJoCo export (:mod:`linearity.present.export.mjcf`).

Each URDF ``<visual>`` and ``<collision>`` becomes a MuJoCo geom in the body of the joint
that carries its link (Pinocchio's BODY frame gives the link's placement in ``B_j``):
boxes, cylinders and spheres as themselves, meshes as binary STL files under ``mesh_dir/``
(STL copied, COLLADA and other formats converted through the view's mesh readers — pycollada,
trimesh — with the file's unit applied; the URDF ``scale`` becomes the mesh asset's
``scale``).  Visual geoms are ``group 1`` without contacts; collision geoms ``group 3`` with
``contype = conaffinity = 1``.  A mesh that cannot be found or read is a
:class:`~linearity.present.view.meshes.MeshWarning`: the visuals fall back to capsules, the collision
geom is left out.
"""
from __future__ import annotations

import re
import struct
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..._util.errors import UserError
from ..._util.pin import pin


def _f(x: float) -> str:
    return repr(float(x))


def _vec(v) -> str:
    return " ".join(_f(x) for x in np.asarray(v, dtype=float).reshape(-1))


def stl_bytes(V: np.ndarray, F: np.ndarray) -> bytes:
    """Binary STL of the triangles ``V[F]`` (normals left 0: MuJoCo recomputes them)."""
    tri = np.asarray(V, dtype="<f4")[np.asarray(F, dtype=np.int64)]
    rec = np.zeros(len(tri), dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    rec["v"] = tri
    return b"linearity mesh".ljust(80, b" ") + struct.pack("<I", len(tri)) + rec.tobytes()


def _mesh_stl(path: Path) -> bytes:
    """The mesh file as binary STL bytes, all its parts merged (vertices in metres)."""
    from ..view.meshes import _load_mesh_file, check_mesh_file

    check_mesh_file(path)
    if path.suffix.lower() == ".stl":
        raw = path.read_bytes()
        n = int.from_bytes(raw[80:84], "little") if len(raw) >= 84 else -1
        if 84 + 50 * n == len(raw) and np.isfinite(np.frombuffer(raw[84:], dtype=np.dtype(
                [("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))["v"]).all():
            return raw          # binary STL with finite vertices: as it is
    parts = _load_mesh_file(path, None, (1, 1, 1, 1))
    if not parts:
        raise ValueError("no triangles")
    if not all(np.isfinite(V).all() for V, _, _ in parts):
        raise ValueError("non-finite vertices")
    offs = np.cumsum([0] + [len(V) for V, _, _ in parts[:-1]])
    V = np.vstack([V for V, _, _ in parts])
    F = np.vstack([np.asarray(F, np.int64) + o for (_, F, _), o in zip(parts, offs)])
    return stl_bytes(V, F)


@dataclass
class Geometry:
    """Geoms per body (joint index → list of geom attribute dicts), the mesh assets and the
    mesh files (relative name → STL bytes)."""

    geoms: dict[int, list[dict]] = field(default_factory=dict)
    assets: list[dict] = field(default_factory=list)
    files: dict[str, bytes] = field(default_factory=dict)
    visual: bool = False

    def attach(self, bodies: dict[int, ET.Element], asset: ET.Element) -> None:
        """Add the mesh assets to ``<asset>`` and the geoms to their bodies."""
        for a in self.assets:
            ET.SubElement(asset, "mesh", **a)
        for j, gs in self.geoms.items():
            for g in gs:
                ET.SubElement(bodies[j], "geom", **g)


def _pose(T: np.ndarray) -> dict[str, str]:
    q = pin.Quaternion(T[:3, :3]).coeffs()  # x y z w
    return {"pos": _vec(T[:3, 3]), "quat": _vec([q[3], q[0], q[1], q[2]])}


def urdf_geometry(robot, mesh_dir: str = "meshes") -> Geometry:
    """The URDF's visual and collision geoms of ``robot`` (module docstring)."""
    from ..view.meshes import MeshWarning, _floats, _origin, _resolve_mesh

    out = Geometry()
    src = Path(robot.source) if robot.source else None
    try:
        root = ET.fromstring(robot.urdf_text) if robot.urdf_text else None
    except ET.ParseError:
        root = None
    if root is None or src is None:
        return out
    frames = {f.name: f for f in robot.model.frames if f.type == pin.FrameType.BODY}
    names: dict[tuple[str, tuple], str] = {}
    missing: list[str] = []
    for link in root.findall("link"):
        f = frames.get(link.get("name") or "")
        if f is None:
            continue
        Tf = np.asarray(f.placement.homogeneous)
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                g = el.find("geometry")
                shape = _shape(g, src, robot, names, out, missing, mesh_dir, _floats, _resolve_mesh)
                if shape is None:
                    continue
                T = Tf @ _origin(el.find("origin"))
                attr = {**shape, **_pose(T)}
                if tag == "visual":
                    attr.update(contype="0", conaffinity="0", group="1")
                    rgba = _rgba(el, root, _floats)
                    if rgba:
                        attr["rgba"] = rgba
                    out.visual = True
                else:
                    attr.update(contype="1", conaffinity="1", group="3", rgba="0.8 0.3 0.3 0.3")
                out.geoms.setdefault(int(f.parentJoint), []).append(attr)
    if missing:
        warnings.warn(f"{robot.name}: meshes not found or unreadable ({'; '.join(missing[:3])}"
                      f"{'; …' if len(missing) > 3 else ''}); the MJCF draws capsules for the visuals and "
                      "leaves those collision geoms out (--package-path DIR finds package:// files)",
                      MeshWarning, stacklevel=3)
        out.visual = False
        for j, gs in out.geoms.items():
            out.geoms[j] = [g for g in gs if g.get("group") != "1"]
    return out


def _rgba(el, root, floats) -> str | None:
    mat = el.find("material")
    if mat is None:
        return None
    c = mat.find("color")
    if c is None:
        named = {m.get("name"): m.find("color") for m in root.findall("material")}
        c = named.get(mat.get("name"))
    if c is None or not c.get("rgba"):
        return None
    return _vec(floats(c.get("rgba"), 4, (0.7, 0.7, 0.7, 1)))


def _shape(g, src, robot, names, out: Geometry, missing: list, mesh_dir: str, floats, resolve) -> dict | None:
    """MuJoCo ``type``/``size``/``mesh`` attributes of a URDF ``<geometry>`` (None to skip)."""
    if g is None:
        return None
    box, cyl, sph, mesh = g.find("box"), g.find("cylinder"), g.find("sphere"), g.find("mesh")
    if box is not None:
        return {"type": "box", "size": _vec(0.5 * floats(box.get("size"), 3, (0, 0, 0)))}
    if cyl is not None:
        return {"type": "cylinder", "size": _vec([float(cyl.get("radius", 0)), 0.5 * float(cyl.get("length", 0))])}
    if sph is not None:
        return {"type": "sphere", "size": _f(float(sph.get("radius", 0)))}
    if mesh is None:
        return None
    fn = mesh.get("filename", "")
    scale = tuple(float(x) for x in floats(mesh.get("scale"), 3, (1, 1, 1)))
    key = (fn, scale)
    if key not in names:
        path = resolve(fn, src, getattr(robot, "package_path", None))
        if path is None:
            missing.append(f"{fn} not found")
            return None
        try:
            data = _mesh_stl(path)
        except Exception as e:  # noqa: BLE001 - mesh readers raise many types; reported
            missing.append(f"{path.name}: {type(e).__name__}" + (f" ({e})" if isinstance(e, UserError) else ""))
            return None
        base = re.sub(r"[^A-Za-z0-9_.-]", "_", path.stem) or "mesh"
        name = base
        while any(a["name"] == name for a in out.assets):
            name = f"{base}_{len(out.assets)}"
        rel = f"{mesh_dir}/{name}.stl"
        out.files[rel] = data
        out.assets.append({"name": name, "file": rel, "scale": _vec(scale)})
        names[key] = name
    return {"type": "mesh", "mesh": names[key]}
