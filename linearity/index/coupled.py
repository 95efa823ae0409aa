"""The Linearity Index on coupled mimic coordinates (``--mimic couple``; docs/models.md).

With ``q = A q_r + b`` (:class:`~linearity.model.prepare.Coupling`) the reduced equations of
motion are ``H_r = Aᵀ H A``, ``G_r = Aᵀ G`` and the velocity products ``Aᵀ c(q, A q̇_r)`` in
the report's layout over pairs ``a ≤ b`` of independent joints.  Each entry is still linear
in π: ``f(q_r) = Y_f(q_r) · π̃`` with ``π̃ = [π, 1]`` and π the parameters of *all* links
(P = 10N), so ``LE = π̃ᵀ Q̃ π̃`` as for an uncoupled robot.

The factored closed form (:mod:`linearity.index.gram`) needs every joint to be integrated on
its own; a follower moves with its driver, so here the box averages are sums over a grid
that is exact for these functions.  Along an independent joint with followers of multipliers
``m_k`` every entry is a trigonometric polynomial of degree ≤ ``2 Σ|m_k|`` (``m = 1`` for the
driver; revolute joints, integer multipliers) or a polynomial of degree ≤ 2 per joint
(prismatic); a product of two entries has twice that degree.  The 1-D rules are
:func:`linearity.dynamics.integrate.exact_rule` at that degree (exact, only rounding), and,
for non-integer multipliers on revolute joints or revolute and prismatic joints in one group,
Gauss–Legendre with enough nodes that the error is below rounding (:func:`axis_rule`).  The
rows ``Y_f`` at each node come from Pinocchio's joint-torque regressor of the full model
(:func:`regressor_at`), reduced by ``Aᵀ``.  The grid is the
tensor product of the rules: the index is for grippers and small coupled robots; a grid over
:data:`MAX_NODES` nodes is refused with the option that avoids it (lock the gripper).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .._util.errors import UserError
from ..dynamics import pairs
from ..dynamics.integrate import exact_rule

if TYPE_CHECKING:
    from ..model.prepare import Coupling
    from ..model.robot import Robot

#: largest tensor grid of the coupled index (nodes); each node costs a few regressor calls
MAX_NODES = 200_000


class CoupledCoordinates:
    """The independent joints of a coupled robot, as the index's region checks see them:
    ``name``, ``n``, ``joint_names``, ``joint_types``, ``lower``, ``upper``, :meth:`limits`.
    The limits are the driver's, narrowed so that every follower stays within its own."""

    def __init__(self, robot: Robot):
        cp = robot.coupling
        assert cp is not None
        self.name = robot.name
        self.n = cp.n
        self.joint_names = list(cp.names)
        idx = [robot.joint_names.index(nm) for nm in cp.names]
        self.joint_types = [robot.joint_types[i] for i in idx]
        lo = np.array([float(robot.lower[i]) for i in idx])
        hi = np.array([float(robot.upper[i]) for i in idx])
        for m in cp.mimics:
            k = robot.joint_names.index(m.joint)
            a = cp.names.index(m.driver)
            if m.multiplier == 0.0:
                continue
            ends = sorted(((float(robot.lower[k]) - m.offset) / m.multiplier,
                           (float(robot.upper[k]) - m.offset) / m.multiplier))
            lo[a], hi[a] = max(lo[a], ends[0]), min(hi[a], ends[1])
        for a in range(self.n):
            if not hi[a] > lo[a]:
                raise UserError(f"{robot.name}: the limits of {cp.names[a]} and of the joints that mimic it "
                                "leave no common range; give the region (--region lo:hi, one per independent "
                                "joint)")
        self.lower, self.upper = lo, hi

    def limits(self) -> np.ndarray:
        return np.column_stack([self.lower, self.upper])


def _group(robot: Robot, cp: Coupling, a: int) -> list[tuple[str, float]]:
    """(kind, multiplier) of independent joint ``a`` and of every joint that follows it."""
    out = [(robot.joint_types[robot.joint_names.index(cp.names[a])], 1.0)]
    out += [(robot.joint_types[robot.joint_names.index(m.joint)], m.multiplier)
            for m in cp.mimics if m.driver == cp.names[a]]
    return out


def axis_rule(group: list[tuple[str, float]], lo: float, hi: float) -> tuple[np.ndarray, np.ndarray, str]:
    """Nodes, weights (summing to 1: the mean over ``[lo, hi]``) and the rule's name for the
    products of two entries along one independent joint with followers ``group`` ((kind,
    multiplier) pairs, the driver first)."""
    L = hi - lo
    kinds = {k for k, _ in group}
    if kinds == {"revolute"} and all(float(m).is_integer() for _, m in group):
        deg = int(4 * sum(abs(m) for _, m in group))
        x, w = exact_rule("revolute", lo, hi, max(deg, 1))
        return x, w / L, "exact"
    if kinds == {"prismatic"}:
        x, w = exact_rule("prismatic", lo, hi, 2 * len(group) + 1)   # degree 4·len(group) < 2n
        return x, w / L, "exact"
    # trigonometric terms of frequency ≤ K times polynomials of degree ≤ 4·(prismatic count)
    K = 4 * sum(abs(m) for k, m in group if k == "revolute")
    n = int(math.ceil(0.75 * K * L)) + 4 * sum(k == "prismatic" for k, _ in group) + 24
    t, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * L * t + 0.5 * (hi + lo), 0.5 * w, "Gauss-Legendre"


