"""Springs between adjacent links (report eq. 2.12–2.15): energy, generalized force, CasADi."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from _support import ENGINES

from linearity._util.errors import UserError
from linearity._util.pin import pin
from linearity.model.robot import from_pinocchio, load_robot
from linearity.model.springs import (
    Spring,
    is_polynomial,
    load_springs,
    require_polynomial,
    spring_force,
    spring_force_casadi,
    spring_lengths,
    spring_potential,
    spring_potential_casadi,
    spring_trig_coefficients,
)


def random_chain(n: int, seed: int, prismatic: tuple[int, ...] = ()):
    """A serial chain with random joint placements and random (unaligned) axes."""
    rng = np.random.default_rng(seed)
    model = pin.Model()
    parent = 0
    for j in range(1, n + 1):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        if j in prismatic:
            jm = pin.JointModelPrismaticUnaligned(axis)
        else:
            jm = pin.JointModelRevoluteUnaligned(axis) if j % 2 else pin.JointModelRY()
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.3, size=3))
        jid = model.addJoint(parent, jm, placement, f"j{j}")
        fid = model.addJointFrame(jid)
        model.lowerPositionLimit[j - 1] = -1.0
        model.upperPositionLimit[j - 1] = 1.0
        I = pin.Inertia(1.0 + rng.random(), rng.normal(scale=0.1, size=3), np.diag([0.1, 0.2, 0.25]))
        model.appendBodyToJoint(jid, I, pin.SE3.Identity())
        model.addBodyFrame(f"link{j}", jid, pin.SE3.Identity(), fid)
        parent = jid
    return from_pinocchio(model, name=f"chain{n}")


def random_springs(robot, rng, l0: float = 0.0, count: int | None = None) -> list[Spring]:
    links = range(1, robot.n + 1) if count is None else rng.choice(robot.n, count, replace=False) + 1
    return [Spring(int(j), rng.normal(scale=0.2, size=3), rng.normal(scale=0.2, size=3),
                   float(50 + 100 * rng.random()), l0) for j in links]


def _fd_grad(f, q, h=1e-6):
    g = np.zeros_like(q)
    for i in range(q.size):
        e = np.zeros_like(q)
        e[i] = h
        g[i] = (f(q + e) - f(q - e)) / (2 * h)
    return g


@pytest.mark.parametrize("l0", [0.0, 0.05])
def test_force_is_gradient_of_potential_ur5(ur5, l0):
    rng = np.random.default_rng(1)
    springs = random_springs(ur5, rng, l0=l0)
    for _ in range(3):
        q = rng.uniform(-math.pi, math.pi, ur5.n)
        g = spring_force(ur5, springs, q)
        fd = _fd_grad(lambda x: spring_potential(ur5, springs, x), q)
        assert np.allclose(g, fd, rtol=1e-6, atol=1e-6 * max(1.0, np.abs(g).max()))


def test_force_is_gradient_of_potential_random_chain_with_prismatic():
    robot = random_chain(4, seed=3, prismatic=(2,))
    rng = np.random.default_rng(4)
    springs = random_springs(robot, rng, l0=0.0) + random_springs(robot, rng, l0=0.1, count=2)
    for _ in range(3):
        q = rng.uniform(-1, 1, robot.n)
        g = spring_force(robot, springs, q)
        fd = _fd_grad(lambda x: spring_potential(robot, springs, x), q)
        assert np.allclose(g, fd, rtol=1e-6, atol=1e-6 * max(1.0, np.abs(g).max()))


@pytest.mark.parametrize("which", ["ur5", "chain"])
@pytest.mark.parametrize("l0", [0.0, 0.07])
def test_casadi_matches_numeric(ur5, which, l0):
    robot = ur5 if which == "ur5" else random_chain(5, seed=7, prismatic=(3,))
    rng = np.random.default_rng(11)
    springs = random_springs(robot, rng, l0=l0)
    q_sx = ca.SX.sym("q", robot.n)
    fun = ca.Function("g", [q_sx], [spring_force_casadi(robot, springs, q_sx),
                                    spring_potential_casadi(robot, springs, q_sx)])
    for _ in range(5):
        q = rng.uniform(-2, 2, robot.n)
        g_ca, u_ca = fun(q)
        g = spring_force(robot, springs, q)
        u = spring_potential(robot, springs, q)
        assert np.allclose(np.array(g_ca).ravel(), g, rtol=1e-12, atol=1e-12 * max(1, np.abs(g).max()))
        assert float(u_ca) == pytest.approx(u, rel=1e-12, abs=1e-12)


def test_casadi_force_equals_symbolic_gradient_of_casadi_potential(ur5):
    rng = np.random.default_rng(5)
    springs = random_springs(ur5, rng, l0=0.03)
    q_sx = ca.SX.sym("q", ur5.n)
    diff = ca.Function("d", [q_sx], [spring_force_casadi(ur5, springs, q_sx)
                                     - ca.gradient(spring_potential_casadi(ur5, springs, q_sx), q_sx)])
    for _ in range(3):
        assert np.abs(np.array(diff(rng.uniform(-3, 3, ur5.n)))).max() < 1e-10


def pendulum(axis="z", length=0.5):
    """1-DOF revolute pendulum about the base z axis (or y), link frame at the pivot."""
    model = pin.Model()
    jm = pin.JointModelRZ() if axis == "z" else pin.JointModelRY()
    jid = model.addJoint(0, jm, pin.SE3.Identity(), "j1")
    fid = model.addJointFrame(jid)
    model.appendBodyToJoint(jid, pin.Inertia(1.0, np.array([length, 0, 0]), np.eye(3) * 1e-3),
                            pin.SE3.Identity())
    model.addBodyFrame("link1", jid, pin.SE3.Identity(), fid)
    return from_pinocchio(model, name="pendulum")


def test_pendulum_zero_length_spring_closed_form():
    """Ground point A = (0, h, 0), link point D = (r, 0, 0) rotating about z:
    l² = r² + h² − 2 r h sin θ, so U = ½k(r² + h² − 2rh sin θ), G_sp = −k r h cos θ."""
    robot = pendulum()
    k, r, h = 120.0, 0.3, 0.4
    s = Spring(1, [0.0, h, 0.0], [r, 0.0, 0.0], k)
    for th in np.linspace(-3, 3, 7):
        q = np.array([th])
        assert spring_lengths(robot, [s], q)[0] == pytest.approx(math.sqrt(r * r + h * h - 2 * r * h * math.sin(th)))
        assert spring_potential(robot, [s], q) == pytest.approx(0.5 * k * (r * r + h * h - 2 * r * h * math.sin(th)))
        assert spring_force(robot, [s], q)[0] == pytest.approx(-k * r * h * math.cos(th), abs=1e-12)


def test_pendulum_free_length_closed_form():
    robot = pendulum()
    k, r, h, l0 = 80.0, 0.3, 0.4, 0.2
    s = Spring(1, [0.0, h, 0.0], [r, 0.0, 0.0], k, l0)
    th = 0.7
    l = math.sqrt(r * r + h * h - 2 * r * h * math.sin(th))
    dl = -r * h * math.cos(th) / l
    assert spring_force(robot, [s], [th])[0] == pytest.approx(k * (l - l0) * dl, rel=1e-12)


def test_energy_conservation_pendulum_with_spring():
    """Integrate H θ̈ + G_grav + G_spring = 0 with Pinocchio's ABA plus the spring force:
    kinetic + gravity + spring energy stays constant (RK4, small step)."""
    robot = pendulum(axis="y", length=0.4)
    model = robot.model
    data = model.createData()
    s = Spring(1, [0.1, 0.0, 0.3], [0.35, 0.0, 0.05], 60.0)
    m, c = 1.0, np.array([0.4, 0.0, 0.0])

    def energy(q, v):
        pin.forwardKinematics(model, data, q, v)
        ke = pin.computeKineticEnergy(model, data, q, v)
        pe = -m * model.gravity.linear @ (data.oMi[1].act(c))
        return ke + pe + spring_potential(robot, [s], q)

    def acc(q, v):
        return pin.aba(model, data, q, v, -spring_force(robot, [s], q))

    q, v, dt = np.array([0.3]), np.array([0.0]), 1e-3
    e0 = energy(q, v)
    for _ in range(500):
        k1q, k1v = v, acc(q, v)
        k2q, k2v = v + 0.5 * dt * k1v, acc(q + 0.5 * dt * k1q, v + 0.5 * dt * k1v)
        k3q, k3v = v + 0.5 * dt * k2v, acc(q + 0.5 * dt * k2q, v + 0.5 * dt * k2v)
        k4q, k4v = v + dt * k3v, acc(q + dt * k3q, v + dt * k3v)
        q = q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        v = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    assert abs(v[0]) > 0.1  # it moved
    assert energy(q, v) == pytest.approx(e0, abs=1e-8 * max(1.0, abs(e0)))


def test_zero_free_length_is_degree_one_trig_polynomial_in_own_joint(ur5):
    """With l0 = 0, G_spring = a + b cos q_j + c sin q_j and depends on q_j only."""
    rng = np.random.default_rng(21)
    for j in (1, 3, 6):
        s = Spring(j, rng.normal(scale=0.2, size=3), rng.normal(scale=0.2, size=3), 90.0)
        q = rng.uniform(-3, 3, ur5.n)
        angles = rng.uniform(-3, 3, 4)

        def g_at(t, base=q):
            qq = base.copy()
            qq[j - 1] = t
            return spring_force(ur5, [s], qq)

        G = np.array([g_at(t) for t in angles])  # 4 × N
        # only entry j is non-zero
        others = np.delete(G, j - 1, axis=1)
        assert np.abs(others).max() < 1e-12
        A = np.column_stack([np.ones(4), np.cos(angles), np.sin(angles)])
        coef = np.linalg.solve(A[:3], G[:3, j - 1])
        assert A[3] @ coef == pytest.approx(G[3, j - 1], rel=1e-10, abs=1e-12)
        # independent of the other joints
        q2 = rng.uniform(-3, 3, ur5.n)
        assert g_at(angles[0], q2)[j - 1] == pytest.approx(G[0, j - 1], rel=1e-10, abs=1e-12)


def test_nonzero_free_length_is_not_degree_one():
    robot = pendulum()
    s = Spring(1, [0.0, 0.4, 0.0], [0.3, 0.0, 0.0], 100.0, 0.2)
    angles = np.array([-1.0, 0.2, 1.1, 2.5])
    G = np.array([spring_force(robot, [s], [t])[0] for t in angles])
    A = np.column_stack([np.ones(4), np.cos(angles), np.sin(angles)])
    coef = np.linalg.solve(A[:3], G[:3])
    assert abs(A[3] @ coef - G[3]) > 1e-3


def test_is_polynomial():
    a = Spring(1, [0, 0, 0], [1, 0, 0], 10.0)
    b = Spring(2, [0, 0, 0], [1, 0, 0], 10.0, free_length=0.1)
    assert is_polynomial([]) and is_polynomial([a]) and not is_polynomial([a, b])


def test_no_springs_give_zero(ur5):
    q = np.zeros(ur5.n)
    assert spring_potential(ur5, [], q) == 0.0
    assert np.all(spring_force(ur5, [], q) == 0.0)
    assert np.all(spring_force(ur5, None, q) == 0.0)  # robot.springs is empty


def test_robot_springs_default(ur5):
    import copy
    s = Spring(2, [0, 0.1, 0], [0.2, 0, 0], 10.0)
    r = copy.copy(ur5)
    r.springs = [s]
    q = np.linspace(-1, 1, ur5.n)
    assert np.array_equal(spring_force(r, None, q), spring_force(ur5, [s], q))


@pytest.mark.parametrize("kwargs, word", [
    (dict(link=0, point_prev=[0, 0, 0], point=[0, 0, 0], stiffness=1.0), "≥ 1"),
    (dict(link=1.5, point_prev=[0, 0, 0], point=[0, 0, 0], stiffness=1.0), "integer"),
    (dict(link=1, point_prev=[0, 0], point=[0, 0, 0], stiffness=1.0), "point_prev"),
    (dict(link=1, point_prev=[0, 0, 0], point=[0, float("nan"), 0], stiffness=1.0), "point"),
    (dict(link=1, point_prev=[0, 0, 0], point=[0, 0, 0], stiffness=-1.0), "stiffness"),
    (dict(link=1, point_prev=[0, 0, 0], point=[0, 0, 0], stiffness=1.0, free_length=-0.1), "free_length"),
    (dict(link=1, point_prev=[0, 0, 0], point="abc", stiffness=1.0), "point"),
])
def test_spring_validation(kwargs, word):
    with pytest.raises(UserError, match=word):
        Spring(**kwargs)


def test_link_beyond_robot_is_user_error(ur5):
    with pytest.raises(UserError, match="only 6"):
        spring_force(ur5, [Spring(7, [0, 0, 0], [0, 0, 0], 1.0)], np.zeros(6))


def test_spring_equality_and_hash():
    a = Spring(1, [0, 0, 0], [1, 0, 0], 10.0)
    b = Spring(1, (0.0, 0.0, 0.0), np.array([1.0, 0, 0]), 10)
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    assert a != Spring(1, [0, 0, 0], [1, 0, 0], 11.0)


def test_load_springs_toml(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[[spring]]\nlink = 2\npoint_prev = [0.0, 0.1, 0.0]\npoint = [0.2, 0, 0]\n"
                 "stiffness = 100.0\n\n[[spring]]\nlink = 1\npoint_prev = [0, 0, 0.1]\n"
                 "point = [0.1, 0, 0]\nstiffness = 5\nfree_length = 0.05\n", encoding="utf-8")
    springs = load_springs(f)
    assert springs == [Spring(2, [0, 0.1, 0], [0.2, 0, 0], 100.0), Spring(1, [0, 0, 0.1], [0.1, 0, 0], 5.0, 0.05)]
    assert load_springs(str(f)) == springs
    assert load_springs([s.to_dict() for s in springs]) == springs
    assert load_springs(springs) == springs
    assert load_springs(None) == []


@pytest.mark.parametrize("text, word", [
    ("[[spring]]\nlink = 1\npoint = [0,0,0]\nstiffness = 1\n", "missing key"),
    ("[[spring]]\nlink = 1\npoint_prev=[0,0,0]\npoint = [0,0,0]\nstiffness = 1\ncolour = 2\n", "unknown key"),
    ("[[spring]]\nlink = 1\npoint_prev=[0,0,0]\npoint = [0,0,0]\nstiffness = -1\n", "stiffness"),
    ("springs = 3\n", "unknown top-level"),
    ("[[spring]\n", "not valid TOML"),
])
def test_load_springs_errors(tmp_path, text, word):
    f = tmp_path / "bad.toml"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(UserError, match=word):
        load_springs(f)


def test_load_springs_missing_file(tmp_path):
    with pytest.raises(UserError, match="springs file not found"):
        load_springs(tmp_path / "nope.toml")


def test_trig_coefficients_closed_form():
    robot = random_chain(4, seed=9, prismatic=(2,))
    rng = np.random.default_rng(10)
    for s in random_springs(robot, rng):
        kind, coef = spring_trig_coefficients(robot, s)
        assert kind == ("prismatic" if s.link == 2 else "revolute")
        for _ in range(3):
            q = rng.uniform(-1, 1, robot.n)
            t = q[s.link - 1]
            expect = coef[0] + coef[1] * t if kind == "prismatic" else coef[0] * np.cos(t) + coef[1] * np.sin(t)
            g = spring_force(robot, [s], q)
            assert g[s.link - 1] == pytest.approx(expect, rel=1e-12, abs=1e-12)
            assert np.abs(np.delete(g, s.link - 1)).max() < 1e-12


def test_require_polynomial():
    require_polynomial([Spring(1, [0, 0, 0], [1, 0, 0], 10.0)])
    with pytest.raises(UserError, match="link 2.*free_length = 0"):
        require_polynomial([Spring(2, [0, 0, 0], [1, 0, 0], 10.0, 0.1)], "the exact LE")


def test_casadi_force_accepts_mx(ur5):
    springs = random_springs(ur5, np.random.default_rng(2), l0=0.02)
    q_mx = ca.MX.sym("q", ur5.n)
    f = ca.Function("g", [q_mx], [spring_force_casadi(ur5, springs, q_mx)])
    q = np.linspace(-1, 1, ur5.n)
    assert np.allclose(np.array(f(q)).ravel(), spring_force(ur5, springs, q), rtol=1e-12, atol=1e-12)
    q_sx = ca.SX.sym("q", ur5.n)
    assert spring_force_casadi(ur5, [], q_sx).shape == (ur5.n, 1)


@pytest.mark.parametrize("engine", ENGINES)
def test_dynamics_G_includes_spring_force(ur5, engine):
    """G of the dynamics engines = gravity part + spring_force (τ = H q̈ + C q̇² + G_g + G_sp)."""
    import copy
    dynamics = pytest.importorskip("linearity.dynamics")
    r = copy.copy(ur5)
    r.springs = [Spring(2, [0, 0.1, 0.05], [0.2, 0, 0.1], 150.0), Spring(4, [0.05, 0, 0], [0, 0.1, 0], 80.0)]
    d0, d1 = dynamics.build_dynamics(ur5, engine), dynamics.build_dynamics(r, engine)
    for q in np.random.default_rng(4).uniform(-3, 3, (3, ur5.n)):
        assert np.allclose(d1.G(q) - d0.G(q), spring_force(r, None, q), rtol=1e-10, atol=1e-10)


def test_ld_engine_G_includes_spring_force():
    """The native LD derivation (springs moved into DH frames) agrees with spring_force,
    zero and non-zero free length."""
    import copy
    import warnings
    dynamics = pytest.importorskip("linearity.dynamics")
    pytest.importorskip("linearity.dynamics.ld.engine")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # ODTU link 1 is published physically inconsistent
        robot = load_robot("odtu_aselsan")
    r = copy.copy(robot)
    r.springs = [Spring(1, [0.1, 0.1, 0.2], [0.05, 0.0, 0.1], 40.0),
                 Spring(2, [0, 0.1, 0.05], [0.2, 0, 0.1], 150.0),
                 Spring(3, [0.05, 0, 0], [0, 0.1, 0], 80.0, 0.05)]
    d0, d1 = dynamics.build_dynamics(robot, "ld"), dynamics.build_dynamics(r, "ld")
    for q in np.random.default_rng(6).uniform(-3, 3, (3, robot.n)):
        assert np.allclose(d1.G(q) - d0.G(q), spring_force(r, None, q), rtol=1e-10, atol=1e-10)


def test_exact_linearity_index_with_spring_matches_quadrature():
    """1-DOF pendulum (H constant, C = 0) with gravity and a zero-length spring:
    LE = (1/V)∫(G − G_av)² dq over the region, with G = G_gravity + G_spring (docs/method.md §5)."""
    index = pytest.importorskip("linearity.index.le")
    from scipy.integrate import simpson
    robot = pendulum(axis="y", length=0.4)
    robot.springs = [Spring(1, [0.1, 0.0, 0.3], [0.35, 0.0, 0.05], 60.0)]
    lo, hi = -1.0, 2.0
    le = index.LinearityIndex(robot, region=[[lo, hi]])
    qs = np.linspace(lo, hi, 4001)
    data = robot.model.createData()
    G = np.array([pin.computeGeneralizedGravity(robot.model, data, np.array([q]))[0]
                  + spring_force(robot, None, [q])[0] for q in qs])
    mean = simpson(G, x=qs) / (hi - lo)
    expect = simpson((G - mean) ** 2, x=qs) / (hi - lo)
    assert le.value() == pytest.approx(expect, rel=1e-9)
    # the spring makes b and c of LE = πᵀQπ + 2bᵀπ + c non-zero
    assert le.c > 0 and np.abs(le.b).max() > 0
    pi = robot.pi
    assert pi @ le.Q @ pi + 2 * le.b @ pi + le.c == pytest.approx(le.value(), rel=1e-10)


def test_exact_linearity_index_refuses_free_length():
    index = pytest.importorskip("linearity.index.le")
    robot = pendulum()
    robot.springs = [Spring(1, [0.0, 0.4, 0.0], [0.3, 0.0, 0.0], 100.0, 0.2)]
    with pytest.raises(UserError, match="free_length = 0"):
        index.LinearityIndex(robot, region=[[0.0, 1.0]])


# ---------------------------------------------------------------------- springs across several joints
def _chain_springs(robot, rng, count: int = 4) -> list[Spring]:
    """Random zero-length springs between random link pairs i < j (i = 0 is the ground)."""
    out = []
    for _ in range(count):
        j = int(rng.integers(1, robot.n + 1))
        i = int(rng.integers(0, j))
        out.append(Spring(j, rng.normal(scale=0.2, size=3), rng.normal(scale=0.2, size=3),
                          float(50 + 100 * rng.random()), from_link=i))
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_nonadjacent_force_is_gradient_of_potential_random_chains(seed):
    from _support.chains import random_chain as urdf_chain
    robot = urdf_chain(seed, 5, prismatic_prob=0.3)
    rng = np.random.default_rng(100 + seed)
    springs = _chain_springs(robot, rng) + [Spring(5, [0.1, 0, 0.2], [0, 0.1, 0], 80.0, 0.05, from_link=1)]
    for _ in range(3):
        q = rng.uniform(-1, 1, robot.n)
        g = spring_force(robot, springs, q)
        fd = _fd_grad(lambda x: spring_potential(robot, springs, x), q)
        assert np.allclose(g, fd, rtol=1e-6, atol=1e-6 * max(1.0, np.abs(g).max()))


@pytest.mark.parametrize("seed", [3, 4])
def test_spring_features_times_sigma_is_force_and_casadi_agrees(seed):
    from _support.chains import random_chain as urdf_chain

    from linearity.model.springs import feature_vector, proximal_link, spring_features
    robot = urdf_chain(seed, 5, prismatic_prob=0.4)
    rng = np.random.default_rng(seed)
    springs = _chain_springs(robot, rng, 5)
    q_sx = ca.SX.sym("q", robot.n)
    fun = ca.Function("g", [q_sx], [spring_force_casadi(robot, springs, q_sx),
                                    spring_potential_casadi(robot, springs, q_sx)])
    for _ in range(3):
        q = rng.uniform(-1, 1, robot.n)
        g = spring_force(robot, springs, q)
        S = sum(spring_features(robot, proximal_link(robot, s), s.link, q) @ feature_vector(s) for s in springs)
        assert np.allclose(S, g, rtol=1e-12, atol=1e-12 * max(1, np.abs(g).max()))
        g_ca, u_ca = fun(q)
        assert np.allclose(np.array(g_ca).ravel(), g, rtol=1e-12, atol=1e-12 * max(1, np.abs(g).max()))
        assert float(u_ca) == pytest.approx(spring_potential(robot, springs, q), rel=1e-12)


def test_nonadjacent_spring_depends_only_on_its_path_with_degree_one(ur5):
    """Spring from link 1 to link 4 of UR5: G depends on q2, q3, q4 only, and is a degree-1
    trigonometric polynomial in q3 (the others fixed)."""
    s = Spring(4, [0.05, 0.1, 0.0], [0.0, 0.1, 0.05], 300.0, from_link=1)
    rng = np.random.default_rng(3)
    q = rng.uniform(-3, 3, 6)
    q2 = q.copy()
    q2[[0, 4, 5]] = rng.uniform(-3, 3, 3)
    assert np.allclose(spring_force(ur5, [s], q), spring_force(ur5, [s], q2), atol=1e-12)
    assert abs(spring_force(ur5, [s], q)[0]) < 1e-12   # joint 1 is not on the path
    ts = rng.uniform(-3, 3, 4)
    G = []
    for t in ts:
        qq = q.copy()
        qq[2] = t
        G.append(spring_force(ur5, [s], qq))
    G = np.array(G)
    A = np.column_stack([np.ones(4), np.cos(ts), np.sin(ts)])
    coef = np.linalg.solve(A[:3], G[:3])
    assert np.allclose(A[3] @ coef, G[3], rtol=1e-10, atol=1e-10)


def test_exact_index_with_nonadjacent_springs_equals_quadrature():
    """Exact LE (springs in G's constant block) = Gauss–Legendre quadrature of Pinocchio's
    regressor plus spring_force, on a random chain with springs across several joints."""
    from _support.chains import random_chain as urdf_chain
    from _support.quadrature_index import QuadratureIndex

    from linearity.index.le import LinearityIndex
    robot = urdf_chain(7, 3, prismatic_prob=0.0)
    robot.springs = [Spring(3, [0.1, 0.2, 0.0], [0.0, 0.1, 0.3], 200.0, from_link=0),
                     Spring(3, [0.0, -0.1, 0.1], [0.2, 0.0, 0.0], 120.0, from_link=1),
                     Spring(2, [0.1, 0.0, 0.1], [0.0, 0.2, 0.0], 90.0)]
    region = [[-1.0, 2.0], [-2.0, 0.5], [-0.5, 1.5]]
    ex = LinearityIndex(robot, region=region, engine="regressor")
    qd = QuadratureIndex(robot, region=region, points=14)
    assert ex.c > 0
    assert qd.value() == pytest.approx(ex.value(), rel=1e-10)
    assert np.allclose(ex.b, qd.b, rtol=1e-9, atol=1e-9 * np.abs(qd.b).max())
    assert ex.c == pytest.approx(qd.c, rel=1e-10)
    cq, ce = qd.contributions(), ex.contributions()
    assert np.allclose(ce["G"], cq["G"], rtol=1e-9, atol=1e-12)


def test_index_spring_groups_equal_fixed_springs():
    """LE with a spring group and σ = the spring's features equals LE with the spring fixed on
    the robot; σ = 0 gives the robot without springs."""
    import copy

    from _support.chains import random_chain as urdf_chain

    from linearity.index.le import LinearityIndex
    from linearity.model.springs import feature_vector
    robot = urdf_chain(11, 4, prismatic_prob=0.3)
    springs = [Spring(4, [0.1, 0.0, 0.2], [0.0, 0.1, 0.0], 150.0, from_link=1),
               Spring(2, [0.0, 0.1, 0.0], [0.1, 0.0, 0.1], 90.0, from_link=0)]
    r2 = copy.copy(robot)
    r2.springs = springs
    ix = LinearityIndex(robot, engine="regressor", spring_groups=[(1, 4), (0, 2)])
    sig = np.concatenate([feature_vector(s) for s in springs])
    assert ix.value(None, sig) == pytest.approx(LinearityIndex(r2, engine="regressor").value(), rel=1e-11)
    assert ix.value() == pytest.approx(LinearityIndex(robot, engine="regressor").value(), rel=1e-12)
    pi, sg = ca.SX.sym("pi", ix.P), ca.SX.sym("s", sig.size)
    f = ca.Function("f", [pi, sg], [ix.expression(pi, sg)])
    assert float(f(robot.pi, sig)) == pytest.approx(ix.value(None, sig), rel=1e-11)
    c1, c2 = ix.contributions(None, sig), LinearityIndex(r2, engine="regressor").contributions()
    assert np.allclose(c1["G"], c2["G"], rtol=1e-10)


def test_ld_engine_agrees_with_default_engine_nonadjacent_spring():
    import copy
    import warnings
    dynamics = pytest.importorskip("linearity.dynamics")
    pytest.importorskip("linearity.dynamics.ld.engine")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("odtu_aselsan")
    r = copy.copy(robot)
    r.springs = [Spring(3, [0.1, 0.1, 0.2], [0.05, 0.0, 0.1], 140.0, from_link=0),
                 Spring(3, [0.0, 0.1, 0.05], [0.2, 0, 0.1], 150.0, from_link=1),
                 Spring(2, [0.05, 0, 0], [0, 0.1, 0], 80.0, 0.05, from_link=0)]
    ld, de = dynamics.build_dynamics(r, "ld"), dynamics.build_dynamics(r)
    for q in np.random.default_rng(6).uniform(-3, 3, (3, robot.n)):
        assert np.allclose(ld.G(q), de.G(q), rtol=1e-10, atol=1e-10)
        assert np.allclose(ld.G(q) - dynamics.build_dynamics(robot, "ld").G(q), spring_force(r, None, q),
                           rtol=1e-10, atol=1e-10)


def test_ld_symbolic_equations_with_nonadjacent_spring():
    """The LD symbolic listing carries a non-adjacent spring: G₂ of a planar 2R arm with a
    ground-to-link-2 spring gains k·(terms in q1 and q1+q2)."""
    import copy
    api = pytest.importorskip("linearity.dynamics.ld.api")
    robot = load_robot("planar_3r")
    r = copy.copy(robot)
    r.springs = [Spring(3, [0.1, 0.0, 0.0], [0.1, 0.0, 0.0], 50.0, from_link=0)]
    from linearity.dynamics import build_dynamics
    d0, d1 = build_dynamics(robot, "ld"), build_dynamics(r, "ld")
    q = np.array([0.3, -0.4, 0.8])
    assert np.allclose(d1.G(q) - d0.G(q), spring_force(r, None, q), atol=1e-10)
    assert np.abs(spring_force(r, None, q)).max() > 1.0


def test_from_must_precede_to_and_share_branch():
    with pytest.raises(UserError, match=r"spring 3→2.*before"):
        Spring(2, [0, 0, 0], [0, 0, 0], 1.0, from_link=3)
    with pytest.raises(UserError, match="from"):
        Spring(2, [0, 0, 0], [0, 0, 0], 1.0, from_link=-1)
    # a tree: joint 1 from the base, joints 2 and 3 both off joint 1
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    j2 = model.addJoint(j1, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.1, 0, 0])), "j2")
    j3 = model.addJoint(j1, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([-0.1, 0, 0])), "j3")
    for j in (j1, j2, j3):
        model.appendBodyToJoint(j, pin.Inertia(1.0, np.zeros(3), np.eye(3) * 0.01), pin.SE3.Identity())
    tree = from_pinocchio(model, name="tree")
    with pytest.raises(UserError, match=r"spring 2→3: links 2 and 3 are not on one branch"):
        spring_force(tree, [Spring(3, [0, 0, 0], [0, 0, 0], 1.0, from_link=2)], np.zeros(3))
    assert spring_force(tree, [Spring(3, [0, 0.1, 0], [0.1, 0, 0], 1.0, from_link=0)], np.zeros(3)).shape == (3,)


def test_load_springs_from_key_and_round_trip(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[[spring]]\nlink = 3\nfrom = 0\npoint_prev = [0.0, 0.1, 0.0]\npoint = [0.2, 0, 0]\n"
                 "stiffness = 100.0\n", encoding="utf-8")
    springs = load_springs(f)
    assert springs == [Spring(3, [0, 0.1, 0], [0.2, 0, 0], 100.0, from_link=0)]
    assert springs[0].to_dict()["from"] == 0
    assert load_springs([s.to_dict() for s in springs]) == springs
    f.write_text("[[spring]]\nlink = 2\nfrom = 2\npoint_prev = [0, 0, 0]\npoint = [0, 0, 0]\nstiffness = 1\n")
    with pytest.raises(UserError, match="spring #1.*before"):
        load_springs(f)


@pytest.mark.parametrize("engine", ENGINES)
def test_dynamics_G_with_free_length_and_nonadjacent_springs(ur5, engine):
    """Every engine's G carries springs with a free length (not polynomial) and springs across
    several joints exactly (the regressor engine adds the non-polynomial ones directly)."""
    import copy

    from linearity.dynamics import build_dynamics
    r = copy.copy(ur5)
    r.springs = [Spring(3, [0, 0.1, 0.05], [0.2, 0, 0.1], 150.0, 0.04, from_link=0),
                 Spring(4, [0.05, 0, 0], [0, 0.1, 0], 80.0, from_link=1)]
    d0, d1 = build_dynamics(ur5, engine), build_dynamics(r, engine)
    for q in np.random.default_rng(5).uniform(-3, 3, (3, ur5.n)):
        assert np.allclose(d1.G(q) - d0.G(q), spring_force(r, None, q), rtol=1e-10, atol=1e-10)


def test_equations_command_lists_a_nonadjacent_spring(tmp_path, capsys):
    """``linearity equations --springs`` with a ground-to-link-3 spring: G gains terms
    without g (the spring's), in every row the spring's path reaches."""
    from linearity.cli.main import main
    f = tmp_path / "s.toml"
    f.write_text("[[spring]]\nlink = 3\nfrom = 0\npoint_prev = [0.1, 0.0, 0.0]\npoint = [0.1, 0.0, 0.0]\n"
                 "stiffness = 50\n")
    assert main(["equations", "planar_3r", "--format", "text"]) == 0
    plain = capsys.readouterr().out
    assert main(["equations", "planar_3r", "--springs", str(f), "--format", "text"]) == 0
    sprung = capsys.readouterr().out
    rows = [ln for ln in sprung.splitlines() if ln.startswith("GRPSP(")]
    assert len(rows) == 3 and sprung != plain
    for ln in rows:   # a term free of g: the spring's
        terms = ln.split(":=")[1].replace("- ", "+ ").split("+ ")
        assert any(t.strip() and "g" not in t for t in terms)


def _rotation(e: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotations about the unit axis ``e`` by each angle (Rodrigues), shape (N, 3, 3)."""
    K = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def _chain_points(robot, link: int, point, Q: np.ndarray) -> np.ndarray:
    """World position (m) of ``point`` (frame B_link) of a serial chain at each row of ``Q``: the
    joint placements and axes composed as batched rotations and translations, an oracle apart
    from the library's (Pinocchio's) forward kinematics."""
    from linearity.model.springs import joint_axis
    m = robot.model
    R, p = np.broadcast_to(np.eye(3), (len(Q), 3, 3)), np.zeros((len(Q), 3))
    for j in range(1, link + 1):
        pl = m.jointPlacements[j]
        p, R = p + R @ np.asarray(pl.translation), R @ np.asarray(pl.rotation)
        kind, e = joint_axis(m, j)
        qj = Q[:, m.joints[j].idx_q]
        if kind == "revolute":
            R = R @ _rotation(e, qj)
        else:
            p = p + (R @ e) * qj[:, None]
    return p + R @ np.asarray(point, dtype=float)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_length_extremes_bound_a_dense_sample(seed):
    """length_max / length_min on random 3-joint chains (revolute and prismatic): never inside
    the range of 20,000 random configurations and the box's corners; the configurations
    reported reach the lengths reported, and no small move inside the box improves on them
    (the search is a grid plus exact coordinate steps, the sample an independent check)."""
    import itertools

    from _support.chains import random_chain

    from linearity.model.springs import Spring, length_max, length_min, spring_lengths
    robot = random_chain(seed, 3, prismatic_prob=0.5)
    rng = np.random.default_rng(seed)
    a, d = rng.uniform(-0.2, 0.2, 3), rng.uniform(-0.2, 0.2, 3)
    region = np.column_stack([np.where(robot.is_revolute, -2.0, -0.3), np.where(robot.is_revolute, 2.5, 0.4)])
    corners = np.array(list(itertools.product(*region)))
    Q = np.vstack([rng.uniform(region[:, 0], region[:, 1], (20000, robot.n)), corners])
    ls = np.linalg.norm(_chain_points(robot, 3, d, Q) - a, axis=1)
    assert ls[:5] == pytest.approx([spring_lengths(robot, [Spring(3, a, d, 1.0, from_link=0)], q)[0]
                                    for q in Q[:5]], rel=1e-12)   # the oracle is the same geometry
    lmax, qmax = length_max(robot, 0, 3, a, d, region)
    lmin, qmin = length_min(robot, 0, 3, a, d, region)
    assert lmax >= ls.max() - 1e-12 and lmin <= ls.min() + 1e-12
    for sign, l_, q in ((1, lmax, qmax), (-1, lmin, qmin)):
        assert spring_lengths(robot, [Spring(3, a, d, 1.0, from_link=0)], q)[0] == pytest.approx(l_, rel=1e-12)
        near = np.clip(q + rng.uniform(-1e-3, 1e-3, (200, robot.n)), region[:, 0], region[:, 1])
        ln = np.array([spring_lengths(robot, [Spring(3, a, d, 1.0, from_link=0)], x)[0] for x in near])
        assert np.all(sign * (ln - l_) <= 1e-9 * l_)


def test_springs_file_reads_the_design_files_key_names(tmp_path):
    """``to``/``at_from``/``at_to`` (the design file's [[springs]] names) read as
    ``link``/``point_prev``/``point``: the same spring; both spellings of one key is an error."""
    from linearity.model.springs import SpringError, load_springs
    old = tmp_path / "old.toml"
    old.write_text("[[spring]]\nlink = 3\nfrom = 1\npoint_prev = [0, 0.1, 0.2]\npoint = [0.3, 0, 0]\n"
                   "stiffness = 50.0\n")
    new = tmp_path / "new.toml"
    new.write_text("[[spring]]\nto = 3\nfrom = 1\nat_from = [0, 0.1, 0.2]\nat_to = [0.3, 0, 0]\n"
                   "stiffness = 50.0\n")
    a, b = load_springs(old)[0], load_springs(new)[0]
    assert (a.link, a.from_link, a.stiffness) == (b.link, b.from_link, b.stiffness) == (3, 1, 50.0)
    assert np.array_equal(a.point_prev, b.point_prev) and np.array_equal(a.point, b.point)
    both = tmp_path / "both.toml"
    both.write_text("[[spring]]\nto = 3\nlink = 3\nat_from = [0, 0, 0]\nat_to = [0, 0, 0]\nstiffness = 1.0\n")
    with pytest.raises(SpringError, match="either 'to' or 'link'"):
        load_springs(both)


def test_one_stiffness_limit_in_both_file_formats(tmp_path):
    """Above 1e9 N/m is refused by the springs file and by a design's bounds alike."""
    from linearity.design import loads_design
    from linearity.model.springs import SpringError, load_springs
    f = tmp_path / "s.toml"
    f.write_text("[[spring]]\nlink = 2\npoint_prev = [0, 0, 0]\npoint = [0, 0, 0]\nstiffness = 2e9\n")
    with pytest.raises(SpringError, match="1e"):
        load_springs(f)
    with pytest.raises(UserError, match=r"springs\[0\]\.stiffness.*above 1e\+09 N/m"):
        loads_design('model = "planar_3r"\n[[springs]]\nto = 2\nstiffness = [0, 2e9]\nat_from = [0, 0, 0]\n'
                     'at_to = [0, 0, 0]\n')


@pytest.mark.parametrize("name, pairs", [("ur5", [(0, 2), (1, 3), (2, 3)]), ("panda", [(0, 4), (1, 2), (3, 4)])])
def test_relative_transforms_at_many_configurations_equal_pinocchios(name, pairs):
    """The numpy chain of relative_transforms against Pinocchio's forward kinematics one
    configuration at a time (relative_transform)."""
    import warnings

    from linearity.model.robot import load_robot
    from linearity.model.springs import relative_transform, relative_transforms
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(name)
    Q = np.random.default_rng(7).uniform(robot.lower, robot.upper, size=(40, robot.n))
    for a, b in pairs:
        R, p = relative_transforms(robot, a, b, Q)
        for k, q in enumerate(Q):
            R1, p1 = relative_transform(robot, a, b, q)
            np.testing.assert_allclose(R[k], R1, atol=1e-13)
            np.testing.assert_allclose(p[k], p1, atol=1e-13)
