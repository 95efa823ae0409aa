"""A URDF prepared for Pinocchio: urdfdom's requirements filled in, joints locked (named ones
at 0, mimic followers at their reference), mimic joints locked as grippers or kept as coupled
coordinates (:class:`Coupling`), ``continuous`` joints made revolute over [-π, π], unsupported
joint types and closed loops refused."""
from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._util.pin import pin
from .errors import ModelError, ModelNote
from .urdf_check import check_urdf, fill_urdfdom_defaults, refuse_entities


@dataclass
class Mimic:
    """A mimic follower ``q_joint = multiplier · q_driver + offset``, with ``driver`` the root
    of the mimic chain (a joint that mimics no other)."""

    joint: str
    driver: str
    multiplier: float
    offset: float


@dataclass
class Coupling:
    """Coupled coordinates of ``--mimic couple``: the full joint vector (the Pinocchio
    model's N joints) is ``q = A q_r + b`` in terms of the ``n_r`` independent joints
    ``names`` (rad or m); velocities are ``q̇ = A q̇_r``.  Generalized forces reduce by ``Aᵀ``."""

    A: np.ndarray
    b: np.ndarray
    names: list[str]
    mimics: list[Mimic]

    @property
    def n(self) -> int:
        """Number of independent joints n_r."""
        return int(self.A.shape[1])

    def full_q(self, q_r: ArrayLike) -> np.ndarray:
        return self.A @ np.asarray(q_r, dtype=float) + self.b

    def reduce_H(self, H: np.ndarray) -> np.ndarray:
        """``Aᵀ H A`` (n_r × n_r)."""
        return self.A.T @ np.asarray(H) @ self.A

    def reduce_G(self, G: np.ndarray) -> np.ndarray:
        """``Aᵀ G`` (n_r)."""
        return self.A.T @ np.asarray(G)

    def reduce_C(self, C: np.ndarray) -> np.ndarray:
        """The report-layout velocity-product matrix (N × N(N+1)/2, pairs ``i ≤ j``) of the
        reduced coordinates: ``Aᵀ c(q, A q̇_r)`` as n_r × n_r(n_r+1)/2 coefficients of
        ``q̇_ra q̇_rb`` (a ≤ b)."""
        N, n = self.A.shape
        full = [(i, j) for i in range(N) for j in range(i, N)]
        T = np.zeros((N, n, n))
        for p, (i, j) in enumerate(full):
            T += np.asarray(C)[:, p][:, None, None] * np.outer(self.A[i], self.A[j])[None]
        S = T + np.transpose(T, (0, 2, 1))   # 2 × the symmetric part
        cols = [S[:, a, a] / 2 if a == b else S[:, a, b] for a in range(n) for b in range(a, n)]
        return self.A.T @ np.column_stack(cols)

    def describe(self) -> list[str]:
        return [f"{m.joint} = {m.multiplier:g}·{m.driver} + {m.offset:g}" for m in self.mimics]


def mimic_chains(root, source: str) -> dict[str, Mimic]:
    """Every ``<mimic>`` follower that can move, resolved to the root of its chain (``a``
    mimics ``b`` mimics ``c`` → ``a`` in terms of ``c``); an unknown or circular target is an
    error.  ``<mimic>`` on a fixed joint is ignored; the followers of a fixed joint are held at
    their offset (:func:`_prepare`)."""
    direct: dict[str, tuple[str, float, float]] = {}
    names = {j.get("name", "?") for j in root.findall("joint")}
    for j in root.findall("joint"):
        m = j.find("mimic")
        if m is None or j.get("type") == "fixed":   # a fixed joint does not move: its <mimic> is void
            continue
        name, target = j.get("name", "?"), m.get("joint")
        if target not in names:
            raise ModelError(f"joint '{name}' in {source} mimics '{target}', which is not a joint of the robot")
        direct[name] = (str(target), float(m.get("multiplier", 1.0)), float(m.get("offset", 0.0)))
    out: dict[str, Mimic] = {}
    for name in direct:
        mult, off, cur, seen = 1.0, 0.0, name, {name}
        while cur in direct:
            t, m_, o_ = direct[cur]
            mult, off = mult * m_, mult * o_ + off
            if t in seen:
                raise ModelError(f"joint '{name}' in {source}: its <mimic> chain is circular; break it")
            seen.add(t)
            cur = t
        out[name] = Mimic(name, cur, mult, off)
    return out


def _is_leaf_group(root, group: set[str]) -> bool:
    """True when every moving joint below the joints of ``group`` belongs to it: the group
    moves a leaf sub-tree of links (a gripper)."""
    below: dict[str, list] = {}
    for j in root.findall("joint"):
        parent = j.find("parent")
        below.setdefault(parent.get("link") if parent is not None else "", []).append(j)
    joints = {j.get("name"): j for j in root.findall("joint")}
    stack = [joints[g] for g in group if g in joints]
    while stack:
        j = stack.pop()
        if j.get("name") not in group and j.get("type") != "fixed":
            return False
        child = j.find("child")
        stack += below.get(child.get("link") if child is not None else "", [])
    return True


