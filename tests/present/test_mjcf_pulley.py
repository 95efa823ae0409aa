"""Real springs in MuJoCo: a pulley mount as a tendon wrapping a cylinder, a direct part."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from linearity.model.pulley import pulley_force, pulley_summary
from linearity.model.robot import load_robot
from linearity.model.springs import Spring, spring_force, spring_lengths
from linearity.present.export.mjcf import (
    check_against_toolkit,
    joint_order,
    load_mjcf,
    mjcf_text,
    mujoco_dynamics,
    tendon_spring_forces,
)

pytest.importorskip("mujoco", reason="mujoco not installed (pip install -e '.[mujoco]')")


def _planar(springs):
    r = copy.copy(load_robot("planar_3r"))
    r.springs = springs
    return r


def test_pulley_tendon_force_is_k_times_PA_within_the_stated_pulley_error():
    s = Spring(2, [0.0, 0.1, 0.0], [0.2, 0.0, 0.0], 800.0, 0.1, None, 20.0, "pulley", 2,
               hook=[-0.5, 0.1, 0.0], pulley_radius=0.015)
    robot = _planar([s])
    m, d = load_mjcf(mjcf_text(robot))
    perm = joint_order(robot, m)
    summ = pulley_summary(robot, s, np.array([[-np.pi, np.pi]] * 3))
    bound = np.array(summ["generalized_force_error"])
    rng = np.random.default_rng(4)
    for _ in range(8):
        q = rng.uniform(robot.lower, robot.upper)
        mujoco_dynamics(m, d, q[perm])
        g_mj = tendon_spring_forces(m, d)[0]
        ideal = spring_force(robot, [s.ideal()], q)[perm]
        # the plane of H, P, A is the cylinder's: MuJoCo's wrap is the tangent law exactly
        exact = pulley_force(robot, s, q, summ["wrap_allowance"])[perm]
        np.testing.assert_allclose(g_mj, exact, atol=1e-8 * max(1.0, np.abs(exact).max()))
        assert np.all(np.abs(g_mj - ideal) <= 1.1 * bound[perm] + 1e-9)
        assert np.abs(ideal).max() > 1.0
    assert 0 < summ["force_error_share"] < 0.15   # the anchor swings a full turn here


def test_direct_part_agrees_with_mujoco_while_stretched():
    ur5 = copy.copy(load_robot("ur5"))
    s = Spring(3, [0.0, 0.13, 0.1], [0.2, 0.0, 0.05], 600.0, 0.1, 1, 25.0, "direct", 2)
    ur5.springs = [s]
    m, d = load_mjcf(mjcf_text(ur5))
    perm = joint_order(ur5, m)
    rng = np.random.default_rng(1)
    seen = 0
    for _ in range(20):
        q = rng.uniform(ur5.lower, ur5.upper)
        if spring_lengths(ur5, [s], q)[0] <= s.free_length:
            continue
        _, gg, gs = mujoco_dynamics(m, d, q[perm])
        np.testing.assert_allclose(gs, spring_force(ur5, [s], q)[perm], atol=1e-9)
        seen += 1
    assert seen >= 5
    err = check_against_toolkit(ur5, mjcf_text(ur5), samples=4)
    assert err["G"] < 1e-8 and err["H"] < 1e-8
