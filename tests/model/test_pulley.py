"""Real springs (initial tension, slack, parts in parallel) and the pulley mount."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from linearity._util.errors import UserError
from linearity._util.pin import pin
from linearity.model.pulley import path_length, pulley_force, pulley_summary, spring_body
from linearity.model.robot import from_pinocchio, load_robot
from linearity.model.springs import (
    Spring,
    load_springs,
    spring_force,
    spring_force_casadi,
    spring_lengths,
    spring_potential,
    spring_potential_casadi,
)


def pendulum():
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    fid = model.addJointFrame(jid)
    model.appendBodyToJoint(jid, pin.Inertia(1.0, np.array([0.5, 0, 0]), np.eye(3) * 1e-3), pin.SE3.Identity())
    model.addBodyFrame("link1", jid, pin.SE3.Identity(), fid)
    return from_pinocchio(model, name="pendulum")


def direct(**kw):
    base = dict(link=1, point_prev=[0.0, 0.4, 0.0], point=[0.3, 0.0, 0.0], stiffness=800.0, free_length=0.2,
                initial_tension=30.0, mount="direct", count=2)
    return Spring(**(base | kw))


def test_direct_law_closed_form_and_slack():
    """T = count (F0 + k (l − l0)) above l0, 0 below; the generalized force T ∂l/∂θ."""
    robot, s = pendulum(), direct()
    r, h = 0.3, 0.4
    for th in (-1.2, 0.0, 0.7, 1.4):
        l = math.sqrt(r * r + h * h - 2 * r * h * math.sin(th))
        dl = -r * h * math.cos(th) / l
        t = 2 * (30.0 + 800.0 * (l - 0.2)) if l > 0.2 else 0.0
        assert spring_force(robot, [s], [th])[0] == pytest.approx(t * dl, rel=1e-12, abs=1e-12)
    slack = direct(free_length=0.6)   # longer than any l: no pull anywhere
    assert spring_force(robot, [slack], [0.3])[0] == 0.0 and spring_potential(robot, [slack], [0.3]) == 0.0


def test_real_law_force_is_gradient_of_energy_and_casadi_agrees():
    ur5 = load_robot("ur5")
    rng = np.random.default_rng(3)
    springs = [direct(link=3, from_link=1, point_prev=[0.0, 0.13, 0.1], point=[0.2, 0.0, 0.05], free_length=0.1),
               Spring(2, [0.1, 0.05, 0.2], [0.3, 0.0, 0.1], 500.0, 0.05, None, 20.0, "pulley", 1, 2.0,
                      hook=[0.1, 0.05, -0.2])]
    q_sx = ca.SX.sym("q", ur5.n)
    fun = ca.Function("g", [q_sx], [spring_force_casadi(ur5, springs, q_sx),
                                    spring_potential_casadi(ur5, springs, q_sx)])
    for _ in range(4):
        q = rng.uniform(-2, 2, ur5.n)
        g = spring_force(ur5, springs, q)
        fd = np.array([(spring_potential(ur5, springs, q + e) - spring_potential(ur5, springs, q - e)) / 2e-6
                       for e in 1e-6 * np.eye(ur5.n)])
        assert np.allclose(g, fd, rtol=1e-6, atol=1e-5)
        g_ca, u_ca = fun(q)
        assert np.allclose(np.array(g_ca).ravel(), g, rtol=1e-12, atol=1e-9)
        assert float(u_ca) == pytest.approx(spring_potential(ur5, springs, q), rel=1e-12, abs=1e-12)


def test_pulley_with_nulling_preset_is_ideal_zero_free_length():
    """Pull = count k / ratio² · |P − A| while |P − A| > ratio F0 / k; zero below."""
    s = Spring(1, [0.0, 0.4, 0.0], [0.3, 0.0, 0.0], 900.0, 0.25, None, 45.0, "pulley", 3, 1.5,
               hook=[0.0, 1.2, 0.0])
    assert s.effective_rate == pytest.approx(3 * 900 / 2.25)
    assert s.slack_length == pytest.approx(1.5 * 45 / 900)
    assert s.ideal().free_length == 0.0 and s.ideal().stiffness == pytest.approx(1200.0)
    for d in (0.08, 0.2, 0.5):
        assert float(s.tension(d)) == pytest.approx(1200.0 * d if d > 0.075 else 0.0)
    robot = pendulum()
    for th in (-1.0, 0.4):
        assert np.allclose(spring_force(robot, [s], [th]), spring_force(robot, [s.ideal()], [th]), rtol=1e-12)


def test_pulley_cable_length_shifts_the_zero():
    """A cable 10 mm longer than the preset: the pull loses k·10 mm (ratio 1)."""
    base = dict(link=1, point_prev=[0.0, 0.4, 0.0], point=[0.3, 0.0, 0.0], stiffness=900.0, free_length=0.25,
                initial_tension=45.0, mount="pulley", hook=[0.0, 1.2, 0.0])
    preset = 0.8 - 0.25 + 45.0 / 900.0
    s = Spring(**base, cable_length=preset + 0.01)
    assert s.effective_free_length == pytest.approx(0.01)
    assert float(s.tension(0.3)) == pytest.approx(900.0 * 0.29)


def test_path_length_closed_forms():
    rho, h, d = 0.02, 0.5, 0.3
    # folded back (A on the hook's side, γ = 0): two tangents and the arc between them
    L, g = path_length(np.array([0.0, -h, 0.0]), np.array([[0.0, -d, 0.0]]), rho)
    expect = math.sqrt(h * h - rho * rho) + math.sqrt(d * d - rho * rho) + rho * (
        2 * math.pi - math.acos(rho / h) - math.acos(rho / d))
    assert L[0] == pytest.approx(expect, rel=1e-14)
    # straight through the centre: around the half of the pulley beyond the tangent points
    L, _ = path_length(np.array([0.0, -h, 0.0]), np.array([[0.0, d, 0.0]]), rho)
    b1, b2 = math.asin(rho / h), math.asin(rho / d)
    assert L[0] == pytest.approx(math.sqrt(h * h - rho * rho) + math.sqrt(d * d - rho * rho) + rho * (b1 + b2),
                                 rel=1e-14)
    # the gradient is unit and equals a central difference
    a = np.array([0.2, -0.1, 0.05])
    L0, g = path_length(np.array([0.0, -h, 0.0]), a[None], rho)
    fd = [(path_length(np.array([0.0, -h, 0.0]), (a + e)[None], rho)[0][0]
           - path_length(np.array([0.0, -h, 0.0]), (a - e)[None], rho)[0][0]) / 2e-7 for e in 1e-7 * np.eye(3)]
    assert np.allclose(g[0], fd, atol=1e-7) and np.linalg.norm(g[0]) == pytest.approx(1.0)


def test_pulley_force_tends_to_ideal_and_error_is_bounded():
    planar = load_robot("planar_3r")
    # a point pulley with H, P and A in one plane normal to its axis: the ideal pull k |P − A|
    kw = dict(link=2, point_prev=[0.0, 0.1, 0.0], point=[0.2, 0.0, 0.0], stiffness=800.0, free_length=0.1,
              initial_tension=20.0, mount="pulley", hook=[-0.5, 0.1, 0.0])
    tiny = Spring(**kw, pulley_radius=1e-9)
    for q in ([0.3, -0.8, 0.0], [-1.0, -2.0, 0.5]):   # A stays on the side the cable wraps
        assert np.allclose(pulley_force(planar, tiny, q), spring_force(planar, [tiny], q), rtol=1e-7, atol=1e-7)
    s = Spring(**kw, pulley_radius=0.015)
    region = np.array([[-1, 1], [-2.0, -0.3], [-1, 1]])
    summ = pulley_summary(planar, s, region)
    assert summ["cable_off_pulley"] == 0
    assert 0 < summ["force_error"] < 0.05 * 800 * 0.6
    assert summ["length_error"] <= 0.015 * 1.7 / 2 + 1e-4   # ρ × half the anchor's swing (1.7 rad)
    # the generalized-force error at new configurations stays within the stated largest (+ 10 %)
    rng = np.random.default_rng(0)
    ideal = s.ideal()
    for _ in range(5):
        q = rng.uniform(region[:, 0], region[:, 1])
        err = np.abs(pulley_force(planar, s, q, summ["wrap_allowance"]) - spring_force(planar, [ideal], q))
        assert np.all(err <= 1.1 * np.array(summ["generalized_force_error"]) + 1e-9)
    body = spring_body(planar, Spring(**kw, outer_diameter=0.03, mass=0.8), region)
    assert body.link == 1 and body.radius == pytest.approx(0.015) and body.mass == 0.8
    assert body.ends[0] == pytest.approx([-0.5, 0.1, 0.0])
    # the stretched body's far end: l0 + extension at the longest line, along H → P
    d_max = np.linalg.norm(np.array([0.4 + 0.2 * np.cos(-0.3), 0.2 * np.sin(-0.3)]) - [0.0, 0.1])
    assert body.ends[1][0] == pytest.approx(-0.5 + 0.1 + d_max - 20.0 / 800.0, abs=2e-3)


def test_spring_file_reads_real_parts(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[[spring]]\nlink = 2\npoint_prev = [0.1, 0, 0]\npoint = [0.1, 0, 0]\nstiffness = 500\n'
                 'free_length = 0.1\ninitial_tension = 20\nmount = "pulley"\nhook = [0, 0, -0.3]\n'
                 'count = 2\nratio = 2\npart = "9654K123"\nmass = 0.4\n', encoding="utf-8")
    (s,) = load_springs(f)
    assert s.mount == "pulley" and s.count == 2 and s.part == "9654K123"
    assert load_springs({"spring": [s.to_dict()]}) == [s]


@pytest.mark.parametrize("kw, word", [
    (dict(mount="pulley"), "hook"),
    (dict(mount="screw"), "mount"),
    (dict(mount="direct", count=0), "count"),
    (dict(mount="pulley", hook=[0, 0, 0], pulley_radius=0.0), "pulley_radius"),
    (dict(initial_tension=5.0), "mount"),
])
def test_bad_real_spring_is_one_line(kw, word):
    with pytest.raises(UserError, match=word):
        Spring(1, [0, 0, 0], [0.1, 0, 0], 10.0, **kw)


def test_lengths_unchanged_by_mount():
    robot = pendulum()
    s = direct()
    assert spring_lengths(robot, [s], [0.3])[0] == pytest.approx(math.sqrt(0.09 + 0.16 - 0.24 * math.sin(0.3)))


# ---------------------------------------------------------------------- the swivel pulley
def _tangent_path_2d(h_vec, a_vec, rho):
    """An explicit construction in the plane of H, P and A: 2-D coordinates with H on the −x
    axis and A above it, the cable from H to its lower tangent point, counter-clockwise round
    the pulley to A's tangent point, then straight to A (lengths as vector differences)."""
    e1 = -h_vec / np.linalg.norm(h_vec)
    perp = a_vec - (a_vec @ e1) * e1
    e2 = perp / np.linalg.norm(perp)
    H2 = np.array([h_vec @ e1, h_vec @ e2])
    A2 = np.array([a_vec @ e1, a_vec @ e2])
    h, d = np.linalg.norm(H2), np.linalg.norm(A2)
    tH = math.atan2(H2[1], H2[0]) + math.acos(rho / h)          # lower tangent from H
    tA = math.atan2(A2[1], A2[0]) - math.acos(rho / d)          # where the cable leaves towards A
    TH, TA = rho * np.array([math.cos(tH), math.sin(tH)]), rho * np.array([math.cos(tA), math.sin(tA)])
    # tangency: the cable's direction at each point is the counter-clockwise tangent there
    assert abs((TH - H2) @ TH) < 1e-12 and abs((A2 - TA) @ TA) < 1e-12
    ccw = np.array([-TH[1], TH[0]])
    assert (TH - H2) @ ccw > 0 and (A2 - TA) @ np.array([-TA[1], TA[0]]) > 0
    arc = (tA - tH) % (2 * math.pi)
    return float(np.linalg.norm(TH - H2) + rho * arc + np.linalg.norm(A2 - TA))


