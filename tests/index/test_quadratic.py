"""Every public entry point of both indices refuses NaN, inf and wrong-shape inputs with a
one-line UserError (one quadratic-form core, linearity.index.quadratic)."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from linearity._util.errors import UserError
from linearity.index.le import LinearityIndex
from linearity.index.quadratic import QuadraticIndex
from linearity.index.torque import TorqueIndex
from linearity.model.robot import load_robot

NAN, INF = float("nan"), float("inf")
REGION = [[0.0, 2 * math.pi]] * 3


@pytest.fixture(scope="module")
def robot():
    return load_robot("planar_3r")


@pytest.fixture(scope="module")
def indices(robot):
    return [LinearityIndex(robot, region=REGION), TorqueIndex(robot, vmax=1.0, amax=2.0, region=REGION)]


def _bad_pis(n_params: int) -> list:
    good = np.ones(n_params)
    nan, inf = good.copy(), good.copy()
    nan[3], inf[7] = NAN, -INF
    return [nan, inf, good[:-1], np.ones((2, n_params)), [NAN] * n_params]


@pytest.mark.parametrize("which", [0, 1])
def test_every_entry_point_refuses_bad_pi(indices, which):
    ix = indices[which]
    assert isinstance(ix, QuadraticIndex)
    calls = [ix.value, ix.gradient, ix.value_and_gradient, ix.pi_tilde, ix.contributions, ix.to_dict]
    if isinstance(ix, TorqueIndex):
        calls += [ix.row_values, ix.rms, ix.rms_total, ix.parts]
    for bad in _bad_pis(ix.P):
        for call in calls:
            with pytest.raises(UserError) as e:
                call(bad)
            assert "\n" not in str(e.value), (call.__name__, str(e.value))


@pytest.mark.parametrize("which", [0, 1])
def test_good_pi_gives_the_form(indices, which):
    """The shared value, gradient, expression and function agree with πᵀQπ + 2bᵀπ + c."""
    ix = indices[which]
    pi = ix.robot.pi * 1.1
    exact = float(pi @ ix.Q @ pi + 2 * ix.b @ pi + ix.c)
    assert ix.value(pi) == pytest.approx(exact, rel=1e-12)
    v, g = ix.value_and_gradient(pi)
    assert v == pytest.approx(exact, rel=1e-12)
    assert np.allclose(g, 2 * (ix.Q @ pi + ix.b), rtol=1e-12, atol=1e-12 * np.abs(g).max())
    assert np.allclose(ix.gradient(pi), g, rtol=1e-13, atol=0)
    f = ix.function()
    le, grad = f(pi)
    assert float(le) == pytest.approx(exact, rel=1e-12)
    assert np.allclose(np.asarray(grad).ravel(), g, rtol=1e-10, atol=1e-10 * np.abs(g).max())
    x = ca.SX.sym("x", ix.P)
    ex = ca.Function("e", [x], [ix.expression(x)])
    assert float(ex(pi)) == pytest.approx(exact, rel=1e-12)
    totals = sum(float(np.sum(c)) for c in ix.contributions(pi).values())
    assert totals == pytest.approx(exact, rel=1e-9)


@pytest.mark.parametrize("bad", [[NAN, 0, 0], [0, INF, 0], [0, 0], [[0, 0, -9.81]] * 2])
@pytest.mark.parametrize("which", ["le", "torque"])
def test_constructors_refuse_bad_gravity(robot, which, bad):
    with pytest.raises(UserError) as e:
        if which == "le":
            LinearityIndex(robot, region=REGION, gravity=bad)
        else:
            TorqueIndex(robot, vmax=1.0, amax=2.0, region=REGION, gravity=bad)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("kw", [{"region": [[0, NAN]] * 3}, {"region": [[0, INF]] * 3}, {"region": [[0, 1]] * 2},
                                {"h_target": "nope"}, {"c_target": "mean"}, {"g_target": 3}])
@pytest.mark.parametrize("which", ["le", "torque"])
def test_constructors_refuse_bad_region_and_targets(robot, which, kw):
    args = {"region": REGION, **kw}
    with pytest.raises(UserError) as e:
        if which == "le":
            LinearityIndex(robot, **args)
        else:
            TorqueIndex(robot, vmax=1.0, amax=2.0, **args)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("env", [{"vmax": NAN, "amax": 1.0}, {"vmax": 1.0, "amax": INF}, {"vmax": [1.0, 2.0], "amax": 1.0},
                                 {"vmax": 1.0, "amax": [[1.0, 1.0, 1.0]] * 2}, {"vmax": 1.0}])
def test_torque_index_refuses_a_bad_envelope(robot, env):
    with pytest.raises(UserError) as e:
        TorqueIndex(robot, region=REGION, **env)
    assert "\n" not in str(e.value)


def test_le_refuses_bad_sigma_and_weights(robot):
    li = LinearityIndex(robot, region=REGION, spring_groups=[(0, 2)])
    for bad in ([NAN] * 16, [1.0] * 15, [INF] + [0.0] * 15):
        for call in (li.value, li.contributions, li.to_dict):
            with pytest.raises(UserError):
                call(None, bad)
    for w in ({"G": [NAN, 1, 1]}, {"G": [1, 1]}, {"H": np.full((3, 3), INF)}):
        with pytest.raises(UserError):
            LinearityIndex(robot, region=REGION, weights=w)
