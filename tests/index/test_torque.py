"""The torque index LE_τ = E‖τ − τ_lin‖²: Monte Carlo and exact quadrature from
Pinocchio's RNEA, zero at the eq. 2.50 design, the conditions, gravity scaling, the gradient,
and bad envelopes."""
from __future__ import annotations

import importlib.util
import itertools
import math
import warnings

import numpy as np
import pytest
from _support import ROOT
from _support.chains import planar_3r, random_chain

from linearity._util.errors import UserError
from linearity._util.pin import pin
from linearity.dynamics import pairs
from linearity.index.gram import GramBuilder
from linearity.index.le import LinearityIndex, entry_inner, entry_mean
from linearity.index.torque import (
    EnvelopeError,
    TorqueIndex,
    envelope,
    velocity_limits,
)
from linearity.model.springs import Spring, spring_force
from linearity.testing.oracles import torque_monte_carlo as monte_carlo

OPTIONS = [{}, {"h_target": "diagonal"}, {"c_target": "constant"}, {"g_target": "zero"},
           {"h_target": "diagonal", "c_target": "constant", "g_target": "zero"}]


# ---------------------------------------------------------------------- Monte Carlo (RNEA)
@pytest.mark.parametrize("case", range(5))
def test_monte_carlo_with_rnea_on_random_chains(case):
    """20k samples of (q, q̇, q̈) through pin.rnea: within 5 standard errors, every target
    option, revolute and prismatic joints, gravity-dominated and velocity-dominated."""
    seed, gscale = [(2, 1.0), (10, 0.1), (11, 0.1), (12, 1.0), (2, 0.05)][case]
    robot = random_chain(seed, 3, prismatic_prob=0.4)
    assert "prismatic" in robot.joint_types
    robot = robot.with_gravity(gscale * robot.gravity)
    env = {"vmax": [3.0, 2.0, 4.0], "amax": [1.0, 2.0, 1.5]}
    opts = OPTIONS[case]
    ti = TorqueIndex(robot, engine="regressor", **env, **opts)
    mc, se, rows = monte_carlo(robot, 20000, seed=case, **env, **opts)
    assert abs(ti.value() - mc) <= 5 * se
    assert se < 0.03 * mc                      # the test has teeth: a 15 % error would fail
    assert np.allclose(ti.row_values(), rows, rtol=0.1)


# ---------------------------------------------------------------------- exact quadrature (RNEA)
def _quadrature_le_tau(robot, v, a, nodes=20, **opts):
    """E‖τ − τ_lin‖² by tensor Gauss-Legendre quadrature straight from pin.rnea: exact in
    q̇ (3 nodes, degree 4) and q̈ (2 nodes, degree 2), converged in q (``nodes`` per revolute
    joint, 4 per prismatic joint: degree ≤ 4)."""
    n = robot.n
    m, d = robot.model, robot.model.createData()
    h_diag = opts.get("h_target") == "diagonal"
    c_const = opts.get("c_target") == "constant"
    g_const = opts.get("g_target", "constant") == "constant"

    def rule(k, lo, hi):
        x, w = np.polynomial.legendre.leggauss(k)
        return 0.5 * (hi - lo) * x + 0.5 * (hi + lo), 0.5 * w
    qr = [rule(nodes if t == "revolute" else 4, lo, hi) for t, (lo, hi) in zip(robot.joint_types, robot.limits())]
    Q = np.array(list(itertools.product(*[r[0] for r in qr])))
    WQ = np.prod(np.array(list(itertools.product(*[r[1] for r in qr]))), axis=1)
    V = np.array(list(itertools.product(*[rule(3, -x, x)[0] for x in v])))
    WV = np.prod(np.array(list(itertools.product(*[rule(3, -x, x)[1] for x in v]))), axis=1)
    A = np.array(list(itertools.product(*[rule(2, -x, x)[0] for x in a])))
    WA = np.prod(np.array(list(itertools.product(*[rule(2, -x, x)[1] for x in a]))), axis=1)
    sp = np.array([spring_force(robot, robot.springs, q) for q in Q]) if robot.springs else np.zeros((len(Q), n))
    G = np.array([pin.computeGeneralizedGravity(m, d, q) for q in Q]) + sp
    H = np.array([pin.crba(m, d, q) for q in Q])
    H = np.triu(H) + np.transpose(np.triu(H, 1), (0, 2, 1))
    Hbar = np.einsum("q,qij->ij", WQ, H)
    if h_diag:
        Hbar = np.diag(np.diag(Hbar))
    Gbar = WQ @ G
    total = 0.0
    for iv, vel in enumerate(V):
        cw = np.array([pin.rnea(m, d, q, vel, np.zeros(n)) for q in Q]) + sp      # C q̇² + G
        cwbar = WQ @ cw - Gbar                                                    # C̄ q̇²
        for ia, acc in enumerate(A):
            tau = cw + (H @ acc)
            lin = Hbar @ acc + (cwbar if c_const else 0.0) + (Gbar if g_const else 0.0)
            total += WV[iv] * WA[ia] * (WQ @ np.sum((tau - lin) ** 2, axis=1))
    return total