def test_swivel_path_length_is_the_tangent_construction_in_the_plane_HPA():
    from linearity.model.pulley import swivel_path_length
    rng = np.random.default_rng(11)
    rho = 0.015
    h_vec = np.array([0.05, -0.4, 0.1])
    A = rng.normal(size=(300, 3))
    A *= rng.uniform(0.05, 0.5, (300, 1)) / np.linalg.norm(A, axis=1)[:, None]
    L, g = swivel_path_length(h_vec, A, rho)
    for a, l_ in zip(A, L):
        assert l_ == pytest.approx(_tangent_path_2d(h_vec, a, rho), abs=1e-12)
    # path_length's swivel branch is the same; the gradient is unit and a central difference
    assert np.array_equal(path_length(h_vec, A, rho, swivel=True)[0], L)
    for a, gg in zip(A[:20], g[:20]):
        fd = [(swivel_path_length(h_vec, (a + e)[None], rho)[0][0]
               - swivel_path_length(h_vec, (a - e)[None], rho)[0][0]) / 2e-7 for e in 1e-7 * np.eye(3)]
        assert np.allclose(gg, fd, atol=2e-7) and np.linalg.norm(gg) == pytest.approx(1.0)
    # a fixed pulley whose axis is normal to H, P, A gives the same (its wrap is that plane's)
    a = A[0]
    n = np.cross(a / np.linalg.norm(a), h_vec / np.linalg.norm(h_vec))
    assert path_length(h_vec, a[None], rho, n)[0][0] == pytest.approx(L[0], abs=1e-12)


