"""Exact linearisability conditions: eq. 2.44–2.46 (planar 3R) and eq. 2.50–2.51 (ODTÜ-ASELSAN)."""
from __future__ import annotations

import numpy as np
import pytest
from _support.chains import planar_3r

import linearity as L
from linearity._util.errors import UserError
from linearity.index.conditions import constant_equations, linear_conditions
from linearity.index.le import LinearityIndex
from linearity.testing.reference import planar_3r_linear_masses


def _point_on(cond, rng, base):
    """A π satisfying A π_F = b: random non-pivot values, pivots solved."""
    pi = base.copy()
    x = rng.normal(size=len(cond.parameters))
    A, b = cond.A, cond.b
    piv = [int(np.flatnonzero(np.abs(r) > 0)[0]) for r in A]
    for r, c in enumerate(piv):
        x[c] = 0.0
    for r, c in enumerate(piv):
        x[c] = b[r] - A[r] @ x
    pi[cond.free_index] = x
    return pi


def _rows(cond):
    return dict(zip(cond.equations, range(len(cond.equations))))


@pytest.mark.parametrize("seed", [0, 1])
def test_planar_3r_conditions_are_eq_2_44_to_2_46(seed):
    robot, dims = planar_3r(seed)
    li = LinearityIndex(robot.with_gravity([0, 0, -10]), region=[[0, 2 * np.pi]] * 3, engine="regressor")
    cond = linear_conditions(li, free_links=[1, 2, 3])
    assert cond.linearisable
    names = cond.parameters
    a12, a23 = dims["a12"], dims["a23"]
    expected = {  # name -> coefficients of the row solving for it
        "MX1": {"MX1": 1, "M2": a12, "M3": a12}, "MY1": {"MY1": 1},
        "MX2": {"MX2": 1, "M3": a23}, "MY2": {"MY2": 1}, "MX3": {"MX3": 1}, "MY3": {"MY3": 1}}
    assert cond.A.shape[0] == len(expected)
    for row, rhs in zip(cond.A, cond.b):
        lead = names[int(np.flatnonzero(row)[0])]
        want = np.zeros(len(names))
        for k, v in expected[lead].items():
            want[names.index(k)] = v
        assert np.allclose(row, want, atol=1e-9) and abs(rhs) < 1e-12
    rng = np.random.default_rng(seed)
    pi = _point_on(cond, rng, robot.pi)
    scale = li.value()
    assert li.value(pi) <= 1e-12 * scale
    off = pi.copy(); off[robot.param_names.index("MY2")] += 0.01
    assert li.value(off) > 1e-8 * scale
    # the report's m2, m3 (eq. 2.46) satisfy them: m2 = m1x1a23/(a12(x2−a23)), m3 = −m1x1x2/(a12(x2−a23))
    m1, x1, x2 = dims["m"][0], dims["x"][0], 0.3 * dims["a23"]
    m2, m3 = planar_3r_linear_masses(a12, a23, m1, x1, x2)
    p = robot.pi.copy(); nm = robot.param_names
    for k, v in {"MX1": m1 * x1, "M1": m1, "MX2": m2 * x2, "M2": m2, "M3": m3, "MY1": 0, "MY2": 0,
                 "MX3": 0, "MY3": 0}.items():
        p[nm.index(k)] = v
    assert cond.satisfied(p)
    assert li.value(p) <= 1e-12 * scale


def test_odtu_aselsan_conditions_are_eq_2_50_and_equations_2_51():
    with pytest.warns(L.PhysicalConsistencyWarning):
        robot = L.load_robot("odtu_aselsan")
    li = LinearityIndex(robot, engine="regressor")
    cond = linear_conditions(li, free_links=[2, 3])
    assert cond.linearisable
    assert sorted(cond.equations) == sorted([
        "XX2 - YY2 - 0.09 M3 = 0", "XY2 = 0", "XZ2 - 0.3 MZ3 = 0", "YZ2 = 0", "MX2 + 0.3 M3 = 0",
        "MY2 = 0", "XX3 - YY3 = 0", "XY3 = 0", "XZ3 = 0", "YZ3 = 0", "MX3 = 0", "MY3 = 0"])
    eqs = constant_equations(li, cond)
    assert eqs[1] == "τ2 = (ZZ2 + ZZ3 + 0.09 M3) θ''2 + (ZZ3) θ''3"
    assert eqs[2] == "τ3 = (ZZ3) θ''2 + (ZZ3) θ''3"
    assert eqs[0].startswith("τ1 = (") and eqs[0].endswith(") θ''1")
    rng = np.random.default_rng(2)
    pi = _point_on(cond, rng, robot.pi)
    assert li.value(pi) <= 1e-12 * li.value()
    off = pi.copy(); off[robot.param_names.index("XY3")] += 1e-3
    assert li.value(off) > 0


def test_not_linearisable_reports_least_le():
    with pytest.warns(L.PhysicalConsistencyWarning):
        robot = L.load_robot("odtu_aselsan")
    li = LinearityIndex(robot, engine="regressor")
    cond = linear_conditions(li, free_params=["M3"])
    assert not cond.linearisable
    k = robot.param_names.index("M3")
    # LE is a 1-D quadratic in M3: its minimum by hand
    e = np.zeros(robot.n_params); e[k] = 1
    qa = e @ li.Q @ e
    qb = e @ (li.Q @ robot.pi + li.b)
    m3 = robot.pi[k] - qb / qa
    best = robot.pi.copy(); best[k] = m3
    assert cond.le_min == pytest.approx(li.value(best), rel=1e-9)
    assert cond.pi_best[k] == pytest.approx(m3, rel=1e-9)
    assert cond.le_min < cond.le_now


def test_bad_free_sets_are_clear_errors():
    robot = L.load_robot("ur5")
    li = LinearityIndex(robot, engine="regressor")
    with pytest.raises(UserError, match="does not exist"):
        linear_conditions(li, free_links=[9])
    with pytest.raises(UserError, match="unknown parameter"):
        linear_conditions(li, free_params=["QQ2"])
    with pytest.raises(UserError, match="no free parameters"):
        linear_conditions(li)
