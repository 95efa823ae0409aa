"""The report's LD size claims (docs/method.md §4): 9 vs 103 and 45 vs 640,306 terms, exactly."""
from __future__ import annotations

import importlib.util
from pathlib import Path
from support import STUDIES


def _study():
    path = STUDIES / "ld_term_counts.py"
    spec = importlib.util.spec_from_file_location("ld_term_counts", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_point_mass_m3_at_O3():
    r = _study().point_mass_energy(3)
    assert r["ld_form"] == 9
    assert r["expanded_collected"] == 103


def test_point_mass_m6_at_O6():
    r = _study().point_mass_energy(6)
    assert r["ld_form"] == 45
    assert r["expanded_before_collecting"] == 640306


def test_general_3r_ld_and_grouping_shorter():
    c = _study().general_3r_equations()
    assert c["none, grouping"]["total_H_all"] < c["semi, grouping"]["total_H_all"] < c["full, no grouping"]["total_H_all"]
    assert 2.5 < c["full sin²→1−cos², no grouping"]["total_H_upper"] / c["none, grouping"]["total_H_all"] < 3.5