def _world(robot, link, point, q):
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, np.asarray(q, float))
    M = pin.SE3.Identity() if link == 0 else data.oMi[link]
    return M.rotation, M.act(np.asarray(point, float))


def test_cable_angles_against_world_frame_brute_force():
    """θ (swivel) and the signed wrap arc (fixed) from world positions of H, P and A."""
    from linearity.model.pulley import cable_angles, pulley_axis
    ur5 = load_robot("ur5")
    kw = dict(link=3, from_link=1, point_prev=[0.0, -0.078, 0.14], point=[0.0, -0.087, 0.3], stiffness=900.0,
              free_length=0.2, initial_tension=30.0, mount="pulley", hook=[0.05, 0.03, -0.6], pulley_radius=0.02)
    rng = np.random.default_rng(5)
    Q = rng.uniform(-2.5, 2.5, (40, ur5.n))
    for swivel in (True, False):
        s = Spring(**kw, swivel=swivel)
        got = cable_angles(ur5, s, Q)
        n_body = None if swivel else pulley_axis(ur5, s)
        for q, th in zip(Q, got):
            R, P = _world(ur5, 1, s.pulley, q)
            _, H = _world(ur5, 1, s.hook, q)
            _, A = _world(ur5, 3, s.point, q)
            if swivel:
                c = (P - H) @ (A - P) / np.linalg.norm(P - H) / np.linalg.norm(A - P)
                assert th == pytest.approx(math.acos(c), abs=1e-9)
                continue
            n = R @ n_body                                   # the axis in the world
            hp, ap = H - P - ((H - P) @ n) * n, A - P - ((A - P) @ n) * n
            rho, h, d = s.pulley_radius, np.linalg.norm(hp), np.linalg.norm(ap)
            turn = math.atan2(np.cross(hp, ap) @ n, hp @ ap)          # from H's side to A's, about n
            arc = (turn - math.acos(rho / d) - math.acos(rho / h) + 0.5 * math.pi) % (2 * math.pi) - 0.5 * math.pi
            assert th == pytest.approx(arc, abs=1e-9)


