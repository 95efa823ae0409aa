"""Vendor URDFs as they come: mimic grippers locked by default (same H, C, G as locking by
name, and as a hand-fixed URDF), coupled mimic coordinates against Pinocchio's own mimic
model, placeholder ranges refused, xacro files and package paths."""
from __future__ import annotations

import sys

import numpy as np
import pytest

import linearity as L
from linearity._util.errors import UserError
from linearity._util.pin import pin
from linearity.cli.main import main
from linearity.model.errors import ModelError, ModelNote
from linearity.model.robot import load_robot

INERTIAL = ('<inertial><origin xyz="{c} 0.01 0.02" rpy="0 0 0"/><mass value="{m}"/>'
            '<inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.02" iyz="0" izz="0.015"/></inertial>')


def _link(name: str, m: float = 1.0, c: float = 0.1) -> str:
    return f'<link name="{name}">{INERTIAL.format(m=m, c=c)}</link>'


def _joint(name, parent, child, kind="revolute", xyz="0 0 0.3", rpy="0 0 0", axis="0 1 0", extra="",
           lim='<limit lower="-2" upper="2" effort="10" velocity="2"/>') -> str:
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{lim}{extra}</joint>')


def gripper_arm(finger2: str | None = None) -> str:
    """A 3R arm with a two-finger gripper: finger_2 mimics finger_1 (prismatic, −1, offset
    0.01 m); ``finger2``: replace finger_2's joint (e.g. by a fixed one)."""
    f2 = finger2 or _joint("finger_2", "hand", "f2", "prismatic", xyz="0 -0.02 0.05", rpy="0.3 0 0",
                           axis="0 1 0", extra='<mimic joint="finger_1" multiplier="-1" offset="0.01"/>',
                           lim='<limit lower="-0.04" upper="0.04" effort="10" velocity="0.1"/>')
    return ('<robot name="arm">' + _link("base") + _link("l1", 2.0) + _link("l2", 1.5, 0.2) + _link("hand", 0.7)
            + _link("f1", 0.1, 0.01) + _link("f2", 0.1, 0.01)
            + _joint("j1", "base", "l1", axis="0 0 1") + _joint("j2", "l1", "l2")
            + _joint("j3", "l2", "hand", rpy="0 0.2 0")
            + _joint("finger_1", "hand", "f1", "prismatic", xyz="0 0.02 0.05", axis="0 1 0",
                     lim='<limit lower="-0.04" upper="0.04" effort="10" velocity="0.1"/>')
            + f2 + "</robot>")


def _hcg(robot, q, qd):
    data = robot.model.createData()
    H = pin.crba(robot.model, data, q)
    H = np.triu(H) + np.triu(H, 1).T
    return H, pin.rnea(robot.model, data, q, qd, np.zeros_like(q)), pin.computeGeneralizedGravity(robot.model, data, q)


