"""Balancing figures (linearity/index/balancing.py) against tensor Gauss–Legendre quadrature of
Pinocchio's gravity plus spring_force."""
from __future__ import annotations

import numpy as np
from _support.chains import random_chain

from linearity._util.pin import pin
from linearity.index.balancing import gravity_rms, single_joint_share
from linearity.index.le import LinearityIndex
from linearity.model.springs import Spring, spring_force


def test_share_and_rms_equal_quadrature():
    robot = random_chain(5, 3, prismatic_prob=0.0)
    robot.springs = [Spring(3, [0.1, 0.0, 0.2], [0.0, 0.1, 0.0], 150.0, from_link=1)]
    region = np.array([[-1.0, 2.0], [-2.0, 0.5], [-0.5, 1.5]])
    ix = LinearityIndex(robot, region=region, engine="regressor")
    k = 14
    t, w = np.polynomial.legendre.leggauss(k)
    axes = [lo + (hi - lo) * (t + 1) / 2 for lo, hi in region]
    data = robot.model.createData()
    G = np.empty((k, k, k, 3))
    for a in range(k):
        for b in range(k):
            for c in range(k):
                q = np.array([axes[0][a], axes[1][b], axes[2][c]])
                G[a, b, c] = pin.computeGeneralizedGravity(robot.model, data, q) + spring_force(robot, None, q)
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
