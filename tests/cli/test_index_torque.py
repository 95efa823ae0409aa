"""``linearity index MODEL --torque``: the table, the JSON keys, the heatmap, and one-line
errors with exit status 2."""
from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from _support.chains import planar_3r

from linearity.cli.main import main
from linearity.index.torque import TorqueIndex
from linearity.model.robot import load_robot


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_torque_json_keys_match_the_library(capsys, tmp_path):
    png = tmp_path / "tau.png"
    rc, out, err = run(capsys, "index", "odtu_aselsan", "--torque", "--amax", "5", "--vmax", "1,2,1.5",
                       "--json", "--plot", str(png))
    assert rc == 0, err
    d = json.loads(out)
    assert {"LE_tau", "rms_tau", "rms_tau_total", "envelope", "contributions"} <= set(d)
    assert set(d["contributions"]) == {"H", "C", "G"}
    assert d["envelope"]["vmax"] == [1.0, 2.0, 1.5] and d["envelope"]["amax"] == [5.0] * 3
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ti = TorqueIndex(load_robot("odtu_aselsan"), vmax=[1, 2, 1.5], amax=5)
    assert d["LE_tau"] == pytest.approx(ti.value(), rel=1e-12)
    assert np.allclose(d["rms_tau"], ti.rms(), rtol=1e-12)
    assert d["rms_tau_total"] == pytest.approx(np.sqrt(ti.value() / 3), rel=1e-12)
    assert png.stat().st_size > 1000


def test_torque_table_names_joints_and_units(capsys):
    rc, out, err = run(capsys, "index", "odtu_aselsan", "--torque", "--amax", "2", "--c-target", "constant")
    assert rc == 0, err
    assert "LE_τ =" in out and "N²·m²" in out and "RMS missed" in out and "joint2" in out
    assert "2 rad/s" in out and "2 rad/s²" in out and "τ_lin = H̄ q̈ + C̄ q̇² + Ḡ" in out
    assert "acceleration H" in out and "largest entries" in out


def test_missing_velocity_limit_and_vmax(capsys, tmp_path):
    robot, _ = planar_3r(1)                      # continuous joints without <limit>
    path = tmp_path / "p3r.urdf"
    path.write_text(robot.urdf_text)
    rc, out, err = run(capsys, "index", str(path), "--torque", "--amax", "1")
    assert rc == 2 and "no velocity limit" in err.strip().splitlines()[-1] and "--vmax" in err
    rc, out, err = run(capsys, "index", str(path), "--torque", "--amax", "1", "--vmax", "2", "--json")
    assert rc == 0, err
    assert json.loads(out)["LE_tau"] > 0 and json.loads(out)["envelope"]["vmax_source"] == "given"


@pytest.mark.parametrize("argv,needle", [
    (["--torque"], "needs --amax"),
    (["--torque", "--amax", "-1"], "--amax must be > 0, got -1 for joint 1 (joint1, rad/s²)"),
    (["--torque", "--amax", "1", "--vmax", "1,0,1"], "--vmax must be > 0, got 0 for joint 2 (joint2, rad/s)"),
    (["--torque", "--amax", "1", "--vmax", "1,1,nan"], "--vmax of joint 3 (joint3)"),
    (["--torque", "--amax", "1,1,1e999"], "--amax of joint 3 (joint3)"),
    (["--torque", "--amax", "1", "--vmax", "inf"], "--vmax"),
    (["--torque", "--amax", "1,2"], "--amax needs one number or 3 (one per joint), got 2"),
    (["--vmax", "1"], "--vmax applies only to the torque index"),
    (["--amax", "1"], "--amax applies only to the torque index"),
    (["--torque", "--amax", "1", "--weights", "w.json"], "--weights does not apply with --torque"),
])
def test_bad_torque_input_is_one_line_and_status_2(capsys, argv, needle):
    rc, out, err = run(capsys, "index", "odtu_aselsan", *argv)
    assert rc == 2
    last = err.strip().splitlines()[-1]
    assert last.startswith("linearity: error:") and needle in last, err
    assert "Traceback" not in err
