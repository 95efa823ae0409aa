"""Gravity-balancing figures of a robot (with its springs) over a box of joint space.

* :func:`gravity_rms` — the RMS of each ``G_i(q)`` (gravity + springs) over the region
  (N·m or N): what the actuators must hold on average;
* :func:`single_joint_share` — the share of the variance of each ``G_i`` that depends on
  ``q_i`` alone: ``Var(E[G_i | q_i]) / Var(G_i)``.  A zero-free-length spring across joint i
  (between its two adjacent links) adds to ``G_i`` a degree-1 trigonometric function of
  ``q_i`` alone (:mod:`linearity.model.springs`), so this share is an upper bound on the part of
  ``Var(G_i)`` — the G part of LE — that ideal adjacent springs can remove.

Both are exact: the means and variances come from the closed-form coefficient tensors and
the index (no sampling); the one-dimensional conditional mean is integrated by Gauss–Legendre
quadrature of a degree-1 trigonometric polynomial, exact to rounding with 32 nodes.
"""
from __future__ import annotations

import numpy as np


def _g_variance(index, pi=None, sigma=None) -> np.ndarray:
    """``Var(G_i)`` over the region (needs an index with ``g_target = "constant"``)."""
    w = np.asarray(index.weights.G, float)
    c = index.contributions(pi) if sigma is None else index.contributions(pi, sigma)
    return np.where(w > 0, c["G"] / np.where(w > 0, w, 1.0), np.nan)


def gravity_rms(index, pi=None) -> np.ndarray:
    """RMS over the index's region of each ``G_i`` (gravity and the robot's springs), N·m/N:
    ``√(Var(G_i) + Ḡ_i²)``."""
    from .le import region_means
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
