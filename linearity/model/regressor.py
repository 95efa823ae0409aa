"""The joint-torque regressor ``τ = Y(q, q̇, q̈) π`` of a robot (report eq. 2.17), columns in
the report's order, from Pinocchio: at one state, and stacked over seeded random states.

Used by the model layer (:mod:`.repair`: the null space of a link's columns) and above it by
the base parameters and identification.  ``random_regressor`` samples its own states;
:func:`linearity.identification.regressor.stacked_regressor` stacks given ones.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._util.pin import pin
from . import params as P

if TYPE_CHECKING:
    from .robot import Robot


def report_regressor(robot: Robot, q, v, a, model=None, data=None) -> np.ndarray:
    """Joint-torque regressor ``Y`` (N, 10N) with columns in the report's order, so that
    ``τ = Y π`` with ``π = robot.pi`` (Pinocchio ``computeJointTorqueRegressor``; gravity
    from the model)."""
    model = robot.model if model is None else model
    data = model.createData() if data is None else data
    Y = pin.computeJointTorqueRegressor(model, data, np.asarray(q, float), np.asarray(v, float),
                                        np.asarray(a, float))
    Y = np.asarray(Y).reshape(model.nv, -1)
    perm = P.permutation_pinocchio_from_report(model.nv)  # pinocchio col i = report col perm[i]
    out = np.empty_like(Y)
    out[:, perm] = Y
    return out


def random_states(robot: Robot, n_samples: int, rng: np.random.Generator
                  ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Random ``(q, q̇, q̈)``: revolute angles uniform on a full turn, prismatic uniform within
    the limits (at most 2 m wide around their middle, to keep columns of similar size), rates
    and accelerations standard normal."""
    rev = robot.is_revolute
    lower, upper = np.where(rev, -1.0, robot.lower), np.where(rev, 1.0, robot.upper)
    mid = 0.5 * lower + 0.5 * upper
    half = np.minimum(0.5 * upper - 0.5 * lower, 1.0)
    lo = np.where(robot.is_revolute, -np.pi, mid - half)
    hi = np.where(robot.is_revolute, np.pi, mid + half)
    return [(rng.uniform(lo, hi), rng.normal(size=robot.n), rng.normal(size=robot.n))
            for _ in range(n_samples)]


def random_regressor(robot: Robot, n_samples: int, seed: int) -> np.ndarray:
    """``Y`` stacked over ``n_samples`` random states (``n_samples·N`` × 10N)."""
    rng = np.random.default_rng(seed)
    model = robot.model
    data = model.createData()
    return np.vstack([report_regressor(robot, q, v, a, model, data)
                      for q, v, a in random_states(robot, n_samples, rng)])
