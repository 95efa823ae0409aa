"""Payloads (linearity.model.payload, docs/payload.md): the payload in π against Pinocchio's point-mass
gravity, links welded by fixed joints, MuJoCo against the toolkit with a payload and springs
(G to 1e-10), ``--payload`` on dynamics, simulate, sweep and index, and bad input."""
from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from linearity._util.errors import UserError
from linearity.cli.main import main
from linearity.model.payload import Payload, make_payload, parse_payload, with_payload
from linearity.model.robot import load_robot
from linearity.model.springs import Spring


@pytest.fixture(scope="module")
def ur5q():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_robot("ur5")


def test_payload_gravity_equals_pinocchio_point_mass(ur5q):
    """G with the payload = G without it − m J_pᵀ g (the point's Jacobian, Pinocchio)."""
    from linearity._util.pin import pin
    pl = make_payload(ur5q, 3.0, "wrist_3_link", (0.01, 0.02, 0.05))
    r = with_payload(ur5q, pl)
    q = np.array([0.3, -0.7, 1.1, 0.2, -0.4, 0.9])
    m, d = ur5q.model, ur5q.model.createData()
    pin.computeJointJacobians(m, d, q)
    pin.updateFramePlacements(m, d)
    J = pin.getJointJacobian(m, d, 6, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    p_world = d.oMi[6].rotation @ np.array(pl.point)
    Jp = J[:3] - np.cross(p_world, J[3:].T).T          # velocity of the point, world frame
    g0 = pin.computeGeneralizedGravity(m, d, q)
    g1 = pin.computeGeneralizedGravity(r.model, r.model.createData(), q)
    np.testing.assert_allclose(g1, g0 - 3.0 * Jp.T @ ur5q.gravity, atol=1e-12)
    assert r.model.inertias[6].mass == pytest.approx(ur5q.model.inertias[6].mass + 3.0)


def test_fixed_frame_payload_is_carried_into_the_moving_link(ur5q):
    """tool0 is welded to wrist_3_link: the point is carried into B_6 (same G as the B_6 point)."""
    a = parse_payload("2@tool0:0,0,0.1", ur5q)
    assert a.link == 6
    pl = ur5q.model.frames[ur5q.model.getFrameId("tool0")].placement
    np.testing.assert_allclose(a.point, pl.act(np.array([0, 0, 0.1])), atol=1e-15)
    assert parse_payload("1.5", ur5q) == Payload(1.5, 6, (0.0, 0.0, 0.0))


def test_mujoco_and_toolkit_agree_on_g_with_payload_and_springs(ur5q):
    """MuJoCo, with the payload as its own welded body (MuJoCo adds it), against the toolkit's
    π + m φ with springs: G to 1e-10."""
    pytest.importorskip("mujoco")
    import xml.etree.ElementTree as ET

    from linearity._util.pin import pin
    from linearity.model.springs import spring_force
    from linearity.present.export.mjcf import load_mjcf, mjcf_text, mujoco_dynamics
    r = ur5q.with_pi(ur5q.pi)
    r.springs = [Spring(3, [0.0, 0.13585, 0.15], [0.0, 0.0, 0.15], 900.0, from_link=1),
                 Spring(2, [0.0, 0.13585, 0.15], [0.0, 0.0, 0.15], 400.0, from_link=1)]
    pl = make_payload(r, 4.0, 6, (0.02, -0.03, 0.05))
    root = ET.fromstring(mjcf_text(r))
    body = root.find(".//body[@name='wrist_3_link']")
    extra = ET.SubElement(body, "body", name="payload", pos=" ".join(repr(v) for v in pl.point))
    ET.SubElement(extra, "inertial", pos="0 0 0", mass="4.0", diaginertia="1e-14 1e-14 1e-14")
    m, d = load_mjcf(ET.tostring(root, encoding="unicode"))
    rp = with_payload(r, pl)
    data = rp.model.createData()
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = rng.uniform(r.lower, r.upper)
        _, gg, gs = mujoco_dynamics(m, d, q)
        G = pin.computeGeneralizedGravity(rp.model, data, q) + spring_force(rp, None, q)
        np.testing.assert_allclose(gg + gs, G, atol=1e-10, rtol=0)
        assert np.abs(gs).max() > 1.0


@pytest.mark.parametrize("arg, words", [
    ("2@9", "link 9 does not exist"),
    ("2@panda_leftfinger", "is locked"),
    ("-1", "finite mass ≥ 0"),
    ("2@", "no link after '@'"),
    ("2@7:1,2", "3"),
])
def test_bad_payload_option(capsys, arg, words):
    assert main(["index", "panda", "--payload", arg]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert words in err[-1]


def test_payload_option_on_dynamics_simulate_and_sweep(capsys):
    """--payload changes G in ``dynamics`` by exactly −m J_pᵀ g, and is accepted by simulate/sweep."""
    assert main(["dynamics", "planar_3r", "--q", "0.1,0.2,0.3", "--json"]) == 0
    g0 = np.array(json.loads(capsys.readouterr().out)["G"])
    assert main(["dynamics", "planar_3r", "--q", "0.1,0.2,0.3", "--payload", "1.5@3:0.3,0,0", "--json"]) == 0
    g1 = np.array(json.loads(capsys.readouterr().out)["G"])
    r = load_robot("planar_3r")
    g2 = np.array(json.loads(_dyn(with_payload(r, 1.5, 3, (0.3, 0, 0)), capsys)))
    np.testing.assert_allclose(g1, g2, atol=1e-12)
    assert np.abs(g1 - g0).max() > 0.1
    args = ["--step", "10,10,10", "--kp", "50,50,50", "--kv", "5,5,5", "--duration", "0.5", "--json"]
    assert main(["simulate", "planar_3r", *args]) == 0
    pi0 = json.loads(capsys.readouterr().out)["PI"]
    assert main(["simulate", "planar_3r", "--payload", "2@3:0.3,0,0", *args]) == 0
    pi1 = json.loads(capsys.readouterr().out)["PI"]
    assert pi1 != pytest.approx(pi0, rel=1e-3)
    assert main(["sweep", "planar_3r", "--payload", "2@3", "--param", "M3", "--values", "1,2", *args]) == 0


def _dyn(robot, capsys) -> str:
    from linearity._util.pin import pin
    q = np.array([0.1, 0.2, 0.3])
    return json.dumps(pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q).tolist())


def test_with_payload_refuses_bad_values(ur5q):
    with pytest.raises(UserError, match="finite mass"):
        with_payload(ur5q, float("nan"))
    with pytest.raises(UserError, match="does not exist"):
        with_payload(ur5q, 1.0, 7)
