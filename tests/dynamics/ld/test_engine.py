"""LD engine vs Pinocchio: H, C, G and τ = H q̈ + C q̇² + G on shipped models, ur5 and random DH chains."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from linearity._util.pin import pin
from linearity.dynamics.ld.dh import DHJoint, DHTable, dh_step, table_from_robot, transform_report_params
from linearity.dynamics.ld.engine import LDDynamics
from linearity.model.robot import from_pinocchio, load_robot
from linearity.present.labels import entry_labels
from linearity.testing import reference as ref


def _se3(T):
    return pin.SE3(T[:3, :3], T[:3, 3])


def pin_model_from_table(tab: DHTable, rng) -> pin.Model:
    """An independent Pinocchio model of a DH chain with random physical inertias."""
    m = pin.Model()
    parent = 0
    for i, j in enumerate(tab.joints):
        T = dh_step(j.alpha, j.a, j.theta, j.S)
        jm = pin.JointModelRZ() if j.kind == "revolute" else pin.JointModelPZ()
        jid = m.addJoint(parent, jm, _se3(T), f"j{i + 1}")
        if j.kind == "prismatic":
            m.lowerPositionLimit[jid - 1] = -1.0
            m.upperPositionLimit[jid - 1] = 1.0
        mass = rng.uniform(0.5, 5.0)
        com = rng.uniform(-0.3, 0.3, 3)
        A = rng.normal(size=(3, 3))
        Ic = A @ A.T * 0.05 + 0.01 * np.eye(3)
        m.appendBodyToJoint(jid, pin.Inertia(mass, com, Ic), pin.SE3.Identity())
        parent = jid
    return m


def pin_residual(robot, dyn, rng, trials=4):
    """max relative error of H (crba), G (computeGeneralizedGravity) and τ (rnea)."""
    model = robot.model
    data = model.createData()
    err = 0.0
    for _ in range(trials):
        q = rng.uniform(-math.pi, math.pi, robot.n)
        qd = rng.uniform(-2, 2, robot.n)
        qdd = rng.uniform(-2, 2, robot.n)
        tau = pin.rnea(model, data, q, qd, qdd)
        Hp = pin.crba(model, data, q)
        Hp = np.triu(Hp) + np.triu(Hp, 1).T
        Gp = pin.computeGeneralizedGravity(model, data, q)
        tl = dyn.tau(q, qd, qdd)
        err = max(err, np.abs(tau - tl).max() / max(np.abs(tau).max(), 1e-300),
                  np.abs(Hp - dyn.H(q)).max() / np.abs(Hp).max(),
                  np.abs(Gp - dyn.G(q)).max() / max(np.abs(Gp).max(), 1e-12))
    return err


@pytest.mark.parametrize("name", ["odtu_aselsan", "planar_3r", "puma560", "ur5"])
def test_models_match_pinocchio(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(name)
    dyn = LDDynamics(robot)
    assert pin_residual(robot, dyn, np.random.default_rng(1)) < 1e-10


def test_other_pi_and_gravity():
    """H_fun/G_fun take any π and g (the engine is linear in π, g)."""
    robot = load_robot("planar_3r")
    dyn = LDDynamics(robot)
    rng = np.random.default_rng(2)
    other = robot.with_pi(robot.pi * rng.uniform(0.5, 2.0, robot.n_params)).with_gravity([1.0, -2.0, -9.0])
    model, data = other.model, other.model.createData()
    q = rng.uniform(-3, 3, 3)
    Hp = pin.crba(model, data, q)
    Hp = np.triu(Hp) + np.triu(Hp, 1).T
    assert np.allclose(dyn.H(q, other.pi), Hp, rtol=1e-12, atol=1e-12)
    assert np.allclose(dyn.G(q, other.pi, other.gravity), pin.computeGeneralizedGravity(model, data, q),
                       rtol=1e-12, atol=1e-12)


def test_report_layout_of_C():
    """C columns are (0,0),(0,1),…: C q̇² equals the Coriolis/centrifugal part of rnea."""
    robot = load_robot("odtu_aselsan")
    dyn = LDDynamics(robot)
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(3)
    q = rng.uniform(-3, 3, 3)
    for k, (i, j) in enumerate(dyn.pairs):
        qd = np.zeros(3)
        qd[i] += 1.0
        qd[j] += 1.0
        # single pair excitation: rnea(q, e_i + e_j, 0) − G = Σ over pairs inside {i, j}
        full = pin.rnea(model, data, q, qd, np.zeros(3)) - pin.computeGeneralizedGravity(model, data, q)
        assert np.allclose(dyn.C(q) @ dyn.qd2(qd), full, atol=1e-12)
    assert dyn.C(q).shape == (3, 6)


def test_report_values_odtu_aselsan():
    """Report appendix 4 / docs/method.md §5.7: H33 = 0.0458097 and H22 = 0.44505949 + … ."""
    robot = load_robot("odtu_aselsan")
    dyn = LDDynamics(robot)
    q = np.array([0.3, 1.0, 2.0])
    assert abs(dyn.H(q)[2, 2] - ref.odtu_printed_entries(q)["H33"]) < 1e-6
    for t3 in (0.0, 1.0, -2.0):
        q = np.array([0.0, 0.0, t3])
        assert abs(dyn.H(q)[1, 1] - ref.odtu_printed_entries(q)["H22"]) < 1e-6
    assert dyn.H(np.zeros(3)).shape == (3, 3)


kinds_st = st.lists(st.sampled_from(["revolute", "prismatic"]), min_size=1, max_size=4)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(kinds=kinds_st, seed=st.integers(0, 2 ** 31 - 1))
def test_random_dh_chains(kinds, seed):
    rng = np.random.default_rng(seed)
    choices = [0.0, math.pi / 2, -math.pi / 2]
    joints = []
    for k in kinds:
        al = rng.choice(choices) if rng.random() < 0.5 else rng.uniform(-3, 3)
        joints.append(DHJoint(k, float(al), float(rng.uniform(0, 0.5) * (rng.random() < 0.7)),
                              float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-3, 3))))
    tab = DHTable(joints)
    model = pin_model_from_table(tab, rng)
    model.gravity = pin.Motion(np.array([0.3, -1.0, -9.81]), np.zeros(3))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = from_pinocchio(model, name="random")
    dyn = LDDynamics(robot)
    assert pin_residual(robot, dyn, rng, trials=3) < 1e-10


def test_dh_conversion_reproduces_placements():
    """table_from_robot: DH frames times the stored link transforms give Pinocchio's joint frames."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("ur5")
    tab = table_from_robot(robot)
    data = robot.model.createData()
    rng = np.random.default_rng(4)
    for _ in range(3):
        q = rng.uniform(-3, 3, robot.n)
        pin.forwardKinematics(robot.model, data, q)
        for j, T in enumerate(tab.transforms(q)):
            R, p = tab.link_from_joint[j]
            # x_B = R x_J + p  →  J in base = B · (R, p)
            assert np.allclose(T[:3, :3] @ R, data.oMi[j + 1].rotation, atol=1e-9)
            assert np.allclose(T[:3, :3] @ p + T[:3, 3], data.oMi[j + 1].translation, atol=1e-9)


