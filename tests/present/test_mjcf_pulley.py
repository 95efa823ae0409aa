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


def _ur5_swivel():
    """UR5, a swivel spring from the upper arm to the forearm: the pulley on link 2 away from the
    elbow, the anchor near the elbow's axis (seen from the pulley it sweeps a narrow cone over the
    joint limits), the mount line from :func:`swivel_direction`."""
    from linearity.model.pulley import anchor_positions, region_samples, swivel_direction
    ur5 = copy.copy(load_robot("ur5"))
    kw = dict(link=3, point_prev=[0.12, 0.0, 0.05], point=[0.03, 0.0, 0.02], stiffness=900.0, free_length=0.1,
              initial_tension=20.0, mount="pulley", pulley_radius=0.015, count=2)
    region = np.column_stack([np.clip(ur5.lower, -np.pi, np.pi), np.clip(ur5.upper, -np.pi, np.pi)])
    probe = Spring(**kw, hook=[0.5, 0.5, 0.5])
    u, margin = swivel_direction(anchor_positions(ur5, probe, region_samples(ur5, region, 256)))
    assert margin > 1.4
    s = Spring(**kw, hook=(np.array(kw["point_prev"]) - 0.3 * u).tolist(), swivel=True)
    ur5.springs = [s]
    return ur5, s, region


def test_swivel_pulley_is_a_sphere_wrap_with_the_swivel_length_and_force():
    from linearity.model.pulley import anchor_positions, path_length
    robot, s, region = _ur5_swivel()
    text = mjcf_text(robot)
    assert 'type="sphere"' in text and 'type="cylinder"' not in text and "half-turn" not in text
    m, d = load_mjcf(text)
    perm = joint_order(robot, m)
    summ = pulley_summary(robot, s, region)
    bound = np.array(summ["generalized_force_error"])
    rng = np.random.default_rng(8)
    for _ in range(20):
        q = rng.uniform(region[:, 0], region[:, 1])
        mujoco_dynamics(m, d, q[perm])
        L = path_length(s.hook - s.pulley, anchor_positions(robot, s, q[None]), s.pulley_radius, swivel=True)[0][0]
        assert d.ten_length[0] == pytest.approx(L, abs=1e-9)
        g_mj = tendon_spring_forces(m, d)[0]
        exact = pulley_force(robot, s, q, summ["wrap_allowance"])[perm]
        np.testing.assert_allclose(g_mj, exact, atol=1e-8 * max(1.0, np.abs(exact).max()))
        ideal = spring_force(robot, [s.ideal()], q)[perm]
        assert np.all(np.abs(g_mj - ideal) <= 1.1 * bound[perm] + 1e-9)
    assert summ["cable_off_pulley"] == 0 and 0 < summ["force_error_share"] < 0.06


def test_mujoco_sphere_wrap_needs_the_sidesite_in_the_angle_opposite_HPA():
    """The rule :func:`swivel_sidesite` relies on (measured on MuJoCo): a sphere wraps round the
    outside of H P A iff the sidesite, projected into that plane, lies between P − H and P − A;
    elsewhere the tendon runs straight."""
    import mujoco

    from linearity.model.pulley import path_length
    rho, H = 0.02, np.array([-0.3, 0.0, 0.0])
    xml = (f'<mujoco><worldbody><site name="H" pos="{H[0]} 0 0"/><site name="A" pos="0 0.2 0"/>'
           f'<site name="S" pos="0.04 0 0"/><geom name="g" type="sphere" size="{rho}"/></worldbody>'
           '<tendon><spatial><site site="H"/><geom geom="g" sidesite="S"/><site site="A"/></spatial></tendon></mujoco>')
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(1)
    seen = {True: 0, False: 0}
    for _ in range(600):
        a = rng.normal(size=3)
        a *= rng.uniform(0.05, 0.4) / np.linalg.norm(a)
        sd = rng.normal(size=3)
        sd *= rng.uniform(0.03, 0.3) / np.linalg.norm(sd)
        m.site_pos[1], m.site_pos[2] = a, sd
        mujoco.mj_forward(m, d)
        x, y = np.linalg.lstsq(np.column_stack([-H / 0.3, -a / np.linalg.norm(a)]), sd, rcond=None)[0]
        inside = x > 0 and y > 0
        straight = np.linalg.norm(a - H)
        if inside:
            assert d.ten_length[0] == pytest.approx(path_length(H, a[None], rho, swivel=True)[0][0], abs=1e-9)
        elif np.linalg.norm(np.cross(a - H, H)) / np.linalg.norm(a - H) > 2 * rho:   # H → A clears the sphere
            assert d.ten_length[0] == pytest.approx(straight, abs=1e-12)
        seen[bool(inside)] += 1
    assert min(seen.values()) > 100


