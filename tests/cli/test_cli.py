"""The command line: tables, --json keys, and one-line errors with exit status 2."""
from __future__ import annotations

import json

import numpy as np
import pytest

import linearity as L
from linearity._util.pin import pin
from linearity.cli.main import main


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_info_lists_joints_parameters_and_warning(capsys):
    rc, out, err = run(capsys, "info", "odtu_aselsan")
    assert rc == 0
    assert "joint2" in out and "XX" in out and "MZ" in out
    assert "not physically consistent" in out + err
    rc, out, _ = run(capsys, "info", "panda", "--json")
    data = json.loads(out)
    assert data["n"] == 7 and data["default_engine"] in ("casadi", "regressor")
    assert "panda_finger_joint1" in data["locked"]


def test_dynamics_json_matches_pinocchio_with_negative_q(capsys):
    rc, out, err = run(capsys, "dynamics", "ur5", "--q", "-0.5,0.2,1,-pi/4,0,0.3", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert set(["H", "C", "G", "pairs"]) <= set(d)
    robot = L.load_robot("ur5")
    q = np.array([-0.5, 0.2, 1, -np.pi / 4, 0, 0.3])
    g = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    assert np.allclose(d["G"], g, rtol=1e-10, atol=1e-12)
    assert np.array(d["C"]).shape == (6, 21) and d["pairs"][1] == [1, 2]


def test_dynamics_gravity_option(capsys):
    rc, out, _ = run(capsys, "dynamics", "planar_3r", "--q", "0,0,0", "--gravity", "0,0,0", "--json")
    assert rc == 0 and np.allclose(json.loads(out)["G"], 0)


def test_index_json_and_plot(capsys, tmp_path):
    png = tmp_path / "c.png"
    rc, out, err = run(capsys, "index", "odtu_aselsan", "--json", "--plot", str(png))
    assert rc == 0, err
    d = json.loads(out)
    assert set(["LE", "volume", "region", "contributions"]) <= set(d)
    assert set(d["contributions"]) == {"H", "C", "G"}
    assert png.stat().st_size > 1000
    rc, out, _ = run(capsys, "index", "odtu_aselsan", "--region", "0:2*pi,-pi/2:pi/4,-5*pi/4:pi/4", "--json")
    assert json.loads(out)["LE"] == pytest.approx(d["LE"], rel=1e-12)


def test_conditions_json(capsys):
    rc, out, err = run(capsys, "conditions", "odtu_aselsan", "--free", "2,3", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert "MX2 + 0.3 M3 = 0" in d["equations"]
    A, b = np.array(d["A"]), np.array(d["b"])
    assert A.shape == (len(d["b"]), len(d["parameters"]))


@pytest.mark.parametrize("argv,needle", [
    (["info", "/nonexistent/robot.urdf"], "not found"),
    (["info", "no_such_robot"], "unknown model"),
    (["dynamics", "ur5", "--q", "1,2"], "has 2 values"),
    (["dynamics", "ur5", "--q", "1,x,2,3,4,5"], "not a number"),
    (["index", "ur5", "--region", "0:1,0:1,0:1,0:1,0:1,1:0"], "empty or inverted"),
    (["info", "ur5", "--lock", "no_joint"], "cannot lock"),
    (["conditions", "ur5", "--free", "9"], "does not exist"),
])
def test_bad_input_is_one_line_and_status_2(capsys, argv, needle):
    rc, out, err = run(capsys, *argv)
    assert rc == 2
    lines = [l for l in err.strip().splitlines() if not l.startswith("linearity: warning")]
    assert len(lines) == 1 and lines[0].startswith("linearity: error:") and needle in lines[0]


@pytest.mark.parametrize("body,needle", [
    ("<robot name='x'><link name='a'/", "malformed URDF"),
    ("<robot name='x'><link name='a'/><link name='b'/><joint name='f' type='floating'><parent link='a'/>"
     "<child link='b'/></joint></robot>", "floating"),
    ("<robot name='x'><link name='a'/><link name='b'/><joint name='s' type='planar'><parent link='a'/>"
     "<child link='b'/></joint></robot>", "planar"),
    ("<robot name='x'><link name='a'/><link name='b'/><link name='c'/><joint name='j1' type='revolute'>"
     "<parent link='a'/><child link='b'/><axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/>"
     "</joint><joint name='j2' type='revolute'><parent link='a'/><child link='c'/><axis xyz='0 0 1'/>"
     "<mimic joint='j1'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint><link name='d'/>"
     "<joint name='j3' type='revolute'><parent link='c'/><child link='d'/><axis xyz='0 0 1'/>"
     "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>", "mimic"),  # not a gripper
])
def test_bad_urdfs_are_named(capsys, tmp_path, body, needle):
    f = tmp_path / "bad.urdf"
    f.write_text(body)
    rc, out, err = run(capsys, "info", str(f))
    assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1


def test_springs_option_changes_G_and_LE(capsys, tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[[spring]]\nlink = 2\npoint_prev = [0.1, 0.0, 0.0]\npoint = [0.15, 0.0, 0.0]\n"
                 "stiffness = 200.0\nfree_length = 0.0\n")
    rc, out, _ = run(capsys, "index", "odtu_aselsan", "--json")
    le0 = json.loads(out)["LE"]
    rc, out, err = run(capsys, "index", "odtu_aselsan", "--springs", str(f), "--json")
    assert rc == 0, err
    assert json.loads(out)["LE"] < le0                    # this spring partly balances link 2
    f.write_text(f.read_text().replace("free_length = 0.0", "free_length = 0.05"))
    rc, out, err = run(capsys, "index", "odtu_aselsan", "--springs", str(f), "--json")
    assert rc == 0, err               # a free length: numerically, with the method and an error estimate
    ev = json.loads(out)["springs_evaluation"]
    assert not ev["exact"] and ev["error_estimate"] > 0 and "quasi-Monte Carlo" in ev["method"]