@pytest.mark.parametrize("seed,opts", [(3, OPTIONS[0]), (5, OPTIONS[2]), (7, OPTIONS[4]), (8, OPTIONS[1])])
def test_exact_against_rnea_quadrature_two_joints(seed, opts):
    """Independent and exact to rounding: tensor quadrature of the definition through pin.rnea."""
    robot = random_chain(seed, 2, prismatic_prob=0.5)
    v, a = np.array([2.5, 1.5]), np.array([3.0, 0.7])
    ti = TorqueIndex(robot, vmax=v, amax=a, engine="regressor", **opts)
    assert ti.value() == pytest.approx(_quadrature_le_tau(robot, v, a, **opts), rel=1e-9)


def test_exact_against_rnea_quadrature_with_springs():
    robot = random_chain(4, 2, prismatic_prob=0.0)
    rng = np.random.default_rng(4)
    robot.springs = [Spring(j, rng.normal(scale=0.2, size=3), rng.normal(scale=0.2, size=3), 80.0 + 20 * j)
                     for j in (1, 2)]
    v, a = np.array([1.0, 2.0]), np.array([2.0, 1.0])
    ti = TorqueIndex(robot, vmax=v, amax=a, engine="regressor")
    plain = TorqueIndex(random_chain(4, 2, prismatic_prob=0.0), vmax=v, amax=a, engine="regressor")
    assert abs(ti.value() - plain.value()) > 1e-3 * plain.value()       # the springs matter
    assert ti.value() == pytest.approx(_quadrature_le_tau(robot, v, a), rel=1e-9)


