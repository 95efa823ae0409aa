"""LE with symbolic kinematics: the planar 3R closed form (eq. 2.41) and an
IPOPT kinematic design that reaches the LE = 0 conditions (eq. 2.47–2.49)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from _support import STUDIES

from linearity.dynamics.ld.dh import DHJoint, DHTable
from linearity.dynamics.ld.index_symbolic import KinematicLE
from linearity.testing.reference import planar_3r_le


def closed_form(a12, a23, m1, m2, m3, x1, y1, x2, y2, x3, y3):
    """docs/method.md §5.6 (eq. 2.41 cleaned), g = 10, R = [0, 2π]³, weights 1."""
    return planar_3r_le(a12, a23, (m1, m2, m3), (x1, x2, x3), (y1, y2, y3))

def _pi(m, com, rng):
    pi = np.zeros(30)
    for j in range(3):
        pi[10 * j + 9] = m[j]
        pi[10 * j + 6:10 * j + 8] = m[j] * np.asarray(com[j][:2])
        pi[10 * j + 5] = rng.uniform(0.1, 1.0)   # ZZ (does not enter LE of a planar arm)
        pi[10 * j + 0] = rng.uniform(0.1, 1.0)
    return pi


@pytest.fixture(scope="module")
def planar_kle():
    tab = DHTable([DHJoint("revolute"), DHJoint("revolute", 0.0, 0.4), DHJoint("revolute", 0.0, 0.3)])
    return KinematicLE(tab, [(2, "a"), (3, "a")], region=[[0.0, 2 * math.pi]] * 3,
                       gravity_B0=(0.0, -10.0, 0.0))


def test_le_is_eq_2_41(planar_kle):
    rng = np.random.default_rng(0)
    for _ in range(4):
        a12, a23 = rng.uniform(0.1, 1.0, 2)
        m = rng.uniform(0.5, 3.0, 3)
        com = rng.uniform(-0.3, 0.3, (3, 2))
        got = planar_kle.value([a12, a23], _pi(m, com, rng))
        want = closed_form(a12, a23, *m, *com.ravel())
        assert abs(got - want) <= 1e-10 * want


def test_ipopt_finds_linearising_lengths(planar_kle):
    """m1 = 3, x1 = −0.2, m2 = 2, x2 = −0.1, m3 = 1, y = x3 = 0: eq. 2.47–2.49 give
    a23 = −x2 m2/m3 = 0.2, a12 = −m1 x1 x2 / (m3 (x2 − a23)) = 0.2, where LE = 0."""
    rng = np.random.default_rng(1)
    pi = _pi([3.0, 2.0, 1.0], [(-0.2, 0.0), (-0.1, 0.0), (0.0, 0.0)], rng)
    res = planar_kle.minimize([0.7, 0.6], pi, [(0.05, 1.0), (0.05, 1.0)])
    assert res["success"], res["status"]
    assert res["LE0"] > 1.0
    assert res["LE"] < 1e-9
    assert abs(res["kappa"]["A12"] - 0.2) < 1e-5 and abs(res["kappa"]["A23"] - 0.2) < 1e-5


def test_joint_design_with_masses(planar_kle):
    """Lengths and masses together, with bounds: LE drops and bounds hold."""
    rng = np.random.default_rng(2)
    pi = _pi([3.0, 2.0, 1.0], [(-0.2, 0.05), (0.1, 0.0), (0.05, 0.02)], rng)
    res = planar_kle.minimize([0.4, 0.3], pi, [(0.2, 0.6), (0.2, 0.6)], free_pi={"M2": (0.5, 5.0), "M3": (0.5, 5.0)})
    assert res["success"]
    assert res["LE"] < res["LE0"]
    assert 0.2 - 1e-8 <= res["kappa"]["A12"] <= 0.6 + 1e-8
    assert 0.5 - 1e-8 <= res["pi_free"]["M2"] <= 5.0 + 1e-8
    # IPOPT's point is a local minimum: no better point on a coarse grid around it
    best = min(planar_kle.value([a, b], pi) for a in np.linspace(0.2, 0.6, 5) for b in np.linspace(0.2, 0.6, 5))
    assert res["LE"] <= best + 1e-9


@pytest.mark.slow
def test_shipped_planar_3r_against_the_index_and_the_design_module():
    """LE(a12, a23) at the model's lengths equals linearity.index.le, and at the lengths the
    design module finds (studies/designs/planar_3r_lengths.toml) it equals the design's LE."""
    import warnings

    from linearity.design import optimize
    from linearity.dynamics.ld.dh import dh_params_from_robot, table_from_robot
    from linearity.index.le import LinearityIndex
    from linearity.model.robot import load_robot
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("planar_3r")
    tab = table_from_robot(robot)
    pi = dh_params_from_robot(robot, tab)
    kle = KinematicLE(tab, [(2, "a"), (3, "a")], region=robot.limits(), gravity_B0=tab.base_R.T @ robot.gravity)
    le_model = LinearityIndex(robot).value()
    assert abs(kle.value([0.4, 0.3], pi) - le_model) <= 1e-9 * le_model
    run = optimize(STUDIES / "designs" / "planar_3r_lengths.toml")
    lens = [r["length_after"] for r in run.report["lengths"]]
    assert kle.value(lens, pi) == pytest.approx(run.le_after, rel=1e-9)
