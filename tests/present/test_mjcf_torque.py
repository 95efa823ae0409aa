"""The static torque left on the joints from MuJoCo (linearity.present.export.mjcf_torque):
without springs it is Pinocchio's RNEA gravity, with an ideal spring tendon gravity + the
toolkit's spring_force (∂U/∂q), configuration for configuration; the RMS per robot over the same
scrambled Sobol samples.  Skips without mujoco."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from linearity._util.errors import UserError
from linearity._util.pin import pin
from linearity.model.payload import with_payload
from linearity.model.robot import load_robot
from linearity.model.springs import Spring, spring_force
from linearity.present.export.mjcf_torque import (
    mujoco_static_torques,
    mujoco_torque_rms,
    reduction_pct,
    sobol_configurations,
)

pytest.importorskip("mujoco", reason="mujoco not installed (pip install -e '.[mujoco]')")

REGION = [[-np.pi, np.pi], [-np.pi, 0.0], [-2.0, 2.0], [-np.pi, np.pi], [-np.pi, np.pi], [-np.pi, np.pi]]


def _rnea_gravity(robot, q: np.ndarray) -> np.ndarray:
    data = robot.model.createData()
    z = np.zeros(robot.n)
    return np.array([pin.rnea(robot.model, data, qi, z, z) for qi in q])


def test_sobol_samples_cover_the_region_and_repeat_with_the_seed():
    q = sobol_configurations(REGION, 512, seed=3)
    reg = np.asarray(REGION)
    assert q.shape == (512, 6)
    assert np.all(q >= reg[:, 0]) and np.all(q <= reg[:, 1])
    assert np.allclose(q.mean(axis=0), reg.mean(axis=1), atol=0.05 * (reg[:, 1] - reg[:, 0]).max())
    np.testing.assert_array_equal(q, sobol_configurations(REGION, 512, seed=3))
    assert not np.allclose(q, sobol_configurations(REGION, 512, seed=4))
    assert sobol_configurations(REGION, 300).shape == (300, 6)
    with pytest.raises(UserError, match="region"):
        sobol_configurations([[1.0, 0.0]] * 6)


def test_without_springs_the_rms_is_pinocchio_rnea_gravity_rms():
    ur5 = load_robot("ur5")
    robots = [with_payload(ur5, m, 6, (0.0, 0.0, 0.0)) for m in (0.0, 2.5, 5.0)]
    out = mujoco_torque_rms(robots, REGION, samples=256, seed=1)
    q = sobol_configurations(REGION, 256, seed=1)
    assert out["samples"] == 256 and len(out["rms"]) == 3
    for r, rms, peak in zip(robots, out["rms"], out["peak"]):
        g = _rnea_gravity(r, q)
        np.testing.assert_allclose(rms, np.sqrt(np.mean(g ** 2, axis=0)), rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(peak, np.abs(g).max(axis=0), rtol=1e-6, atol=1e-9)
    assert out["rms"][2][1] > out["rms"][0][1] + 1.0       # the payload loads joint 2


def test_an_ideal_spring_tendon_gives_gravity_plus_spring_force():
    """A zero-free-length spring 1→3 (across joints 2 and 3): MuJoCo's torque at rest is
    Pinocchio's gravity + spring_force at every sample, and the spring changes it."""
    ur5 = copy.copy(load_robot("ur5"))
    ur5.springs = [Spring(3, [0.0, -0.078, 0.14], [0.0, -0.087, 0.3], 600.0, from_link=1)]
    q = sobol_configurations(REGION, 64, seed=2)
    tau = mujoco_static_torques(ur5, q)
    data = ur5.model.createData()
    expect = np.array([pin.computeGeneralizedGravity(ur5.model, data, qi) + spring_force(ur5, None, qi) for qi in q])
    np.testing.assert_allclose(tau, expect, rtol=1e-9, atol=1e-8)
    bare = _rnea_gravity(ur5, q)
    assert np.abs(tau - bare)[:, 1:3].max() > 10.0         # 600 N/m over ~0.1 m levers: tens of N·m
    # the RMS of the sprung arm through the levels' entry point is the same numbers
    rms = mujoco_torque_rms([ur5], REGION, samples=64, seed=2)["rms"][0]
    np.testing.assert_allclose(rms, np.sqrt(np.mean(expect ** 2, axis=0)), rtol=1e-9, atol=1e-9)


def test_reduction_pct_per_joint():
    assert reduction_pct([10.0, 0.0, 4.0], [1.0, 0.0, 5.0]) == pytest.approx([90.0, 0.0, -25.0])
