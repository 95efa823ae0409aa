"""studies/planar_3r_kinematic_design.py and studies/ur5_kinematic_design.py (``[[lengths]]``)."""
from __future__ import annotations

import importlib.util
import json
import sys

import pytest
from _support import ROOT


def _study(name: str):
    sys.path.insert(0, str(ROOT / "studies"))
    spec = importlib.util.spec_from_file_location(name, ROOT / "studies" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_planar_3r_study_reproduces_the_ld_figures(capsys):
    assert _study("planar_3r_kinematic_design").main(["--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    one, prev = d["lengths_only"], d["previous_LD"]["lengths_only"]
    assert one["LE"] == pytest.approx(prev["LE"], rel=1e-5)
    assert (one["A12"], one["A23"]) == pytest.approx((prev["A12"], prev["A23"]), abs=1e-6)
    assert d["lengths_and_first_moments"]["LE"] < 1e-10
    assert max(abs(v) for v in d["eq_2_47_49_residuals"].values()) < 1e-9


@pytest.mark.slow
def test_ur5_study_lengths_against_fixed_lengths(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["ur5_kinematic_design.py", "--json"])
    assert _study("ur5_kinematic_design").main() == 0
    d = json.loads(capsys.readouterr().out)
    for name in ("counterweights", "springs"):
        x = d["designs"][name]
        fixed, free, same = x["fixed_lengths"], x["lengths"], x["lengths_same_reach"]
        assert free["LE_check"] == pytest.approx(free["LE_after"], rel=1e-9)
        # s = 0 (the fixed-length design) is feasible for the lengths problem: its best start
        # must not be worse
        assert free["LE_after"] <= fixed["LE_after"] * (1 + 1e-9)
        assert 0.819 - 1e-9 <= free["total_length"]["after"] <= 0.849 + 1e-9
        assert same["total_length"]["after"] == pytest.approx(same["total_length"]["before"], abs=1e-9)
        assert all(abs(r["offset"]) <= 0.08 + 1e-12 for r in free["lengths"])
