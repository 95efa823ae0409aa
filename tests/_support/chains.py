"""Random serial chains as URDF text, for property tests (random axes and origins, mixed
revolute/prismatic joints, random physically consistent inertias)."""
from __future__ import annotations

import numpy as np

from linearity._util.pin import pin
from linearity.model.prepare import _prepare_urdf
from linearity.model.robot import from_pinocchio
from linearity.testing.reference import planar_3r_le


def _rpy(rng):
    return rng.uniform(-np.pi, np.pi, 3)


def random_inertia(rng, mass_range=(0.5, 5.0)):
    """(mass, com, inertia about com as 6 URDF numbers) of a random solid: principal moments
    from a random box, rotated randomly — always physically consistent."""
    m = rng.uniform(*mass_range)
    dims = rng.uniform(0.05, 0.5, 3)
    a, b, c = dims
    I = m / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    Rm = pin.rpy.rpyToMatrix(*_rpy(rng))
    I = Rm @ I @ Rm.T
    com = rng.uniform(-0.2, 0.2, 3)
    return m, com, I


def random_chain_urdf(seed: int, n: int, prismatic_prob: float = 0.3, aligned: bool = False) -> str:
    rng = np.random.default_rng(seed)
    parts = ['<robot name="chain">', '<link name="base"/>']
    for k in range(1, n + 1):
        m, com, I = random_inertia(rng)
        parts.append(
            f'<link name="l{k}"><inertial><origin xyz="{com[0]} {com[1]} {com[2]}" rpy="0 0 0"/>'
            f'<mass value="{m}"/><inertia ixx="{I[0,0]}" ixy="{I[0,1]}" ixz="{I[0,2]}" iyy="{I[1,1]}" '
            f'iyz="{I[1,2]}" izz="{I[2,2]}"/></inertial></link>')
        prism = rng.uniform() < prismatic_prob
        xyz = rng.uniform(-0.4, 0.4, 3)
        rpy = _rpy(rng)
        if aligned:
            axis = np.eye(3)[rng.integers(3)]
        else:
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
        parent = "base" if k == 1 else f"l{k - 1}"
        jt = "prismatic" if prism else "revolute"
        lo, hi = (-0.3, 0.5) if prism else (-2.5, 2.0)
        parts.append(
            f'<joint name="j{k}" type="{jt}"><parent link="{parent}"/><child link="l{k}"/>'
            f'<origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}" rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/>'
            f'<axis xyz="{axis[0]} {axis[1]} {axis[2]}"/>'
            f'<limit lower="{lo}" upper="{hi}" effort="10" velocity="1"/></joint>')
    parts.append("</robot>")
    return "\n".join(parts)


def random_chain(seed: int, n: int, **kw):
    """A :class:`linearity.Robot` for a random chain."""
    text = random_chain_urdf(seed, n, **kw)
    xml, cont = _prepare_urdf(text, "random chain")
    model = pin.buildModelFromXML(xml)
    return from_pinocchio(model, name=f"chain{seed}", urdf_text=text, continuous=cont)


def planar_3r(seed: int):
    """A planar 3R arm (report Fig. 2.3) with random dimensions; motion plane vertical.

    Returns ``(robot, dims)`` with dims = dict(a12, a23, m, x, y) (lists of 3)."""
    rng = np.random.default_rng(seed)
    a12, a23 = rng.uniform(0.2, 0.8, 2)
    links, joints = [], []
    ms, xs, ys = [], [], []
    origins = [(0.0, "1.5707963267948966 0 0"), (a12, "0 0 0"), (a23, "0 0 0")]
    for k in range(3):
        m, _, I = random_inertia(rng)
        com = np.array([rng.uniform(-0.3, 0.5), rng.uniform(-0.1, 0.1), rng.uniform(-0.05, 0.05)])
        ms.append(m); xs.append(com[0]); ys.append(com[1])
        links.append(
            f'<link name="l{k + 1}"><inertial><origin xyz="{com[0]} {com[1]} {com[2]}"/>'
            f'<mass value="{m}"/><inertia ixx="{I[0,0]}" ixy="{I[0,1]}" ixz="{I[0,2]}" iyy="{I[1,1]}" '
            f'iyz="{I[1,2]}" izz="{I[2,2]}"/></inertial></link>')
        a, rpy = origins[k]
        parent = "base" if k == 0 else f"l{k}"
        joints.append(f'<joint name="j{k + 1}" type="continuous"><parent link="{parent}"/><child link="l{k + 1}"/>'
                      f'<origin xyz="{a} 0 0" rpy="{rpy}"/><axis xyz="0 0 1"/></joint>')
    text = '<robot name="p3r"><link name="base"/>' + "".join(links) + "".join(joints) + "</robot>"
    xml, cont = _prepare_urdf(text, "planar 3R")
    model = pin.buildModelFromXML(xml)
    robot = from_pinocchio(model, name="planar3r", urdf_text=text, continuous=cont)
    return robot, dict(a12=a12, a23=a23, m=ms, x=xs, y=ys)


def le_eq_2_41(a12, a23, m, x, y):
    """docs/method.md §5.6 (report eq. 2.41, OCR cleaned), g = 10, R = [0, 2π]³."""
    return planar_3r_le(a12, a23, m, x, y)


def random_tree(seed: int, parents: list[int], prismatic_prob: float = 0.3):
    """A random fixed-base tree: joint k (0-based) hangs from joint ``parents[k]`` (−1 = the
    base); random axes, origins and consistent inertias as in :func:`random_chain`."""
    rng = np.random.default_rng(seed)
    parts = ['<robot name="tree">', '<link name="base"/>']
    for k, p in enumerate(parents):
        m, com, I = random_inertia(rng)
        parts.append(
            f'<link name="l{k + 1}"><inertial><origin xyz="{com[0]} {com[1]} {com[2]}" rpy="0 0 0"/>'
            f'<mass value="{m}"/><inertia ixx="{I[0,0]}" ixy="{I[0,1]}" ixz="{I[0,2]}" iyy="{I[1,1]}" '
            f'iyz="{I[1,2]}" izz="{I[2,2]}"/></inertial></link>')
        prism = rng.uniform() < prismatic_prob
        xyz = rng.uniform(-0.4, 0.4, 3)
        rpy = _rpy(rng)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        parent = "base" if p < 0 else f"l{p + 1}"
        jt = "prismatic" if prism else "revolute"
        lo, hi = (-0.3, 0.5) if prism else (-2.5, 2.0)
        parts.append(
            f'<joint name="j{k + 1}" type="{jt}"><parent link="{parent}"/><child link="l{k + 1}"/>'
            f'<origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}" rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/>'
            f'<axis xyz="{axis[0]} {axis[1]} {axis[2]}"/>'
            f'<limit lower="{lo}" upper="{hi}" effort="10" velocity="1"/></joint>')
    parts.append("</robot>")
    text = "\n".join(parts)
    xml, cont = _prepare_urdf(text, "random tree")
    model = pin.buildModelFromXML(xml)
    return from_pinocchio(model, name=f"tree{seed}", urdf_text=text, continuous=cont)
