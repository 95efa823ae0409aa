"""Gravity-balancing figures of a robot (with its springs) over a box of joint space.

* :func:`gravity_rms` — the RMS of each ``G_i(q)`` (gravity + springs) over the region
  (N·m or N): what the actuators must hold on average;
* :func:`single_joint_share` — the share of the variance of each ``G_i`` that depends on
  ``q_i`` alone: ``Var(E[G_i | q_i]) / Var(G_i)``.  A zero-free-length spring across joint i
  (between its two adjacent links) adds to ``G_i`` a degree-1 trigonometric function of
  ``q_i`` alone (:mod:`linearity.model.springs`), so this share is an upper bound on the part of
  ``Var(G_i)`` — the G part of LE — that ideal adjacent springs can remove.

* :func:`reach_floor` — the smallest RMS of each ``G_i`` that any forces depending only on a
  set of joints can leave, ``√(E[G_i²] − E[E[G_i | q_S]²])``: springs whose ends lie on links
  whose relative placement depends only on the joints S (a spring from link a to link b on
  joints a+1 … b ⊆ S) are such forces.  On the UR5, springs across joints 2 and 3 leave each of
  them at least the RMS torque of joint 4: the wrist's own gravity torque acts on every parallel
  joint below it and depends on q4.

All are exact: the means and variances come from the closed-form coefficient tensors and
the index (no sampling); the one-dimensional conditional mean of :func:`single_joint_share` is
integrated by Gauss–Legendre quadrature of a degree-1 trigonometric polynomial (exact to
rounding with 32 nodes); :func:`reach_floor` takes the conditional mean's coefficients from its
values at the basis' nodes and their exact Gram form.
"""
from __future__ import annotations

import numpy as np


def _g_variance(index, pi=None, sigma=None) -> np.ndarray:
    """``Var(G_i)`` over the region (needs an index with ``g_target = "constant"``)."""
    w = np.asarray(index.weights.G, float)
    c = index.contributions(pi) if sigma is None else index.contributions(pi, sigma)
    return np.where(w > 0, c["G"] / np.where(w > 0, w, 1.0), np.nan)


def _constant_target(index):
    """``index``, or the same one with ``g_target = "constant"`` (Var(G) is read from it)."""
    if getattr(index, "g_target", "constant") == "constant":
        return index
    from .le import LinearityIndex
    return LinearityIndex(index.robot, region=np.asarray(index.region, float), dynamics=index.dynamics,
                          gravity=index.gravity)


def gravity_rms(index, pi=None) -> np.ndarray:
    """RMS over the index's region of each ``G_i`` (gravity and the robot's springs), N·m/N:
    ``√(Var(G_i) + Ḡ_i²)``."""
    from .le import region_means
    index = _constant_target(index)
    _, Gm = region_means(index.robot, index.region, pi=pi, gravity=index.gravity, dynamics=index.dynamics)
    return np.sqrt(np.maximum(_g_variance(index, pi) + Gm ** 2, 0.0))


def single_joint_share(index, pi=None, nodes: int = 32) -> np.ndarray:
    """``Var(E[G_i | q_i]) / Var(G_i)`` for each joint i (0 where G_i is constant)."""
    from .gram import GramBuilder
    fa = index.dynamics.coefficients
    robot = index.robot
    p = robot.pi if pi is None else np.asarray(pi, float).reshape(-1)
    pit = np.append(p, 1.0)
    reg = np.asarray(index.region, float)
    t, w = np.polynomial.legendre.leggauss(nodes)
    var = _g_variance(index, p)
    out = np.zeros(robot.n)
    for i in range(robot.n):
        lo, hi = reg[i]
        xs = lo + (hi - lo) * (t + 1) / 2
        entry = fa.g_entry(i, index.gravity)
        # E[G_i | q_i = x]: every other joint averaged over its interval, exactly
        vals = np.array([float(GramBuilder(fa, reg, at={i: x}).mean(entry) @ pit) for x in xs])
        m = float(w @ vals) / 2
        vi = float(w @ (vals - m) ** 2) / 2
        out[i] = vi / var[i] if var[i] > 1e-300 else 0.0
    return out


def spanned_joints(robot, springs) -> list[int]:
    """The joints (0-based) whose angles a set of springs' forces depend on: a spring from link
    a to link b (0 = the ground) depends on joints a+1 … b (its path, the links between)."""
    from ..model.springs import path_joints, proximal_link
    out: set[int] = set()
    for s in springs:
        out |= {k - 1 for k in path_joints(robot, proximal_link(robot, s), s.link)}
    return sorted(out)


def reach_floor(index, joints, pi=None) -> np.ndarray:
    """Per joint i, the smallest RMS of ``G_i`` (against 0; N·m or N) over the index's region that
    any generalized force depending only on ``q_j, j ∈ joints`` (0-based) can leave:
    ``√(E[G_i²] − E[E[G_i | q_joints]²])`` (the part of G_i's mean square that varies with the
    other joints).  Exact: ``E[G_i | q_joints]`` (:class:`linearity.index.gram.GramBuilder` with
    those joints held) is of degree ≤ 2 in each held joint's basis (:mod:`linearity.dynamics.basis`),
    so its values at that basis' nodes (5 angles, or 3 displacements, per joint) give its
    coefficients, and its mean square is their quadratic form with each joint's exact Gram
    matrix over its interval.  ``joints`` empty: the standard deviation (a constant cancels the
    mean); every joint: 0.  Costs 5^len(joints) conditional means."""
    from ..dynamics import basis as B
    from ..dynamics.integrate import gram
    from .gram import GramBuilder
    fa = index.dynamics.coefficients
    robot = index.robot
    p = robot.pi if pi is None else np.asarray(pi, float).reshape(-1)
    pit = np.append(p, 1.0)
    reg = np.asarray(index.region, float)
    S = sorted({int(j) for j in joints})
    if any(not 0 <= j < robot.n for j in S):
        raise ValueError(f"joints {S}: each must be 0 … {robot.n - 1}")
    rms = gravity_rms(index, p)
    if len(S) == robot.n:
        return np.zeros(robot.n)
    entries = [fa.g_entry(i, index.gravity) for i in range(robot.n)]
    scales = [max(abs(reg[j, 0]), abs(reg[j, 1]), 1e-3) for j in S]
    grids = [B.nodes(fa.kinds[j], 2, sc) for j, sc in zip(S, scales)]
    vals = np.empty(tuple(len(g) for g in grids) + (robot.n,))
    for idx in np.ndindex(*vals.shape[:-1]):
        gb = GramBuilder(fa, reg, at={j: float(grids[k][m]) for k, (j, m) in enumerate(zip(S, idx))})
        vals[idx] = [float(gb.mean(e) @ pit) for e in entries]
    coef, quad = vals, vals
    for ax, (j, sc) in enumerate(zip(S, scales)):      # values -> coefficients, then the Gram form
        W = B.interpolation_matrix(fa.kinds[j], 2, sc)
        coef = np.moveaxis(np.tensordot(W, coef, axes=([1], [ax])), 0, ax)
    quad = coef
    for ax, j in enumerate(S):
        quad = np.moveaxis(np.tensordot(gram(fa.kinds[j], *reg[j]), quad, axes=([1], [ax])), 0, ax)
    square = np.sum(coef * quad, axis=tuple(range(len(S))))
    return np.sqrt(np.maximum(rms ** 2 - square, 0.0))
