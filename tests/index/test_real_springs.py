"""LE with real springs: exact where the pull is k_eff·l over the region, else a numerical
correction with an error estimate (checked against the closed form and Monte Carlo)."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from linearity._util.pin import pin
from linearity.index.le import LinearityIndex
from linearity.index.real_springs import spring_index
from linearity.model.robot import load_robot
from linearity.model.springs import Spring, spring_force
from linearity.testing.oracles import le_monte_carlo

REGION = [[-1.0, 1.0], [-1.5, 0.5], [-1.0, 1.5]]


def _robot(springs):
    r = copy.copy(load_robot("planar_3r"))
    r.springs = springs
    return r


def test_pulley_mount_stretched_everywhere_is_exact():
    s = Spring(2, [0.0, 0.3, 0.0], [0.3, 0.0, 0.0], 400.0, 0.2, None, 10.0, "pulley", 2, 1.0,
               hook=[0.0, 1.0, 0.0])
    got = spring_index(_robot([s]), region=REGION)
    want = LinearityIndex(_robot([Spring(2, [0.0, 0.3, 0.0], [0.3, 0.0, 0.0], 800.0)]), region=REGION)
    assert got.is_exact and got.value == pytest.approx(want.value(), rel=1e-12)


def test_numeric_correction_matches_closed_form_for_an_ideal_spring():
    """The RQMC correction of an ideal spring, against the closed-form difference of two exact indices."""
    from linearity.index.real_springs import _correction
    ideal = Spring(3, [0.1, 0.2, 0.0], [0.2, 0.05, 0.0], 300.0, from_link=1)
    r0, r1 = _robot([]), _robot([ideal])
    exact = LinearityIndex(r1, region=REGION).value() - LinearityIndex(r0, region=REGION).value()
    reg = np.asarray(REGION)
    est = _correction(r0, [], [ideal], reg, np.ones(3), True, 1024, 8, 0)
    se = est.std(ddof=1) / np.sqrt(len(est))
    assert abs(est.mean() - exact) <= 4 * se + 1e-9 * abs(exact)
    assert se < 0.01 * abs(exact)


def test_slack_direct_spring_against_monte_carlo():
    """A direct part with initial tension that goes slack in part of the region."""
    s = Spring(2, [0.0, 0.25, 0.0], [0.3, 0.0, 0.0], 500.0, 0.3, None, 15.0, "direct")
    robot = _robot([s])
    got = spring_index(robot, region=REGION)
    assert not got.is_exact and got.error > 0
    # independent: the H and C part by the Monte-Carlo oracle without springs, the G part by
    # plain Monte Carlo of Pinocchio's gravity plus the spring's pull on a uniform grid
    reg = np.asarray(REGION)
    w = {"G": [0.0, 0.0, 0.0]}
    hc, hc_se = le_monte_carlo(_robot([]), 20000, region=REGION, weights=w, seed=3)
    rng = np.random.default_rng(5)
    Q = rng.uniform(reg[:, 0], reg[:, 1], size=(20000, 3))
    m = robot.model
    dat = m.createData()
    G = np.array([pin.computeGeneralizedGravity(m, dat, q) + spring_force(robot, [s], q) for q in Q])
    f = ((G - G.mean(axis=0)) ** 2).sum(axis=1)
    g_mc, g_se = f.mean(), f.std(ddof=1) / np.sqrt(len(f))
    assert abs(got.value - (hc + g_mc)) <= 4 * np.hypot(hc_se, g_se) + 2 * got.error
    assert got.error < 0.01 * got.value
    d = got.to_dict()
    assert d["LE"] == got.value and d["springs_evaluation"]["numeric_springs"] == [s.label]