def test_inertia_transform_matches_pinocchio():
    rng = np.random.default_rng(5)
    I = pin.Inertia.Random()
    M = pin.SE3.Random()  # x_B = M x_J
    from linearity.model.params import report_from_pinocchio
    pJ = report_from_pinocchio(I.toDynamicParameters())
    pB = report_from_pinocchio(M.act(I).toDynamicParameters())
    assert np.allclose(transform_report_params(pJ, M.rotation, M.translation), pB, atol=1e-12)
    assert rng is not None


def test_tree_is_refused():
    from linearity.dynamics.ld.dh import DHError, table_from_pinocchio
    m = pin.Model()
    a = m.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "a")
    m.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "b")
    with pytest.raises(DHError, match="branched"):
        table_from_pinocchio(m, kinds=["revolute", "revolute"])
    assert a == 1


def test_springs_enter_G():
    """Spring energy in LD form (eq. 2.12–2.15): G = gravity + linearity.model.springs.spring_force."""
    from linearity.model.springs import Spring, spring_force
    robot = load_robot("planar_3r")
    robot.springs = [Spring(2, [0.01, 0.02, 0.05], [0.1, 0.03, -0.02], 100.0, 0.0),
                     Spring(3, [0.2, 0.0, 0.01], [0.05, 0.01, 0.0], 50.0, 0.07),
                     Spring(1, [0.1, 0.1, 0.1], [0.02, 0.0, 0.03], 30.0, 0.0)]
    dyn = LDDynamics(robot)
    data = robot.model.createData()
    rng = np.random.default_rng(6)
    for _ in range(3):
        q = rng.uniform(-3, 3, 3)
        want = pin.computeGeneralizedGravity(robot.model, data, q) + spring_force(robot, robot.springs, q)
        assert np.allclose(dyn.G(q), want, rtol=1e-12, atol=1e-12)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(kinds=kinds_st, seed=st.integers(0, 2 ** 31 - 1))
