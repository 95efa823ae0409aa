"""The fully linear ODTÜ-ASELSAN design of eq. 2.50: consistent, LE = 0, and the constant
equations of eq. 2.51."""
from __future__ import annotations

import importlib.util
import warnings

import numpy as np
import pytest
from _support import STUDIES

from linearity._util.errors import UserError
from linearity._util.pin import pin
from linearity.model.params import consistency_problems
from linearity.model.robot import load_robot
from linearity.testing import reference as ref


def _study_helper():
    """``studies/_fully_linear.py`` (a study helper, not part of the library)."""
    spec = importlib.util.spec_from_file_location("_fully_linear", STUDIES / "_fully_linear.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


_FL = _study_helper()
fully_linear_design, odtu_link_length = _FL.fully_linear_design, _FL.odtu_link_length


@pytest.fixture(scope="module")
def linear(odtu):
    return fully_linear_design(odtu)


def test_fully_linear_design_is_consistent_and_heavy(odtu, linear):
    p = linear.pi.reshape(3, 10)
    assert not consistency_problems(p[1]) and not consistency_problems(p[2])
    assert p[1, 9] == pytest.approx(ref.ODTU_A23 * 3.296 / 0.040105, rel=1e-12)      # ≈ 24.66 kg
    assert p[1, 9] == pytest.approx(24.655, abs=1e-3)
    assert p[1, 9] == pytest.approx(ref.ODTU_FULLY_LINEAR_M2, abs=0.005)   # as printed
    assert np.allclose(p[0], odtu.pi[:10])


def test_fully_linear_design_has_constant_eq_2_51_dynamics(linear):
    """Eq. 2.51: τ2 = (m3 a23² + ZZ2 + ZZ3) θ̈2 + ZZ3 θ̈3, τ3 = ZZ3 (θ̈2 + θ̈3), τ1 = const·θ̈1,
    with no velocity or gravity terms, at any configuration."""
    p = linear.pi.reshape(3, 10)
    zz2, zz3, m3 = p[1, 5], p[2, 5], p[2, 9]
    model, data = linear.model, linear.model.createData()
    rng = np.random.default_rng(0)
    H0 = None
    for _ in range(6):
        q = rng.uniform(-3, 3, 3)
        v = rng.normal(0, 2, 3)
        H = pin.crba(model, data, q)
        H = np.triu(H) + np.triu(H, 1).T
        H0 = H if H0 is None else H0
        assert np.allclose(H, H0, atol=1e-12)
        assert np.allclose(pin.rnea(model, data, q, v, np.zeros(3)), 0, atol=1e-12)   # C q̇² + G = 0
    assert H0[1, 1] == pytest.approx(m3 * ref.ODTU_A23 ** 2 + zz2 + zz3, rel=1e-12)
    assert H0[1, 2] == pytest.approx(zz3, rel=1e-12) and H0[2, 2] == pytest.approx(zz3, rel=1e-12)
    assert np.allclose(H0[0, 1:], 0, atol=1e-12)


def test_fully_linear_design_has_zero_le(linear, odtu):
    from linearity.index.le import LinearityIndex
    assert abs(LinearityIndex(linear).value(linear.pi)) < 1e-9 * LinearityIndex(odtu).value(odtu.pi)


def test_conditions_of_the_index_hold_on_the_design(linear, odtu):
    """The design satisfies the exact conditions that linear_conditions derives for links 2, 3."""
    from linearity.index.conditions import linear_conditions
    from linearity.index.le import LinearityIndex
    cond = linear_conditions(LinearityIndex(odtu), free_links=[2, 3])
    assert cond.linearisable and cond.satisfied(linear.pi)
    assert not cond.satisfied(odtu.pi)


def test_other_kinematics_are_refused():
    assert odtu_link_length(load_robot("odtu_aselsan").with_gravity([0, 0, -9.81])) == pytest.approx(ref.ODTU_A23)
    for name in ("planar_3r", "puma560"):
        with pytest.raises(UserError, match="eq. 2.50"):
            fully_linear_design(load_robot(name))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tilted = load_robot("odtu_aselsan", gravity=[0, 9.81, 0])
    with pytest.raises(UserError, match="gravity along axis 1"):
        fully_linear_design(tilted)
