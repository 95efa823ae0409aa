"""Random serial chains as URDF text, for property tests (random axes and origins, mixed
revolute/prismatic joints, random physically consistent inertias)."""
from __future__ import annotations

import numpy as np

from linearity.models import from_pinocchio, _prepare_urdf
from linearity._pin import pin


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
