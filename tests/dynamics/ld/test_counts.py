"""The report's LD size claims (docs/method.md §4): 9 vs 103 and 45 vs 640,306 terms, exactly."""
from __future__ import annotations

import importlib.util

from _support import STUDIES

from linearity.dynamics.ld.counts import general_3r_equations, point_mass_energy
from linearity.testing.reference import LD_TERM_COUNTS


def test_point_mass_m3_at_O3():
    r = point_mass_energy(3)
    assert (r["ld_form"], r["expanded_collected"]) == LD_TERM_COUNTS["m3_at_O3"] == (9, 103)


def test_point_mass_m6_at_O6():
    r = point_mass_energy(6)
    assert (r["ld_form"], r["expanded_before_collecting"]) == LD_TERM_COUNTS["m6_at_O6"] == (45, 640306)


def test_general_3r_ld_and_grouping_shorter():
    c = general_3r_equations()
    assert c["none, grouping"]["total_H_all"] < c["semi, grouping"]["total_H_all"] < c["full, no grouping"]["total_H_all"]
    assert 2.5 < c["full sin²→1−cos², no grouping"]["total_H_upper"] / c["none, grouping"]["total_H_all"] < 3.5


def test_study_uses_the_package_counters():
    spec = importlib.util.spec_from_file_location("ld_term_counts", STUDIES / "ld_term_counts.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.point_mass_energy is point_mass_energy and mod.general_3r_equations is general_3r_equations
    assert mod.REPORT["m6"] == LD_TERM_COUNTS["m6_at_O6"]
