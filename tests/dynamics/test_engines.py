"""H, C, G of both engines against Pinocchio's RNEA, CRBA and generalized gravity."""
from __future__ import annotations

import numpy as np
import pytest
from _support import ENGINES
from _support.chains import random_chain
from hypothesis import given, settings
from hypothesis import strategies as st

import linearity as L
from linearity._util.pin import HAVE_CPIN, pin
from linearity.dynamics import build_dynamics, pairs, qd_products
from linearity.model.params import PhysicalConsistencyWarning
from linearity.present.labels import entry_labels
from linearity.testing import reference as ref

MODELS = ["odtu_aselsan", "planar_3r", "puma560", "ur5", "panda", "kinova"]

_cache: dict = {}


def dyn_for(name, engine):
    key = (name, engine)
    if key not in _cache:
        with pytest.warns(PhysicalConsistencyWarning) if name == "odtu_aselsan" else _nullctx():
            robot = L.load_robot(name)
        _cache[key] = build_dynamics(robot, engine)
    return _cache[key]


class _nullctx:
    def __enter__(self):
        return self

    def __exit__(self, *a):
        return False


def check_against_pinocchio(dyn, rng, n_points=4, rtol=1e-10):
    """τ, H, G at points (Pinocchio numerics, or the LD functions), of the engine's CasADi
    functions, and of its exact factored form, vs Pinocchio."""
    robot = dyn.robot
    m, d = robot.model, robot.model.createData()
    lo = np.where(np.isfinite(robot.lower), robot.lower, -3)
    hi = np.where(np.isfinite(robot.upper), robot.upper, 3)
    co = dyn.coefficients
    for _ in range(n_points):
        q = rng.uniform(lo, hi)
        qd, qdd = rng.normal(size=robot.n), rng.normal(size=robot.n)
        tau = pin.rnea(m, d, q, qd, qdd)
        scale = max(np.abs(tau).max(), 1e-12)
        H, C, G = dyn.H(q), dyn.C(q), dyn.G(q)
        assert np.abs(H @ qdd + C @ qd_products(qd) + G - tau).max() <= rtol * scale
        crba = pin.crba(m, d, q)
        crba = np.triu(crba) + np.triu(crba, 1).T
        assert np.abs(H - crba).max() <= rtol * max(np.abs(crba).max(), 1e-12)
        gg = pin.computeGeneralizedGravity(m, d, q)
        assert np.abs(G - gg).max() <= rtol * max(np.abs(gg).max(), 1e-9)
        # the engine's symbolic functions give the same numbers
        pi = robot.pi
        assert np.abs(np.array(dyn.H_fun(q, pi)) - H).max() <= rtol * max(np.abs(H).max(), 1e-12)
        assert np.abs(np.array(dyn.C_fun(q, pi)) - C).max() <= rtol * max(np.abs(C).max(), np.abs(H).max())
        assert np.abs(np.array(dyn.G_fun(q, pi, robot.gravity)).ravel() - G).max() <= rtol * max(np.abs(G).max(), 1e-9)
        # the exact factored form gives the same numbers
        assert np.abs(co.H_at(q, pi) - H).max() <= rtol * max(np.abs(H).max(), 1e-12)
        assert np.abs(co.C_at(q, pi) - C).max() <= rtol * max(np.abs(C).max(), np.abs(H).max())
        assert np.abs(co.G_at(q, pi, robot.gravity) - G).max() <= rtol * max(np.abs(G).max(), 1e-9)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("name", MODELS)
def test_tau_matches_rnea_on_models(name, engine):
    check_against_pinocchio(dyn_for(name, engine), np.random.default_rng(1))


@pytest.mark.parametrize("engine", ENGINES)
@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 4))
def test_tau_matches_rnea_on_random_chains(engine, seed, n):
    robot = random_chain(seed, n, prismatic_prob=0.35)
    check_against_pinocchio(build_dynamics(robot, engine, coefficients_from="self"), np.random.default_rng(seed))


@pytest.mark.skipif(not HAVE_CPIN, reason="pinocchio.casadi not installed")
@pytest.mark.parametrize("name", ["odtu_aselsan", "ur5"])
def test_engines_give_the_same_coefficients(name):
    """The factored form from Pinocchio's kinematics and the one sampled from the casadi
    engine's own functions give the same exact Linearity Index."""
    from linearity.index.le import LinearityIndex
    a = dyn_for(name, "regressor")
    b = build_dynamics(dyn_for(name, "casadi").robot, "casadi", coefficients_from="self")
    qa = LinearityIndex(a.robot, dynamics=a)._Qt
    qb = LinearityIndex(b.robot, dynamics=b)._Qt
    assert np.abs(qa - qb).max() <= 1e-10 * np.abs(qa).max()