def _bake_joint_value(j, value: float) -> None:
    """Make joint element ``j`` fixed at ``value`` (rad or m): its motion is folded into the
    origin, ``T_origin · T_joint(value)``."""
    if value != 0.0:
        o = j.find("origin")
        if o is None:
            o = ET.SubElement(j, "origin")
        xyz = np.array([float(x) for x in (o.get("xyz") or "0 0 0").split()])
        R = pin.rpy.rpyToMatrix(*[float(x) for x in (o.get("rpy") or "0 0 0").split()])
        ax_el = j.find("axis")
        axis = np.array([float(x) for x in ((ax_el.get("xyz") if ax_el is not None else None) or "1 0 0").split()])
        axis = axis / np.linalg.norm(axis)
        if j.get("type") == "prismatic":
            xyz = xyz + R @ axis * value
        else:
            R = R @ pin.AngleAxis(value, axis).matrix()
        o.set("xyz", " ".join(repr(float(x)) for x in xyz))
        o.set("rpy", " ".join(repr(float(x)) for x in pin.rpy.matrixToRpy(R)))
    j.set("type", "fixed")
    for tag in ("mimic", "limit", "axis"):
        for el in j.findall(tag):
            j.remove(el)


def _lock_values(lock: Sequence[str], mimics: dict[str, Mimic]) -> dict[str, float]:
    """Locked joint → its value: 0 for named joints, ``multiplier · 0 + offset`` for the
    followers of a locked driver, named or not (the mimic's reference position)."""
    values = {jn: 0.0 for jn in lock}
    for m in mimics.values():
        if m.driver in values:
            values[m.joint] = m.multiplier * values[m.driver] + m.offset
    return values


@dataclass
class _Prepared:
    text: str
    continuous: set[str]
    locked: list[str]
    mimics: list[Mimic]
    #: locked joints that are mimic followers or drivers (named by the no-joint error)
    mimic_locked: list[str] = field(default_factory=list)


def _gripper_locks(root, source: str, mimics: dict[str, Mimic], lock: list[str]) -> list[str]:
    """Drivers of mimic groups to lock by default: every group that moves a leaf sub-tree
    (a gripper); a group inside the arm is an error naming the option to use."""
    out: list[str] = []
    for driver in dict.fromkeys(m.driver for m in mimics.values()):
        group = {driver} | {m.joint for m in mimics.values() if m.driver == driver}
        if group <= set(lock) or driver in lock:
            continue
        if not _is_leaf_group(root, group):
            follower = next(m.joint for m in mimics.values() if m.driver == driver)
            raise ModelError(f"joint '{follower}' in {source} mimics '{driver}', which moves more than a "
                             f"gripper; lock them (--lock {driver}) or keep the coupling (--mimic couple)")
        out.append(driver)
    return out


def _prepare(text: str, source: str, lock: Sequence[str] = (), mimic: str | None = "lock",
             auto_lock: bool = False, name: str = "robot") -> _Prepared:
    """Validate a URDF (urdfdom's requirements filled in with warnings), lock joints (named
    ones at 0, mimic followers at their reference), handle the remaining mimic joints
    (``mimic``: ``"lock"`` locks leaf mimic groups when ``auto_lock``, ``"couple"`` keeps them
    as coupled coordinates, ``None`` locks them unless nothing else moves, then couples them,
    with a note; kept joints otherwise become independent with a warning), and turn
    ``continuous`` joints into revolute ones over [-π, π]."""
    refuse_entities(text, source)
    from .._util.run import forced
    from .urdf_check import parse_urdf_xml
    try:
        root = parse_urdf_xml(text, source, force=forced())
    except ET.ParseError as e:
        raise ModelError(f"malformed URDF {source}: {e}") from None
    if root.tag != "robot":
        raise ModelError(f"malformed URDF {source}: the root element is <{root.tag}>, not <robot>")
    fill_urdfdom_defaults(root, source, name)
    check_urdf(root, source)
    all_joints = [j.get("name", "?") for j in root.findall("joint")]
    for jn in lock:
        if jn not in all_joints:
            raise ModelError(f"cannot lock joint '{jn}': {source} has joints " + ", ".join(all_joints))
    mimics = mimic_chains(root, source)
    lock = list(lock)
    if mimic is None:   # the default: lock mimic grippers, unless that leaves nothing that moves
        mimic = "lock"
        if auto_lock and mimics:
            extra = _gripper_locks(root, source, mimics, lock)
            moving = {j.get("name", "?") for j in root.findall("joint") if j.get("type") != "fixed"}
            if extra and moving <= set(_lock_values(lock + extra, mimics)):
                mimic = "couple"
                warnings.warn(f"{name}: only a mimic gripper moves: kept as coupled coordinates "
                              f"({', '.join(extra)} independent; --mimic lock locks it and leaves no joint)",
                              ModelNote, stacklevel=4)
    if auto_lock and mimic == "lock" and mimics:
        extra = _gripper_locks(root, source, mimics, lock)
        if extra:
            values = _lock_values(extra, mimics)
            warnings.warn(f"{name}: locked mimic gripper joints at their reference position: "
                          f"{', '.join(values)} (--lock none keeps them)", ModelNote, stacklevel=4)
            lock += extra
    fixed = [j.get("name", "?") for j in root.findall("joint") if j.get("type") == "fixed"]
    values = _lock_values(lock + [d for d in dict.fromkeys(m.driver for m in mimics.values()) if d in fixed],
                          mimics)
    values = {jn: v for jn, v in values.items() if jn not in fixed}
    kept = [m for jn, m in mimics.items() if jn not in values]
    if kept and mimic != "couple":
        warnings.warn(f"{name}: mimic joints {', '.join(m.joint for m in kept)} are kept as independent "
                      "joints (--mimic couple keeps the coupling)", ModelNote, stacklevel=4)
    continuous = _rewrite_joints(root, source, values)
    in_groups = set(mimics) | {m.driver for m in mimics.values()}
    return _Prepared(ET.tostring(root, encoding="unicode"), continuous, list(values),
                     kept if mimic == "couple" else [], [jn for jn in values if jn in in_groups])


