"""A scene as a PNG, headless: the same camera and painter's algorithm as the HTML viewer,
drawn with matplotlib's Agg canvas as 2D polygons (no ``mplot3d``, no ``pyplot``: importing
those costs more than the whole picture).

Triangles are depth-sorted together and flat-shaded (Lambert, light from the camera's upper
left); lines (axes, rails, springs) and CoM markers are drawn on top so that they stay visible.
A small x-y-z triad in the corner shows the base-frame axes.
"""
from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

from .scene import Scene


def _world_points(T: list[np.ndarray], frame: int, P: np.ndarray) -> np.ndarray:
    M = T[frame]
    return P @ M[:3, :3].T + M[:3, 3]


def _capsules(scene: Scene, T: list[np.ndarray]) -> list:
    """Lines with a radius (designed springs) as capsule meshes in the base frame at ``T``."""
    from .meshes import Mesh, segment_cylinder, sphere
    out = []
    for ln in scene.lines:
        if ln.radius <= 0:
            continue
        a = _world_points(T, ln.fa, ln.a[None, :])[0]
        b = _world_points(T, ln.fb, ln.b[None, :])[0]
        parts = [sphere(ln.radius)]
        parts = [(V + a, F) for V, F in parts] + [(V + b, F) for V, F in parts]
        if np.linalg.norm(b - a) > 1e-9:
            parts.append(segment_cylinder(a, b, ln.radius))
        out += [Mesh(0, V, F, ln.rgba, ln.label, "spring") for V, F in parts]
    return out


class Camera:
    """Perspective camera looking at ``target`` from azimuth/elevation (deg), the HTML viewer's
    convention (z up)."""

    def __init__(self, target, radius: float, azim: float, elev: float, fov_deg: float = 35.0):
        az, el = math.radians(azim), math.radians(elev)
        d = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
        self.dist = 3.2 * radius
        self.eye = np.asarray(target, float) + self.dist * d
        self.f = -d
        r = np.cross(self.f, [0.0, 0.0, 1.0])
        self.r = r / (np.linalg.norm(r) or 1.0)
        self.u = np.cross(self.r, self.f)
        self.focal = 0.5 / math.tan(math.radians(fov_deg) / 2)

    def project(self, P: np.ndarray) -> np.ndarray:
        """(n, 3) world points → (n, 3): x, y in units of the half image height, depth (m)."""
        d = P - self.eye
        z = d @ self.f
        zs = np.where(z > 1e-9, z, 1e-9)
        return np.column_stack([self.focal * (d @ self.r) / zs, self.focal * (d @ self.u) / zs, z])


def _draw_meshes(ax, cam: Camera, meshes: list, worlds: list, light: np.ndarray, xy: list) -> None:
    """The link and body meshes, shaded against ``light`` and painted far to near; their
    projected points are added to ``xy``."""
    from matplotlib.collections import PolyCollection
    polys, cols, depth = [], [], []
    for m, W in zip(meshes, worlds):
        if len(m.F) == 0:
            continue
        S = cam.project(W)
        tri = W[m.F]
        nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        ln = np.linalg.norm(nrm, axis=1)
        ln[ln == 0] = 1.0
        shade = 0.35 + 0.65 * np.abs(nrm @ light) / ln
        c = np.clip(np.asarray(m.rgba[:3], float)[None, :] * shade[:, None], 0, 1)
        polys.append(S[m.F][:, :, :2])
        depth.append(S[m.F][:, :, 2].mean(axis=1))
        cols.append(c)
    if polys:
        polys_a, cols_a, depth_a = np.concatenate(polys), np.concatenate(cols), np.concatenate(depth)
        order = np.argsort(-depth_a)
        pc = PolyCollection(list(polys_a[order]), facecolors=cols_a[order], edgecolors=cols_a[order], linewidths=0.3,
                            antialiaseds=True)
        ax.add_collection(pc)
        xy.append(polys_a.reshape(-1, 2))


def _draw_markers(ax, cam: Camera, scene: Scene, T, xy: list) -> list:
    """The centre-of-mass markers (their points added to ``xy``); the legend handles."""
    from matplotlib.lines import Line2D
    handles = []
    has_before = any(m.group == "com_before" for m in scene.markers)
    for g, mk in (("com_before", "o"), ("com_after", "X")):
        ms = [m for m in scene.markers if m.group == g]
        if ms:
            S = cam.project(np.array([_world_points(T, m.frame, m.p[None, :])[0] for m in ms]))
            xy.append(S[:, :2])
            ax.scatter(S[:, 0], S[:, 1], color=ms[0].rgba[:3], marker=mk, s=ms[0].size ** 2 * 0.8, zorder=4,
                       edgecolors="white", linewidths=0.6)
            handles.append(Line2D([], [], color=ms[0].rgba[:3], marker=mk, ls="", markersize=7,
                                  label="CoM before" if g == "com_before" else ("CoM after" if has_before else "CoM")))
    if any(m.group == "body" for m in scene.meshes):
        handles.append(Line2D([], [], color=(0.95, 0.55, 0.1), marker="s", ls="", markersize=7, label="bolt-on bodies"))
    if any(ln.group == "spring" for ln in scene.lines):
        handles.append(Line2D([], [], color=(0.1, 0.65, 0.2), ls="--", label="springs"))
    handles.append(Line2D([], [], color=(0.1, 0.35, 0.9), label="joint axes"))
    return handles