def test_swivel_direction_on_a_286_degree_planar_sweep_and_a_cone():
    from linearity.model.pulley import swivel_direction
    n0 = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
    e1 = np.cross(n0, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n0, e1)
    t = np.linspace(0.0, math.radians(286.0), 300) + 0.4
    D = np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2
    u, margin = swivel_direction(D * np.linspace(0.1, 0.6, 300)[:, None])    # any lengths
    assert abs(abs(u @ n0) - 1.0) < 1e-9 and margin == pytest.approx(math.pi / 2, abs=1e-8)
    # directions on a cone of half-angle 60° about a: the best is a itself, θ = 60° everywhere
    a = np.array([0.0, 0.6, 0.8])
    b1, b2 = np.array([1.0, 0.0, 0.0]), np.cross(a, [1.0, 0.0, 0.0])
    t = np.linspace(0, 2 * math.pi, 200, endpoint=False)
    C = 0.5 * a + math.sin(math.pi / 3) * (np.cos(t)[:, None] * b1 + np.sin(t)[:, None] * b2)
    u, margin = swivel_direction(C)
    assert margin == pytest.approx(math.pi / 3, abs=1e-6) and abs(u @ a) == pytest.approx(1.0, abs=1e-6)
    # no direction does better (a grid over the sphere)
    rng = np.random.default_rng(2)
    V = rng.normal(size=(20000, 3))
    V /= np.linalg.norm(V, axis=1)[:, None]
    best = (0.5 * math.pi - np.arcsin(np.abs(V @ C.T).max(axis=1))).max()
    assert best <= margin + 1e-9


