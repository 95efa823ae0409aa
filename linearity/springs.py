"""Linear springs between adjacent links (report eq. 2.11–2.15, METHOD.md §2).

A spring joins a point ``A`` fixed on link ``j−1`` (the ground for ``j = 1``) to a point
``D`` fixed on link ``j``.  With length ``l = |AD|`` and free length ``l0`` its energy is

    U_sp = ½ k (l − l0)² = ½ k (l² − 2 l0 l + l0²)                      (eq. 2.12)

and its generalized force ``∂U_sp/∂q`` enters ``G`` beside gravity, so that
``τ = H q̈ + C q̇² + G_gravity + G_spring``.

Frames.  ``point_prev`` is given in ``B_{j−1}``, the Pinocchio joint frame of joint ``j−1``
(the base/universe frame for ``j = 1``); ``point`` in ``B_j``, the Pinocchio joint frame of
joint ``j`` (which is the URDF child-link frame of joint ``j``).  In a tree "link ``j−1``" means
the parent link of joint ``j`` (``model.parents[j]``); in a serial chain they coincide.

Because the two points sit on adjacent links, ``l`` depends only on the joint variable ``q_j``:
``l² = |p|² + |t − a|² + 2 (t − a)ᵀ R_pl R(q_j) p`` (``p`` = ``point``, ``a`` = ``point_prev``,
``(R_pl, t)`` the joint placement).  For a revolute joint with ``l0 = 0`` the spring term of
``G`` is therefore ``c₁ cos q_j + c₂ sin q_j`` — a trigonometric polynomial of degree 1, which
keeps the Linearity Index a closed-form quadratic.  A non-zero free length brings in ``√(l²)``
and the equations are no longer trigonometric polynomials (the report insists on ``l0 = 0``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from .errors import UserError
from .numbers import finite_array, to_float
from ._pin import pin


class SpringError(UserError):
    """A spring is ill-defined or does not fit the robot."""


_KEYS = {"link", "point_prev", "point", "stiffness", "free_length"}


@dataclass(frozen=True)
class Spring:
    """A linear spring from link ``link − 1`` to link ``link`` (1-based; 0 is the ground).

    Attributes
    ----------
    link: distal link ``j`` (1-based); the spring joins link ``j−1`` (0 = base) to link ``j``.
    point_prev: attachment on link ``j−1``, (3,) m, in ``B_{j−1}`` (base frame for ``j = 1``).
    point: attachment on link ``j``, (3,) m, in ``B_j``.
    stiffness: ``k`` ≥ 0, N/m.
    free_length: ``l0`` ≥ 0, m (default 0; only 0 keeps ``G`` a trigonometric polynomial).
    """

    link: int
    point_prev: Any
    point: Any
    stiffness: float
    free_length: float = 0.0

    def __post_init__(self) -> None:
        link = self.link
        if isinstance(link, bool) or not isinstance(link, (int, np.integer)) and not (
                isinstance(link, float) and link.is_integer()):
            raise SpringError(f"spring link must be an integer link number ≥ 1, got {link!r}")
        link = int(link)
        if link < 1:
            raise SpringError(f"spring link must be ≥ 1 (the spring joins link j−1 to link j; "
                              f"0 is the ground), got {link}")
        object.__setattr__(self, "link", link)
        for name in ("point_prev", "point"):
            try:
                v = finite_array(getattr(self, name), name)
            except (TypeError, ValueError):
                raise SpringError(f"spring on link {link}: {name} must be three numbers "
                                  f"(x, y, z in m), got {getattr(self, name)!r}") from None
            if v.size != 3 or not np.isfinite(v).all():
                raise SpringError(f"spring on link {link}: {name} must be three finite numbers "
                                  f"(x, y, z in m), got {getattr(self, name)!r}")
            v.setflags(write=False)
            object.__setattr__(self, name, v)
        for name in ("stiffness", "free_length"):
            val = getattr(self, name)
            try:
                f = to_float(val, name)
            except (TypeError, ValueError):
                raise SpringError(f"spring on link {link}: {name} must be a number, got {val!r}") from None
            if not math.isfinite(f) or f < 0:
                unit = "N/m" if name == "stiffness" else "m"
                raise SpringError(f"spring on link {link}: {name} must be finite and ≥ 0 ({unit}), got {val!r}")
            object.__setattr__(self, name, f)

    def __eq__(self, other: object) -> bool:  # arrays break the generated __eq__
        if not isinstance(other, Spring):
            return NotImplemented
        return (self.link == other.link and np.array_equal(self.point_prev, other.point_prev)
                and np.array_equal(self.point, other.point) and self.stiffness == other.stiffness
                and self.free_length == other.free_length)

    def __hash__(self) -> int:
        return hash((self.link, tuple(self.point_prev), tuple(self.point), self.stiffness,
                     self.free_length))

    def to_dict(self) -> dict:
        return {"link": self.link, "point_prev": self.point_prev.tolist(),
                "point": self.point.tolist(), "stiffness": self.stiffness,
                "free_length": self.free_length}


# ---------------------------------------------------------------------- input
def load_springs(source: "str | Path | Iterable[Spring | dict] | dict | None") -> list[Spring]:
    """Springs from a TOML file, a TOML-like dict, or a list of dicts/``Spring``.

    File form (``--springs FILE``)::

        [[spring]]
        link = 2
        point_prev = [0.0, 0.1, 0.0]   # m, in B_1
        point = [0.2, 0.0, 0.0]        # m, in B_2
        stiffness = 100.0              # N/m
        free_length = 0.0              # m (optional, default 0)
    """
    if source is None:
        return []
    if isinstance(source, (str, Path)):
        import tomllib

        path = Path(source).expanduser()
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except OSError as e:
            raise SpringError(f"cannot read springs file {path}: {e.strerror or e}") from None
        except UnicodeDecodeError:
            raise SpringError(f"springs file {path} is not UTF-8 text") from None
        except tomllib.TOMLDecodeError as e:
            raise SpringError(f"springs file {path} is not valid TOML: {e}") from None
        where = str(path)
        return _from_table(data, where)
    if isinstance(source, dict):
        return _from_table(source, "springs")
    out: list[Spring] = []
    for i, item in enumerate(source):
        out.append(_one(item, f"spring #{i + 1}"))
    return out


def _from_table(data: dict, where: str) -> list[Spring]:
    extra = set(data) - {"spring"}
    if extra:
        raise SpringError(f"{where}: unknown top-level key(s) {', '.join(sorted(extra))}; "
                          "write each spring as a [[spring]] table")
    items = data.get("spring", [])
    if isinstance(items, dict):
        items = [items]
    if not isinstance(items, list):
        raise SpringError(f"{where}: 'spring' must be a list of [[spring]] tables")
    return [_one(item, f"{where}: spring #{i + 1}") for i, item in enumerate(items)]


def _one(item: "Spring | dict", where: str) -> Spring:
    if isinstance(item, Spring):
        return item
    if not isinstance(item, dict):
        raise SpringError(f"{where}: expected a table with keys link, point_prev, point, "
                          f"stiffness[, free_length], got {type(item).__name__}")
    missing = {"link", "point_prev", "point", "stiffness"} - set(item)
    if missing:
        raise SpringError(f"{where}: missing key(s) {', '.join(sorted(missing))}")
    extra = set(item) - _KEYS
    if extra:
        raise SpringError(f"{where}: unknown key(s) {', '.join(sorted(extra))}; allowed: "
                          + ", ".join(sorted(_KEYS)))
    try:
        return Spring(**item)
    except SpringError as e:
        raise SpringError(f"{where}: {e}") from None


def check_springs(robot, springs: Sequence[Spring] | None = None) -> list[Spring]:
    """The springs (default ``robot.springs``), checked against the robot's link count."""
    springs = list(robot.springs if springs is None else springs)
    for s in springs:
        if not isinstance(s, Spring):
            raise SpringError(f"expected Spring objects, got {type(s).__name__}")
        if s.link > robot.n:
            raise SpringError(f"spring on link {s.link}: {robot.name} has only {robot.n} moving "
                              f"links (1…{robot.n})")
    return springs