def test_mimic_gripper_locked_by_default_equals_locking_by_name_and_a_hand_fixed_urdf(tmp_path):
    """Default: one note names the gripper joints; H, C (via RNEA at q̈ = 0), G equal those of
    --lock finger_1 and of a URDF where the fingers are fixed by hand (finger_2 at its offset
    0.01 m along its axis, rotated by the joint's rpy)."""
    f = tmp_path / "arm.urdf"
    f.write_text(gripper_arm())
    with pytest.warns(ModelNote, match=r"locked mimic gripper joints at their reference position: finger_1, "
                                       r"finger_2 \(--lock none keeps them\)") as rec:
        auto = load_robot(str(f))
    assert len([w for w in rec if issubclass(w.category, ModelNote)]) == 1
    byname = load_robot(str(f), lock=["finger_1"])
    R = pin.rpy.rpyToMatrix(0.3, 0, 0)
    shift = np.array([0, -0.02, 0.05]) + R @ np.array([0, 0.01, 0])

    def by_hand(xyz) -> L.Robot:
        fixed = gripper_arm(finger2=_joint("finger_2", "hand", "f2", "fixed", xyz=" ".join(repr(float(x)) for x in xyz),
                                           rpy="0.3 0 0", lim=""))
        g = tmp_path / "fixed.urdf"
        g.write_text(fixed.replace('type="prismatic"', 'type="fixed"'))   # finger_1 fixed at 0
        return load_robot(str(g))
    hand = by_hand(shift)
    at_zero = by_hand([0, -0.02, 0.05])
    assert auto.n == byname.n == hand.n == 3 and set(auto.locked) == {"finger_1", "finger_2"}
    rng = np.random.default_rng(3)
    for _ in range(4):
        q, qd = rng.uniform(-2, 2, 3), rng.uniform(-1, 1, 3)
        for other in (byname, hand):
            for a, b in zip(_hcg(auto, q, qd), _hcg(other, q, qd)):
                np.testing.assert_allclose(a, b, atol=1e-13, rtol=0)
    # the finger offset matters: finger_2 fixed at 0 instead of its offset gives another G
    assert np.abs(_hcg(auto, q, qd)[2] - _hcg(at_zero, q, qd)[2]).max() > 1e-4
    # naming the follower too locks it at its reference as well
    both = load_robot(str(f), lock=["finger_1", "finger_2"])
    np.testing.assert_allclose(_hcg(both, q, qd)[2], _hcg(auto, q, qd)[2], atol=1e-13, rtol=0)


def test_lock_none_keeps_mimic_joints_as_independent_with_a_note(tmp_path):
    f = tmp_path / "arm.urdf"
    f.write_text(gripper_arm())
    with pytest.warns(ModelNote, match="finger_2 are kept as independent joints"):
        r = load_robot(str(f), lock=[])
    assert r.n == 5 and r.coupling is None


def test_mimic_inside_the_arm_is_refused_by_default_naming_the_options(tmp_path):
    text = gripper_arm().replace('<joint name="j3" type="revolute">',
                                 '<joint name="j3" type="revolute"><mimic joint="j2" multiplier="1"/>', 1)
    f = tmp_path / "arm.urdf"
    f.write_text(text)
    with pytest.raises(ModelError, match=r"'j3'.*mimics 'j2'.*--lock j2.*--mimic couple"):
        load_robot(str(f))


def _mimic_chain(tmp_path):
    """4R chain where j3 mimics j1 (multiplier −1, offset 0.3 rad) and j4 hangs below j3."""
    links = "".join(_link(f"l{k}", 1.0 + 0.3 * k, 0.05 * k) for k in range(1, 5))
    text = ('<robot name="chain">' + _link("base") + links
            + _joint("j1", "base", "l1", axis="0 0 1") + _joint("j2", "l1", "l2", rpy="0.4 0 0")
            + _joint("j3", "l2", "l3", extra='<mimic joint="j1" multiplier="-1" offset="0.3"/>', axis="1 0 0")
            + _joint("j4", "l3", "l4", xyz="0.1 0 0.2") + "</robot>")
    f = tmp_path / "chain.urdf"
    f.write_text(text)
    return f, text


def test_coupled_reduction_equals_pinocchio_mimic_model(tmp_path):
    """--mimic couple: Aᵀ H A, Aᵀ c(q, A q̇_r) in the report's layout and Aᵀ G equal the
    CRBA, RNEA and gravity of Pinocchio's own mimic model (buildModelFromXML(…, mimic=True))."""
    f, text = _mimic_chain(tmp_path)
    robot = load_robot(str(f), mimic="couple")
    cp = robot.coupling
    assert robot.n == 4 and cp.n == 3 and cp.names == ["j1", "j2", "j4"]
    pm = pin.buildModelFromXML(text, True)
    assert pm.nv == 3
    dyn = L.build_dynamics(robot)
    rng = np.random.default_rng(5)
    for _ in range(4):
        qr, vr = rng.uniform(-1.5, 1.5, 3), rng.uniform(-1, 1, 3)
        qf = cp.full_q(qr)
        H_r, C_r, G_r = cp.reduce_H(dyn.H(qf)), cp.reduce_C(dyn.C(qf)), cp.reduce_G(dyn.G(qf))
        pd = pm.createData()   # Pinocchio 4.1's mimic CRBA keeps entries of a previous call in a reused Data
        Hp = pin.crba(pm, pd, qr)
        Hp = np.triu(Hp) + np.triu(Hp, 1).T
        Gp = pin.computeGeneralizedGravity(pm, pd, qr)
        cp_ = pin.rnea(pm, pd, qr, vr, np.zeros(3)) - Gp
        prods = np.array([vr[a] * vr[b] for a in range(3) for b in range(a, 3)])
        np.testing.assert_allclose(H_r, Hp, atol=1e-12, rtol=0)
        np.testing.assert_allclose(G_r, Gp, atol=1e-12, rtol=0)
        np.testing.assert_allclose(C_r @ prods, cp_, atol=1e-12, rtol=0)


