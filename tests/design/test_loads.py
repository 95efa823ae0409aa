"""``[constraints] max_joint_load`` as a constraint of the design (linearity.design.loads): the
design keeps it by an independent, denser check, its LE cost is reported, a limit that cannot
be met is a clear error, and a violated limit is a violation of the verdict."""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from linearity._util.errors import InfeasibleDesignError
from linearity.design.parts import joint_loads
from linearity.design.pipeline import optimize
from linearity.design.spec import loads_design

DESIGN = """model = "planar_3r"
name = "loads"
[region]
lower = [-1.0, -1.0, -1.0]
upper = [1.0, 1.0, 1.0]
[[springs]]
name = "shoulder"
from = 0
to = 1
stiffness = [{lo}, 3000]
at_from = [0.0, 0.0, 0.2]
at_to = [0.2, 0.0, 0.0]
[[springs]]
name = "elbow"
from = 1
to = 2
stiffness = [0, 3000]
at_from = [0.2, 0.05, 0.0]
box_to = [[0.05, -0.05, -0.05], [0.2, 0.05, 0.05]]
"""


def _run(limit=None, lo=0):
    text = DESIGN.format(lo=lo) + ("" if limit is None else f"\n[constraints]\nmax_joint_load = {limit}\n")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return optimize(loads_design(text), plots=False)


@pytest.fixture(scope="module")
def free():
    return _run()


@pytest.fixture(scope="module")
def limited():
    return _run(150)


def test_tight_limit_is_met_over_a_denser_independent_sample(free, limited):
    res = limited.result
    region = np.asarray(res.problem.index.region, float)
    before = joint_loads(res.problem.robot, res.spring_objects(0), region, samples=4096)
    assert joint_loads(free.result.problem.robot, free.result.spring_objects(0), region)[0]["max_force"] > 200
    assert before[0]["max_force"] <= 150 * (1 + 1e-6)                # 16x the report's 256 samples
    assert before[0]["max_force"] >= 150 * (1 - 2e-3)                 # and it binds (the rows' margin)
    rep = limited.report
    assert rep["limits_check"]["all_hold"] and not any("max_joint_load" in w for w in rep["warnings"])
    assert any(c.kind == "joint_load" for c in res.problem.constraints)


def test_the_LE_cost_is_reported(free, limited):
    jl = limited.report["joint_load_limit"]
    assert jl["active"] and jl["limit"] == 150
    assert jl["LE_with_limit"] == pytest.approx(limited.le_after, rel=1e-12)
    assert jl["LE_without_limit"] == pytest.approx(free.le_after, rel=1e-6)   # convex in k: the same optimum
    assert jl["cost"] == pytest.approx(limited.le_after - free.le_after, rel=1e-6) and jl["cost"] > 0
    assert {j["joint"] for j in jl["largest"]} == {1, 2}
    from linearity.present.design_text import report_text
    text = report_text(limited.report)
    assert "max_joint_load 150 N (a constraint" in text and f"{jl['cost_pct']:+.4g} %" in text
    assert "joint_load_limit" not in free.report


def test_a_limit_that_cannot_be_met_is_a_clear_error():
    with pytest.raises(InfeasibleDesignError,
                       match=r"joint 1 \(joint1\) spring load.*raise constraints.max_joint_load"):
        _run(50, lo=1000)


def test_fixed_rates_and_points_above_the_limit_fail_before_the_solve():
    text = DESIGN.format(lo=1000).replace("stiffness = [1000, 3000]", "stiffness = [1000, 1000]")
    with pytest.raises(InfeasibleDesignError, match=r"joint 1 \(joint1\) carries up to 3[78]\d N from the "
                                                     r"springs .*with their fixed rates and points") as e:
        optimize(loads_design(text + "\n[constraints]\nmax_joint_load = 100\n"), plots=False)
    assert float(str(e.value).split("carries up to ")[1].split(" N")[0]) <= 1000 * 0.38382   # k · l_max


def test_a_violated_limit_is_a_violation_of_the_verdict(limited):
    from linearity.design.geometry import limits_verdict
    res = limited.result
    pr = res.problem
    spec = pr.spec
    try:
        pr.spec = dataclasses.replace(spec, max_joint_load=100.0)
        for key in [k for k in res.__dict__ if k.startswith("_joint_load_maxima")]:
            del res.__dict__[key]
        v = limits_verdict(res)
    finally:
        pr.spec = spec
        for key in [k for k in res.__dict__ if k.startswith("_joint_load_maxima")]:
            del res.__dict__[key]
    assert not v["all_hold"] and v["verdict"].startswith("NOT buildable")
    bad = [x for x in v["violations"] if x["limit"] == "max_joint_load"]
    assert len(bad) == 1 and bad[0]["spring"] == "shoulder" and "joint 1" in bad[0]["what"]
    assert bad[0]["value"] == pytest.approx(150, rel=2e-3) and bad[0]["required"] == 100