def test_swivel_sidesite_margin_and_the_wide_sweep_comment():
    """A planar sweep of 286° about the mount line: no fixed sidesite holds (margin < 0) and the
    export says so; a narrow cone: a sidesite with a margin."""
    from linearity.model.pulley import anchor_positions, region_samples
    from linearity.present.export.mjcf import swivel_sidesite
    t = np.linspace(0, np.radians(286.0), 200)
    A = 0.3 * np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)])
    _, margin, share = swivel_sidesite(np.array([0.0, 0.0, 0.4]), A)
    assert margin < 0 and 0.55 < share < 0.7                               # at most 180° of the 286°
    _, margin, share = swivel_sidesite(np.array([0.0, 0.0, 0.4]), A[:100])        # 143°: one holds
    assert margin > 0.05 and share == 1.0
    robot, s, region = _ur5_swivel()
    side, margin, _ = swivel_sidesite(s.hook - s.pulley,
                                      anchor_positions(robot, s, region_samples(robot, region, 256)))
    assert margin > 0.3
    # planar_3r: the pulley 50 mm from joint 2 (at x = 0.4 on link 1), the anchor 0.2 m out on link 2,
    # the mount line normal to the plane: the anchor circles the pulley over joint 2's ±π
    planar = _planar([Spring(2, [0.45, 0.0, 0.0], [0.2, 0.0, 0.0], 800.0, 0.1, None, 20.0, "pulley", 2,
                             hook=[0.45, 0.0, -0.4], pulley_radius=0.015, swivel=True)])
    text = mjcf_text(planar)
    assert 'type="sphere"' in text and "half-turn" in text


def test_wide_swivel_sweep_in_mujoco_is_the_swivel_path_where_the_sidesite_holds():
    """The export's comment, checked: planar_3r's anchor circling its pulley; where the exported
    sidesite lies in the angle opposite H P A MuJoCo's length is the swivel path, elsewhere the
    straight H → A."""
    from linearity.index.region import check_region
    from linearity.model.pulley import anchor_positions, path_length, region_samples
    from linearity.present.export.mjcf import swivel_sidesite
    s = Spring(2, [0.45, 0.0, 0.0], [0.2, 0.0, 0.0], 800.0, 0.1, None, 20.0, "pulley", 2,
               hook=[0.45, 0.0, -0.4], pulley_radius=0.015, swivel=True)
    robot = _planar([s])
    region = check_region(robot, None)
    A = anchor_positions(robot, s, region_samples(robot, region, 256, seed=11))      # the export's samples
    side, margin, share = swivel_sidesite(s.hook - s.pulley, A)
    assert margin < 0 and 0.3 < share < 0.7
    m, d = load_mjcf(mjcf_text(robot))
    perm = joint_order(robot, m)
    rng = np.random.default_rng(12)
    seen = {True: 0, False: 0}
    u = (s.pulley - s.hook) / np.linalg.norm(s.pulley - s.hook)
    for _ in range(60):
        q = rng.uniform(region[:, 0], region[:, 1])
        mujoco_dynamics(m, d, q[perm])
        a = anchor_positions(robot, s, q[None])[0]
        D = a / np.linalg.norm(a)
        x, y = np.linalg.lstsq(np.column_stack([u, -D]), side, rcond=None)[0]
        holds = bool(x > 1e-3 and y > 1e-3)
        if holds:
            ref = path_length(s.hook - s.pulley, a[None], s.pulley_radius, swivel=True)[0][0]
        elif x < -1e-3 or y < -1e-3:
            ref = float(np.linalg.norm(a - (s.hook - s.pulley)))
        else:
            continue
        assert d.ten_length[0] == pytest.approx(ref, abs=1e-9)
        seen[holds] += 1
    assert min(seen.values()) >= 10