def _rewrite_joints(root, source: str, values: dict[str, float]) -> set[str]:
    """Lock the joints in ``values``, drop remaining ``<mimic>`` tags, refuse unsupported
    joint types and closed loops; returns the names of the continuous joints (made revolute)."""
    from .urdf_check import normalized_axis, vector
    continuous: set[str] = set()
    for j in root.findall("joint"):
        name = j.get("name", "?")
        if name in values:
            _bake_joint_value(j, values[name])
        for el in j.findall("mimic"):
            j.remove(el)
        jtype = j.get("type")
        if jtype in ("floating", "planar"):
            raise ModelError(f"joint '{name}' in {source} is {jtype}: only revolute, continuous, "
                             "prismatic and fixed joints are supported; make it fixed or remove it")
        if jtype not in ("revolute", "continuous", "prismatic", "fixed"):
            raise ModelError(f"joint '{name}' in {source} has unsupported type '{jtype}'; "
                             "use revolute, continuous, prismatic or fixed")
        if j.find("parent") is None or j.find("child") is None:
            raise ModelError(f"malformed URDF {source}: joint '{name}' lacks <parent> or <child>")
        for ax in j.findall("axis"):  # urdfdom's own normalisation overflows for 1e200
            v = vector(ax, "xyz", f"{source}: joint '{name}'")
            if v is not None and any(v):
                ax.set("xyz", " ".join(repr(x) for x in normalized_axis(v)))
        if jtype == "continuous":
            continuous.add(name)
            j.set("type", "revolute")
            lim = j.find("limit")
            if lim is None:
                lim = ET.SubElement(j, "limit", {"effort": "0", "velocity": "0"})
            lim.set("lower", repr(-math.pi))
            lim.set("upper", repr(math.pi))
    # A link may be the child of at most one joint: anything else is a closed loop.
    children: dict[str, str] = {}
    for j in root.findall("joint"):
        child = j.find("child")
        c = child.get("link") if child is not None else None
        if c is None:       # Pinocchio's parser reports a joint without a child link
            continue
        if c in children:
            raise ModelError(f"link '{c}' in {source} is the child of joints '{children[c]}' and "
                             f"'{j.get('name')}': closed kinematic loops are not supported")
        children[c] = j.get("name", "")
    return continuous


def _prepare_urdf(text: str, source: str, lock: Sequence[str] = ()) -> tuple[str, set[str]]:
    """Validate a URDF, lock the joints in ``lock`` at 0 (they become fixed), and turn
    ``continuous`` joints into revolute ones over [-π, π] (:func:`_prepare` without the
    mimic defaults).  Returns the rewritten XML text and the names of the continuous joints."""
    p = _prepare(text, source, lock)
    return p.text, p.continuous


def coupling_for(names: Sequence[str], mimics: Sequence[Mimic]) -> Coupling:
    """``q = A q_r + b`` for the model's joints ``names`` (Pinocchio order) given the kept mimics."""
    follow = {m.joint: m for m in mimics}
    free = [nm for nm in names if nm not in follow]
    A = np.zeros((len(names), len(free)))
    b = np.zeros(len(names))
    for i, nm in enumerate(names):
        if nm in follow:
            m = follow[nm]
            A[i, free.index(m.driver)] = m.multiplier
            b[i] = m.offset
        else:
            A[i, free.index(nm)] = 1.0
    return Coupling(A, b, free, list(mimics))
