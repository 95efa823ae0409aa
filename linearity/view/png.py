"""A scene as a PNG, headless: matplotlib's 3D axes on the Agg backend.

All triangles go into one ``Poly3DCollection`` (so that matplotlib depth-sorts them together)
with flat Lambert shading from a light at the viewer's upper left; lines (axes, rails, springs)
and CoM markers are drawn on top of the solids so that they stay visible.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .scene import Scene


def _world_points(T: list[np.ndarray], frame: int, P: np.ndarray) -> np.ndarray:
    M = T[frame]
    return P @ M[:3, :3].T + M[:3, 3]


def render_figure(scene: Scene, q=None, elev: float = 22.0, azim: float = -60.0, size=(7.0, 6.0),
                  title: str | None = None):
    """The matplotlib figure of ``scene`` at ``q`` (default ``scene.q``)."""
    from ..files import pyplot
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    plt = pyplot()
    q = scene.q if q is None else np.asarray(q, float)
    T = scene.world(q)
    fig = plt.figure(figsize=size)
    ax = fig.add_subplot(111, projection="3d", computed_zorder=False)
    tris, cols = [], []
    el, az = np.radians(elev), np.radians(azim)
    view = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    light = view + np.array([0.0, 0.0, 0.6])
    light /= np.linalg.norm(light)
    pts = [np.zeros((1, 3))]
    for m in scene.meshes:
        W = _world_points(T, m.frame, m.V)
        pts.append(W)
        tri = W[m.F]
        nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        ln = np.linalg.norm(nrm, axis=1)
        ln[ln == 0] = 1.0
        shade = 0.35 + 0.65 * np.abs(nrm @ light) / ln
        base = np.asarray(m.rgba[:3], float)
        c = np.clip(base[None, :] * shade[:, None], 0, 1)
        tris.append(tri)
        cols.append(np.column_stack([c, np.full(len(c), m.rgba[3] if len(m.rgba) > 3 else 1.0)]))
    if tris:
        pc = Poly3DCollection(np.concatenate(tris), facecolors=np.concatenate(cols), edgecolors="none",
                              linewidths=0.0, zorder=1)
        ax.add_collection3d(pc)
    for ln_ in scene.lines:
        a = _world_points(T, ln_.fa, ln_.a[None, :])[0]
        b = _world_points(T, ln_.fb, ln_.b[None, :])[0]
        pts.append(np.vstack([a, b]))
        style = "--" if ln_.group == "spring" else "-"
        ax.plot(*np.column_stack([a, b]), style, color=ln_.rgba[:3], lw=ln_.width, zorder=3)
    for g, mk in (("com_before", "o"), ("com_after", "X")):
        ms = [m for m in scene.markers if m.group == g]
        if ms:
            P = np.array([_world_points(T, m.frame, m.p[None, :])[0] for m in ms])
            pts.append(P)
            ax.scatter(*P.T, color=ms[0].rgba[:3], marker=mk, s=ms[0].size ** 2, depthshade=False, zorder=4,
                       label="CoM before" if g == "com_before" else "CoM" + (" after" if any(
                           m.group == "com_before" for m in scene.markers) else ""))
    P = np.vstack(pts)
    lo, hi = P.min(axis=0), P.max(axis=0)
    c = 0.5 * (lo + hi)
    r = 0.5 * float(np.max(hi - lo)) * 1.05 or 0.5
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(title or f"{scene.name} at q = ({', '.join(f'{v:.3g}' for v in q)})", fontsize=9)
    if any(m.group == "com_before" for m in scene.markers) or scene.markers:
        ax.legend(loc="upper left", fontsize=7)
    return fig


def write_png(scene: Scene, path: str | Path, q=None, dpi: int = 110, **kw) -> Path:
    """Render and save atomically (complete or not at all)."""
    from ..files import save_figure

    fig = render_figure(scene, q, **kw)
    return save_figure(fig, path, dpi=dpi)
