"""The Python API (:mod:`linearity.model.robot` and the pipelines it feeds): wrong types, shapes
and values are UserError, never another exception and never a NaN result; a robot changed after
loading is checked where it is used."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import linearity as L
from linearity._util.errors import UserError


@pytest.fixture(scope="module")
def robot():
    return L.load_robot("planar_3r")


@pytest.fixture(scope="module")
def index(robot):
    return L.LinearityIndex(robot)


def test_dynamics_q(robot):
    dyn = L.Dynamics(robot)
    for q in ("0.1,0.2,0.3", np.array([1j, 0, 0]), [1j, 0, 0], [True, 0, 0], [np.nan, 0, 0], [0, 0]):
        with pytest.raises(UserError):
            dyn.H(q)
    assert np.allclose(dyn.H([0.1, 0.2, 0.3]), dyn.H(np.array([0.1, 0.2, 0.3])))


def test_value_and_gradient_validate_like_value(index, robot):
    v, g = index.value_and_gradient(robot.pi)
    assert v == pytest.approx(index.value(robot.pi), rel=1e-12)
    for bad in (np.full(robot.pi.size, np.inf), np.full(robot.pi.size, np.nan), "abc"):
        with pytest.raises(UserError):
            index.value_and_gradient(bad)
        with pytest.raises(UserError):
            index.value(bad)


def test_with_pi_refuses_negative_mass_and_keeps_the_record(robot):
    pi = robot.pi.copy()
    pi[9] = -1.0
    with pytest.raises(UserError, match="mass of link 1 .* -1 kg"):
        robot.with_pi(pi)
    pi[9] = 1e7
    with pytest.raises(UserError, match="plausible range"):
        robot.with_pi(pi)
    same = robot.with_pi(robot.pi)
    assert same.consistency == robot.consistency


def test_simulate_inputs(robot):
    from linearity.simulation.controllers import make_controller
    c = make_controller("pd", robot, kp=[1.0] * 3, kv=[1.0] * 3)
    with pytest.raises(UserError, match="gravity"):
        L.simulate(robot, c, [0.1, 0, 0], t_final=0.1, gravity=[0, 0, np.nan])
    with pytest.raises(UserError, match="max_step"):
        L.simulate(robot, c, [0.1, 0, 0], t_final=0.1, max_step=-1)


def test_conditions_and_optimize_types(index):
    with pytest.raises(UserError, match="free link: 'x' is not an integer"):
        L.linear_conditions(index, free_links=["x"])
    with pytest.raises(UserError, match="model: missing"):
        L.optimize({})
    with pytest.raises(UserError, match="expected a design"):
        L.optimize(3)


def test_a_robot_changed_after_loading_is_rechecked():
    r = L.load_robot("planar_3r")
    r.model.inertias[2] = pin.Inertia(-5.0, np.zeros(3), np.eye(3))
    with pytest.raises(UserError, match="mass of link 2 is -5 kg"):
        L.LinearityIndex(r)
