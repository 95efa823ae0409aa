"""A payload: a point mass carried by one link, and the robot that carries it.

A point mass ``m`` at the point ``p`` of link ``j`` (in ``B_j``, m) enters the inertial
parameters linearly: ``π(m) = π + m·φ`` with ``φ`` (:func:`payload_vector`) the unit point mass
at ``p`` in link ``j``'s ten slots — ``(y² + z², −xy, −xz, x² + z², −yz, x² + y², x, y, z, 1)``
in the report order (:mod:`linearity.model.params`: inertia about the frame origin ``O_j``, first
moments, mass).  H, C and G are linear in π, so every quantity of the toolkit sees the payload
through ``π(m)`` alone.

On the command line ``--payload MASS[@LINK[:X,Y,Z]]`` (kg; LINK a joint number or a link/joint
name, default the last link; the point in that link's frame, default its origin) is parsed
by :func:`parse_payload` and applied by :func:`with_payload`.  A link merged into its parent by
a fixed joint is accepted (the point is carried into the moving link's frame); a link behind a
locked joint is refused.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._util.errors import UserError
from . import params as P


class PayloadError(UserError):
    """A payload is ill-defined or does not fit the robot."""


@dataclass(frozen=True)
class Payload:
    """``mass`` (kg) at ``point`` (m, in ``B_link``) of the moving link ``link`` (1-based)."""

    mass: float
    link: int
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def to_dict(self) -> dict:
        return {"mass": self.mass, "link": self.link, "point": list(self.point)}


def payload_vector(point) -> np.ndarray:
    """``φ`` (10,): the report-order parameters of a 1 kg point mass at ``point`` (m, link frame)."""
    return P.report_vector(1.0, np.asarray(point, dtype=float), np.zeros((3, 3)))


def payload_direction(robot, link: int, point) -> np.ndarray:
    """``f`` (10N,): ``φ`` in link ``link``'s slots (1-based) of the stacked π, zero elsewhere."""
    f = np.zeros(robot.n_params)
    f[10 * (link - 1):10 * link] = payload_vector(point)
    return f


def check_mass(mass, what: str = "payload mass") -> float:
    """A finite, non-negative mass (kg)."""
    try:
        m = float(mass)
    except (TypeError, ValueError):
        raise PayloadError(f"{what} must be a number (kg), got {mass!r}") from None
    if isinstance(mass, bool) or not math.isfinite(m) or m < 0:
        raise PayloadError(f"{what} must be a finite mass ≥ 0 (kg), got {mass!r}")
    return m


def resolve_payload_link(robot, ref=None, point=(0.0, 0.0, 0.0), what: str = "payload link"
                         ) -> tuple[int, tuple[float, float, float]]:
    """``(moving link, point in its frame)`` for a link reference: None (the last link), a
    joint number (1-based) or a link/joint name.  A link merged by a fixed joint gives its
    moving link and the point carried into that link's frame; a locked link is an error."""
    p = np.asarray(point, dtype=float).reshape(-1)
    if p.size != 3 or not np.isfinite(p).all():
        raise PayloadError(f"{what}: the point must be three finite numbers (x, y, z in m), got {point!r}")
    if ref is None:
        return robot.n, (float(p[0]), float(p[1]), float(p[2]))
    if isinstance(ref, (int, np.integer)) and not isinstance(ref, bool) or str(ref).isdigit():
        j = int(ref)
        if not 1 <= j <= robot.n:
            raise PayloadError(f"{what}: link {j} does not exist; {robot.name} has links 1…{robot.n}")
        return j, (float(p[0]), float(p[1]), float(p[2]))
    name = str(ref)
    for names in (robot.link_names, robot.joint_names):
        if name in names:
            return names.index(name) + 1, (float(p[0]), float(p[1]), float(p[2]))
    return _merged_link(robot, name, p, what)


def _merged_link(robot, name: str, p: np.ndarray, what: str) -> tuple[int, tuple[float, float, float]]:
    """A link welded to a moving link by fixed (not locked) joints: the moving link and ``p`` in it."""
    model = robot.model
    links = ", ".join(f"{k + 1}={nm}" for k, nm in enumerate(robot.link_names))
    fid = next((i for i, f in enumerate(model.frames) if f.name == name and str(f.type).endswith("BODY")), None)
    if fid is None:
        raise PayloadError(f"{what}: no link named '{name}'; links are {links}")
    j = int(model.frames[fid].parentJoint)
    k = fid
    while k != 0 and model.frames[k].name not in (robot.joint_names[j - 1] if j else "universe",):
        if model.frames[k].name in robot.locked:
            raise PayloadError(f"{what}: link '{name}' is locked (joint '{model.frames[k].name}' is locked "
                               "at 0); put the payload on a moving link or unlock the joint (--lock)")
        k = int(model.frames[k].parentFrame)
    if j == 0:
        raise PayloadError(f"{what}: link '{name}' is fixed to the base and carries nothing; links are {links}")
    q = np.asarray(model.frames[fid].placement.act(p), dtype=float)
    return j, (float(q[0]), float(q[1]), float(q[2]))


def make_payload(robot, mass, link=None, point=(0.0, 0.0, 0.0), what: str = "payload") -> Payload:
    """A checked :class:`Payload` on ``robot`` (see :func:`resolve_payload_link`)."""
    m = check_mass(mass, f"{what} mass")
    j, p = resolve_payload_link(robot, link, point, f"{what} link")
    return Payload(m, j, p)


def with_payload(robot, payload: Payload | float, link=None, point=(0.0, 0.0, 0.0)):
    """A copy of ``robot`` carrying the payload: π + m·φ in link ``j``'s slots (springs,
    actuators and everything else kept).  ``payload``: a :class:`Payload` or a mass (kg) with
    ``link`` and ``point``."""
    pl = payload if isinstance(payload, Payload) else make_payload(robot, payload, link, point)
    out = robot.with_pi(robot.pi + pl.mass * payload_direction(robot, pl.link, pl.point), name=robot.name)
    out.consistency = dict(robot.consistency)
    return out


def parse_payload(text: str, robot, flag: str = "--payload") -> Payload:
    """``MASS[@LINK[:X,Y,Z]]`` → :class:`Payload` (kg; link number or name; m in ``B_link``)."""
    from .._util.numbers import NumberError, parse_list, parse_number
    s = text.strip()
    mass_txt, _, rest = s.partition("@")
    link_txt, _, point_txt = rest.partition(":")
    try:
        mass = parse_number(mass_txt, flag)
        point = parse_list(point_txt, flag, 3) if point_txt.strip() else (0.0, 0.0, 0.0)
    except NumberError as e:
        raise PayloadError(f"{flag} {text!r}: {str(e).split(': ', 1)[-1]}; the form is MASS[@LINK[:X,Y,Z]] "
                           "(kg, a joint number or link name, m in that link's frame)") from None
    if "@" in s and not link_txt.strip():
        raise PayloadError(f"{flag} {text!r}: no link after '@'; the form is MASS[@LINK[:X,Y,Z]]")
    return make_payload(robot, mass, link_txt.strip() or None, point, flag)