def test_random_urdf_like_chains(kinds, seed):
    """Joint frames that are NOT DH frames (random placements and axes): the conversion to
    modified DH and the inertia transform keep H, C, G equal to Pinocchio's."""
    rng = np.random.default_rng(seed)
    m = pin.Model()
    parent = 0
    for i, k in enumerate(kinds):
        place = pin.SE3.Random()
        place.translation = rng.uniform(-0.4, 0.4, 3)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        if rng.random() < 0.4:  # an aligned axis, possibly negative
            axis = np.zeros(3)
            axis[rng.integers(3)] = rng.choice([-1.0, 1.0])
        jm = pin.JointModelRevoluteUnaligned(axis) if k == "revolute" else pin.JointModelPrismaticUnaligned(axis)
        jid = m.addJoint(parent, jm, place, f"j{i + 1}")
        if k == "prismatic":
            m.lowerPositionLimit[jid - 1] = -1.0
            m.upperPositionLimit[jid - 1] = 1.0
        A = rng.normal(size=(3, 3))
        m.appendBodyToJoint(jid, pin.Inertia(rng.uniform(0.5, 4.0), rng.uniform(-0.3, 0.3, 3),
                                             A @ A.T * 0.05 + 0.01 * np.eye(3)), pin.SE3.Identity())
        parent = jid
    m.gravity = pin.Motion(np.array([0.5, 0.2, -9.81]), np.zeros(3))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = from_pinocchio(m, name="random_urdf")
    dyn = LDDynamics(robot)
    assert pin_residual(robot, dyn, rng, trials=3) < 1e-10


@pytest.mark.parametrize("level", ["none", "full"])
def test_engine_levels(level):
    """The CasADi functions built from level none (duals) and full agree with Pinocchio too."""
    robot = load_robot("planar_3r")
    dyn = LDDynamics(robot, level=level)
    assert pin_residual(robot, dyn, np.random.default_rng(7)) < 1e-10


def test_report_C_and_G_odtu_aselsan():
    """docs/method.md §5.7: C[2,(2,3)] = −0.00146342 s3 + 0.0308466 c3, C[2,(3,3)] = half of it,
    C[3,(2,2)] = −C[2,(3,3)], C[1,(1,1)] = 0, G1 = 0 and the printed G2 (g = 9.81)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("odtu_aselsan")
    dyn = LDDynamics(robot)
    rng = np.random.default_rng(8)
    for _ in range(3):
        q = rng.uniform(-3, 3, 3)
        mats = {"H": dyn.H(q), "C": dyn.C(q), "G": dyn.G(q)}
        ours = {lab: float(mats[kind][idx]) for kind, idx, lab in entry_labels(3)}
        printed = ref.odtu_printed_entries(q)
        for lab in ("C2(2,3)", "C2(3,3)", "C3(2,2)"):
            assert abs(ours[lab] - printed[lab]) < 1e-6, lab
        assert abs(ours["C1(1,1)"]) < 1e-12 and abs(ours["G1"]) < 1e-12
        assert abs(ours["G2"] - printed["G2"]) < 1e-5