def is_polynomial(springs: Iterable[Spring]) -> bool:
    """True when every spring has zero free length (``l0 = 0``), so that the spring part of
    ``G`` is a trigonometric polynomial (report §2.2, after eq. 2.15)."""
    return all(s.free_length == 0.0 for s in springs)


# ---------------------------------------------------------------------- numeric (Pinocchio)
def _prev_joint(model, j: int) -> int:
    return int(model.parents[j])


def _point_jacobian(model, data, joint: int, local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World position (3,) and world-frame position Jacobian (3, nv) of a point fixed in joint
    frame ``joint`` (0 = universe).  Needs ``computeJointJacobians`` done on ``data``."""
    if joint == 0:
        return local.copy(), np.zeros((3, model.nv))
    M = data.oMi[joint]
    r = M.rotation @ local
    J = np.asarray(pin.getJointJacobian(model, data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                   ).reshape(6, model.nv)
    # v_point = v_O + ω × r = v_O − [r]× ω
    rx = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    return M.translation + r, J[:3, :] - rx @ J[3:, :]


def _prepare(robot, q) -> tuple[Any, Any, np.ndarray]:
    q = robot.check_q(q)
    model = robot.model
    data = model.createData()
    pin.computeJointJacobians(model, data, q)  # also runs forward kinematics (data.oMi)
    return model, data, q


def spring_lengths(robot, springs: Sequence[Spring] | None, q) -> np.ndarray:
    """Length ``l = |AD|`` of each spring at ``q`` (m)."""
    springs = check_springs(robot, springs)
    model, data, q = _prepare(robot, q)
    out = []
    for s in springs:
        pa, _ = _point_jacobian(model, data, _prev_joint(model, s.link), s.point_prev)
        pd, _ = _point_jacobian(model, data, s.link, s.point)
        out.append(float(np.linalg.norm(pd - pa)))
    return np.array(out)


def spring_potential(robot, springs: Sequence[Spring] | None, q) -> float:
    """Total spring energy ``Σ ½ k (l − l0)²`` at ``q`` (J), eq. 2.12.

    ``springs=None`` uses ``robot.springs``."""
    springs = check_springs(robot, springs)
    if not springs:
        return 0.0
    lengths = spring_lengths(robot, springs, q)
    return float(sum(0.5 * s.stiffness * (l - s.free_length) ** 2 for s, l in zip(springs, lengths)))


def spring_force(robot, springs: Sequence[Spring] | None, q) -> np.ndarray:
    """Generalized spring force ``∂U_sp/∂q`` (N,) at ``q`` (N·m for revolute, N for prismatic
    joints), the spring part of ``G``.

    Analytic: ``∂U/∂q = k (1 − l0/l) dᵀ (J_D − J_A)`` with ``d = D − A`` in the world frame and
    ``J_A, J_D`` the position Jacobians of the attachment points.  At ``l = 0`` with ``l0 > 0``
    the force is undefined; the value returned there is 0 (a subgradient)."""
    springs = check_springs(robot, springs)
    n = robot.n
    if not springs:
        return np.zeros(n)
    model, data, q = _prepare(robot, q)
    g = np.zeros(n)
    for s in springs:
        pa, Ja = _point_jacobian(model, data, _prev_joint(model, s.link), s.point_prev)
        pd, Jd = _point_jacobian(model, data, s.link, s.point)
        d = pd - pa
        if s.free_length == 0.0:
            factor = s.stiffness
        else:
            l = float(np.linalg.norm(d))
            factor = 0.0 if l == 0.0 else s.stiffness * (1.0 - s.free_length / l)
        g += factor * (d @ (Jd - Ja))
    return g


# ---------------------------------------------------------------------- CasADi
def joint_axis(model, j: int) -> tuple[str, np.ndarray]:
    """``("revolute"|"prismatic", unit axis in B_j)`` of Pinocchio joint ``j`` (1-DOF)."""
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)
    J = np.asarray(pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL)).reshape(6, model.nv)
    col = J[:, model.joints[j].idx_v]
    lin, ang = col[:3], col[3:]
    if np.linalg.norm(ang) > 1e-12:
        return "revolute", ang / np.linalg.norm(ang)
    return "prismatic", lin / np.linalg.norm(lin)


def _rodrigues(axis: np.ndarray, c, s):
    """Rotation about unit ``axis`` by the angle with cosine ``c`` and sine ``s`` (CasADi,
    same symbolic type as ``c``)."""
    import casadi as ca

    k = axis
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    KK = K @ K
    return ca.vertcat(*[ca.horzcat(*[(1.0 if a == b else 0.0) + s * K[a, b] + (1 - c) * KK[a, b]
                                     for b in range(3)]) for a in range(3)])


def _relative_point_casadi(model, s: Spring, qj):
    """``D − A`` in ``B_{j−1}`` as CasADi (3×1) and its derivative by ``q_j``."""
    import casadi as ca

    kind, axis = joint_axis(model, s.link)
    pl = model.jointPlacements[s.link]
    Rpl = np.array(pl.rotation)
    t = np.array(pl.translation)
    p = ca.DM(s.point)
    if kind == "revolute":
        R = _rodrigues(axis, ca.cos(qj), ca.sin(qj))
        Rp = ca.mtimes(R, p)
        d = ca.mtimes(ca.DM(Rpl), Rp) + ca.DM(t - s.point_prev)
        ax = ca.DM(axis)
        dd = ca.mtimes(ca.DM(Rpl), ca.cross(ax, Rp))  # ∂(R p)/∂q = a × (R p)
    else:
        d = ca.mtimes(ca.DM(Rpl), p + qj * ca.DM(axis)) + ca.DM(t - s.point_prev)
        dd = ca.DM(Rpl @ axis)
    return d, dd


def _q_of(model, j: int, q_sx):
    return q_sx[model.joints[j].idx_q]


def spring_potential_casadi(robot, springs: Sequence[Spring] | None, q_sx):
    """Total spring energy (J) as a CasADi expression of ``q_sx`` (N×1 SX)."""
    import casadi as ca

    springs = check_springs(robot, springs)
    u = 0
    for s in springs:
        d, _ = _relative_point_casadi(robot.model, s, _q_of(robot.model, s.link, q_sx))
        l2 = ca.dot(d, d)
        if s.free_length == 0.0:
            u += 0.5 * s.stiffness * l2
        else:
            u += 0.5 * s.stiffness * (ca.sqrt(l2) - s.free_length) ** 2
    return u


def spring_force_casadi(robot, springs: Sequence[Spring] | None, q_sx):
    """``∂U_sp/∂q`` (N×1 CasADi SX) as an expression of ``q_sx`` (any SX of length N).

    Built from the joint placements and axes (``robot.model.jointPlacements``) without
    ``pinocchio.casadi``: the spring's length depends only on its own joint, through the
    transform ``B_{j−1} → B_j``.  With ``l0 = 0`` the result is ``k dᵀ ∂d/∂q_j``, a
    trigonometric polynomial of degree 1 in ``q_j`` (revolute) or degree 1 in ``q_j``
    (prismatic)."""
    import casadi as ca

    springs = check_springs(robot, springs)
    model = robot.model
    terms: list = [0] * robot.n
    for s in springs:
        iq = model.joints[s.link].idx_q
        d, dd = _relative_point_casadi(model, s, q_sx[iq])
        if s.free_length == 0.0:
            factor = s.stiffness
        else:
            l = ca.sqrt(ca.dot(d, d))
            factor = s.stiffness * (1 - s.free_length / l)
        terms[iq] = terms[iq] + factor * ca.dot(d, dd)
    zero = q_sx[0] * 0 if robot.n else 0
    return ca.vertcat(*[t if not isinstance(t, int) else zero for t in terms])


def require_polynomial(springs: Iterable[Spring], what: str = "this computation") -> None:
    """Raise :class:`SpringError` if a spring has a non-zero free length (``l0 ≠ 0`` makes
    ``G`` irrational in ``q``, so closed-form integrals such as the exact LE do not exist)."""
    bad = [s for s in springs if s.free_length != 0.0]
    if bad:
        links = ", ".join(f"link {s.link} (l0 = {s.free_length:g} m)" for s in bad)
        raise SpringError(f"{what} needs zero-free-length springs (l0 = 0, report §2.2): the "
                          f"spring(s) on {links} make G non-polynomial; set free_length = 0")


def spring_trig_coefficients(robot, spring: Spring) -> tuple[str, np.ndarray]:
    """Closed form of a zero-free-length spring's generalized force on its own joint ``j``.

    Revolute: ``("revolute", [b, c])`` with ``G_j = b cos q_j + c sin q_j`` (N·m), where, with
    ``w = R_plᵀ (t − a)`` (``a`` = ``point_prev``, ``(R_pl, t)`` the joint placement), ``e`` the
    unit axis and ``p`` = ``point``: ``b = k wᵀ(e × p)``, ``c = −k wᵀ(p − (eᵀp) e)``.
    Prismatic: ``("prismatic", [p0, p1])`` with ``G_j = p0 + p1 q_j`` (N),
    ``p0 = k eᵀ(p + w)``, ``p1 = k``.  All other entries of ``G`` are zero."""
    if spring.free_length != 0.0:
        require_polynomial([spring], "a trigonometric-polynomial spring force")
    check_springs(robot, [spring])
    model = robot.model
    kind, e = joint_axis(model, spring.link)
    pl = model.jointPlacements[spring.link]
    w = np.array(pl.rotation).T @ (np.array(pl.translation) - spring.point_prev)
    p, k = spring.point, spring.stiffness
    if kind == "revolute":
        return kind, np.array([k * w @ np.cross(e, p), -k * w @ (p - (e @ p) * e)])
    return kind, np.array([k * e @ (p + w), k])
