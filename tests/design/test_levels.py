"""Per payload level: the adjusted springs' settings and each level's spec sheet
(linearity.design.levels), against brute force — spring lengths sampled densely over the region
at the level's own attachment points, forces k·l from them."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from linearity.design import loads_design, optimize
from linearity.model.springs import Spring, spring_lengths

from _support.designs import ADJUSTABLE


@pytest.fixture(scope="module")
def run():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return optimize(loads_design(ADJUSTABLE))


def _sampled_lengths(robot, s: dict, region: np.ndarray, count: int = 4000) -> np.ndarray:
    """Spring lengths (m) at random configurations and at every corner of the region."""
    Q = np.random.default_rng(11).uniform(region[:, 0], region[:, 1], (count, robot.n))
    corners = np.array(np.meshgrid(*region)).reshape(robot.n, -1).T
    sp = Spring(s["to"], s["point_from"], s["point_to"], 1.0, from_link=s["from"])
    return np.array([spring_lengths(robot, [sp], q)[0] for q in np.vstack([Q, corners])])


def test_adjusted_values_are_each_levels_springs(run):
    res, pl = run.result, run.report["payload"]
    for lev, lv in enumerate(pl["levels"]):
        objs = res.spring_objects(lev)
        got = {v["spring"]: v for v in lv["adjusted_values"]}
        assert set(got) == {"s01", "s13"}
        assert got["s01"]["adjust"] == "stiffness" and got["s01"]["unit"] == "N/m"
        assert got["s01"]["value"] == pytest.approx(objs[0].stiffness, rel=1e-12)
        assert got["s13"]["frame"] == "B_1"
        np.testing.assert_allclose(got["s13"]["value"], objs[1].point_prev, rtol=0, atol=1e-12)
    ks = [lv["adjusted_values"][0]["value"] for lv in pl["levels"]]
    assert len({round(k, 6) for k in ks}) == 3          # the stiffness is re-set per level


def test_level_sheets_against_sampled_lengths_and_forces(run):
    """Every level's sheet: rate = the level's k; the shortest and longest lengths bracket the
    sampled ones and are close to them; force = k·l_max ≥ every sampled force; travel."""
    res, pl = run.result, run.report["payload"]
    robot, region = res.problem.robot, np.asarray(res.problem.index.region, float)
    assert run.report["spring_spec_sheets"] == pl["levels"][0]["spring_spec_sheets"]
    for lev, lv in enumerate(pl["levels"]):
        sheets = lv["spring_spec_sheets"]
        for sheet, s, obj in zip(sheets, res.springs(lev), res.spring_objects(lev)):
            np.testing.assert_allclose(sheet["point_from"], obj.point_prev, atol=1e-12)
            assert sheet["rate"] == pytest.approx(obj.stiffness, rel=1e-12)
            ls = _sampled_lengths(robot, s, region)
            assert sheet["length_min"] <= ls.min() + 1e-9
            assert sheet["length_max"] >= ls.max() - 1e-9
            assert ls.min() - sheet["length_min"] < 5e-3 and sheet["length_max"] - ls.max() < 5e-3
            assert sheet["force_max"] == pytest.approx(sheet["rate"] * sheet["length_max"], rel=1e-12)
            assert sheet["force_max"] >= sheet["rate"] * ls.max() * (1 - 1e-12)
            assert sheet["travel"] == pytest.approx(sheet["length_max"] - sheet["length_min"], abs=1e-15)
            # the shortest length is reached where the sheet says
            at = Spring(s["to"], s["point_from"], s["point_to"], 1.0, from_link=s["from"])
            assert spring_lengths(robot, [at], np.asarray(sheet["q_at_length_min"]))[0] == pytest.approx(
                sheet["length_min"], abs=1e-12)


def test_envelope_is_the_extreme_over_the_levels(run):
    pl = run.report["payload"]
    env = {e["name"]: e for e in pl["spec_envelope"]}
    for s_idx, name in enumerate(("s01", "s13")):
        sheets = [lv["spring_spec_sheets"][s_idx] for lv in pl["levels"]]
        e = env[name]
        assert e["rate"] == pytest.approx([min(s["rate"] for s in sheets), max(s["rate"] for s in sheets)])
        assert e["force_max"] == pytest.approx(max(s["force_max"] for s in sheets))
        assert e["length_min"] == pytest.approx(min(s["length_min"] for s in sheets))
        assert e["length_max"] == pytest.approx(max(s["length_max"] for s in sheets))
        k = int(np.argmax([s["force_max"] for s in sheets]))
        assert e["force_max_level"] == k + 1
    assert "rate" in env["s01"]["varies"] and "force_max" in env["s01"]["varies"]
    assert "length_min" not in env["s01"]["varies"]        # fixed points: the same lengths


def test_fixed_design_has_no_level_sheets():
    text = ADJUSTABLE.replace('adjust = "stiffness"\n', "").replace('adjust = "from"\n', "")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rep = optimize(loads_design(text)).report
    assert "spec_envelope" not in rep["payload"]
    assert all(lv["adjusted_values"] == [] and "spring_spec_sheets" not in lv for lv in rep["payload"]["levels"])


def test_level_sheets_are_computed_once(run, monkeypatch):
    """report_dict (and str(result)) again: the level sheets come from the result's cache."""
    import linearity.design.geometry as G
    from linearity.design.report import report_dict
    monkeypatch.setattr(G, "spring_check", lambda *a, **k: pytest.fail("searched again"))
    import linearity.model.springs as S
    monkeypatch.setattr(S, "length_min", lambda *a, **k: pytest.fail("searched again"))
    again = report_dict(run.result)["payload"]
    assert again["spec_envelope"] == run.report["payload"]["spec_envelope"]
