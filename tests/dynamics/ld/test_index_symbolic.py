"""The LD engine behind the common API: build_dynamics(engine='ld') and the exact LE agree
with the default engine."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from linearity.dynamics import build_dynamics, default_engine
from linearity.model.robot import load_robot


def _robot(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_robot(name)


@pytest.mark.parametrize("name", ["odtu_aselsan", "planar_3r", "puma560", "ur5"])
def test_build_dynamics_ld_matches_default(name):
    robot = _robot(name)
    ld = build_dynamics(robot, "ld")
    ref = build_dynamics(robot, default_engine())
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = rng.uniform(-3, 3, robot.n)
        for f in ("H", "C", "G"):
            a, b = getattr(ld, f)(q), getattr(ref, f)(q)
            assert np.abs(a - b).max() <= 1e-10 * max(np.abs(b).max(), 1.0), f


@pytest.mark.parametrize("name", ["planar_3r", "odtu_aselsan"])
def test_exact_LE_from_LD_equals_default(name):
    from linearity.index.le import LinearityIndex
    robot = _robot(name)
    a = LinearityIndex(robot, engine="ld")
    b = LinearityIndex(robot, engine=default_engine())
    assert abs(a.value() - b.value()) <= 1e-9 * abs(b.value())
    assert np.allclose(a.Q, b.Q, rtol=1e-9, atol=1e-12 * np.abs(b.Q).max())
    pi = robot.pi * np.random.default_rng(1).uniform(0.5, 1.5, robot.n_params)
    assert abs(a.value(pi) - b.value(pi)) <= 1e-9 * abs(b.value(pi))


def test_exact_LE_with_springs_from_LD():
    """A zero-free-length spring: LE (with its b and c) from the LD engine equals the default's."""
    from linearity.index.le import LinearityIndex
    from linearity.model.springs import Spring
    robot = _robot("planar_3r")
    robot.springs = [Spring(2, [0.01, 0.02, 0.0], [0.1, 0.03, 0.0], 100.0, 0.0)]
    a = LinearityIndex(robot, engine="ld")
    b = LinearityIndex(robot, engine=default_engine())
    assert abs(a.value() - b.value()) <= 1e-9 * abs(b.value())
    assert np.allclose(a.b, b.b, rtol=1e-9, atol=1e-12 * max(np.abs(b.b).max(), 1.0))
    assert abs(a.c - b.c) <= 1e-9 * abs(b.c)