def test_coupled_cli_dynamics_info_index_and_refusal_elsewhere(tmp_path, capsys):
    f, _ = _mimic_chain(tmp_path)
    assert main(["dynamics", str(f), "--mimic", "couple", "--q", "0.1,0.2,0.3", "--json"]) == 0
    out = capsys.readouterr().out
    import json
    data = json.loads(out)
    assert np.asarray(data["H"]).shape == (3, 3) and np.asarray(data["C"]).shape == (3, 6)
    assert data["coupling"] == ["j3 = -1·j1 + 0.3"]
    assert main(["info", str(f), "--mimic", "couple"]) == 0
    assert "coupled mimic joints (3 independent): j3 = -1·j1 + 0.3" in capsys.readouterr().out
    assert main(["index", str(f), "--mimic", "couple", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["joints"] == ["j1", "j2", "j4"] and np.asarray(data["contributions"]["C"]).shape == (3, 6)
    assert data["LE"] == pytest.approx(L.LinearityIndex(load_robot(str(f), mimic="couple")).value(), rel=1e-12)
    for cmd in (["index", str(f), "--mimic", "couple", "--torque", "--amax", "1"],
                ["conditions", str(f), "--mimic", "couple", "--free", "1"]):
        assert main(cmd) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "does not support coupled mimic joints" in err[0] and "--mimic lock" in err[0]
    with pytest.raises(ModelError, match="torque index does not support coupled"):
        L.TorqueIndex(load_robot(str(f), mimic="couple"), amax=1.0)


# ---------------------------------------------------------------------- placeholder ranges
def _mobile(tmp_path):
    text = ('<robot name="mobile">' + _link("world") + _link("base", 20.0) + _link("l1")
            + _joint("base_x", "world", "base", "prismatic", xyz="0 0 0", axis="1 0 0",
                     lim='<limit lower="-999999" upper="999999" effort="100" velocity="1"/>')
            + _joint("j1", "base", "l1") + "</robot>")
    f = tmp_path / "mobile.urdf"
    f.write_text(text)
    return f


@pytest.mark.parametrize("cmd", [["index"], ["index", "--torque", "--amax", "1"], ["conditions", "--free", "2"]])
def test_placeholder_range_is_refused_naming_the_joint(tmp_path, capsys, cmd):
    f = _mobile(tmp_path)
    assert main([cmd[0], str(f), *cmd[1:]]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "base_x" in err[0] and "placeholder" in err[0] and "--region" in err[0]
    assert main([cmd[0], str(f), *cmd[1:], "--region", "-1:1,-2:2", "--json"]) == 0
    capsys.readouterr()
    assert main([cmd[0], str(f), *cmd[1:], "--region", "-1:1,*", "--json"]) == 0   # * = j1's own limits
    capsys.readouterr()
    assert main([cmd[0], str(f), *cmd[1:], "--region", "*,*"]) == 2                # base_x's are a placeholder
    assert "base_x" in capsys.readouterr().err


def test_region_star_keeps_the_joint_limits_and_numbers_entries_as_given():
    from linearity.index.le import RegionError, parse_region
    r = load_robot("planar_3r")
    np.testing.assert_array_equal(parse_region("*,-1:1,*", r), [[r.lower[0], r.upper[0]], [-1, 1],
                                                                 [r.lower[2], r.upper[2]]])
    with pytest.raises(RegionError, match="interval 3 'x' is not lo:hi"):
        parse_region("*,-1:1,x", r)
    with pytest.raises(RegionError, match="has 2 intervals"):
        parse_region("*,*", r)


def test_placeholder_range_in_a_design_is_refused(tmp_path):
    f = _mobile(tmp_path)
    spec = tmp_path / "d.toml"
    spec.write_text(f'model = "{f}"\nname = "m"\n[[links]]\nlink = 2\nfree = ["M"]\nmass = [0.1, 5.0]\n')
    with pytest.raises(UserError, match=r"base_x.*placeholder.*\[region\]"):
        L.optimize(str(spec), out=str(tmp_path / "out"))


# ---------------------------------------------------------------------- xacro and packages
XACRO = '''<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="tiny">
  <xacro:arg name="m2" default="2.0"/>
  <xacro:property name="link_len" value="0.4"/>
  <xacro:include filename="$(find tiny_description)/urdf/link.xacro"/>
  <xacro:include filename="package://tiny_description/urdf/joint.xacro"/>
  <xacro:link_m name="base" m="1.0"/>
  <xacro:link_m name="l1" m="3.0"/>
  <xacro:link_m name="l2" m="$(arg m2)"/>
  <xacro:rev name="j1" parent="base" child="l1" z="0"/>
  <xacro:rev name="j2" parent="l1" child="l2" z="${link_len}"/>
</robot>
'''
LINK_XACRO = '''<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="link_m" params="name m">
    <link name="${name}">
      <visual><geometry><mesh filename="package://tiny_description/meshes/${name}.stl"/></geometry></visual>
      <inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="${m}"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    </link>
  </xacro:macro>
</robot>
'''
JOINT_XACRO = '''<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="rev" params="name parent child z">
    <joint name="${name}" type="revolute"><parent link="${parent}"/><child link="${child}"/>
      <origin xyz="0 0 ${z}" rpy="0 0 0"/><axis xyz="0 1 0"/>
      <limit lower="-2" upper="2" effort="5" velocity="1"/></joint>
  </xacro:macro>
</robot>
'''


def _package(tmp_path):
    """``tmp/ws/tiny_description/{urdf,meshes}`` and the robot file outside the package."""
    pkg = tmp_path / "ws" / "tiny_description"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "urdf" / "link.xacro").write_text(LINK_XACRO)
    (pkg / "urdf" / "joint.xacro").write_text(JOINT_XACRO)
    from linearity.present.export.geometry import stl_bytes
    from linearity.present.view.meshes import box
    for name in ("base", "l1", "l2"):
        (pkg / "meshes" / f"{name}.stl").write_bytes(stl_bytes(*box([0.05, 0.05, 0.2])))
    f = tmp_path / "elsewhere" / "tiny.urdf.xacro"
    f.parent.mkdir()
    f.write_text(XACRO)
    return f, tmp_path / "ws"


def test_xacro_with_args_find_and_package_includes(tmp_path):
    pytest.importorskip("xacro")
    f, ws = _package(tmp_path)
    r = load_robot(str(f), package_path=[ws])
    assert r.name == "tiny" and r.n == 2 and r.joint_names == ["j1", "j2"]
    assert float(r.pi[19]) == pytest.approx(2.0)                 # M2 from the default of m2
    r3 = load_robot(str(f), package_path=[ws], xacro_args={"m2": "3.5"})
    assert float(r3.pi[19]) == pytest.approx(3.5)
    np.testing.assert_allclose(np.asarray(r.model.jointPlacements[2].translation), [0, 0, 0.4])


def test_xacro_through_ros_package_path_and_the_cli(tmp_path, capsys, monkeypatch):
    pytest.importorskip("xacro")
    f, ws = _package(tmp_path)
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(ws))
    assert main(["info", str(f), "--xacro-arg", "m2:=4", "--json"]) == 0
    import json
    assert json.loads(capsys.readouterr().out)["parameters"]["M2"] == pytest.approx(4.0)


def test_package_path_resolves_meshes_for_view_and_export(tmp_path):
    pytest.importorskip("xacro")
    from linearity.present.export.mjcf import mjcf_files
    from linearity.present.view.meshes import urdf_visual_meshes
    f, ws = _package(tmp_path)
    r = load_robot(str(f), package_path=[ws])
    assert len(urdf_visual_meshes(r)) == 3
    _, files = mjcf_files(r)
    assert len(files) == 3 and all(k.endswith(".stl") for k in files)


def test_resolve_uri(tmp_path, monkeypatch):
    from linearity.model.packages import resolve_uri
    pkg = tmp_path / "a" / "pkg_x"
    (pkg / "m").mkdir(parents=True)
    (pkg / "m" / "f.stl").write_bytes(b"x")
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    assert resolve_uri("package://pkg_x/m/f.stl", [tmp_path / "a"]) == pkg / "m" / "f.stl"
    assert resolve_uri("package://pkg_x/m/f.stl", [pkg]) == pkg / "m" / "f.stl"      # the package folder itself
    assert resolve_uri("package://pkg_x/m/f.stl", []) is None
    assert resolve_uri("package://pkg_x/m/f.stl", [], base=pkg / "urdf" / "r.urdf") == pkg / "m" / "f.stl"
    monkeypatch.setenv("ROS_PACKAGE_PATH", f"{tmp_path / 'nothing'}:{tmp_path / 'a'}")
    assert resolve_uri("package://pkg_x/m/f.stl") == pkg / "m" / "f.stl"
    assert resolve_uri("package://pkg_x/m/missing.stl") is None
    assert resolve_uri(f"file://{pkg / 'm' / 'f.stl'}") == pkg / "m" / "f.stl"
    assert resolve_uri("m/f.stl", base=pkg / "r.urdf") == pkg / "m" / "f.stl"


def test_missing_package_mesh_in_view_is_a_warning_with_capsules(tmp_path):
    pytest.importorskip("xacro")
    from linearity.present.view.meshes import MeshWarning
    from linearity.present.view.scene import build_scene
    f, ws = _package(tmp_path)
    (ws / "tiny_description" / "meshes" / "l1.stl").unlink()
    r = load_robot(str(f), package_path=[ws])
    with pytest.warns(MeshWarning, match="l1.stl"):
        sc = build_scene(r)
    assert sc.mesh_source != "URDF visuals" and sc.meshes


def test_xacro_without_the_package_is_one_line_naming_the_extra(tmp_path, capsys, monkeypatch):
    f, _ = _package(tmp_path)
    monkeypatch.setitem(sys.modules, "xacro", None)      # import xacro fails
    with pytest.raises(UserError, match=r'needs the xacro package: pip install -e "\.\[xacro\]"'):
        load_robot(str(f))
    assert main(["info", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "[xacro]" in err[0]


def test_unresolved_package_include_is_one_line(tmp_path, capsys, monkeypatch):
    pytest.importorskip("xacro")
    f, ws = _package(tmp_path)
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    assert main(["info", str(f)]) == 2                   # no --package-path: $(find …) fails first
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "tiny_description" in err[0] and "--package-path" in err[0]
    f.write_text(XACRO.replace('  <xacro:include filename="$(find tiny_description)/urdf/link.xacro"/>\n', ""))
    assert main(["info", str(f), "--package-path", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot resolve package://tiny_description/urdf/joint.xacro" in err[0]


def test_xacro_arg_on_a_plain_urdf_is_refused(tmp_path):
    f = tmp_path / "arm.urdf"
    f.write_text(gripper_arm())
    with pytest.raises(UserError, match="--xacro-arg applies to .xacro files"):
        load_robot(str(f), xacro_args={"a": "1"})


def test_relative_package_path_and_file(tmp_path, monkeypatch):
    """``$(find pkg)`` gives an absolute folder, so relative --package-path and file names work."""
    pytest.importorskip("xacro")
    _package(tmp_path)
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    r = load_robot("elsewhere/tiny.urdf.xacro", package_path=["ws"])
    assert r.n == 2
