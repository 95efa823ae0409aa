"""The exact Linearity Index: closed form (eq. 2.41), Monte Carlo, direct quadrature, options."""
from __future__ import annotations

import itertools

import casadi as ca
import numpy as np
import pytest
from _support.chains import le_eq_2_41, planar_3r, random_chain
from hypothesis import given, settings
from hypothesis import strategies as st

import linearity as L
from linearity._util.errors import RegionError, UserError
from linearity._util.pin import HAVE_CPIN, pin
from linearity.dynamics.rnea import rnea_c
from linearity.index.le import LinearityIndex, Weights, parse_region
from linearity.testing.oracles import le_monte_carlo as monte_carlo

FULL3 = [[0.0, 2 * np.pi]] * 3


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_planar_3r_matches_closed_form_eq_2_41(seed):
    robot, dims = planar_3r(seed)
    li = LinearityIndex(robot.with_gravity([0, 0, -10]), region=FULL3, engine="regressor")
    expected = le_eq_2_41(**dims)
    assert li.value() == pytest.approx(expected, rel=1e-12)


@settings(max_examples=4, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 3))
def test_exact_le_agrees_with_monte_carlo_on_random_chains(seed, n):
    robot = random_chain(seed, n, prismatic_prob=0.4)
    li = LinearityIndex(robot, engine="regressor")
    mc, se = monte_carlo(robot, 6000, seed=seed)
    # the MC estimator of a variance is biased by O(1/n), far below 5 standard errors; when the
    # index is exactly 0 (one vertical revolute axis, or one prismatic joint) the exact value is
    # ⟨f²⟩ − ⟨f⟩² at rounding level: bounded by 1e-12 of the entries' squared means
    pit = np.append(robot.pi, 1.0)
    squares = sum(float(m @ pit) ** 2 for m in li.means.values())
    assert abs(li.value() - mc) <= 5 * se + 1e-9 * li.value() + 1e-12 * squares + 1e-20


def _quadrature_le(robot, region, weights, h_target, c_target, g_target, nodes=24):
    """Direct tensor Gauss-Legendre quadrature of the definition, straight from Pinocchio."""
    n = robot.n
    x, w = np.polynomial.legendre.leggauss(nodes)
    m, d = robot.model, robot.model.createData()
    pts, wts = [], []
    for lo, hi in region:
        pts.append(0.5 * (hi - lo) * x + 0.5 * (hi + lo))
        wts.append(0.5 * (hi - lo) * w)
    vals = {"H": [], "C": [], "G": []}
    W = []
    for idx in itertools.product(range(nodes), repeat=n):
        q = np.array([pts[k][i] for k, i in enumerate(idx)])
        W.append(np.prod([wts[k][i] for k, i in enumerate(idx)]))
        h = pin.crba(m, d, q)
        vals["H"].append(np.triu(h) + np.triu(h, 1).T)
        g = pin.computeGeneralizedGravity(m, d, q)
        vals["G"].append(g)
        vals["C"].append(rnea_c(m, d, q, g))
    W = np.array(W)
    V = W.sum()

    def E(arr, centred):
        arr = np.array(arr)
        mean = np.tensordot(W, arr, axes=(0, 0)) / V
        dev = arr - mean if centred else arr
        return np.tensordot(W, dev ** 2, axes=(0, 0)) / V

    eH = np.where(np.eye(n, dtype=bool), E(vals["H"], True),
                  E(vals["H"], h_target == "constant"))
    return float((weights.H * eH).sum() + (weights.C * E(vals["C"], c_target == "constant")).sum()
                 + (weights.G * E(vals["G"], g_target == "constant")).sum())


@pytest.mark.parametrize("h_target,c_target,g_target", [
    ("constant", "zero", "constant"), ("diagonal", "zero", "constant"),
    ("constant", "constant", "constant"), ("constant", "zero", "zero"), ("diagonal", "constant", "zero")])
def test_each_option_matches_direct_quadrature(h_target, c_target, g_target):
    robot = random_chain(11, 2, prismatic_prob=0.0)
    robot2 = random_chain(5, 2, prismatic_prob=1.0)
    rng = np.random.default_rng(4)
    for rob, region in ((robot, [[-1.0, 2.5], [0.3, 1.9]]), (robot2, [[-0.3, 0.5], [0.0, 0.4]])):
        n = rob.n
        wts = Weights.from_any({"H": rng.uniform(0.5, 2, (n, n)), "C": rng.uniform(0.5, 2, (n, 3)),
                                "G": rng.uniform(0.5, 2, n)}, n)
        li = LinearityIndex(rob, region=region, weights=wts, h_target=h_target, c_target=c_target,
                            g_target=g_target, engine="regressor")
        direct = _quadrature_le(rob, np.array(region), wts, h_target, c_target, g_target)
        assert li.value() == pytest.approx(direct, rel=1e-10)


