"""Readable text and JSON of the library's objects: short reprs, complete to_dict."""
import json
import math

import pytest

import linearity as L
from linearity.present import dumps


@pytest.fixture(scope="module")
def odtu_li(odtu):
    return odtu, L.LinearityIndex(odtu)


def test_robot_repr_is_short_and_str_is_the_info_table(odtu_li):
    robot, _ = odtu_li
    assert repr(robot) == "Robot('odtu_aselsan', 3 joints RRR)"
    text = str(robot)
    assert "joint1" in text and "inertial parameters" in text and "not physically consistent" in text
    assert robot.urdf_text and robot.urdf_text[:20] not in repr(robot)
    d = json.loads(dumps(robot.to_dict()))
    assert d["n"] == 3 and d["parameters"]["M3"] == pytest.approx(float(robot.pi[29]))


def test_index_text_names_the_largest_entries(odtu_li):
    robot, li = odtu_li
    text = str(li)
    assert text.startswith(f"odtu_aselsan: LE = {li.value():.10g}")
    contrib = li.contributions()
    assert "G2" in text.split("largest entries")[1].split("\n")[2]      # G2 is the largest
    assert contrib["G"][1] == max(v.max() for v in contrib.values())
    d = json.loads(dumps(li.to_dict()))
    assert math.isclose(sum(d["totals"].values()), li.value(), rel_tol=1e-12)
    assert repr(li).startswith("LinearityIndex('odtu_aselsan', LE=5.30")


def test_conditions_text_and_dict(odtu_li):
    _, li = odtu_li
    cond = L.linear_conditions(li, free_links=[2, 3])
    text = str(cond)
    assert "LE = 0 exactly when these 12 linear equations hold:" in text
    assert "  MX2 + 0.3 M3 = 0" in text.split("\n")
    assert json.loads(dumps(cond.to_dict()))["equations"] == cond.equations
    assert repr(cond) == "Conditions(20 free, 12 equations, linearisable)"


def test_index_augmented_form_is_public(odtu_li):
    robot, li = odtu_li
    pt = li.pi_tilde()
    assert li.Qt.shape == (31, 31)
    assert math.isclose(float(pt @ li.Qt @ pt), li.value(), rel_tol=1e-12)


def test_dynamics_and_base_parameters_text(odtu_li):
    robot, li = odtu_li
    assert repr(li.dynamics) == f"Dynamics('odtu_aselsan', engine={li.dynamics.engine!r}, n=3)"
    assert li.dynamics.to_dict()["pairs"][1] == [1, 2]
    bp = L.base_parameters(robot)
    assert repr(bp) == f"BaseParameters(rank={bp.rank} of 30)"
    assert str(bp).split("\n")[1:] == bp.text()