def test_swivel_on_a_planar_sweep_keeps_its_cable_and_only_the_tangent_offset_remains():
    """planar_3r, a spring across joint 2 swinging 2.6 rad: a swivel with the mount line normal to
    the plane holds the cable (θ = π/2 everywhere); the force error at A is the tangent's offset,
    about k ρ; a fixed pulley in the plane with the same hook direction lets it off."""
    from linearity.model.pulley import swivel_direction
    planar = load_robot("planar_3r")
    region = np.array([[-1, 1], [-2.6, 0.0], [-1, 1]])
    kw = dict(link=2, point_prev=[0.3, 0.1, 0.0], point=[0.2, 0.0, 0.0], stiffness=800.0, free_length=0.1,
              initial_tension=20.0, mount="pulley", pulley_radius=0.015)
    probe = Spring(**kw, hook=[0.0, 0.1, 0.0])
    from linearity.model.pulley import anchor_positions, region_samples
    u, margin = swivel_direction(anchor_positions(planar, probe, region_samples(planar, region, 256)))
    assert margin == pytest.approx(math.pi / 2, abs=1e-6) and abs(u[2]) == pytest.approx(1.0, abs=1e-9)
    s = Spring(**kw, hook=(np.array(kw["point_prev"]) - 0.4 * u).tolist(), swivel=True)
    summ = pulley_summary(planar, s, region)
    assert summ["swivel"] and summ["axis"] is None
    assert summ["cable_off_pulley"] == 0 and summ["wrap"]["wrap_margin"] > 1.2
    assert summ["length_error"] < 1e-4
    k, rho = s.effective_rate, s.pulley_radius
    assert 0.5 * k * rho < summ["force_error"] < 1.1 * k * rho
    # the mount line along the anchor's mean direction (in the plane, inside its sweep): θ runs
    # through 0 and the swivel is counted off its pulley
    A = anchor_positions(planar, probe, region_samples(planar, region, 256))
    mean = (A / np.linalg.norm(A, axis=1)[:, None]).mean(axis=0)
    bad = Spring(**kw, hook=(np.array(kw["point_prev"]) - 0.4 * mean / np.linalg.norm(mean)).tolist(), swivel=True)
    assert pulley_summary(planar, bad, region)["cable_off_pulley"] > 0


def test_fixed_pulley_axis_from_the_anchor_plane_when_H_P_A_are_collinear():
    """H, P and A in a line at the region's centre (H 2 mm out of the anchor's plane): â × ĥ is
    no axis (it lies in that plane); the anchor's plane's normal (the joint axis z) is."""
    from linearity.model.pulley import pulley_axis
    planar = load_robot("planar_3r")
    region = np.array([[-1.0, 1.0], [-1.0, 1.0], [-1.0, 1.0]])
    probe = Spring(2, [0.1, 0.05, 0.0], [0.2, 0.0, 0.0], 800.0, 0.1, None, 20.0, "pulley", hook=[0.0, 0.0, 0.0])
    from linearity.model.pulley import anchor_positions
    a0 = anchor_positions(planar, probe, np.zeros((1, 3)))[0]
    s = Spring(2, [0.1, 0.05, 0.0], [0.2, 0.0, 0.0], 800.0, 0.1, None, 20.0, "pulley",
               hook=(np.array([0.1, 0.05, 0.002]) - 0.5 * a0 / np.linalg.norm(a0)).tolist())
    hv = s.hook - s.pulley
    assert abs(np.cross(a0 / np.linalg.norm(a0), hv / np.linalg.norm(hv))[2]) < 1e-9   # â × ĥ lies in the plane
    n = pulley_axis(planar, s, region)
    assert abs(n[2]) == pytest.approx(1.0, abs=1e-12)
    # the sign kept wraps the cable on the anchor's side: a margin over the region
    from linearity.model.pulley import region_samples, wrap_angles, wrap_margin
    A = anchor_positions(planar, s, region_samples(planar, region, 128))
    assert wrap_margin(wrap_angles(s.hook - s.pulley, A, s.pulley_radius, n)[0]) >= \
        wrap_margin(wrap_angles(s.hook - s.pulley, A, s.pulley_radius, -n)[0])


def test_swivel_key_round_trips_and_bad_swivel_is_one_line():
    kw = dict(link=2, point_prev=[0.1, 0, 0], point=[0.1, 0, 0], stiffness=500.0, free_length=0.1,
              initial_tension=20.0, mount="pulley", hook=[0, 0, -0.3])
    s = Spring(**kw, swivel=True)
    assert s.to_dict()["swivel"] is True and "swivel" not in Spring(**kw).to_dict()
    assert load_springs({"spring": [s.to_dict()]}) == [s] and s != Spring(**kw)
    with pytest.raises(UserError, match=r"spring on link 2: swivel = true .* needs mount = \"pulley\"") as e:
        Spring(2, [0, 0, 0], [0.1, 0, 0], 10.0, swivel=True)
    assert "\n" not in str(e.value)
    with pytest.raises(UserError, match="spring #1: spring on link 2: swivel must be true or false"):
        load_springs({"spring": [dict(link=2, point_prev=[0, 0, 0], point=[0.1, 0, 0], stiffness=10.0,
                                      mount="pulley", hook=[0, 0, 1], swivel="yes")]})
    with pytest.raises(UserError, match="no fixed pulley_axis"):
        Spring(**kw, swivel=True, pulley_axis=[0, 0, 1])
