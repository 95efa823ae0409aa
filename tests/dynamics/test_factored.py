"""The factored (matrix-product) form of H, C, G against Pinocchio at points."""
from __future__ import annotations

import numpy as np
from _support.chains import random_chain, random_tree

from linearity._util.pin import pin
from linearity.dynamics.factored import factored_from_robot, pairs
from linearity.dynamics.rnea import rnea_c


def test_factored_entries_equal_pinocchio_at_points():
    robot = random_tree(4, [-1, 0, 1, 0, 3], prismatic_prob=0.4)
    fa = factored_from_robot(robot)
    m, d = robot.model, robot.model.createData()
    rng = np.random.default_rng(1)
    for _ in range(3):
        q = rng.uniform(robot.lower, robot.upper)
        H = pin.crba(m, d, q)
        H = np.triu(H) + np.triu(H, 1).T
        assert np.abs(fa.H_at(q, robot.pi) - H).max() <= 1e-12 * np.abs(H).max()
        G = pin.computeGeneralizedGravity(m, d, q)
        assert np.abs(fa.G_at(q, robot.pi, robot.gravity) - G).max() <= 1e-12 * np.abs(G).max()
        C = rnea_c(m, d, q, G)
        assert np.abs(fa.C_at(q, robot.pi) - C).max() <= 1e-12 * np.abs(C).max()


def test_entries_are_polynomial_in_size():
    """A 20-joint chain: O(N²) factors, every C entry at most 3 terms."""
    robot = random_chain(20, 20)
    fa = factored_from_robot(robot)
    assert len(fa.factors) == 3 * 20
    assert max(len(fa.c_entry(r, i, j)) for r in range(20) for i, j in pairs(20)) <= 3
