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