def regressor_at(robot: Robot, dynamics, gravity: np.ndarray):
    """``q ↦ ((q̇, q̈) ↦ Y)``: Pinocchio's joint-torque regressor of the full model (N × 10N,
    report parameter order) under ``gravity``, one model copy for all calls."""
    from .._util.pin import pin
    m = robot.with_gravity(gravity).model
    d = m.createData()
    perm = dynamics._perm

    def at(q):
        return lambda v, a: np.asarray(pin.computeJointTorqueRegressor(m, d, q, v, a)) @ perm
    return at


def coupled_rows(robot: Robot, regressor, q_r: np.ndarray) -> np.ndarray:
    """Rows ``Y`` ((entries, P+1)) of every reduced entry at ``q_r``: H (n_r², row-major),
    then C (n_r × n_r(n_r+1)/2, row-major, :func:`pairs` order), then G (n_r); the last
    column is the π-independent part (zero: springs are refused with coupling)."""
    cp = robot.coupling
    assert cp is not None
    n, A = cp.n, cp.A
    q = cp.full_q(q_r)
    zero = np.zeros(robot.n)
    reg = regressor(q)
    Y0 = reg(zero, zero)         # G (N × P)
    rows = []
    H = np.stack([A.T @ (reg(zero, A[:, b]) - Y0) for b in range(n)], axis=1)
    rows.append(H.reshape(n * n, -1))
    vel = {}
    for a in range(n):
        vel[a] = A.T @ (reg(A[:, a], zero) - Y0)
    cols = []
    for a, b in pairs(n):
        if a == b:
            cols.append(vel[a])
        else:
            cols.append(A.T @ (reg(A[:, a] + A[:, b], zero) - Y0) - vel[a] - vel[b])
    rows.append(np.stack(cols, axis=1).reshape(n * len(cols), -1))
    rows.append(A.T @ Y0)
    Y = np.vstack(rows)
    return np.hstack([Y, np.zeros((Y.shape[0], 1))])


def coupled_grid(robot: Robot, region: np.ndarray, max_memory: float | None = None
                 ) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """The tensor grid (nodes × n_r), its weights and the rule per independent joint; a grid
    above :data:`MAX_NODES` or whose rows exceed the memory limit is refused in one line."""
    from ..dynamics.guard import ResourceError, default_limit, fmt_bytes
    cp = robot.coupling
    assert cp is not None
    rules = [axis_rule(_group(robot, cp, a), float(lo), float(hi)) for a, (lo, hi) in enumerate(region)]
    count = math.prod(len(x) for x, _, _ in rules)
    if count > MAX_NODES:
        raise ResourceError(f"the Linearity Index on coupled mimic joints integrates over a grid of {count:,} "
                            f"nodes here, above {MAX_NODES:,}: it is for grippers and small coupled robots; "
                            "lock the gripper (--mimic lock) for the arm's index")
    n = cp.n
    mem = 2.0 * 8 * count * (n * n + n * n * (n + 1) // 2 + n) * (10 * robot.n + 1)
    limit = default_limit() if max_memory is None else max_memory
    if mem > limit:
        raise ResourceError(f"the Linearity Index on coupled mimic joints needs about {fmt_bytes(mem)} here "
                            f"({count:,} grid nodes), over the limit of {fmt_bytes(limit)}; lock the gripper "
                            "(--mimic lock), or raise the limit with --max-memory")
    X = np.stack(np.meshgrid(*[x for x, _, _ in rules], indexing="ij"), axis=-1).reshape(-1, len(rules))
    W = np.ones(1)
    for _, w, _ in rules:
        W = np.multiply.outer(W, w).reshape(-1)
    return X, W, [r for _, _, r in rules]


def coupled_moments(robot: Robot, dynamics, gravity: np.ndarray, region: np.ndarray,
                    max_memory: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """``(Y, W, means, rules)``: the rows at every node (nodes × entries × (P+1)), the node
    weights (mean over the box), the entries' means (entries × (P+1)) and the 1-D rules."""
    X, W, rules = coupled_grid(robot, region, max_memory)
    reg = regressor_at(robot, dynamics, gravity)
    Y = np.stack([coupled_rows(robot, reg, x) for x in X])
    means = np.tensordot(W, Y, axes=(0, 0))
    return Y, W, means, rules


def entry_keys(n: int) -> list[tuple[str, tuple[int, ...]]]:
    """The entries in the order of :func:`coupled_rows`: ("H", (i, j)), ("C", (r, k)), ("G", (i,))."""
    keys: list[tuple[str, tuple[int, ...]]] = [("H", (i, j)) for i in range(n) for j in range(n)]
    keys += [("C", (r, k)) for r in range(n) for k in range(n * (n + 1) // 2)]
    keys += [("G", (i,)) for i in range(n)]
    return keys
