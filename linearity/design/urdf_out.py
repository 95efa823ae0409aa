"""Write an optimised robot as a URDF (yourdfpy), so that it loads back with the same π.

Pinocchio's body of moving joint k is the joint's URDF child link **plus** every link hung
below it by fixed (or locked) joints, all expressed in the joint frame ``B_k``.  The design
changes that body's parameters from π_k to π_k*; the writer adds the difference
``Δ_k = π_k* − π_k`` (report order, about ``O_k``, in ``B_k``, the URDF child-link frame) to
the child link's own inertial and leaves every other link untouched, so the merged body
becomes exactly π_k*.  The child link's new ``<inertial>`` is written with the centre of mass
as origin (``rpy = 0``) and the inertia about it.  Locked joints stay in the file as they were
(load the file with the same ``lock``).  The file is written atomically (temp file + rename).
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from .._util.errors import UserError
from .._util.files import atomic_write
from ..model import params as P


def _link_params(link) -> np.ndarray:
    """Report-order parameters of a yourdfpy link's own inertial, in the link frame."""
    ine = link.inertial
    if ine is None or ine.mass is None:
        return np.zeros(10)
    T = np.eye(4) if ine.origin is None else np.asarray(ine.origin, dtype=float)
    R, c = T[:3, :3], T[:3, 3]
    Ic = np.zeros((3, 3)) if ine.inertia is None else np.asarray(ine.inertia, dtype=float)
    return P.report_vector(float(ine.mass), c, R @ Ic @ R.T)


def _move_origins(urdf, robot, shifts: dict[int, np.ndarray]) -> None:
    """Move the URDF origins of joints ``k`` (0-based) by ``shifts[k]`` (m, in Pinocchio's
    parent frame ``B_parent``).  Pinocchio's placement is ``T_pf · origin`` (``T_pf``: the fixed
    joints between ``B_parent`` and the URDF parent link), so the URDF translation moves by
    ``R_pfᵀ shift``."""
    joints = {jt.name: jt for jt in urdf.robot.joints}
    for k, shift in shifts.items():
        jt = joints.get(robot.joint_names[k])
        if jt is None:
            raise UserError(f"joint '{robot.joint_names[k]}' is not in the URDF")
        T = np.eye(4) if jt.origin is None else np.asarray(jt.origin, dtype=float).copy()
        R_pf = np.asarray(robot.model.jointPlacements[k + 1].rotation) @ T[:3, :3].T
        T[:3, 3] = T[:3, 3] + R_pf.T @ np.asarray(shift, float)
        jt.origin = T


def optimised_urdf_text(robot, pi_after: np.ndarray, name: str | None = None,
                        shifts: dict[int, np.ndarray] | None = None) -> str:
    """URDF text of ``robot`` with its moving bodies carrying ``pi_after`` (10N, report order)
    and the origins of joints ``k`` (0-based) moved by ``shifts[k]`` (m, parent frame)."""
    import yourdfpy

    pi_after = np.asarray(pi_after, dtype=float).reshape(robot.n, 10)
    pi_before = robot.pi.reshape(robot.n, 10)
    src = robot.source if robot.source and Path(robot.source).is_file() else None
    try:
        kw = dict(build_scene_graph=False, build_collision_scene_graph=False,
                  load_meshes=False, load_collision_meshes=False)
        if src is not None:
            urdf = yourdfpy.URDF.load(src, **kw)
        else:
            import io
            urdf = yourdfpy.URDF.load(io.StringIO(robot.urdf_text), **kw)
    except Exception as e:  # yourdfpy raises a variety of parser errors
        raise UserError(f"cannot read {robot.source or 'the robot URDF'} with yourdfpy: {e}") from None
    links = {lk.name: lk for lk in urdf.robot.links}
    for k in range(robot.n):
        delta = pi_after[k] - pi_before[k]
        if not np.any(delta):
            continue
        lname = robot.link_names[k]
        if lname not in links:
            raise UserError(f"link '{lname}' of joint {robot.joint_names[k]} is not in the URDF")
        link = links[lname]
        own = _link_params(link) + delta
        if own[9] <= 0:
            raise UserError(f"the optimised link '{lname}' would have mass {own[9]:g} kg in the URDF; "
                            "its merged fixed children carry more mass than the design allows")
        probs = P.consistency_problems(own)
        if probs:
            warnings.warn(f"the URDF link '{lname}' on its own (without its fixed children) is not "
                          f"physically consistent ({'; '.join(probs)}); the merged body is",
                          P.PhysicalConsistencyWarning, stacklevel=2)
        li = P.LinkInertia.from_report(own)
        T = np.eye(4)
        T[:3, 3] = li.com
        Ic = 0.5 * (li.inertia_com + li.inertia_com.T)
        if link.inertial is None:
            link.inertial = yourdfpy.Inertial(mass=float(li.mass), inertia=Ic, origin=T)
        else:
            link.inertial.mass = float(li.mass)
            link.inertial.inertia = Ic
            link.inertial.origin = T
    if shifts:
        _move_origins(urdf, robot, shifts)
    if name:
        urdf.robot.name = name
    text = urdf.write_xml_string()
    return text.decode("utf-8") if isinstance(text, bytes) else text


def write_urdf(robot, pi_after: np.ndarray, path: str | Path, name: str | None = None,
               shifts: dict[int, np.ndarray] | None = None) -> Path:
    """Write the optimised URDF to ``path`` atomically (joint origins moved by ``shifts``,
    see :func:`optimised_urdf_text`); returns the path."""
    path = Path(path)
    text = optimised_urdf_text(robot, pi_after, name=name, shifts=shifts)
    atomic_write(path, text)
    return path
