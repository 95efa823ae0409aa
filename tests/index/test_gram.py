"""The factored exact integration (linearity.index.gram) against the dense oracle, exact
quadrature, Monte Carlo and its own identities."""
from __future__ import annotations

import itertools

import numpy as np
import pytest
from _support.chains import random_chain, random_tree
from _support.dense_oracle import dense_Qt

from linearity.dynamics.factored import factored_from_robot
from linearity.index.gram import GramBuilder, inner
from linearity.dynamics.integrate import exact_rule
from linearity.index.le import LinearityIndex, check_region
from linearity.testing.oracles import le_monte_carlo as monte_carlo
from linearity.model.springs import Spring


def _rel(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)


def _weights(rng, n):
    return {"H": rng.uniform(0, 2, (n, n)), "C": rng.uniform(0, 2, (n, n * (n + 1) // 2)),
            "G": rng.uniform(0, 2, n)}


OPTIONS = [dict(), dict(h_target="diagonal"), dict(c_target="constant"), dict(g_target="zero"),
           dict(h_target="diagonal", c_target="constant", g_target="zero")]


@pytest.mark.parametrize("seed,n,prism", [(1, 4, 0.0), (2, 4, 0.5), (3, 5, 0.3), (4, 5, 0.8)])
@pytest.mark.parametrize("opt", range(len(OPTIONS)))
def test_index_equals_dense_oracle_on_random_chains(seed, n, prism, opt):
    robot = random_chain(seed, n, prismatic_prob=prism)
    rng = np.random.default_rng(seed + 10 * opt)
    w = _weights(rng, n) if opt % 2 else None
    region = None if opt < 3 else np.column_stack([robot.lower, robot.lower + rng.uniform(0.2, 1.0, n)])
    li = LinearityIndex(robot, region=region, weights=w, engine="regressor", **OPTIONS[opt])
    Qd = dense_Qt(robot, region=region, weights=w, **OPTIONS[opt])
    assert _rel(li._Qt, Qd) <= 1e-12


def test_all_prismatic_chain_is_linear():
    """Translations only: H and G are constant and C = 0, so LE = 0 (to rounding)."""
    robot = random_chain(4, 5, prismatic_prob=1.0)
    assert set(robot.joint_types) == {"prismatic"}
    scale = np.abs(LinearityIndex(robot, engine="regressor", h_target="diagonal", g_target="zero")._Qt).max()
    assert np.abs(LinearityIndex(robot, engine="regressor")._Qt).max() <= 1e-12 * scale
    assert np.abs(dense_Qt(robot)).max() <= 1e-12 * scale


def test_index_equals_dense_oracle_on_a_6_joint_chain():
    robot = random_chain(7, 6, prismatic_prob=0.3)
    assert _rel(LinearityIndex(robot, engine="regressor")._Qt, dense_Qt(robot)) <= 1e-12


@pytest.mark.parametrize("seed,parents", [(1, [-1, 0, 1, 1, 3]), (2, [-1, -1, 0, 1, 1]),
                                          (3, [-1, 0, 0, 2, 2, 1])])
def test_index_equals_dense_oracle_on_random_trees(seed, parents):
    robot = random_tree(seed, parents)
    for opt in (dict(), dict(h_target="diagonal", c_target="constant")):
        li = LinearityIndex(robot, engine="regressor", **opt)
        assert _rel(li._Qt, dense_Qt(robot, **opt)) <= 1e-12
        c = li.contributions()
        assert sum(v.sum() for v in c.values()) == pytest.approx(li.value(), rel=1e-12)


def test_index_with_springs_equals_dense_oracle():
    robot = random_chain(11, 4, prismatic_prob=0.3)
    robot.springs = [Spring(2, [0.1, 0.05, 0.0], [0.0, 0.2, 0.1], 50.0),
                     Spring(4, [0.0, -0.1, 0.05], [0.1, 0.0, 0.0], 20.0),
                     Spring(1, [0.2, 0.0, 0.0], [0.0, 0.1, 0.0], 10.0)]
    for opt in (dict(), dict(g_target="zero")):
        li = LinearityIndex(robot, engine="regressor", **opt)
        Qd = dense_Qt(robot, **opt)
        assert np.abs(Qd[-1]).max() > 0            # the springs are really there
        assert _rel(li._Qt, Qd) <= 1e-12
        c = li.contributions()
        assert sum(v.sum() for v in c.values()) == pytest.approx(li.value(), rel=1e-12)


def test_cross_gram_equals_exact_quadrature():
    """inner(f, g) for pairs of different entries, against the exact tensor-product rule of
    integrate.exact_rule (exact for these trigonometric polynomials)."""
    robot = random_chain(5, 3, prismatic_prob=0.4)
    robot.springs = [Spring(2, [0.1, 0.0, 0.0], [0.0, 0.2, 0.0], 30.0)]
    fa = factored_from_robot(robot)
    reg = check_region(robot, None)
    rules = [exact_rule(k, lo, hi) for k, (lo, hi) in zip(fa.kinds, reg)]
    vol = np.prod(reg[:, 1] - reg[:, 0])
    rng = np.random.default_rng(0)
    pa, pb = rng.normal(size=31), rng.normal(size=31)
    pa[-1] = pb[-1] = 1.0
    g = robot.gravity
    entries = [fa.h_entry(0, 1), fa.h_entry(1, 1), fa.c_entry(0, 1, 2), fa.c_entry(2, 0, 0),
               fa.g_entry(0, g), fa.g_entry(1, g)]
    nodes = list(itertools.product(*[range(len(r[0])) for r in rules]))
    qs = [np.array([rules[d][0][i] for d, i in enumerate(idx)]) for idx in nodes]
    ws = np.array([np.prod([rules[d][1][i] for d, i in enumerate(idx)]) for idx in nodes]) / vol
    va = [np.array([fa.value(e, q, pa[:30]) for q in qs]) for e in entries]
    vb = [np.array([fa.value(e, q, pb[:30]) for q in qs]) for e in entries]
    for f, h in itertools.combinations_with_replacement(range(len(entries)), 2):
        M = inner(fa, reg, entries[f], entries[h])
        M2 = inner(fa, reg, entries[h], entries[f])
        assert np.abs(M - M2.T).max() <= 1e-13 * max(np.abs(M).max(), 1e-300)
        quad = float(ws @ (va[f] * vb[h]))
        assert pa @ M @ pb == pytest.approx(quad, rel=1e-10, abs=1e-14)


def test_12_joint_chain_agrees_with_monte_carlo():
    robot = random_chain(12, 12, prismatic_prob=0.2)
    li = LinearityIndex(robot, engine="regressor")
    mc, se = monte_carlo(robot, 1500, seed=3)
    assert abs(li.value() - mc) <= 5 * se


def test_means_are_the_region_means():
    robot = random_tree(6, [-1, 0, 1, 1])
    fa = factored_from_robot(robot)
    gb = GramBuilder(fa, check_region(robot, None))
    rng = np.random.default_rng(2)
    Q = rng.uniform(robot.lower, robot.upper, size=(1500, robot.n))
    pit = np.append(robot.pi, 1.0)
    for terms in (fa.h_entry(0, 2), fa.g_entry(3, robot.gravity), fa.c_entry(1, 0, 3)):
        vals = np.array([fa.value(terms, q, robot.pi) for q in Q[:1500]])
        mean = gb.mean(terms) @ pit
        assert abs(vals.mean() - mean) <= 5 * vals.std() / np.sqrt(len(vals)) + 1e-12


def test_index_cross_gram_of_an_entry_with_itself_is_its_contribution():
    robot = random_tree(8, [-1, 0, 1, 1])
    li = LinearityIndex(robot, engine="regressor", g_target="zero")
    pit = np.append(robot.pi, 1.0)
    c = li.contributions()
    for a in (("C", (2, 4)), ("G", (3,)), ("H", (0, 2))):
        M = li.cross_gram(a, a)
        v = float(pit @ M @ pit)
        if a[0] == "H":
            v -= float(li.means[a] @ pit) ** 2
        assert v == pytest.approx(c[a[0]][a[1]], rel=1e-11)
    M = li.cross_gram(("C", (2, 4)), ("G", (3,)))
    assert np.abs(M - li.cross_gram(("G", (3,)), ("C", (2, 4))).T).max() <= 1e-13 * np.abs(M).max()


def test_torque_index_of_a_12_joint_chain_agrees_with_monte_carlo():
    from linearity.index.torque import TorqueIndex
    from linearity.testing.oracles import torque_monte_carlo as mc_tau
    robot = random_chain(21, 12, prismatic_prob=0.2)
    ti = TorqueIndex(robot, vmax=1.0, amax=2.0, engine="regressor")
    est, se, _ = mc_tau(robot, 3000, vmax=1.0, amax=2.0, seed=4)
    assert abs(ti.value() - est) <= 5 * se