def _draw_triad(ax, cam: Camera, x0: float, y0: float, x1: float, y1: float, pad: float) -> None:
    """The base-frame triad (x, y, z), bottom left."""
    tri_o = np.array([x0 - pad * 0.5, y0 - pad * 0.5])
    L = 0.08 * max(x1 - x0, y1 - y0, 1e-6)
    for k, (name, col) in enumerate((("x", "#c33"), ("y", "#3a3"), ("z", "#33c"))):
        e = np.zeros(3)
        e[k] = 1.0
        v = np.array([e @ cam.r, e @ cam.u])
        tip = tri_o + L * v
        ax.annotate("", xy=(float(tip[0]), float(tip[1])), xytext=(float(tri_o[0]), float(tri_o[1])),
                    arrowprops={"arrowstyle": "->", "color": col, "lw": 1.2})
        lab = tri_o + 1.25 * L * v
        ax.text(float(lab[0]), float(lab[1]), name, color=col, fontsize=8, ha="center", va="center")


def render_figure(scene: Scene, q=None, elev: float = 22.0, azim: float = -60.0, size=(7.0, 6.0),
                  title: str | None = None):
    """A matplotlib ``Figure`` (Agg canvas attached) of ``scene`` at ``q`` (default ``scene.q``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    q = scene.q if q is None else np.asarray(q, float)
    T = scene.world(q)
    pts = [np.zeros((1, 3))]
    worlds = []
    meshes = list(scene.meshes) + _capsules(scene, T)
    for m in meshes:
        W = _world_points(T, m.frame, m.V)
        worlds.append(W)
        pts.append(W)
    seg_world = []
    for ln in scene.lines:
        a = _world_points(T, ln.fa, ln.a[None, :])[0]
        b = _world_points(T, ln.fb, ln.b[None, :])[0]
        seg_world.append((a, b))
        pts.append(np.vstack([a, b]))
    P = np.vstack(pts)
    lo, hi = P.min(axis=0), P.max(axis=0)
    cam = Camera(0.5 * (lo + hi), max(0.05, 0.5 * float(np.linalg.norm(hi - lo))), azim, elev)
    light = -cam.f + 0.4 * cam.u
    light /= np.linalg.norm(light)

    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.9))
    ax.set_axis_off()
    ax.set_aspect("equal")
    xy = [np.zeros((0, 2))]
    _draw_meshes(ax, cam, meshes, worlds, light, xy)
    for ln_, (a, b) in zip(scene.lines, seg_world):
        if ln_.radius > 0:     # drawn as a capsule mesh
            continue
        S = cam.project(np.vstack([a, b]))
        xy.append(S[:, :2])
        lc = LineCollection([S[:, :2]], colors=[ln_.rgba[:3]], linewidths=ln_.width,
                            linestyles="--" if ln_.group == "spring" else "-", zorder=3)
        ax.add_collection(lc)
    handles = _draw_markers(ax, cam, scene, T, xy)
    XY = np.vstack(xy)
    (x0, y0), (x1, y1) = XY.min(axis=0), XY.max(axis=0)
    pad = 0.06 * max(x1 - x0, y1 - y0, 1e-6)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    _draw_triad(ax, cam, x0, y0, x1, y1, pad)
    ax.legend(handles=handles, loc="upper left", fontsize=7, frameon=False)
    fig.suptitle(title or f"{scene.name} at q = ({', '.join(f'{v:.3g}' for v in q)})"
                 + (f"; links: {scene.mesh_source}" if scene.mesh_source else ""), fontsize=9)
    return fig


def png_bytes(scene: Scene, q=None, dpi: int = 110, **kw) -> bytes:
    fig = render_figure(scene, q, **kw)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def write_png(scene: Scene, path: str | Path, q=None, dpi: int = 110, **kw) -> Path:
    """Render and write atomically (complete or not at all)."""
    from ..._util.atomic import atomic_write

    return atomic_write(path, png_bytes(scene, q, dpi=dpi, **kw))
