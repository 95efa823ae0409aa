"""DH tables from models: the report's ODTÜ-ASELSAN table, text and JSON of a table."""
from __future__ import annotations

import json

import pytest

from linearity.dynamics.ld.dh import DHJoint, DHTable, table_from_robot
from linearity.present import dumps
from linearity.testing import reference as ref


@pytest.fixture(scope="module")
def odtu_table(odtu):
    return table_from_robot(odtu)


def test_odtu_table_is_the_reports(odtu_table):
    assert odtu_table.kinds == ["revolute"] * 3
    for joint, (alpha, a, S) in zip(odtu_table.joints, ref.ODTU_DH, strict=True):
        assert (float(joint.alpha), float(joint.a), float(joint.S), float(joint.theta)) == pytest.approx(
            (alpha, a, S, 0.0), abs=1e-12)


def test_table_text_and_json(odtu_table):
    assert repr(odtu_table) == "DHTable('odtu_aselsan', 3 joints RRR)"
    lines = str(odtu_table).split("\n")
    assert lines[0] == "modified DH table of odtu_aselsan:" and len(lines) == 3 + 3
    assert lines[4].split()[:5] == ["2", "revolute", "-1.5708", "0", "0.0815"]
    d = json.loads(dumps(odtu_table.to_dict()))
    assert d["joints"][2]["a"] == pytest.approx(ref.ODTU_A23) and d["base_R"][0] == [1.0, 0.0, 0.0]


def test_symbolic_table_json_names_the_symbols():
    tab = DHTable([DHJoint("revolute"), DHJoint("revolute", 0.0, "sym")], name="two")
    d = json.loads(dumps(tab.to_dict()))
    assert isinstance(d["joints"][1]["a"], str) and "sym" not in str(tab).split("\n")[0]
