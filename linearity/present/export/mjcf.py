"""MuJoCo export: a :class:`~linearity.model.robot.Robot` as an MJCF file with the same H, C, G.

What is written (from the robot's Pinocchio model, so that fixed and locked joints are already
welded: each moving joint's body carries its child link plus everything hung below it by fixed
joints, and a design's bolt-on bodies are in the inertials as in its URDF):

* one ``<body>`` per moving joint ``j``, nested as the kinematic tree, at the joint placement
  (``pos``, ``quat`` w-x-y-z) in its parent's frame; the body frame is ``B_j``;
* its ``<inertial>``: mass, CoM (``pos``) and the inertia about the CoM in ``B_j``
  (``fullinertia = Ixx Iyy Izz Ixy Ixz Iyz``);
* a ``hinge`` or ``slide`` joint along the joint axis (in ``B_j``) with its limits (``range``;
  continuous joints unlimited); ``armature`` = the actuators' reflected rotor inertia
  ``I_r G²``, ``damping`` = viscous ``Fv``, ``frictionloss`` = Coulomb ``Fc``
  (:mod:`linearity.model.actuators`; 0 without ``--actuators``);
* one ``<motor>`` actuator per joint: ``gear`` = the gear ratio G (1 without actuators), so
  that ``ctrl`` is the motor-side torque and the joint torque is ``G·ctrl``; ``ctrlrange`` =
  ``±effort/G`` from the URDF effort limit (unlimited where the URDF gives 0);
* the URDF's visual geometry (``group 1``, no contacts) and collision geometry (``group 3``,
  ``contype = conaffinity = 1``): boxes, cylinders, spheres and meshes, placed by Pinocchio's
  body frames; every mesh is written as binary STL into ``<name>_meshes/`` beside the MJCF
  (COLLADA and other formats converted, the URDF scale kept as the mesh ``scale``), so the
  output set is self-contained.  ``package://`` files resolve through
  :func:`linearity.model.packages.resolve_uri`; a mesh that cannot be found or read is a
  :class:`~linearity.present.view.meshes.MeshWarning` (visuals fall back to capsules, the collision
  geom is left out);
* capsules between joint origins when the URDF has no visual geometry (a picture only;
  ``inertiafromgeom="false"`` — geometry never changes the inertias);
* each spring (:class:`linearity.model.springs.Spring`) as a spatial tendon between two sites, the
  attachment points on the proximal and distal links, with ``stiffness = k`` and
  ``springlength = l0 l0`` (MuJoCo's default −1 would mean "the length at qpos0"): MuJoCo's
  tendon spring force ``−k (l − l0)`` along the tendon is the toolkit's ``∂U/∂q`` (eq. 2.12);
* gravity (``<option gravity>``); contacts on, with every parent–child body pair excluded
  (``<contact><exclude>``), so that only non-adjacent links (and the base) can collide.

Writing the XML needs only the standard library; loading or checking it needs the ``mujoco``
package (``pip install -e ".[mujoco]"``).  In MuJoCo, ``mj_fullM`` is ``H(q)``; with ``q̇ = 0``
``qfrc_bias`` is the gravity part of ``G`` and ``−qfrc_passive`` the spring part.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from ..._util.errors import UserError
from ..._util.pin import pin


class MujocoMissingError(UserError):
    """The optional ``mujoco`` package is needed."""


def require_mujoco():
    """Import ``mujoco`` or raise a one-line :class:`MujocoMissingError` naming the extra."""
    try:
        import mujoco  # type: ignore[import-untyped]
    except ImportError:
        raise MujocoMissingError("export needs the mujoco package: pip install -e \".[mujoco]\" "
                                 "(or pip install mujoco)") from None
    return mujoco


def _f(x: float) -> str:
    return repr(float(x))


def _vec(v) -> str:
    return " ".join(_f(x) for x in np.asarray(v, dtype=float).reshape(-1))


def _proximal(robot, s) -> int:
    fl = getattr(s, "from_link", None)
    return int(robot.model.parents[s.link]) if fl is None else int(fl)


def mjcf_text(robot, name: str | None = None, capsule_radius: float = 0.02, check: bool = True,
              meshes: bool = False) -> str:
    """The MJCF XML of ``robot`` (module docstring) without the mesh files (``meshes=False``
    leaves URDF meshes out); pure XML writing, no MuJoCo needed.  ``check``: validate
    ``robot.springs`` (:func:`linearity.model.springs.check_springs`)."""
    return mjcf_files(robot, name=name, capsule_radius=capsule_radius, check=check, meshes=meshes)[0]


def mjcf_files(robot, name: str | None = None, capsule_radius: float = 0.02, check: bool = True,
               meshes: bool = True, mesh_dir: str = "meshes") -> tuple[str, dict[str, bytes]]:
    """``(MJCF text, {relative file name: bytes})``: the model and its mesh files (binary
    STL under ``mesh_dir/``, referenced relative to the MJCF's folder)."""
    from ...model.springs import check_springs, joint_axis

    model = robot.model
    root = ET.Element("mujoco", model=name or robot.name)
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    ET.SubElement(root, "option", gravity=_vec(robot.gravity))
    ET.SubElement(root, "default").append(ET.Element("geom", contype="0", conaffinity="0",
                                                      rgba="0.6 0.65 0.75 1"))
    asset = ET.SubElement(root, "asset")
    world = ET.SubElement(root, "worldbody")
    bodies: dict[int, ET.Element] = {0: world}
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(int(model.parents[j]), []).append(j)

    def add(j: int, parent_el: ET.Element) -> None:
        pl = model.jointPlacements[j]
        quat = pin.Quaternion(np.asarray(pl.rotation)).coeffs()  # x y z w
        b = ET.SubElement(parent_el, "body", name=robot.link_names[j - 1],
                          pos=_vec(pl.translation), quat=_vec([quat[3], quat[0], quat[1], quat[2]]))
        bodies[j] = b
        ine = model.inertias[j]
        Ic = np.asarray(ine.inertia)
        ET.SubElement(b, "inertial", pos=_vec(ine.lever), mass=_f(ine.mass),
                      fullinertia=_vec([Ic[0, 0], Ic[1, 1], Ic[2, 2], Ic[0, 1], Ic[0, 2], Ic[1, 2]]))
        kind, axis = joint_axis(model, j)
        k = j - 1
        jattr = {"name": robot.joint_names[k], "type": "hinge" if kind == "revolute" else "slide",
                 "axis": _vec(axis), "damping": _f(drive["damping"][k]), "armature": _f(drive["armature"][k]),
                 "frictionloss": _f(drive["frictionloss"][k])}
        if not robot.continuous[k]:
            jattr["range"] = _vec([robot.lower[k], robot.upper[k]])
        ET.SubElement(b, "joint", **jattr)
        if not geoms.visual:
            for c in children.get(j, []):
                t = np.asarray(model.jointPlacements[c].translation)
                if np.linalg.norm(t) > 1e-6:
                    ET.SubElement(b, "geom", type="capsule", size=_f(capsule_radius), fromto=_vec([0, 0, 0, *t]))
            if not children.get(j):
                ET.SubElement(b, "geom", type="sphere", size=_f(capsule_radius * 1.5), pos=_vec(ine.lever))
        for c in children.get(j, []):
            add(c, b)

    drive = _drive(robot)
    from .geometry import urdf_geometry
    geoms: Any = urdf_geometry(robot, mesh_dir) if meshes else _NoGeometry()
    for j in children.get(0, []):
        add(j, world)
    geoms.attach(bodies, asset)
    if not len(asset):
        root.remove(asset)
    _contacts_and_motors(robot, root, drive)
    springs = check_springs(robot) if check else list(robot.springs)
    if springs:
        _spring_tendons(robot, springs, bodies, ET.SubElement(root, "tendon"))
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n", geoms.files


def _spring_tendons(robot, springs, bodies: dict[int, ET.Element], tendon: ET.Element) -> None:
    """One spatial tendon per spring.  Ideal: ``springlength = l0 l0``.  A direct part:
    stiffness ``count k``, ``springlength = 0 λ`` (λ = l0 − F0/k: the pull ``count k (l − λ)``,
    exact while the part is stretched beyond l0; MuJoCo has no jump to F0 at l0).  A pulley
    mount: site H on the body link, a cylinder of the pulley's radius at P (axis normal to the
    plane H, P, A at the centre of the joint limits) wrapped on the outer side, site A;
    stiffness ``count k / ratio²``, ``springlength = 0 (h + w0 + λ)`` (h = |H − P|, w0 the
    spring's ``wrap_allowance``, the cable as cut, which a design writes; without it the one of
    :func:`linearity.model.pulley.pulley_summary` over the joint limits).  A
    swivel pulley: a sphere of the pulley's radius at P instead (:func:`_swivel_tendon`)."""
    for i, s in enumerate(springs):
        a, d = f"spring{i + 1}_a", f"spring{i + 1}_b"
        ET.SubElement(bodies[_proximal(robot, s)], "site", name=a, pos=_vec(s.point_prev), size="0.01")
        ET.SubElement(bodies[s.link], "site", name=d, pos=_vec(s.point), size="0.01")
        mount = getattr(s, "mount", None)
        attr: dict[str, Any] = {"name": f"spring{i + 1}", "damping": "0", "width": "0.004",
                                "rgba": "0.9 0.2 0.2 1"}
        if mount is None:
            sp = ET.SubElement(tendon, "spatial", stiffness=_f(s.stiffness),
                               springlength=_vec([s.free_length, s.free_length]), **attr)
            ET.SubElement(sp, "site", site=a)
            ET.SubElement(sp, "site", site=d)
            continue
        lam = s.effective_free_length
        if lam < -1e-12:
            raise UserError(f"{s.label}: its pull k (l − λ) has λ = {lam:g} m < 0 (more initial tension than "
                            "k·l0); MuJoCo's tendon spring cannot pull at zero length: export it behind a pulley")
        if mount == "direct":
            sp = ET.SubElement(tendon, "spatial", stiffness=_f(s.effective_rate),
                               springlength=_vec([0.0, max(lam, 0.0)]), **attr)
            ET.SubElement(sp, "site", site=a)
            ET.SubElement(sp, "site", site=d)
            continue
        _pulley_tendon(robot, s, i, bodies, tendon, attr, (a, d), max(lam, 0.0))


def swivel_sidesite(h_vec: np.ndarray, a_vec: np.ndarray) -> tuple[np.ndarray, float, float]:
    """The sidesite direction (unit, body link frame, from P) of a swivel pulley's sphere wrap,
    its worst margin (rad) and the share of the anchor positions ``a_vec`` = A − P ((n, 3)) where
    it holds; ``h_vec`` = H − P.  MuJoCo wraps a sphere round the outside of the angle H P A only
    while the sidesite, projected into the plane of H, P and A, lies in the opposite angle,
    between P − H and P − A (measured: elsewhere the tendon runs straight from H to A).  The
    direction kept maximises the smallest angle to that angle's two sides over the samples (a
    Fibonacci sphere, polished by Nelder–Mead); when no direction holds at every sample (margin
    ≤ 0: the anchor sweeps more than a half-turn about the mount line), the one that holds at
    the most."""
    from scipy.optimize import minimize
    a_vec = np.atleast_2d(np.asarray(a_vec, float))
    u = -np.asarray(h_vec, float) / np.linalg.norm(h_vec)
    D = a_vec / np.linalg.norm(a_vec, axis=1)[:, None]
    c = np.clip(D @ u, -1.0, 1.0)
    V = D - c[:, None] * u
    V /= np.maximum(np.linalg.norm(V, axis=1), 1e-300)[:, None]
    theta = np.arccos(c)

    def margins(S: np.ndarray) -> np.ndarray:        # (m, n): each direction's margin at each sample
        S = np.atleast_2d(S) / np.linalg.norm(np.atleast_2d(S), axis=1)[:, None]
        phi = np.arctan2(-(S @ V.T), np.repeat((S @ u)[:, None], len(V), axis=1))
        return np.minimum(phi, np.pi - theta[None, :] - phi)

    k = np.arange(2000) + 0.5
    z = 1 - 2 * k / 2000
    r = np.sqrt(1 - z * z)
    cand = np.column_stack([r * np.cos(np.pi * (1 + 5 ** 0.5) * k), r * np.sin(np.pi * (1 + 5 ** 0.5) * k), z])
    M = margins(cand)
    worst = M.min(axis=1)
    if worst.max() > 0:
        best = cand[int(np.argmax(worst))]
        res = minimize(lambda x: -float(margins(x).min()), best, method="Nelder-Mead",
                       options={"xatol": 1e-8, "fatol": 1e-10})
        x = res.x if -res.fun > worst.max() else best
    else:
        share = (M > 0).mean(axis=1)
        x = cand[int(np.lexsort((worst, share))[-1])]
    m = margins(x)[0]
    return x / np.linalg.norm(x), float(m.min()), float((m > 0).mean())


def _swivel_tendon(robot, s, i: int, bodies, tendon, attr: dict, sites: tuple[str, str], lam: float) -> None:
    """The tendon H → pulley sphere at P → A of a swivel pulley (see :func:`_spring_tendons`):
    MuJoCo's sphere wrap runs in the plane through the centre and both ends, the swivel's
    geometry; the sidesite from :func:`swivel_sidesite` over the joint limits (an XML comment
    says where it cannot hold)."""
    from ...index.region import check_region
    from ...model.pulley import anchor_positions, body_link, pulley_summary, region_samples
    region = check_region(robot, None)
    summ = pulley_summary(robot, s, region)
    bl = body_link(robot, s)
    hv = s.hook - s.pulley
    side, margin, share = swivel_sidesite(hv, anchor_positions(robot, s, region_samples(robot, region, 256, seed=11)))
    hook, wrap, sidesite = f"spring{i + 1}_hook", f"spring{i + 1}_pulley", f"spring{i + 1}_side"
    rho = s.pulley_radius
    ET.SubElement(bodies[bl], "site", name=hook, pos=_vec(s.hook), size="0.01")
    ET.SubElement(bodies[bl], "site", name=sidesite, pos=_vec(s.pulley + 3.0 * rho * side), size="0.002")
    ET.SubElement(bodies[bl], "geom", name=wrap, type="sphere", size=_f(rho), pos=_vec(s.pulley),
                  rgba="0.3 0.3 0.3 1")
    length = float(np.linalg.norm(hv)) + summ["wrap_allowance"] + lam
    if margin <= 0:
        tendon.append(ET.Comment(f" {s.label}: a swivel pulley whose anchor sweeps more than a half-turn about its "
                                 "mount line; MuJoCo's sphere wrap needs its fixed sidesite in the angle opposite "
                                 f"H P A (this one holds at {share:.0%} of the joint limits' samples) and runs the "
                                 "tendon straight where it is not (the toolkit's pulley_force is the reference "
                                 "there) "))
    sp = ET.SubElement(tendon, "spatial", stiffness=_f(s.effective_rate), springlength=_vec([0.0, length]), **attr)
    anchor = sites[1] if s.body == "from" else sites[0]
    ET.SubElement(sp, "site", site=hook)
    ET.SubElement(sp, "geom", geom=wrap, sidesite=sidesite)
    ET.SubElement(sp, "site", site=anchor)


def _pulley_tendon(robot, s, i: int, bodies, tendon, attr: dict, sites: tuple[str, str], lam: float) -> None:
    """The tendon H → pulley cylinder at P → A of a pulley mount (see :func:`_spring_tendons`);
    a swivel pulley: :func:`_swivel_tendon`."""
    if getattr(s, "swivel", False):
        _swivel_tendon(robot, s, i, bodies, tendon, attr, sites, lam)
        return
    from ...index.region import check_region
    from ...model.pulley import body_link, pulley_axis, pulley_summary
    region = check_region(robot, None)
    summ = pulley_summary(robot, s, region)
    bl = body_link(robot, s)
    hv = s.hook - s.pulley
    n = pulley_axis(robot, s)
    rho = s.pulley_radius
    touch, side = _contact_points(hv, n, rho)
    hook, wrap, sidesite = f"spring{i + 1}_hook", f"spring{i + 1}_pulley", f"spring{i + 1}_side"
    meet = f"spring{i + 1}_meets_pulley"
    ET.SubElement(bodies[bl], "site", name=hook, pos=_vec(s.hook), size="0.01")
    ET.SubElement(bodies[bl], "site", name=meet, pos=_vec(s.pulley + touch), size="0.002")
    ET.SubElement(bodies[bl], "site", name=sidesite, pos=_vec(s.pulley + side), size="0.002")
    ET.SubElement(bodies[bl], "geom", name=wrap, type="cylinder", size=_vec([rho, 0.5 * rho]),
                  pos=_vec(s.pulley), zaxis=_vec(n), rgba="0.3 0.3 0.3 1")
    length = float(np.linalg.norm(hv)) + summ["wrap_allowance"] + lam
    sp = ET.SubElement(tendon, "spatial", stiffness=_f(s.effective_rate), springlength=_vec([0.0, length]), **attr)
    anchor = sites[1] if s.body == "from" else sites[0]
    ET.SubElement(sp, "site", site=hook)
    ET.SubElement(sp, "site", site=meet)
    ET.SubElement(sp, "geom", geom=wrap, sidesite=sidesite)
    ET.SubElement(sp, "site", site=anchor)


def _contact_points(hv: np.ndarray, n: np.ndarray, rho: float) -> tuple[np.ndarray, np.ndarray]:
    """A fixed pulley's cable in MuJoCo (relative to P, body link frame): the point where the
    cable from the hook (``hv`` = H − P) meets the pulley, wrapping counter-clockwise about ``n``
    (:func:`linearity.model.pulley.path_length`), just outside it, and the side site, a quarter
    turn further on at twice the radius (the middle of the wraps the design allows,
    ``[WRAP_MARGIN, π − WRAP_MARGIN]``).  The first does not move with the anchor: the tendon
    H → it → the cylinder → A is then the cable at every configuration, where a tendon H →
    cylinder → A with one side site goes straight past the pulley in a hairpin (MuJoCo wraps an
    obstacle, not a pulley)."""
    hp = hv - (hv @ n) * n
    h = float(np.linalg.norm(hp))
    e1 = hp / h
    e2 = np.cross(n, e1)
    ang = math.acos(min(1.0, rho / h))
    touch = (1.0 + 1e-9) * rho * (math.cos(ang) * e1 + math.sin(ang) * e2)
    side = 2.0 * rho * (math.cos(ang + 0.5 * math.pi) * e1 + math.sin(ang + 0.5 * math.pi) * e2)
    return touch, side


def _contacts_and_motors(robot, root: ET.Element, drive: dict[str, np.ndarray]) -> None:
    """``<contact>``: every parent–child body pair excluded; ``<actuator>``: one motor per joint
    (``gear`` G, ``ctrlrange`` ±effort/G where the URDF gives an effort limit)."""
    model = robot.model
    contact = ET.SubElement(root, "contact")
    for j in range(1, model.njoints):
        parent = int(model.parents[j])
        ET.SubElement(contact, "exclude", body1="world" if parent == 0 else robot.link_names[parent - 1],
                      body2=robot.link_names[j - 1])
    act = ET.SubElement(root, "actuator")
    for k in range(robot.n):
        mattr = {"name": f"motor_{robot.joint_names[k]}", "joint": robot.joint_names[k],
                 "gear": _f(drive["gear"][k])}
        if drive["effort"][k] > 0:
            lim = drive["effort"][k] / drive["gear"][k]
            mattr["ctrlrange"] = _vec([-lim, lim])
        ET.SubElement(act, "motor", **mattr)


class _NoGeometry:
    visual: bool = False
    files: dict[str, bytes] = {}

    def attach(self, bodies, asset) -> None:
        return None


def _drive(robot) -> dict[str, np.ndarray]:
    """Per joint: gear, armature (kg·m²), damping (viscous Fv), frictionloss (Coulomb Fc) from
    ``robot.actuators`` (1, 0, 0, 0 without), and the URDF effort limit (joint side)."""
    n = robot.n
    act = robot.actuators
    effort = np.asarray(robot.model.effortLimit, dtype=float).reshape(-1)[:n]
    effort = np.where(np.isfinite(effort) & (effort < 1e300), effort, 0.0)
    if act is None:
        return {"gear": np.ones(n), "armature": np.zeros(n), "damping": np.zeros(n),
                "frictionloss": np.zeros(n), "effort": effort}
    return {"gear": np.asarray(act.gear, float), "armature": np.asarray(act.armature, float),
            "damping": np.asarray(act.Fv, float), "frictionloss": np.asarray(act.Fc, float), "effort": effort}


def load_mjcf(text: str, assets: dict[str, bytes] | None = None):
    """Compile MJCF text (with its mesh files ``assets``) with MuJoCo: ``(MjModel, MjData)``;
    MuJoCo's complaint as a :class:`UserError`."""
    mujoco = require_mujoco()
    try:
        m = mujoco.MjModel.from_xml_string(text, assets or {})
    except ValueError as e:
        raise UserError(f"MuJoCo refuses the model: {str(e).strip().splitlines()[0]}") from None
    return m, mujoco.MjData(m)


def mujoco_dynamics(m, d, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(H, G_gravity, G_spring)`` from MuJoCo at ``q`` with ``q̇ = 0``, in MuJoCo's qpos order:
    ``mj_fullM``, ``qfrc_bias`` and ``−qfrc_passive``."""
    mujoco = require_mujoco()
    d.qpos[:] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    H = np.zeros((m.nv, m.nv))
    try:
        mujoco.mj_fullM(m, d, H)          # MuJoCo ≥ 4
    except TypeError:
        mujoco.mj_fullM(m, H, d.qM)       # MuJoCo 3: (model, dst, qM)
    return H, np.array(d.qfrc_bias), -np.array(d.qfrc_passive)


def joint_order(robot, m) -> np.ndarray:
    """Index array ``p`` with MuJoCo dof ``i`` = toolkit joint ``p[i]`` (matched by name)."""
    mujoco = require_mujoco()
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(m.njnt)]
    return np.array([robot.joint_names.index(nm) for nm in names])


def tendon_spring_forces(m, d) -> np.ndarray:
    """Each tendon's spring part of ``G`` ((ntendon, nv), MuJoCo dof order) after ``mj_forward``:
    ``−J_i f_i`` with ``f_i = k (lo − L)`` below ``lo``, ``k (hi − L)`` above ``hi``, else 0."""
    nt, nv = m.ntendon, m.nv
    J = np.asarray(d.ten_J).reshape(nt, nv) if np.asarray(d.ten_J).size == nt * nv else _dense_ten_J(m, d)
    L = np.asarray(d.ten_length)
    lo, hi = np.asarray(m.tendon_lengthspring).reshape(nt, 2).T
    k = np.asarray(m.tendon_stiffness)
    f = np.where(lo > L, k * (lo - L), np.where(hi < L, k * (hi - L), 0.0))
    return -J * f[:, None]


def _dense_ten_J(m, d) -> np.ndarray:
    """``ten_J`` in MuJoCo's sparse rows (its structure in the model from MuJoCo 4, in the data before)."""
    src = m if hasattr(m, "ten_J_rowadr") else d
    J = np.zeros((m.ntendon, m.nv))
    vals = np.asarray(d.ten_J).reshape(-1)
    for i in range(m.ntendon):
        adr, nnz = int(src.ten_J_rowadr[i]), int(src.ten_J_rownnz[i])
        J[i, np.asarray(src.ten_J_colind)[adr:adr + nnz]] = vals[adr:adr + nnz]
    return J


def check_against_toolkit(robot, text: str, samples: int = 3, seed: int = 0,
                          assets: dict[str, bytes] | None = None) -> dict:
    """Compile ``text`` and compare MuJoCo's H and G (gravity + springs) with Pinocchio's CRBA,
    generalized gravity and :func:`linearity.model.springs.spring_force` at random q.  Returns the
    largest absolute differences ``{"H": …, "G": …}`` (SI).  Pulley mounts are left out of
    ``G`` and compared apart: ``pulley`` (MuJoCo's cylinder wrap against the ideal pull
    ``k_eff |P − A|``, the pulley's force-law error; N·m or N), or absent without one."""
    from ...model.springs import spring_force

    m, d = load_mjcf(text, assets)
    if m.nv != robot.n:
        raise UserError(f"the MJCF has {m.nv} degrees of freedom, {robot.name} has {robot.n}; report this as a bug")
    perm = joint_order(robot, m)
    rng = np.random.default_rng(seed)
    data = robot.model.createData()
    springs = list(robot.springs)
    pul = [i for i, s in enumerate(springs) if getattr(s, "mount", None) == "pulley"]
    # a direct part as MuJoCo has it: its pull while stretched (the real part is slack below l0)
    rest = [s.ideal() if getattr(s, "mount", None) == "direct" else s for i, s in enumerate(springs) if i not in pul]
    worst = {"H": 0.0, "G": 0.0} | ({"pulley": 0.0} if pul else {})
    for _ in range(samples):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        q = np.clip(q, robot.lower, robot.upper)
        Hm, gg, gs = mujoco_dynamics(m, d, q[perm])
        if pul:
            per = tendon_spring_forces(m, d)
            gs = gs - per[pul].sum(axis=0)
            ideal = spring_force(robot, [springs[i].ideal() for i in pul], q)
            worst["pulley"] = max(worst["pulley"], float(np.abs(per[pul].sum(axis=0) - ideal[perm]).max()))
        H = np.asarray(pin.crba(robot.model, data, q))
        H = np.triu(H) + np.triu(H, 1).T + np.diag(_drive(robot)["armature"])
        G = np.asarray(pin.computeGeneralizedGravity(robot.model, data, q)) + (
            spring_force(robot, rest, q) if rest else 0.0)
        worst["H"] = max(worst["H"], float(np.abs(Hm - H[np.ix_(perm, perm)]).max()))
        worst["G"] = max(worst["G"], float(np.abs(gg + gs - G[perm]).max()))
    return worst


def write_mjcf(robot, path: str | Path, name: str | None = None, check: bool = True,
               meshes: bool = True) -> dict:
    """Write ``robot`` as MJCF to ``path`` with its mesh files in ``<stem>_meshes/`` beside it
    (all or nothing).  With ``check`` (default) MuJoCo must be installed: the model is
    compiled and its H (armature included) and G compared with the toolkit's before anything
    is written.  Returns ``{"path", "meshes": [files], "check": {...}}``."""
    from ..._util.atomic import write_output
    from ..._util.outputs import outputs

    path = Path(path)
    if path.suffix.lower() not in (".xml", ".mjcf"):
        raise UserError(f"--output {path}: the file name must end in .xml or .mjcf")
    text, files = mjcf_files(robot, name=name, meshes=meshes, mesh_dir=f"{path.stem}_meshes")
    info: dict = {"path": str(path), "meshes": [str(path.parent / k) for k in files]}
    if check:
        err = check_against_toolkit(robot, text, assets=files)
        scale = max(1.0, float(np.abs(robot.pi).max()))
        if max(err["H"], err["G"]) > 1e-8 * scale:
            raise UserError(f"the MJCF of {robot.name} disagrees with the toolkit (max |ΔH| "
                            f"{err['H']:.3g}, |ΔG| {err['G']:.3g}); report this as a bug")
        info["check"] = err
    with outputs("export") as run:
        for rel, data in files.items():
            staged = run.file(path.parent / rel, "--output mesh")
            assert staged is not None
            write_output(staged, data, "--output mesh")
        staged = run.file(path, "--output")
        assert staged is not None
        write_output(staged, text, "--output")
    return info
