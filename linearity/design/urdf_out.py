"""Write an optimised robot as a URDF (edited as XML), so that it loads back with the same π.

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

from .._util.atomic import atomic_write
from .._util.errors import UserError
from ..model import params as P


def _floats(el, attr: str, default: str) -> np.ndarray:
    text = el.get(attr) if el is not None else None
    return np.array([float(x) for x in (text or default).split()])


def _rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF ``rpy`` (fixed axes x, y, z): ``R = Rz(y) Ry(p) Rx(r)``."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _link_params(link) -> np.ndarray:
    """Report-order parameters of a URDF ``<link>`` element's own inertial, in the link frame."""
    ine = link.find("inertial")
    mass = None if ine is None else ine.find("mass")
    if mass is None or mass.get("value") is None:
        return np.zeros(10)
    origin = ine.find("origin")
    c = _floats(origin, "xyz", "0 0 0")
    R = _rpy_matrix(_floats(origin, "rpy", "0 0 0"))
    el = ine.find("inertia")
    v = [0.0] * 6 if el is None else [float(el.get(k, "0")) for k in _INERTIA_KEYS]
    Ic = np.array([[v[0], v[1], v[2]], [v[1], v[3], v[4]], [v[2], v[4], v[5]]])
    return P.report_vector(float(mass.get("value")), c, R @ Ic @ R.T)


def _set_inertial(link, mass: float, com: np.ndarray, Ic: np.ndarray) -> None:
    """Replace the ``<inertial>`` of a ``<link>`` element: origin at the CoM, ``rpy = 0``."""
    import xml.etree.ElementTree as ET
    old = link.find("inertial")
    ine = ET.Element("inertial")
    ine.text, ine.tail = "\n      ", "\n    " if old is None else old.tail
    ET.SubElement(ine, "origin", xyz=" ".join(repr(float(x)) for x in com), rpy="0 0 0").tail = "\n      "
    ET.SubElement(ine, "mass", value=repr(float(mass))).tail = "\n      "
    vals = (Ic[0, 0], Ic[0, 1], Ic[0, 2], Ic[1, 1], Ic[1, 2], Ic[2, 2])
    ET.SubElement(ine, "inertia", {k: repr(float(x)) for k, x in zip(_INERTIA_KEYS, vals)}).tail = "\n    "
    if old is None:
        link.insert(0, ine)
    else:
        link[list(link).index(old)] = ine


def _move_origins(root, robot, shifts: dict[int, np.ndarray]) -> None:
    """Move the URDF origins of joints ``k`` (0-based) by ``shifts[k]`` (m, in Pinocchio's
    parent frame ``B_parent``).  Pinocchio's placement is ``T_pf · origin`` (``T_pf``: the fixed
    joints between ``B_parent`` and the URDF parent link), so the URDF translation moves by
    ``R_pfᵀ shift``."""
    import xml.etree.ElementTree as ET
    joints = {jt.get("name"): jt for jt in root.findall("joint")}   # not <transmission><joint>
    for k, shift in shifts.items():
        jt = joints.get(robot.joint_names[k])
        if jt is None:
            raise UserError(f"joint '{robot.joint_names[k]}' is not in the URDF")
        origin = jt.find("origin")
        if origin is None:
            origin = ET.SubElement(jt, "origin", xyz="0 0 0", rpy="0 0 0")
        xyz = _floats(origin, "xyz", "0 0 0")
        R = _rpy_matrix(_floats(origin, "rpy", "0 0 0"))
        R_pf = np.asarray(robot.model.jointPlacements[k + 1].rotation) @ R.T
        origin.set("xyz", " ".join(repr(float(x)) for x in xyz + R_pf.T @ np.asarray(shift, float)))


def optimised_urdf_text(robot, pi_after: np.ndarray, name: str | None = None,
                        shifts: dict[int, np.ndarray] | None = None) -> str:
    """URDF text of ``robot`` with its moving bodies carrying ``pi_after`` (10N, report order)
    and the origins of joints ``k`` (0-based) moved by ``shifts[k]`` (m, parent frame).

    The robot's URDF is edited as XML (standard library): only the ``<inertial>`` of the
    changed links and the moved joint origins change, every other element stays as it was."""
    import xml.etree.ElementTree as ET

    pi_after = np.asarray(pi_after, dtype=float).reshape(robot.n, 10)
    pi_before = robot.pi.reshape(robot.n, 10)
    src = robot.source if robot.source and Path(robot.source).is_file() else None
    try:
        # the text the robot was loaded from (a .xacro expanded), else its file
        text = robot.urdf_text or (Path(src).read_text(encoding="utf-8") if src is not None else "")
        parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))   # keep the comments
        root = ET.fromstring(text, parser=parser)
    except (OSError, UnicodeDecodeError, ET.ParseError) as e:
        raise UserError(f"cannot read {robot.source or 'the robot URDF'} as XML: {e}") from None
    links = {lk.get("name"): lk for lk in root.findall("link")}
    for k in range(robot.n):
        delta = pi_after[k] - pi_before[k]
        if not np.any(delta):
            continue
        lname = robot.link_names[k]
        if lname not in links:
            raise UserError(f"link '{lname}' of joint {robot.joint_names[k]} is not in the URDF")
        own = _link_params(links[lname]) + delta
        if own[9] <= 0:
            raise UserError(f"the optimised link '{lname}' would have mass {own[9]:g} kg in the URDF; "
                            "its merged fixed children carry more mass than the design allows")
        probs = P.consistency_problems(own)
        if probs:
            warnings.warn(f"the URDF link '{lname}' on its own (without its fixed children) is not "
                          f"physically consistent ({'; '.join(probs)}); the merged body is",
                          P.PhysicalConsistencyWarning, stacklevel=2)
        li = P.LinkInertia.from_report(own)
        _set_inertial(links[lname], li.mass, li.com, 0.5 * (li.inertia_com + li.inertia_com.T))
    if shifts:
        _move_origins(root, robot, shifts)
    if name:
        root.set("name", name)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_urdf(robot, pi_after: np.ndarray, path: str | Path, name: str | None = None,
               shifts: dict[int, np.ndarray] | None = None) -> Path:
    """Write the optimised URDF to ``path`` atomically (joint origins moved by ``shifts``,
    see :func:`optimised_urdf_text`); returns the path."""
    path = Path(path)
    text = optimised_urdf_text(robot, pi_after, name=name, shifts=shifts)
    atomic_write(path, text)
    return path
