"""Actuator files, SRDF rotor parameters, and armature versus the Linearity Index."""
from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from linearity import cli
from linearity.index.le import LinearityIndex
from linearity.model.actuators import ActuatorError, actuators_from_option, from_srdf, load_actuators, neutral
from linearity.model.robot import load_robot


GOOD = """
[defaults]
gear_ratio = 50
viscous = 0.1
[joint.joint1]
rotor_inertia = 1e-5
coulomb = 0.3
offset = -0.02
kt = 0.05
ke = 0.05
resistance = 2.0
[joint.joint3]
armature = 0.04
"""


def test_file_values_and_armature(tmp_path, odtu):
    p = tmp_path / "a.toml"
    p.write_text(GOOD)
    act = load_actuators(p, odtu.joint_names)
    assert act.gear.tolist() == [50, 50, 50]
    assert np.allclose(act.armature, [1e-5 * 2500, 0.0, 0.04])
    assert act.Fv.tolist() == [0.1] * 3 and act.Fc.tolist() == [0.3, 0, 0]
    assert act.has_motor.tolist() == [True, False, False]
    v = np.array([0.5, -0.2, 0.0])
    assert np.allclose(act.friction_torque(v), [0.1 * 0.5 + 0.3 - 0.02, -0.02, 0.0])
    assert np.isclose(act.motor_torque(np.array([6.0, 0, 0]), v)[0], 50 * 0.05 * (6 - 0.05 * 50 * 0.5) / 2)


@pytest.mark.parametrize("text, msg", [
    ("[joint.joint9]\nviscous = 1\n[defaults]\n", "unknown joint 'joint9'"),
    ("[joint.joint1]\nviscous = 1\n", "joint 'joint2' has no [joint.joint2] table"),
    ("[defaults]\nviscosity = 1\n", "unknown key 'viscosity'"),
    ("[defaults]\nviscous = -1\n", "'viscous' must be >= 0"),
    ("[defaults]\ncoulomb = nan\n", "'coulomb' must be finite"),
    ("[defaults]\ngear_ratio = 0\n", "'gear_ratio' must be > 0"),
    ("[defaults]\nkt = -0.1\n", "'kt' must be > 0"),
    ("[defaults]\nresistance = 0\n", "'resistance' must be > 0"),
    ("[defaults]\nrotor_inertia = -1e-6\n", "'rotor_inertia' must be >= 0"),
    ("[defaults]\nrotor_inertia = 1e-6\narmature = 0.1\n", "not both"),
    ("[defaults]\nviscous = 'a'\n", "must be a number"),
    ("[motor]\nkt = 1\n", "unknown top-level key 'motor'"),
    ("[defaults\n", "not valid TOML"),
])
def test_file_errors_name_joint_or_key(tmp_path, odtu, text, msg):
    p = tmp_path / "a.toml"
    p.write_text(text)
    with pytest.raises(ActuatorError) as e:
        load_actuators(p, odtu.joint_names)
    assert msg in str(e.value) and "\n" not in str(e.value)


