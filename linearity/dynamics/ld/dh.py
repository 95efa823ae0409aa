"""Modified Denavit-Hartenberg (Lipkin-Duffy) tables, and URDF / Pinocchio → DH conversion.

Convention (docs/method.md §1): frame ``B_i`` is fixed to link i with z along the joint axis
``S_i`` and x along the common normal ``a_ij`` to the next axis; the transform from
``B_h`` (h = i−1) to ``B_i`` is ``RotX(α_hi) · TransX(a_hi) · RotZ(θ_i) · TransZ(S_ii)``.
A revolute joint moves ``θ_i = q_i + θ_offset_i``; a prismatic joint moves
``S_ii = q_i + S_offset_i``.  ``B_0`` is the ground frame that precedes joint 1 (the report
calls it ``B_{N+1}``); its placement in the robot's base (world) frame is ``base_R``,
``base_p``.  Lengths in m, angles in rad.

Every kinematic entry of a :class:`DHTable` may be a number or a sympy/symengine symbol.

Conversion from a URDF snaps twists and joint-angle offsets within 1e-10 rad of a multiple of
π/2 to that multiple (so that LD terms get exact zeros and the equations stay short); a URDF
that writes π/2 as 1.57079632679 (ur5) therefore differs from its DH model by 5e-12 rad,
about 3e-11 relative in τ.  A branched (tree) model is refused with :class:`DHError`.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..._util.errors import UserError
from ..._util.inputs import check_keys
from ..._util.result import Result

if TYPE_CHECKING:
    from ...model.robot import Robot

Number = Any  # float | sympy/symengine expression


class DHError(UserError):
    """A model cannot be written as a modified-DH chain; the message says which joint and why."""


@dataclass
class DHJoint:
    """One row of the table: joint i with the twist/length of the link before it.

    ``alpha`` = α_hi (rad), ``a`` = a_hi (m), ``S`` = S_ii offset (m, for a prismatic joint
    the constant added to q), ``theta`` = θ offset (rad, for a revolute joint the constant
    added to q; for a prismatic joint the fixed joint angle)."""

    kind: str  # "revolute" | "prismatic"
    alpha: Number = 0.0
    a: Number = 0.0
    S: Number = 0.0
    theta: Number = 0.0


@dataclass
class DHTable(Result):
    """A serial chain in modified DH, plus the placement of ``B_0`` in the base frame."""

    text_renderer = "linearity.present.text:dh_text"

    joints: list[DHJoint]
    name: str = "chain"
    base_R: np.ndarray = field(default_factory=lambda: np.eye(3))
    base_p: np.ndarray = field(default_factory=lambda: np.zeros(3))
    #: per link, (R, p) with x_B = R x_J + p: the Pinocchio joint frame J_j in B_j.
    link_from_joint: list[tuple[np.ndarray, np.ndarray]] | None = None

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def kinds(self) -> list[str]:
        return [j.kind for j in self.joints]

    def is_numeric(self) -> bool:
        return all(_is_number(v) for j in self.joints for v in (j.alpha, j.a, j.S, j.theta))

    def rows(self) -> list[dict]:
        return [{"joint": i + 1, "type": j.kind, "alpha": _show(j.alpha), "a": _show(j.a),
                 "S": _show(j.S), "theta": _show(j.theta)} for i, j in enumerate(self.joints)]

    def to_dict(self) -> dict:
        """JSON-ready: name, rows (α, a, S, θ offset; symbols as their names), base placement."""
        return {"name": self.name, "joints": self.rows(), "base_R": self.base_R.tolist(),
                "base_p": self.base_p.tolist()}

    def __repr__(self) -> str:
        return f"DHTable({self.name!r}, {self.n} joints {''.join(k[0].upper() for k in self.kinds)})"

    # ------------------------------------------------------------------ numeric kinematics
    def transforms(self, q: ArrayLike) -> list[np.ndarray]:
        """4×4 placements of ``B_1 … B_N`` in the base frame at joint values ``q`` (numeric)."""
        q = np.asarray(q, dtype=float).reshape(-1)
        T = np.eye(4)
        T[:3, :3] = self.base_R
        T[:3, 3] = self.base_p
        out = []
        for i, j in enumerate(self.joints):
            th = float(j.theta) + (q[i] if j.kind == "revolute" else 0.0)
            S = float(j.S) + (q[i] if j.kind == "prismatic" else 0.0)
            T = T @ dh_step(float(j.alpha), float(j.a), th, S)
            out.append(T.copy())
        return out


def _is_number(v) -> bool:
    try:
        float(v)
        return True
    except (TypeError, ValueError, RuntimeError):
        return False


def _show(v):
    return float(v) if _is_number(v) else str(v)


def dh_step(alpha: float, a: float, theta: float, S: float) -> np.ndarray:
    """``RotX(α)·TransX(a)·RotZ(θ)·TransZ(S)`` as a 4×4 matrix (m, rad)."""
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array([[ct, -st, 0.0, a],
                     [ca * st, ca * ct, -sa, -sa * S],
                     [sa * st, sa * ct, ca, ca * S],
                     [0.0, 0.0, 0.0, 1.0]])


# ---------------------------------------------------------------------- inertial parameters
def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def transform_report_params(p: np.ndarray, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Report-order 10-vector (about the origin of frame J, in J) → the same body in frame B,
    where ``x_B = R x_J + t``.  Linear in ``p``:
    ``m' = m``, ``h' = R h + m t``,
    ``I_B = R I_J Rᵀ − [Rh]×[t]× − [t]×[Rh]× − m [t]×²`` (inertia about O_B)."""
    p = np.asarray(p, dtype=float)
    xx, xy, xz, yy, yz, zz, mx, my, mz, m = p
    I = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    h = np.array([mx, my, mz])
    Rh = R @ h
    T = _skew(t)
    Ib = R @ I @ R.T - _skew(Rh) @ T - T @ _skew(Rh) - m * T @ T
    hb = Rh + m * np.asarray(t, dtype=float)
    return np.array([Ib[0, 0], Ib[0, 1], Ib[0, 2], Ib[1, 1], Ib[1, 2], Ib[2, 2], *hb, m])


