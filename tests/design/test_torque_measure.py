"""Designs that minimise the torque index: ``[index] measure = "torque"`` with vmax/amax."""
from __future__ import annotations

import json

import pytest
from _support import DESIGNS

from linearity._util.errors import UserError
from linearity.cli.main import main
from linearity.design import loads_design
from linearity.design.spec import DesignSpecError, build_index
from linearity.index.torque import TorqueIndex
from linearity.model.robot import load_robot

FREE = (DESIGNS / "planar_3r_free.toml").read_text()


def _with_index(table: str) -> str:
    return FREE.replace('name = "free_links"', 'name = "free_links_torque"\n\n[index]\n' + table, 1)


def test_spec_parses_measure_and_builds_the_torque_index():
    spec = loads_design(_with_index('measure = "torque"\nvmax = 1.5\namax = [1, 2, 3]\nc_target = "constant"'))
    assert spec.measure == "torque" and spec.vmax == (1.5,) and spec.amax == (1.0, 2.0, 3.0)
    robot = load_robot("planar_3r")
    ix = build_index(spec, robot)
    assert isinstance(ix, TorqueIndex) and ix.c_target == "constant"
    assert ix.vmax.tolist() == [1.5] * 3 and ix.amax.tolist() == [1, 2, 3]
    assert build_index(loads_design(FREE), robot).__class__.__name__ == "LinearityIndex"


@pytest.mark.parametrize("table,needle", [
    ('measure = "rms"', "index.measure: must be"),
    ('vmax = 1', "index.vmax: applies only with measure"),
    ('measure = "torque"', "index.amax: missing"),
    ('measure = "torque"\namax = [1, -2, 1]', "index.amax[1]: must be positive"),
    ('measure = "torque"\namax = 1\nvmax = 0', "index.vmax: must be positive"),
    ('measure = "torque"\namax = 1\n[index.weights]\nG = [1, 1, 1]', "index.weights: does not apply"),
])
def test_bad_torque_spec_names_the_key(table, needle):
    with pytest.raises(DesignSpecError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        loads_design(_with_index(table))


def test_wrong_envelope_length_names_the_key():
    spec = loads_design(_with_index('measure = "torque"\namax = [1, 2]'))
    with pytest.raises(UserError, match=r"index.amax needs one number or 3 \(one per joint\), got 2"):
        build_index(spec, load_robot("planar_3r"))


def test_optimize_minimises_le_tau_and_reports_both(tmp_path, capsys):
    """Convex design of the planar 3R: LE_τ → 0, hence LE → 0 (the same conditions); the
    report holds both before and after; the URDF reloads to the same LE_τ."""
    path = tmp_path / "p3.toml"
    path.write_text(_with_index('measure = "torque"\namax = [5, 5, 5]'))
    rc = main(["optimize", str(path), "--out", str(tmp_path / "out"), "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    rep = json.loads(out)
    assert rep["measure"] == "torque" and rep["global_optimum"]
    assert rep["LE_tau_before"] > 100 and rep["LE_tau_after"] < 1e-9 * rep["LE_tau_before"]
    assert rep["LE_before"] > 100 and rep["LE_after"] < 1e-9 * rep["LE_before"]
    assert len(rep["rms_tau_before"]) == 3 and max(rep["rms_tau_after"]) < 1e-3
    assert rep["envelope"]["vmax"] == [3.0, 3.0, 3.0] and rep["envelope"]["amax"] == [5.0] * 3
    assert abs(rep["urdf"]["difference"]) <= 1e-9
    assert (tmp_path / "out" / "contributions.png").is_file()
    t = main(["optimize", str(path), "--out", str(tmp_path / "out2")])
    text = capsys.readouterr().out
    assert t == 0 and "LE_τ before" in text and "RMS torque missed per joint" in text and "LE before" in text
