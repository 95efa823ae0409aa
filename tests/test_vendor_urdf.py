"""Vendor URDFs as they come: mimic grippers locked by default (same H, C, G as locking by
name, and as a hand-fixed URDF), coupled mimic coordinates against Pinocchio's own mimic
model, placeholder ranges refused, xacro files and package paths."""
from __future__ import annotations

import sys
import warnings

import numpy as np
import pytest

import linearity as L
from linearity._pin import pin
from linearity.cli import main
from linearity.errors import UserError
from linearity.models import ModelError, ModelNote, load_robot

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
    text = ('<robot name="chain">' + _link("base") + "".join(_link(f"l{k}", 1.0 + 0.3 * k, 0.05 * k) for k in range(1, 5))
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


def test_coupled_cli_dynamics_info_and_refusal_elsewhere(tmp_path, capsys):
    f, _ = _mimic_chain(tmp_path)
    assert main(["dynamics", str(f), "--mimic", "couple", "--q", "0.1,0.2,0.3", "--json"]) == 0
    out = capsys.readouterr().out
    import json
    data = json.loads(out)
    assert np.asarray(data["H"]).shape == (3, 3) and np.asarray(data["C"]).shape == (3, 6)
    assert data["coupling"] == ["j3 = -1·j1 + 0.3"]
    assert main(["info", str(f), "--mimic", "couple"]) == 0
    assert "coupled mimic joints (3 independent): j3 = -1·j1 + 0.3" in capsys.readouterr().out
    assert main(["index", str(f), "--mimic", "couple"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "linearity index does not support coupled mimic joints" in err[0]
    with pytest.raises(ModelError, match="exact Linearity Index does not support coupled"):
        L.LinearityIndex(load_robot(str(f), mimic="couple"))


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


def test_placeholder_range_in_a_design_is_refused(tmp_path):
    f = _mobile(tmp_path)
    spec = tmp_path / "d.toml"
    spec.write_text(f'model = "{f}"\nname = "m"\n[[links]]\nlink = 2\nfree = ["M"]\nmass = [0.1, 5.0]\n')
    with pytest.raises(UserError, match=r"base_x.*placeholder.*\[region\]"):
        L.optimize(str(spec), out=str(tmp_path / "out"))