def test_casadi_functions_are_symbolic_in_pi():
    """H is linear in π: H(q, 2π) = 2 H(q, π), for any π, not only the robot's."""
    dyn = dyn_for("ur5", ENGINES[-1])
    rng = np.random.default_rng(3)
    q = rng.normal(size=6)
    pi = rng.normal(size=60)
    assert np.allclose(dyn.H(q, 2 * pi), 2 * dyn.H(q, pi), rtol=1e-12, atol=1e-12)
    robot2 = dyn.robot.with_pi(np.abs(pi))
    m, d = robot2.model, robot2.model.createData()
    crba = pin.crba(m, d, q)
    crba = np.triu(crba) + np.triu(crba, 1).T
    assert np.allclose(dyn.H(q, np.abs(pi)), crba, rtol=1e-10, atol=1e-12)


def test_report_layout_of_C_pairs():
    assert pairs(3) == [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
    assert np.allclose(qd_products(np.array([1.0, 2.0, 3.0])), [1, 2, 3, 4, 6, 9])


def test_odtu_aselsan_entries_of_method_md():
    """docs/method.md §5.7 (report appendix 4), at a random configuration."""
    q = [0.3, -0.7, -1.9]
    printed = ref.odtu_printed_entries(q)
    for eng in ENGINES:
        dyn = dyn_for("odtu_aselsan", eng)
        mats = {"H": dyn.H(q), "C": dyn.C(q), "G": dyn.G(q)}
        ours = {lab: float(mats[kind][idx]) for kind, idx, lab in entry_labels(3)}
        for lab in ("H22", "H23", "H33", "G2"):
            assert ours[lab] == pytest.approx(printed[lab], rel=1e-6), lab
        for lab in ("C2(2,3)", "C2(3,3)", "C3(2,2)"):
            assert ours[lab] == pytest.approx(printed[lab], rel=1e-5), lab
        assert abs(ours["C1(1,1)"]) < 1e-14 and abs(ours["G1"]) < 1e-12


@pytest.mark.skipif(not HAVE_CPIN, reason="pinocchio.casadi not installed")
def test_casadi_engine_equals_symbolic_crba_and_gravity():
    """The Jacobian-sum form of the casadi engine equals Pinocchio's own symbolic CRBA and
    generalized gravity with a symbolic cpin.Inertia per link (at physical π)."""
    import casadi as ca

    from linearity._util.pin import cpin
    from linearity.model import params as P
    robot = L.load_robot("panda")
    n = robot.n
    q, pi, g = ca.SX.sym("q", n), ca.SX.sym("pi", 10 * n), ca.SX.sym("g", 3)
    dp = pi[P.permutation_pinocchio_from_report(n).tolist()]
    cm = cpin.Model(robot.model)
    for j in range(n):
        cm.inertias[j + 1] = cpin.Inertia.FromDynamicParameters(dp[10 * j:10 * j + 10])
    cm.gravity = cpin.Motion(ca.vertcat(g, ca.SX.zeros(3)))
    cd = cm.createData()
    Hu = cpin.crba(cm, cd, q)
    fH = ca.Function("H", [q, pi], [ca.triu(Hu) + ca.triu(Hu, False).T])
    fG = ca.Function("G", [q, pi, g], [cpin.computeGeneralizedGravity(cm, cm.createData(), q)])
    dyn = build_dynamics(robot, "casadi")
    rng = np.random.default_rng(5)
    for _ in range(3):
        qv = rng.uniform(robot.lower, robot.upper)
        gv = rng.normal(size=3)
        assert np.allclose(dyn.H(qv), np.array(fH(qv, robot.pi)), rtol=1e-12, atol=1e-14)
        assert np.allclose(dyn.G(qv, g=gv), np.array(fG(qv, robot.pi, gv)).ravel(), rtol=1e-12, atol=1e-13)


def test_point_evaluations_build_no_coefficients_on_a_30_joint_chain():
    """dynamics at one q: Pinocchio numerics (CRBA, RNEA, gravity, the regressor for a given
    π), no factored or dense coefficients, no symbolic functions."""
    robot = random_chain(30, 30, prismatic_prob=0.2)
    dyn = build_dynamics(robot, ENGINES[-1])
    q = np.random.default_rng(0).uniform(robot.lower, robot.upper)
    H, C, G = dyn.H(q), dyn.C(q), dyn.G(q)
    assert "coefficients" not in dyn.__dict__ and "_functions" not in dyn.__dict__
    m, d = robot.model, robot.model.createData()
    qd, qdd = np.random.default_rng(1).normal(size=(2, 30))
    tau = pin.rnea(m, d, q, qd, qdd)
    assert np.abs(H @ qdd + C @ qd_products(qd) + G - tau).max() <= 1e-9 * np.abs(tau).max()
    pi2 = 2 * robot.pi
    assert np.abs(dyn.H(q, pi2) - 2 * H).max() <= 1e-10 * np.abs(H).max()
    assert np.abs(dyn.G(q, pi2) - 2 * G).max() <= 1e-10 * np.abs(G).max()
