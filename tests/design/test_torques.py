"""Static torque figures of a design (:mod:`linearity.design.torques`) against Monte Carlo:
Pinocchio's RNEA at q̇ = q̈ = 0 plus the springs' own generalized forces at 20,000 random
configurations, before and after, at every payload level.  The spring runs from the base to link
2: one from link 1 is left unused (k ≈ 0) here, since over the whole q1 range gravity on the
arm depends on the absolute angles, which a spring across joints 2–3 alone cannot follow."""
from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

from linearity.design.spec import loads_design
from linearity.model.springs import spring_force

DESIGN = """
model = "planar_3r"
name = "torques"
[[springs]]
name = "s"
from = 0
to = 2
stiffness = [0, 400]
box_to = [[-0.05, -0.05, 0.0], [0.05, 0.05, 0.12]]
at_from = [0.25, 0.0, 0.07]
start_to = [0.0, 0.0, 0.07]
mass = 0.1
[payload]
mass = [0, 1]
levels = 2
[solve]
multistart = 1
"""


def _static(robot, springs, Q):
    data = robot.model.createData()
    zero = np.zeros(robot.n)
    return np.array([pin.rnea(robot.model, data, q, zero, zero) + spring_force(robot, springs, q) for q in Q])


def test_static_torque_matches_rnea_monte_carlo():
    from linearity.design.pipeline import solve
    from linearity.design.torques import static_torques
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = solve(loads_design(DESIGN))
    assert res.spring_objects(0)[0].stiffness > 1.0     # a spring that acts: its forces are tested
    st = static_torques(res)
    pr = res.problem
    region = np.asarray(pr.index.region, float)
    Q = np.random.default_rng(29).uniform(region[:, 0], region[:, 1], (20000, pr.robot.n))
    f = np.asarray(pr.payload["direction"], float)
    assert len(st["levels"]) == 2
    for lev, lv in enumerate(st["levels"]):
        m = lv["mass"]
        before = _static(pr.robot.with_pi(res.pi_before + m * f), pr.robot.springs, Q)
        after = _static(pr.robot.with_pi(res.pi_after + m * f), list(pr.robot.springs) + res.spring_objects(lev), Q)
        for tag, tau in (("before", before), ("after", after)):
            rms = np.sqrt(np.mean(tau ** 2, axis=0))
            peak = np.max(np.abs(tau), axis=0)
            np.testing.assert_allclose(lv[f"rms_{tag}"], rms, rtol=0.02, atol=1e-3 * rms.max())
            np.testing.assert_allclose(lv[f"peak_{tag}"], peak, rtol=0.03, atol=1e-3 * peak.max())
            for j, q in enumerate(lv[f"q_peak_{tag}"]):     # each peak is the torque at its configuration
                tq = before if tag == "before" else after
                assert tq is not None
                again = _static(pr.robot.with_pi((res.pi_before if tag == "before" else res.pi_after) + m * f),
                                pr.robot.springs if tag == "before" else
                                list(pr.robot.springs) + res.spring_objects(lev), np.array([q]))[0]
                assert abs(again[j]) == pytest.approx(lv[f"peak_{tag}"][j], rel=1e-9, abs=1e-12)
        assert lv["rms_all_after"] < lv["rms_all_before"]


@pytest.mark.slow
def test_springs_designed_for_the_torque_reach_the_floor_of_their_joints():
    """UR5 with 5 kg, ideal springs across joints 2 and 3 designed with g_target = "zero"
    (tests/design/data/ur5_layout_ideal_5kg.toml): the report's floor (exact) is joint 4's RMS
    torque on joints 2 and 3, and the design's sampled RMS on them reaches it within the
    sample's error (1.2 % here: 3.45 against 3.41 N·m), never far below it."""
    from pathlib import Path

    from linearity.design.pipeline import optimize
    from linearity.present.design_text import report_text
    run = optimize(Path(__file__).parent / "data" / "ur5_layout_ideal_5kg.toml", out=None, plots=False)
    st = run.report["static_torque"]
    assert st["floor_joints"] == [2, 3]
    lv = st["levels"][0]
    floor, after, before = (np.array(lv[k]) for k in ("rms_floor", "rms_after", "rms_before"))
    assert np.allclose(floor[1:3], floor[3], rtol=1e-9) and 3.3 < floor[1] < 3.5
    assert np.all(after[1:3] >= 0.97 * floor[1:3]) and np.all(after[1:3] <= 1.03 * floor[1:3])
    assert after[2] / before[2] > 0.12            # joint 3 cannot get 90 % below: 3.45 of 24.8 N·m left
    assert "floor 0 3.41 3.41 3.41 0 0" in report_text(run.report)
