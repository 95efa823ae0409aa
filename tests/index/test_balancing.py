"""Balancing figures (linearity/index/balancing.py) against tensor Gauss–Legendre quadrature of
Pinocchio's gravity plus spring_force."""
from __future__ import annotations

import numpy as np
import pytest
from _support.chains import random_chain

from linearity._util.pin import pin
from linearity.index.balancing import gravity_rms, single_joint_share
from linearity.index.le import LinearityIndex
from linearity.model.springs import Spring, spring_force


def _chain_on_a_grid(k: int = 14, seed: int = 5, prismatic_prob: float = 0.0):
    """A random 3-joint chain with a spring of its own, its index, and its gravity plus spring
    force at the nodes of a k-point Gauss–Legendre tensor grid: ``(ix, G (k, k, k, 3), w)``."""
    robot = random_chain(seed, 3, prismatic_prob=prismatic_prob)
    robot.springs = [Spring(3, [0.1, 0.0, 0.2], [0.0, 0.1, 0.0], 150.0, from_link=1)]
    region = np.array([[-1.0, 2.0], [-2.0, 0.5], [-0.5, 1.5]])
    ix = LinearityIndex(robot, region=region, engine="regressor")
    t, w = np.polynomial.legendre.leggauss(k)
    axes = [lo + (hi - lo) * (t + 1) / 2 for lo, hi in region]
    data = robot.model.createData()
    G = np.empty((k, k, k, 3))
    for a in range(k):
        for b in range(k):
            for c in range(k):
                q = np.array([axes[0][a], axes[1][b], axes[2][c]])
                G[a, b, c] = pin.computeGeneralizedGravity(robot.model, data, q) + spring_force(robot, None, q)
    return ix, G, w


def test_share_and_rms_equal_quadrature():
    ix, G, w = _chain_on_a_grid()
    W = np.einsum("a,b,c->abc", w, w, w) / 8
    mean = np.einsum("abc,abci->i", W, G)
    var = np.einsum("abc,abci->i", W, (G - mean) ** 2)
    rms = np.sqrt(np.einsum("abc,abci->i", W, G ** 2))
    assert np.allclose(gravity_rms(ix), rms, rtol=1e-9)
    share = []
    for i in range(3):
        wo = np.einsum("a,b->ab", w, w) / 4
        Gi = np.moveaxis(G[..., i], i, 0)          # q_i first
        cond = np.einsum("xab,ab->x", Gi, wo)       # E[G_i | q_i] at the nodes
        m = w @ cond / 2
        share.append((w @ (cond - m) ** 2 / 2) / var[i])
    assert np.allclose(single_joint_share(ix), share, rtol=1e-8, atol=1e-12)
    assert min(share) > 0 and max(share) < 1


@pytest.mark.parametrize("seed,prismatic_prob", [(5, 0.0), (6, 0.5)])     # R R R, and P R P
def test_reach_floor_equals_quadrature_of_the_conditional_mean(seed, prismatic_prob):
    """Random 3-joint chains (with a spring of their own; revolute, and mixed with prismatic):
    reach_floor for each pair of joints and each single joint against a 14-node tensor
    Gauss–Legendre rule of Pinocchio's gravity plus
    spring_force (E[G_i | q_S] by summing over the other joints' nodes)."""
    from itertools import combinations

    from linearity.index.balancing import reach_floor
    ix, G, w = _chain_on_a_grid(seed=seed, prismatic_prob=prismatic_prob)
    W1 = w / 2
    W = np.einsum("a,b,c->abc", W1, W1, W1)
    square = np.einsum("abc,abci->i", W, G ** 2)
    for size in (1, 2):
        for S in combinations(range(3), size):
            rest = tuple(ax for ax in range(3) if ax not in S)
            cond = G
            for ax in sorted(rest, reverse=True):             # E over the other joints, axis by axis
                cond = np.tensordot(cond, W1, axes=([ax], [0])) if cond.ndim > 1 else cond
                cond = np.moveaxis(cond, -1, -1)
            ws = np.einsum(",".join("abc"[:size]) + "->" + "abc"[:size], *([W1] * size)) if size > 1 else W1
            mean_sq = np.tensordot(cond ** 2, ws, axes=(list(range(size)), list(range(size))))
            want = square - mean_sq        # compare the squares: a floor near 0 is a root of rounding
            assert np.allclose(reach_floor(ix, S) ** 2, want, rtol=1e-8, atol=1e-12 * square.max()), S
    std = np.sqrt(np.maximum(square - np.einsum("abc,abci->i", W, G) ** 2, 0.0))
    assert np.allclose(reach_floor(ix, []), std, rtol=1e-8)     # no joints: a constant cancels the mean
    assert np.allclose(reach_floor(ix, [0, 1, 2]), 0.0)


def test_ur5_springs_across_joints_2_and_3_leave_them_the_wrist_torque():
    """On the UR5 (q4 over a full turn), E[G_4 | q1, q2, q3] = 0 and G_2 − G_4, G_3 − G_4 depend
    on q1 … q3 only, so springs across joints 2 and 3 leave each of them at least the RMS of G_4:
    reach_floor gives exactly that, with 0 and 5 kg at the flange."""
    from linearity.index.balancing import reach_floor, spanned_joints
    from linearity.model.params import report_vector
    from linearity.model.robot import load_robot
    robot = load_robot("ur5")
    region = np.array([[-np.pi, np.pi], [-np.pi, 0.0], [-2.0, 2.0]] + [[-np.pi, np.pi]] * 3)
    ix = LinearityIndex(robot, region=region)
    springs = [Spring(2, [0.0, 0.03, 0.17], [0.0, -0.1, 0.28], 800.0, from_link=1),
               Spring(3, [0.0, -0.11, 0.16], [0.0, -0.13, 0.42], 400.0, from_link=1),
               Spring(3, [0.0, 0.12, 0.125], [0.0, 0.24, -0.14], 1700.0, from_link=2)]
    S = spanned_joints(robot, springs)
    assert S == [1, 2]
    for mass in (0.0, 5.0):
        pi = np.array(robot.pi, float)
        pi[50:60] += report_vector(mass, np.zeros(3), np.zeros((3, 3)))
        floor, rms = reach_floor(ix, S, pi), gravity_rms(ix, pi)
        assert np.allclose(floor[1:4], rms[3], rtol=1e-9)
    assert 3.3 < rms[3] < 3.5 and rms[2] > 24.0          # 5 kg: joint 3 can lose at most 86 %