def test_quadratic_form_expression_function_and_gradient():
    robot = L.load_robot("ur5")
    li = LinearityIndex(robot, engine="regressor")
    rng = np.random.default_rng(0)
    pi = robot.pi + 0.1 * rng.normal(size=robot.n_params)
    assert np.linalg.eigvalsh(li.Q).min() >= -1e-12 * np.linalg.eigvalsh(li.Q).max()
    v = pi @ li.Q @ pi + 2 * li.b @ pi + li.c
    assert li.value(pi) == pytest.approx(v, rel=1e-12)
    f = li.function()
    le, grad = f(pi)
    assert float(le) == pytest.approx(li.value(pi), rel=1e-12)
    x = ca.SX.sym("x", robot.n_params)
    fe = ca.Function("e", [x], [li.expression(x)])
    assert float(fe(pi)) == pytest.approx(li.value(pi), rel=1e-12)
    h = 1e-6
    k = 37
    e = np.zeros(robot.n_params); e[k] = h
    fd = (li.value(pi + e) - li.value(pi - e)) / (2 * h)
    assert float(np.asarray(grad).ravel()[k]) == pytest.approx(fd, rel=1e-5, abs=1e-8)


def test_contributions_add_up_and_prismatic_regions_work():
    robot = random_chain(7, 3, prismatic_prob=0.6)
    li = LinearityIndex(robot, engine="regressor")
    c = li.contributions()
    assert sum(float(v.sum()) for v in c.values()) == pytest.approx(li.value(), rel=1e-12)
    assert c["H"].shape == (3, 3) and c["C"].shape == (3, 6) and c["G"].shape == (3,)
    assert np.allclose(c["H"], c["H"].T)


def test_bad_regions_are_clear_errors():
    robot = L.load_robot("ur5")
    with pytest.raises(RegionError, match="empty or inverted"):
        LinearityIndex(robot, region=[[0, 1]] * 5 + [[1, 1]])
    with pytest.raises(RegionError, match="empty or inverted"):
        LinearityIndex(robot, region=[[0, 1]] * 5 + [[2, 1]])
    with pytest.raises(RegionError, match="6 intervals"):
        LinearityIndex(robot, region=[[0, 1]] * 5)
    with pytest.raises(RegionError, match="6 joints"):
        parse_region("0:1,0:1", robot)
    reg = parse_region("-pi/2:pi/4," * 5 + "0:2*pi", robot)
    assert reg[0, 0] == pytest.approx(-np.pi / 2) and reg[5, 1] == pytest.approx(2 * np.pi)
    with pytest.raises(UserError, match="h_target"):
        LinearityIndex(robot, h_target="sideways")
    with pytest.raises(UserError, match="shape"):
        LinearityIndex(robot, weights={"G": [1, 2]})


def test_odtu_aselsan_le_over_report_region_both_engines():
    with pytest.warns(L.PhysicalConsistencyWarning):
        robot = L.load_robot("odtu_aselsan")
    vals = []
    for eng in ("regressor", "casadi") if HAVE_CPIN else ("regressor",):
        vals.append(LinearityIndex(robot, engine=eng).value())
    assert max(vals) - min(vals) <= 1e-12 * max(vals)
    mc, se = monte_carlo(robot, 20000, seed=1)
    assert abs(vals[0] - mc) <= 5 * se


@pytest.mark.parametrize("lo,hi", [(-0.3, 0.2), (0.0, 2 * np.pi), (-5 * np.pi / 4, np.pi / 4), (1.0, 7.5)])
def test_exact_rule_integrates_degree_4_trig_polynomials_exactly(lo, hi):
    from linearity.dynamics.integrate import exact_rule
    x, w = exact_rule("revolute", lo, hi)
    rng = np.random.default_rng(0)
    a = rng.normal(size=9)
    f = lambda t: a[0] + sum(a[2 * k - 1] * np.cos(k * t) + a[2 * k] * np.sin(k * t) for k in range(1, 5))
    F = lambda t: a[0] * t + sum((a[2 * k - 1] * np.sin(k * t) - a[2 * k] * np.cos(k * t)) / k for k in range(1, 5))
    assert w @ f(x) == pytest.approx(F(hi) - F(lo), rel=1e-12, abs=1e-13)
    xp, wp = exact_rule("prismatic", lo, hi)
    assert wp @ xp ** 4 == pytest.approx((hi ** 5 - lo ** 5) / 5, rel=1e-12)


def test_baxter_le_is_the_sum_over_its_branches():
    """baxter's head and two arms hang from the fixed torso and share no moving joint: every
    entry coupling two branches vanishes, so LE is the sum of the branches' LEs."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        full = L.load_robot("baxter")
        default = list(full.locked)
        head = ["head_pan"]
        left = [j for j in full.joint_names if j.startswith("left_")]
        right = [j for j in full.joint_names if j.startswith("right_")]
        parts = [L.load_robot("baxter", lock=default + a + b) for a, b in ((left, right), (head, right), (head, left))]
    le = LinearityIndex(full, engine="regressor").value()
    branches = [LinearityIndex(p, engine="regressor").value() for p in parts]
    assert [p.n for p in parts] == [1, 7, 7]
    assert le == pytest.approx(sum(branches), rel=1e-12)
    assert branches[1] > 0 and branches[2] > 0   # the head pans about the vertical: LE = 0


def test_value_and_gradient_is_value_and_gradient():
    robot = random_chain(3, 4)
    li = LinearityIndex(robot, engine="regressor")
    pi = robot.pi * np.random.default_rng(0).uniform(0.5, 1.5, robot.n_params)
    v, g = li.value_and_gradient(pi)
    assert v == pytest.approx(li.value(pi), rel=1e-13)
    assert np.abs(g - li.gradient(pi)).max() <= 1e-13 * np.abs(g).max()
