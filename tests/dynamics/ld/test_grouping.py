"""Gautier-Khalil grouping (eq. 2.18–2.19): literal formulas and equality of the grouped equations."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
import symengine as se

from linearity.dynamics.ld.chain import general_chain
from linearity.dynamics.ld.dh import dh_params_from_robot, table_from_robot
from linearity.dynamics.ld.engine import LDDynamics, equations_functions
from linearity.dynamics.ld.grouping import group, grouped_chain, grouped_set
from linearity.dynamics.ld.lagrange import derive
from linearity.model.robot import load_robot


def test_eq_2_18_general_RR():
    ch = general_chain("RR")
    _, params = group(ch)
    d = {p.name: p.expr for p in params}
    S, a, c, s = (se.Symbol(x) for x in ("S22", "A12", "C_AL12", "S_AL12"))
    XX1, XY1, XZ1, YY1, YZ1, ZZ1, MX1, MY1, MZ1, M1 = ch.pi[:10]
    XX2, XY2, XZ2, YY2, YZ2, ZZ2, MX2, MY2, MZ2, M2 = ch.pi[10:]
    XXR1_218 = XX1 + YY2 + 2 * S * MZ2 + S ** 2 * M2
    YYR1_218 = YY1 + c ** 2 * YY2 + 2 * S * c ** 2 * MZ2 + (a ** 2 + S ** 2 * c ** 2) * M2
    expect = {
        "XXR1": XXR1_218 - YYR1_218,   # then link 1's own reduction XXR1 − YYR1
        "XYR1": XY1 + a * s * MZ2 + a * S * s * M2,
        "XZR1": XZ1 - a * c * MZ2 - a * S * c * M2,
        "YZR1": YZ1 + c * s * YY2 + 2 * S * c * s * MZ2 + S ** 2 * c * s * M2,
        "ZZR1": ZZ1 + s ** 2 * YY2 + 2 * S * s ** 2 * MZ2 + (a ** 2 + S ** 2 * s ** 2) * M2,
        "MXR1": MX1 + a * M2,
        "MYR1": MY1 - s * MZ2 - S * s * M2,
        "XXR2": XX2 - YY2,
    }
    for k, v in expect.items():
        diff = se.expand((d[k] - v).subs({c ** 2: 1 - s ** 2}))
        assert diff == 0, k
    assert "YY2" not in d and "MZ2" not in d and "M2" not in d and "MR1" not in d


def _grouped_values(params, pi_dh, n):
    from linearity.model.params import param_names
    env = {se.Symbol(nm): v for nm, v in zip(param_names(n), pi_dh)}
    return {p.name: float(p.expr.xreplace(env)) for p in params}


@pytest.mark.parametrize("name", ["planar_3r", "odtu_aselsan", "puma560"])
def test_grouped_equations_equal_ungrouped(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(name)
    dyn = LDDynamics(robot)
    tab = table_from_robot(robot)
    ch, params = grouped_chain(tab)
    eq = derive(ch, "semi")
    Hf, Cf, Gf = equations_functions(eq, None, tab.base_R)
    vals = _grouped_values(params, dh_params_from_robot(robot, tab), robot.n)
    pig = np.array([vals[str(s)] if s != 0 else 0.0 for s in ch.pi])
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = rng.uniform(-3, 3, robot.n)
        assert np.allclose(np.array(Hf(q, pig)), dyn.H(q), rtol=1e-11, atol=1e-12)
        assert np.allclose(np.array(Cf(q, pig)), dyn.C(q), rtol=1e-11, atol=1e-12)
        assert np.allclose(np.array(Gf(q, pig, robot.gravity)).ravel(), dyn.G(q), rtol=1e-11, atol=1e-12)
    # grouping shortens the equations
    assert eq.term_count() < dyn.equations.term_count()


def test_planar_3r_grouped_set():
    """Planar 3R with in-plane gravity: the classical 9 parameters ZZR_j, MXR_j, MY_j (MY_j unchanged: α = 0, S = 0)."""
    robot = load_robot("planar_3r")
    gs = [p for p in grouped_set(table_from_robot(robot)) if p.appears]
    assert sorted(p.name for p in gs) == sorted(
        ["ZZR1", "MXR1", "MY1", "ZZR2", "MXR2", "MY2", "ZZ3", "MX3", "MY3"])