# ---------------------------------------------------------------------- the conditions
def _fully_linear(odtu):
    spec = importlib.util.spec_from_file_location("odtu_study", ROOT / "studies" / "odtu_aselsan_control.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return mod.fully_linear_design(odtu)


def test_zero_at_the_eq_2_50_design(odtu):
    linear = _fully_linear(odtu)
    for opts in ({}, {"c_target": "constant"}):
        ref = TorqueIndex(odtu, amax=5.0, **opts)
        ti = TorqueIndex(linear, amax=5.0, **opts)
        assert ref.value() > 1.0
        assert ti.value() <= 1e-13 * ref.value()
        assert np.all(ti.rms() <= 1e-6 * ref.rms_total())
        assert abs(ti.value(linear.pi) - ref.value(linear.pi)) <= 1e-12 * ref.value()   # same Q_τ


@pytest.mark.parametrize("opts", [{}, {"h_target": "diagonal"}, {"g_target": "zero"}])
def test_le_tau_vanishes_exactly_where_le_does(odtu, opts):
    """LE_τ = 0 ⇔ LE = 0 (c_target zero, same H and G targets): Q̃ and Q̃_τ over π̃ = [π, 1]
    have the same null space, for any positive envelope."""
    A = LinearityIndex(odtu, **opts)._Qt
    B = TorqueIndex(odtu, vmax=[1.0, 2.0, 0.5], amax=[3.0, 1.0, 2.0], **opts)._Qt

    def null(M):
        w, U = np.linalg.eigh(M)
        return U[:, w < 1e-12 * w.max()], w
    NA, wa = null(A)
    NB, wb = null(B)
    assert NA.shape[1] == NB.shape[1] and 0 < NA.shape[1] < A.shape[0]
    assert np.sort(wa)[NA.shape[1]] > 1e-4 * wa.max()     # a clear gap: the rank is not a tolerance artefact
    assert np.linalg.norm(B @ NA) <= 1e-12 * wb.max()
    assert np.linalg.norm(A @ NB) <= 1e-12 * wa.max()


# ---------------------------------------------------------------------- structure
def test_gravity_scales_the_g_only_part_by_s_squared():
    robot = random_chain(21, 3, prismatic_prob=0.3)
    env = {"vmax": [1.0, 2.0, 1.5], "amax": [2.0, 1.0, 3.0]}
    base = TorqueIndex(robot, engine="regressor", **env)
    p1 = base.parts()
    assert abs(p1["CG"]) > 1e-6 * base.value()          # the cross term is present in this case
    for s in (0.5, -2.0, 3.0):
        ps = TorqueIndex(robot, gravity=s * robot.gravity, engine="regressor", **env).parts()
        assert ps["G"] == pytest.approx(s * s * p1["G"], rel=1e-12)
        assert ps["CG"] == pytest.approx(s * p1["CG"], rel=1e-9)
        assert ps["H"] == pytest.approx(p1["H"], rel=1e-12) and ps["C"] == pytest.approx(p1["C"], rel=1e-12)
    assert sum(p1.values()) == pytest.approx(base.value(), rel=1e-12)


def test_parts_and_contributions_add_up_and_match_le(odtu):
    a, v = 4.0, 1.5
    ti = TorqueIndex(odtu, vmax=v, amax=a)
    c = ti.contributions()
    assert sum(float(x.sum()) for x in c.values()) == pytest.approx(ti.value(), rel=1e-12)
    assert np.all(c["H"] >= 0)
    assert ti.row_values().sum() == pytest.approx(ti.value(), rel=1e-12)
    for r in range(odtu.n):
        assert c["H"][r].sum() + c["C"][r].sum() + c["G"][r] == pytest.approx(ti.row_values()[r], rel=1e-10)
    le = LinearityIndex(odtu)
    tot = le.to_dict()["totals"]
    # with one amax, the acceleration part is (a²/3)·(LE's H share), the gravity part LE's G share
    assert ti.parts()["H"] == pytest.approx(a * a / 3 * tot["H"], rel=1e-12)
    assert ti.parts()["G"] == pytest.approx(tot["G"], rel=1e-12)
    assert ti.rms_total() == pytest.approx(math.sqrt(ti.value() / 3), rel=1e-15)


def test_gradient_and_function_match_finite_differences():
    robot = random_chain(5, 3, prismatic_prob=0.4)
    ti = TorqueIndex(robot, vmax=1.2, amax=2.0, engine="regressor")
    rng = np.random.default_rng(0)
    pi = robot.pi * (1 + 0.1 * rng.standard_normal(robot.pi.size))
    val, grad = ti.function()(pi)
    assert float(val) == pytest.approx(ti.value(pi), rel=1e-12)
    g = np.asarray(grad).reshape(-1)
    assert np.allclose(g, ti.gradient(pi), rtol=1e-12, atol=1e-12 * np.abs(g).max())
    h = 1e-6
    fd = np.array([(ti.value(pi + h * e) - ti.value(pi - h * e)) / (2 * h) for e in np.eye(pi.size)])
    assert np.allclose(g, fd, rtol=1e-6, atol=1e-7 * np.abs(g).max())
    import casadi as ca
    x = ca.SX.sym("x", pi.size)
    f = ca.Function("f", [x], [ti.expression(x)])
    assert float(f(pi)) == pytest.approx(ti.value(pi), rel=1e-12)


def test_entry_inner_cross_gram_is_the_product_average():
    """The seam: π̃ᵀ entry_inner(a, b) π̃ = ⟨f_a f_b⟩ by Gauss quadrature of the coefficients."""
    robot = random_chain(6, 2, prismatic_prob=0.5)
    ti = TorqueIndex(robot, vmax=1.0, amax=1.0, engine="regressor")
    co = ti.dynamics.coefficients
    R = GramBuilder(co, ti.region)
    a, b = co.c_entry(0, 0, 0), co.g_entry(0, robot.gravity)
    p = np.append(robot.pi, 1.0)
    x, w = np.polynomial.legendre.leggauss(24)
    pts = [0.5 * (hi - lo) * x + 0.5 * (hi + lo) for lo, hi in ti.region]
    fa = lambda q: co.value(a, q, robot.pi)
    fb = lambda q: co.value(b, q, robot.pi)
    vals = np.array([[fa(np.array([s, t])) * fb(np.array([s, t])) for t in pts[1]] for s in pts[0]])
    ma = np.array([[fa(np.array([s, t])) for t in pts[1]] for s in pts[0]])
    avg = 0.25 * w @ vals @ w
    assert p @ entry_inner(a, b, R) @ p == pytest.approx(avg, rel=1e-10)
    assert p @ entry_mean(a, R) == pytest.approx(0.25 * w @ ma @ w, rel=1e-10)
    cov = p @ entry_inner(a, b, R, centred=True) @ p
    assert cov == pytest.approx(avg - (p @ entry_mean(a, R)) * (p @ entry_mean(b, R)), rel=1e-9, abs=1e-12 * abs(avg))


# ---------------------------------------------------------------------- the envelope
def test_default_speeds_are_the_urdf_limits(odtu):
    assert np.allclose(velocity_limits(odtu), 2.0)
    ti = TorqueIndex(odtu, amax=[1, 2, 3])
    assert np.allclose(ti.vmax, 2.0) and np.allclose(ti.amax, [1, 2, 3])
    assert ti.to_dict()["envelope"]["vmax_source"] == "URDF velocity limits"


@pytest.mark.parametrize("vmax,amax,needle", [
    (None, None, "needs amax"),
    ([1, -1, 1], 1.0, "vmax must be > 0, got -1 for joint 2 (joint2, rad/s)"),
    (0.0, 1.0, "vmax must be > 0, got 0 for joint 1 (joint1, rad/s)"),
    ([1, 1, float("nan")], 1.0, "vmax must be finite, got nan for joint 3 (joint3, rad/s)"),
    (1.0, [1, 1, float("inf")], "amax must be finite, got inf for joint 3 (joint3, rad/s²)"),
    (1.0, [1, 0, 1], "amax must be > 0, got 0 for joint 2 (joint2, rad/s²)"),
    ([1, 2], 1.0, "vmax needs one number or 3 (one per joint), got 2"),
    (1.0, "1,x,2", "not a number"),
])
def test_bad_envelope_is_a_user_error_naming_the_joint(odtu, vmax, amax, needle):
    with pytest.raises(EnvelopeError, match=needle.replace("(", r"\(").replace(")", r"\)")):
        envelope(odtu, vmax, amax)


def test_missing_velocity_limit_needs_vmax():
    robot, _ = planar_3r(0)                      # continuous joints without <limit>
    with pytest.raises(EnvelopeError, match=r"joint 1 \(j1\) has no velocity limit.*vmax"):
        TorqueIndex(robot, amax=1.0)
    assert TorqueIndex(robot, vmax=1.0, amax=1.0, engine="regressor").value() > 0
    assert isinstance(EnvelopeError("x"), UserError)


def test_summary_keys_and_pairs(odtu):
    s = TorqueIndex(odtu, amax=2.0).to_dict()
    assert {"LE_tau", "rms_tau", "rms_tau_total", "envelope", "contributions", "parts"} <= set(s)
    assert len(s["rms_tau"]) == 3 and s["pairs"] == [[i + 1, j + 1] for i, j in pairs(3)]
