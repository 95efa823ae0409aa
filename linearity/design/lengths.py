"""``[[lengths]]``: joint origins as design variables (docs/method.md §5.8).

A length moves joint k's origin, in its parent link's frame ``B_parent``, from the published
``p`` to ``p + s d`` (``d`` unit, offset ``s`` in m).  With ``link_model = "rod"`` the parent
link gains a uniform thin rod of density ρ (kg/m) from ``p`` to ``p + s d`` (for ``s < 0`` the
rod from ``p + s d`` to ``p`` is removed): :func:`rod_params`.  ``total_length`` bounds
``Σ_k |p_k + s_k d_k|`` (the norms of the resulting origin vectors).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._util.errors import InfeasibleDesignError, UserError

if TYPE_CHECKING:
    from .spec import DesignSpec, LengthSpec


@dataclass
class ResolvedLength:
    """A ``[[lengths]]`` table on a robot: joint and parent link (0-based; parent −1 = base),
    published origin ``p`` and unit ``direction`` (parent frame, m), offset bounds (m)."""

    spec: LengthSpec
    joint: int
    parent: int
    origin: np.ndarray
    direction: np.ndarray
    lo: float
    hi: float

    @property
    def free(self) -> bool:
        return self.hi > self.lo

    def norm_range(self) -> tuple[float, float]:
        """Least and largest ``|p + s d|`` over the offset bounds (m): the norm is convex in s."""
        p, d = self.origin, self.direction
        s_min = float(np.clip(-p @ d, self.lo, self.hi))
        return (float(np.linalg.norm(p + s_min * d)),
                max(float(np.linalg.norm(p + self.lo * d)), float(np.linalg.norm(p + self.hi * d))))


def _joint_index(robot, ls: LengthSpec) -> int:
    key = f"{ls.key}.joint"
    ref = ls.joint
    if isinstance(ref, int) or str(ref).isdigit():
        k = int(ref)
        if not 1 <= k <= robot.n:
            raise UserError(f"{key}: joint {k} does not exist; {robot.name} has joints 1…{robot.n}")
        return k - 1
    s = str(ref)
    if s in robot.joint_names:
        return robot.joint_names.index(s)
    if s in robot.locked:
        raise UserError(f"{key}: joint '{s}' is locked (its links are merged); unlock it (lock = [...]) or "
                        "choose a moving joint")
    raise UserError(f"{key}: no moving joint named '{s}'; joints are "
                    + ", ".join(f"{k + 1}={nm}" for k, nm in enumerate(robot.joint_names)))


def resolve_lengths(spec: DesignSpec, robot) -> list[ResolvedLength]:
    """Each ``[[lengths]]`` table resolved on ``robot``; :class:`UserError` naming the key for a
    missing, locked or first joint (no parent link), a joint used twice, or a published origin
    at the parent's origin without a direction."""
    out: list[ResolvedLength] = []
    seen: dict[int, str] = {}
    for ls in spec.lengths:
        k = _joint_index(robot, ls)
        parent = int(robot.model.parents[k + 1]) - 1
        if parent < 0:
            raise UserError(f"{ls.key}.joint: joint {k + 1} ({robot.joint_names[k]}) hangs from the base: it has "
                            "no parent link to lengthen; choose a later joint")
        if k in seen:
            raise UserError(f"{ls.key}.joint: joint {k + 1} is already moved by {seen[k]}; merge them")
        seen[k] = ls.key
        p = np.array(robot.model.jointPlacements[k + 1].translation, float)
        if ls.direction is None:
            if np.linalg.norm(p) < 1e-12:
                raise UserError(f"{ls.key}.direction: joint {k + 1}'s published origin is at its parent's origin, "
                                "so it has no direction of its own; give direction = [x, y, z]")
            d = p / np.linalg.norm(p)
        else:
            d = np.array(ls.direction, float)
        out.append(ResolvedLength(ls, k, parent, p, d, float(ls.offset[0]), float(ls.offset[1])))
    return out


def check_total_length(spec: DesignSpec, lengths: list[ResolvedLength]) -> None:
    """``constraints.total_length`` must be reachable within the offset bounds (exact range)."""
    if spec.total_length is None:
        return
    lo, hi = spec.total_length
    rng = [r.norm_range() for r in lengths]
    tmin, tmax = sum(a for a, _ in rng), sum(b for _, b in rng)
    if hi < tmin - 1e-12 or lo > tmax + 1e-12:
        raise InfeasibleDesignError(
            f"{spec.source}: constraints.total_length: [{lo:g}, {hi:g}] m cannot be met: within the offset "
            f"bounds the lengths add up to [{tmin:.6g}, {tmax:.6g}] m; widen the offsets or the bounds")


def rod_params(rho: float, p, d, s) -> list:
    """Report-order parameters (about the frame origin, parent frame) of a uniform thin rod of
    density ``rho`` (kg/m) from ``p`` to ``p + s d`` (``d`` unit; negative for ``s < 0``: the
    rod from ``p + s d`` to ``p`` removed).  Polynomial in ``s``: numbers or CasADi symbols.

    With ``r(u) = p + u d``: ``m = ρ s``, ``h = ρ ∫₀ˢ r du = ρ (s p + s²/2 d)``,
    ``S = ρ ∫₀ˢ r rᵀ du = ρ (s p pᵀ + s²/2 (p dᵀ + d pᵀ) + s³/3 d dᵀ)``, ``I_O = tr(S) 1 − S``."""
    p = [float(v) for v in p]
    d = [float(v) for v in d]
    s2, s3 = s * s, s * s * s
    S = [[rho * (s * p[a] * p[b] + 0.5 * s2 * (p[a] * d[b] + d[a] * p[b]) + s3 / 3.0 * d[a] * d[b])
          for b in range(3)] for a in range(3)]
    tr = S[0][0] + S[1][1] + S[2][2]
    inertia = [tr - S[0][0], -S[0][1], -S[0][2], tr - S[1][1], -S[1][2], tr - S[2][2]]
    h = [rho * (s * p[a] + 0.5 * s2 * d[a]) for a in range(3)]
    return inertia + h + [rho * s]


def length_rows(lengths: list[ResolvedLength], s_before, s_after) -> list[dict]:
    """Report rows: offset (m), origin before/after (parent frame, m), its norm, mass change (kg)."""
    rows = []
    for r, s0, s1 in zip(lengths, s_before, s_after):
        o0, o1 = r.origin + s0 * r.direction, r.origin + float(s1) * r.direction
        rho = r.spec.density if r.spec.link_model == "rod" else 0.0
        rows.append({"name": r.spec.name, "joint": r.joint + 1, "parent_link": r.parent + 1,
                     "direction": r.direction.tolist(), "offset": float(s1), "bounds": [r.lo, r.hi],
                     "origin_before": o0.tolist(), "origin_after": o1.tolist(),
                     "length_before": float(np.linalg.norm(o0)), "length_after": float(np.linalg.norm(o1)),
                     "link_model": r.spec.link_model, "mass_change": rho * (float(s1) - s0)})
    return rows
