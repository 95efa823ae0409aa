"""Real springs in MuJoCo: a pulley mount as a tendon wrapping a cylinder, a direct part."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from linearity.model.pulley import anchor_positions, path_length, pulley_axis, pulley_force, pulley_summary, wrap_angles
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

mujoco = pytest.importorskip("mujoco", reason="mujoco not installed (pip install -e '.[mujoco]')")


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
    on = off = 0
    largest = 0.0
    for _ in range(24):
        q = rng.uniform(robot.lower, robot.upper)
        arc = wrap_angles(s.hook - s.pulley, anchor_positions(robot, s, q[None]), s.pulley_radius,
                          pulley_axis(robot, s))[0][0]
        mujoco_dynamics(m, d, q[perm])
        g_mj = tendon_spring_forces(m, d)[0]
        if arc < 0:   # the cable has left the pulley: a configuration no design allows, modelled
            off += 1  # apart (the toolkit: straight H → A; MuJoCo: H → where it meets the pulley → A)
            continue
        on += 1
        ideal = spring_force(robot, [s.ideal()], q)[perm]
        # the plane of H, P, A is the cylinder's: MuJoCo's wrap is the tangent law exactly
        exact = pulley_force(robot, s, q, summ["wrap_allowance"])[perm]
        np.testing.assert_allclose(g_mj, exact, atol=1e-8 * max(1.0, np.abs(exact).max()))
        assert np.all(np.abs(g_mj - ideal) <= 1.1 * bound[perm] + 1e-9)
        largest = max(largest, float(np.abs(ideal).max()))
    assert on >= 12 and off >= 1 and largest > 10.0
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


def test_a_hairpin_cable_stays_on_its_pulley_in_mujoco():
    """The UR5 layout's shoulder spring (studies/designs/ur5_payload_catalogue_layout.toml, its
    part and hook as designed): the cable turns by up to ~160° round a pulley 0.28 m up the
    upper arm.  MuJoCo's tendon (hook → where the cable meets the pulley → the cylinder → anchor)
    has the toolkit's path length wherever the cable is on the pulley; a tendon hook → cylinder
    → anchor with one side site went straight past the pulley there (0.54 m short)."""
    from linearity.present.export.mjcf_torque import sobol_configurations
    s = Spring(2, [0.0, 0.031, 0.11332376129761439], [0.0, -0.105, 0.28], 4588.32141732283, 0.2032, 1,
               43.0587696, "pulley", 2, ratio=3.0, body="to", hook=[0.22625468810429422, -0.105, 0.04562340045654533],
               pulley_radius=0.015, pulley_axis=[0.0, -1.0, 0.0])
    ur5 = copy.copy(load_robot("ur5"))
    ur5.springs = [s]
    m, d = load_mjcf(mjcf_text(ur5))
    perm = joint_order(ur5, m)
    region = np.array([[-np.pi, np.pi], [-np.pi, 0.0], [-2.0, 2.0]] + [[-np.pi, np.pi]] * 3)
    Q = sobol_configurations(region, 256, 3)
    A = anchor_positions(ur5, s, Q)
    arc = wrap_angles(s.hook - s.pulley, A, s.pulley_radius, pulley_axis(ur5, s))[0]
    L = path_length(s.hook - s.pulley, A, s.pulley_radius, pulley_axis(ur5, s))[0]
    on = (arc >= 0.15) & (arc <= np.pi - 0.15)
    assert on.all() and arc.max() > 2.5                  # the design keeps it on; hairpins included
    got = []
    for q in Q:
        d.qpos[:] = q[perm]
        mujoco.mj_forward(m, d)
        got.append(d.ten_length[0])
    np.testing.assert_allclose(got, L, atol=1e-6)