def test_cli_errors_are_one_line(tmp_path, capsys):
    p = tmp_path / "a.toml"
    p.write_text("[joint.nope]\nviscous = 1\n")
    rc = cli.main(["info", "odtu_aselsan", "--actuators", str(p)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and "unknown joint 'nope'" in err[-1]


def test_info_shows_actuators(tmp_path, capsys):
    p = tmp_path / "a.toml"
    p.write_text(GOOD)
    assert cli.main(["info", "odtu_aselsan", "--actuators", str(p), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    rows = data["actuators"]["joints"]
    assert rows[0]["armature"] == pytest.approx(0.025) and rows[2]["armature"] == 0.04
    assert rows[1]["kt"] is None
    assert cli.main(["info", "odtu_aselsan", "--actuators", str(p)]) == 0
    out = capsys.readouterr().out
    assert "armature = I_r·G²" in out and "joint3" in out


def test_srdf_rotor_parameters(tmp_path, odtu):
    """Pinocchio's loadRotorParameters: armature = rotor inertia × gear²."""
    srdf = tmp_path / "r.srdf"
    srdf.write_text("""<?xml version="1.0"?>
<robot name="odtu_aselsan"><rotor_params>
  <joint name="joint1" mass="2e-5" gear_ratio="40"/>
  <joint name="joint2" mass="1e-5" gear_ratio="80"/>
  <joint name="joint3" mass="3e-5" gear_ratio="20"/>
</rotor_params></robot>""")
    act = actuators_from_option(str(srdf), odtu)
    assert np.allclose(act.gear, [40, 80, 20])
    assert np.allclose(act.armature, [2e-5 * 1600, 1e-5 * 6400, 3e-5 * 400])
    plain = tmp_path / "p.srdf"
    plain.write_text('<?xml version="1.0"?><robot name="x"></robot>')
    assert from_srdf(odtu.model, plain, odtu.joint_names) is None
    with pytest.raises(ActuatorError, match="ships no SRDF"):
        actuators_from_option("srdf", odtu)


def _H_part(robot, armature, h_target, k=9):
    """Σ_ij ∫(H_ij − target_ij)² / V over the joint limits by Gauss–Legendre quadrature of
    Pinocchio's CRBA with ``model.armature`` set (target: the mean; 0 off the diagonal for
    'diagonal'); and the uncentred Σ ∫ H_ii² for contrast."""
    model = robot.model.copy()
    model.armature = np.asarray(armature, float)
    data = model.createData()
    t, w = np.polynomial.legendre.leggauss(k)
    n = robot.n
    grids = [robot.lower[j] + (robot.upper[j] - robot.lower[j]) * (t + 1) / 2 for j in range(n)]
    ws = w / 2
    Hs, W = [], []
    for idx in np.ndindex(*(k,) * n):
        q = np.array([grids[j][i] for j, i in enumerate(idx)])
        M = np.array(pin.crba(model, data, q))
        Hs.append(np.triu(M) + np.triu(M, 1).T)
        W.append(np.prod([ws[i] for i in idx]))
    Hs, W = np.array(Hs), np.array(W)
    mean = np.tensordot(W, Hs, axes=1)
    target = mean if h_target == "constant" else np.diag(np.diag(mean))
    iu = np.triu_indices(n)
    E = np.tensordot(W, (Hs - target) ** 2, axes=1)[iu].sum()
    raw = np.tensordot(W, np.einsum("mii->mi", Hs) ** 2, axes=1).sum()
    return E, raw


@pytest.mark.parametrize("h_target", ["constant", "diagonal"])
def test_armature_does_not_change_le(odtu, h_target):
    """The diagonal of H is centred on its mean, so a constant armature drops out of LE."""
    arm = np.array([0.5, 0.2, 0.1])
    e0, raw0 = _H_part(odtu, np.zeros(3), h_target)
    e1, raw1 = _H_part(odtu, arm, h_target)
    assert abs(e1 - e0) <= 1e-12 * e0
    assert raw1 - raw0 > 1e-2 * raw0       # the armature is there: it just cancels
    robot = odtu.with_pi(odtu.pi)
    robot.actuators = neutral(robot.joint_names)
    robot.actuators.rotor_inertia[:] = arm
    le0 = LinearityIndex(odtu, h_target=h_target).value()
    le1 = LinearityIndex(robot, h_target=h_target).value()
    assert le1 == pytest.approx(le0, rel=1e-13)


def test_talos_arm_ships_rotor_parameters():
    """example-robot-data's TALOS SRDF: rotor inertia 1e-5 kg·m², gear 100 → armature 0.1."""
    import xml.etree.ElementTree as ET

    from linearity.model.names import resolve
    _, urdf = resolve("talos_arm")
    root = ET.parse(urdf).getroot()
    grip = [j.get("name") for j in root.findall("joint")
            if j.find("mimic") is not None or "gripper" in j.get("name", "")]
    robot = load_robot("talos_arm", lock=grip)
    act = actuators_from_option("srdf", robot)
    assert np.allclose(act.gear, 100.0) and np.allclose(act.rotor_inertia, 1e-5)
    assert np.allclose(act.armature, 0.1)
    assert "rotor_params" in act.source