def transform_matrix(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The 10×10 matrix ``K`` with ``transform_report_params(p, R, t) = K p``."""
    return np.column_stack([transform_report_params(e, R, t) for e in np.eye(10)])


# ---------------------------------------------------------------------- conversion
_TOL = 1e-9


def _snap_angle(x: float) -> float:
    """Snap to a multiple of π/2 (and to 0) when within 1e-10 rad."""
    k = round(x / (math.pi / 2))
    if abs(x - k * math.pi / 2) < 1e-10:
        k = ((k + 2) % 4) - 2  # in {-2,-1,0,1}  → -π, -π/2, 0, π/2
        return k * math.pi / 2 if k != -2 else math.pi
    return x


def _snap_len(x: float) -> float:
    return 0.0 if abs(x) < 1e-12 else x


def _angle_about(u: np.ndarray, v: np.ndarray, axis: np.ndarray) -> float:
    """Angle from unit vector u to unit vector v about ``axis`` (both ⊥ axis)."""
    return math.atan2(float(np.dot(np.cross(u, v), axis)), float(np.dot(u, v)))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


#: An axis line: (unit direction z, a point p on it), base frame, at q = 0
Line = tuple[np.ndarray, np.ndarray]
#: A joint frame's placement in the base frame: (rotation, origin)
Placement = tuple[np.ndarray, np.ndarray]


def table_from_pinocchio(model, name: str = "model", kinds: Sequence[str] | None = None) -> DHTable:
    """Modified-DH table of a serial Pinocchio model of N one-DOF joints.

    The DH frames are built from the joint axis lines at the neutral configuration:
    where a joint frame already is a modified-DH frame it is kept (so models whose joint
    frames are DH frames keep the report's parameters); otherwise ``x_j`` is the common
    normal to the next axis.  ``B_0`` is the base frame when the base frame's x axis can
    reach joint 1 in one DH step, else ``B_1`` at q = 0.  The per-link transform
    (joint frame → ``B_j``) is stored in ``link_from_joint`` for the inertial parameters.

    Steps: :func:`_check_serial`, :func:`_joint_kinds`, :func:`_axis_lines`,
    :func:`_dh_frames`, :func:`_ground_frame`, :func:`_dh_joints`, :func:`_links_from_joints`.

    Raises :class:`DHError` for branched (tree) models, which DH cannot describe."""
    _check_serial(model, name)
    kinds = list(kinds) if kinds is not None else _joint_kinds(model)
    lines, placements = _axis_lines(model, kinds)
    O, X = _dh_frames(lines, placements, name)
    base_R, base_p, foot0 = _ground_frame(lines[0], O[0], X[0])
    joints = _dh_joints(kinds, lines, O, X, base_R, base_p, foot0)
    tab = DHTable(joints, name=name, base_R=base_R, base_p=base_p)
    tab.link_from_joint = _links_from_joints(lines, O, X, placements)
    return tab


def _check_serial(model, name: str) -> None:
    """:class:`DHError` unless every joint hangs off the joint before it."""
    for j in range(1, model.njoints):
        if model.parents[j] != j - 1:
            raise DHError(f"joint '{model.names[j]}' of {name} hangs off joint "
                          f"'{model.names[model.parents[j]]}', not off the joint before it: a "
                          "branched (tree) robot is not one modified-DH chain; lock the joints of "
                          "the other branches (--lock) to keep one serial chain")


def _joint_kinds(model) -> list[str]:
    """``"revolute"`` or ``"prismatic"`` per joint, from Pinocchio's joint model names."""
    kinds = []
    for j in range(1, model.njoints):
        s = model.joints[j].shortname()
        kinds.append("prismatic" if s.replace("JointModel", "").startswith("P") else "revolute")
    return kinds


def _axis_lines(model, kinds: Sequence[str]) -> tuple[list[Line], list[Placement]]:
    """The joint axis lines and the joint frames' placements, in the base frame at q = 0.

    A revolute axis's reference point is moved along the line next to its joint frame's
    origin; a prismatic axis passes through its joint frame's origin."""
    from ..._util.pin import pin

    n = model.nv
    data = model.createData()
    q0 = pin.neutral(model)
    pin.forwardKinematics(model, data, q0)
    pin.computeJointJacobians(model, data, q0)
    J = np.array(data.J).reshape(6, model.nv)
    lines, placements = [], []
    for j in range(1, n + 1):
        col = J[:, model.joints[j].idx_v]
        v, w = col[:3], col[3:]
        oM = data.oMi[j]
        o = np.array(oM.translation)
        placements.append((np.array(oM.rotation), o))
        if kinds[j - 1] == "revolute":
            z = w / np.linalg.norm(w)
            p = np.cross(z, v)            # closest point of the axis to the origin (v = p × ω at O)
            p = p + np.dot(o - p, z) * z  # moved along the line next to the joint frame origin
        else:
            z = v / np.linalg.norm(v)
            p = o
        lines.append((z, p))
    return lines, placements


def _normal_to_next(line: Line, nxt: Line, RJ: np.ndarray, foot: np.ndarray | None,
                    x_prev: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Origin and x axis of a DH frame on ``line`` whose x is the common normal to ``nxt``.

    Skew or intersecting axes have one common normal (for intersecting ones x = z × z_next,
    signed like the joint frame's x).  For parallel axes the normal passes through ``foot``
    (the foot of the previous normal, so S_jj = 0) or, for the first joint, through the line's
    reference point."""
    z, p = line
    z2, p2 = nxt
    d = np.cross(z, z2)
    if np.linalg.norm(d) > 1e-9:
        A = np.column_stack([z, -z2, d])
        t, u, _ = np.linalg.solve(A, p2 - p)
        o1 = p + t * z
        dv = p2 + u * z2 - o1
        if np.linalg.norm(dv) > 1e-9:
            return o1, _unit(dv)
        x = _unit(d)
        if np.dot(x, RJ[:, 0]) < -1e-9:  # prefer the joint frame's sign
            x = -x
        return o1, x
    origin = foot if foot is not None else p
    dv = p2 - origin
    dv = dv - np.dot(dv, z) * z
    if np.linalg.norm(dv) > 1e-9:
        return origin, _unit(dv)
    # coincident axes: keep the previous x (or the joint frame's), made perpendicular to z
    x = x_prev - np.dot(x_prev, z) * z if x_prev is not None else RJ[:, 0] - np.dot(RJ[:, 0], z) * z
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, [1.0, 0, 0]) if abs(z[0]) < 0.9 else np.cross(z, [0, 1.0, 0])
    return origin, _unit(x)


def _last_frame(line: Line, RJ: np.ndarray, foot: np.ndarray | None,
                x_prev: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Origin and x axis of the last DH frame: at the foot of the previous normal, x from the
    joint frame's x (else its y, or the previous x) made perpendicular to z."""
    z, p = line
    origin = foot if foot is not None else p
    x = RJ[:, 0] - np.dot(RJ[:, 0], z) * z
    if np.linalg.norm(x) < 1e-6:
        x = x_prev - np.dot(x_prev, z) * z if x_prev is not None else RJ[:, 1] - np.dot(RJ[:, 1], z) * z
    return origin, _unit(x)


def _foot_on(origin: np.ndarray, x: np.ndarray, nxt: Line, j: int, name: str) -> np.ndarray:
    """Where the line ``origin + s x`` meets the next axis (0-based joint j)."""
    z2, p2 = nxt
    A = np.column_stack([x, -z2])
    sol, *_ = np.linalg.lstsq(A, p2 - origin, rcond=None)
    foot = origin + sol[0] * x
    if np.linalg.norm(foot - (p2 + sol[1] * z2)) > 1e-7:
        raise DHError(f"internal: the common normal of joints {j + 1} and {j + 2} of {name} "
                      "does not meet the next axis")
    return foot


def _dh_frames(lines: list[Line], placements: list[Placement], name: str
               ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Origins ``O_j`` and x axes ``x_j`` of the DH frames (base frame, q = 0).  A joint frame
    that already is a modified-DH frame is kept."""
    n = len(lines)
    O: list[np.ndarray] = []
    X: list[np.ndarray] = []
    foot: np.ndarray | None = None
    for j in range(n):
        RJ, oJ = placements[j]
        x_prev = X[j - 1] if j > 0 else None
        nxt = lines[j + 1] if j + 1 < n else None
        if nxt is not None:
            origin, x = _normal_to_next(lines[j], nxt, RJ, foot, x_prev)
        else:
            origin, x = _last_frame(lines[j], RJ, foot, x_prev)
        z, p = lines[j]
        if _is_dh_frame(RJ, oJ, z, p, nxt[0] if nxt else None, nxt[1] if nxt else None):
            origin, x = oJ.copy(), RJ[:, 0].copy()
        O.append(origin)
        X.append(x)
        foot = _foot_on(origin, x, nxt, j, name) if nxt is not None else None
    return O, X


def _ground_frame(first: Line, O1: np.ndarray, X1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``B_0``: the base frame when its x axis meets axis 1 at a right angle (one DH step),
    else ``B_1`` at q = 0.  Returns (rotation, origin, foot of x_0 on axis 1)."""
    z1, p1 = first
    x0 = np.array([1.0, 0.0, 0.0])
    if abs(np.dot(x0, z1)) < 1e-9:
        A = np.column_stack([x0, -z1])
        sol, *_ = np.linalg.lstsq(A, p1, rcond=None)
        if np.linalg.norm(sol[0] * x0 - (p1 + sol[1] * z1)) < 1e-9:
            return np.eye(3), np.zeros(3), sol[0] * x0
    return np.column_stack([X1, np.cross(z1, X1), z1]), O1.copy(), O1.copy()


def _dh_joints(kinds: Sequence[str], lines: list[Line], O: list[np.ndarray], X: list[np.ndarray],
               base_R: np.ndarray, base_p: np.ndarray, foot0: np.ndarray) -> list[DHJoint]:
    """α, a, S, θ-offset of every joint from consecutive frames (snapped to exact values)."""
    n = len(lines)
    zs = [z for z, _ in lines]
    ps = [p for _, p in lines]
    joints: list[DHJoint] = []
    prevR, prevO, prev_foot = base_R, base_p, foot0
    for j in range(n):
        z = zs[j]
        xprev, zprev = prevR[:, 0], prevR[:, 2]
        alpha = _snap_angle(_angle_about(zprev, z, xprev))
        a = _snap_len(float(np.dot(prev_foot - prevO, xprev)))
        S = _snap_len(float(np.dot(O[j] - prev_foot, z)))
        th = _snap_angle(_angle_about(xprev, X[j], z))
        joints.append(DHJoint(kinds[j], alpha, a, S, th))
        prevR, prevO = np.column_stack([X[j], np.cross(z, X[j]), z]), O[j]
        if j + 1 < n:
            prev_foot = O_feet_next(O, X, zs, ps, j)
    return joints


def _links_from_joints(lines: list[Line], O: list[np.ndarray], X: list[np.ndarray],
                       placements: list[Placement]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Joint frame J_j → B_j per link (constant: both are fixed to link j), from q = 0."""
    out = []
    for (z, _), o, x, (RJ, oJ) in zip(lines, O, X, placements):
        Rj = np.column_stack([x, np.cross(z, x), z])
        out.append((Rj.T @ RJ, Rj.T @ (oJ - o)))
    return out


def _is_dh_frame(RJ, oJ, z, p, z2, p2, tol: float = 1e-9) -> bool:
    """Is the joint frame (RJ, oJ) a modified-DH frame for axis line (p, z) and the next
    axis (p2, z2): z along the axis (same sense), origin on it, x along a common normal that
    meets the next axis (any x ⊥ z for the last joint)."""
    if np.linalg.norm(RJ[:, 2] - z) > tol:
        return False
    d = oJ - p
    if np.linalg.norm(d - np.dot(d, z) * z) > tol:
        return False
    if z2 is None:
        return True
    x = RJ[:, 0]
    if abs(np.dot(x, z2)) > tol:
        return False
    A = np.column_stack([x, -z2])
    sol, *_ = np.linalg.lstsq(A, p2 - oJ, rcond=None)
    return bool(np.linalg.norm(oJ + sol[0] * x - (p2 + sol[1] * z2)) < 1e-7)


def O_feet_next(O, X, zs, ps, j):
    """Foot on axis j+1 of the normal from O_j along x_j (0-based j)."""
    A = np.column_stack([X[j], -zs[j + 1]])
    sol, *_ = np.linalg.lstsq(A, ps[j + 1] - O[j], rcond=None)
    return O[j] + sol[0] * X[j]


def table_from_robot(robot: Robot) -> DHTable:
    """DH table of a :class:`linearity.model.robot.Robot` (see :func:`table_from_pinocchio`)."""
    return table_from_pinocchio(robot.model, name=robot.name, kinds=list(robot.joint_types))


def dh_params_from_robot(robot: Robot, table: DHTable | None = None) -> np.ndarray:
    """The robot's π (report order, Pinocchio joint frames) re-expressed in the DH frames B_j."""
    table = table or table_from_robot(robot)
    if table.link_from_joint is None:
        raise DHError(f"DH table {table.name} does not come from a robot: it has no joint-frame transforms")
    pi = robot.pi.reshape(robot.n, 10)
    lfj = table.link_from_joint
    return np.concatenate([transform_report_params(pi[j], *lfj[j]) for j in range(robot.n)])


def param_map(table: DHTable) -> np.ndarray:
    """Block-diagonal 10N×10N ``K`` with π_DH = K π_joint-frames."""
    n = table.n
    K = np.zeros((10 * n, 10 * n))
    lfj = table.link_from_joint or [(np.eye(3), np.zeros(3))] * n
    for j in range(n):
        K[10 * j:10 * j + 10, 10 * j:10 * j + 10] = transform_matrix(*lfj[j])
    return K


def load_dh_table(path: str) -> DHTable:
    """A DH table from a TOML or JSON file (the report's own input form).

    ``[[joint]]`` entries (TOML) or a ``"joints"`` list (JSON) with ``type`` (revolute |
    prismatic), ``alpha`` (rad, twist from the previous axis), ``a`` (m), ``S`` (m), ``theta``
    (rad); missing entries are 0.  A value is a number, an expression in pi (``"-pi/2"``), or
    ``"sym"`` to keep it symbolic — except the offset of the joint variable (``theta`` of a
    revolute joint, ``S`` of a prismatic one), which must be a number.  Optional ``name``.
    Anything else (other keys, other strings such as ``"0.3m"``, booleans, lists) is a
    :class:`DHError` naming the joint and the key."""

    from ..._util.errors import UserError
    from ..._util.reading import read_input_text
    try:
        text = read_input_text(path, "DH table")
    except UserError as e:
        raise DHError(str(e)) from None
    from ..._util.inputs import parse_table
    data = parse_table(text, path, "DH table", json_format=path.endswith(".json"), error=DHError)
    return dh_table_from_data(data, path)


#: Keys of one ``[[joint]]`` entry of a DH table file.
DH_KEYS = ("type", "alpha", "a", "S", "theta")


def dh_table_from_data(data, source: str = "<DH table>") -> DHTable:
    """Validate a parsed DH table (see :func:`load_dh_table`)."""
    import os

    from ..._util.numbers import parse_number, to_float
    if not isinstance(data, dict):
        raise DHError(f"DH table {source}: the top level must be a table with [[joint]] entries (TOML) "
                      f"or {{\"joints\": [...]}} (JSON), not a {type(data).__name__}")
    check_keys(data, ("name", "joint", "joints"), f"DH table {source}", error=DHError)
    rows = data.get("joints", data.get("joint"))
    if not isinstance(rows, list) or not rows:
        raise DHError(f"DH table {source} has no joints: give [[joint]] entries (TOML) or a "
                      "\"joints\" list (JSON) with type, alpha, a, S, theta")
    joints = []
    for k, r in enumerate(rows, start=1):
        where = f"DH table {source}, joint {k}"
        if not isinstance(r, dict):
            raise DHError(f"{where}: expected a table with type, alpha, a, S, theta, not {type(r).__name__}")
        check_keys(r, DH_KEYS, where, error=DHError)
        kind = r.get("type", "revolute")
        if not isinstance(kind, str) or kind.lower() not in ("revolute", "prismatic"):
            raise DHError(f"{where}: type must be revolute or prismatic, not {kind!r}")
        kind = kind.lower()
        variable = "theta" if kind == "revolute" else "S"
        vals: dict[str, float | str] = {}
        for key in ("alpha", "a", "S", "theta"):
            v = r.get(key, 0.0)
            if isinstance(v, str) and v.strip() == "sym":
                if key == variable:
                    raise DHError(f"{where}: {key} is the offset of the {kind} joint's variable and must "
                                  "be a number, not 'sym'")
                vals[key] = "sym"
            elif isinstance(v, str):
                vals[key] = parse_number(v, f"{where} {key}")  # '0.3m' is an error, not a symbol
            else:
                vals[key] = to_float(v, f"{where} {key}")
        joints.append(DHJoint(kind, **vals))
    name = data.get("name", os.path.splitext(os.path.basename(source))[0])
    if not isinstance(name, str):
        raise DHError(f"DH table {source}: name must be a string, not {type(name).__name__}")
    return DHTable(joints, name=name)
