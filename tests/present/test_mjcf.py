"""MJCF export (linearity.present.export.mjcf): MuJoCo's mj_fullM and qfrc_bias − qfrc_passive (q̇ = 0: gravity
+ springs) equal the toolkit's H and G at random q to 1e-10, for ur5, panda, the ODTÜ attachment
design (repaired inertia) and robots with springs.  Skips without mujoco."""
from __future__ import annotations

import shutil
import sys
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from linearity._util.errors import UserError
from linearity._util.pin import pin
from linearity.model import params as P
from linearity.model.robot import load_robot
from linearity.model.springs import Spring, spring_force
from linearity.present.export.mjcf import mjcf_text, require_mujoco

mujoco = pytest.importorskip("mujoco", reason="mujoco not installed (pip install -e '.[mujoco]')")

from linearity.present.export.mjcf import joint_order, load_mjcf, mujoco_dynamics

TOL = 1e-10
ROOT_MODELS = __import__('pathlib').Path(__file__).resolve().parents[2] / "models"


def _compare(robot, n_q: int = 6, seed: int = 11, dyn=None):
    m, d = load_mjcf(mjcf_text(robot))
    assert m.nv == robot.n
    perm = joint_order(robot, m)
    np.testing.assert_array_equal(perm, np.arange(robot.n))  # same joint order as Pinocchio
    rng = np.random.default_rng(seed)
    data = robot.model.createData()
    for _ in range(n_q):
        q = rng.uniform(robot.lower, robot.upper)
        Hm, gg, gs = mujoco_dynamics(m, d, q)
        if dyn is not None:
            H, G = dyn.H(q), dyn.G(q)
        else:
            H = np.asarray(pin.crba(robot.model, data, q))
            H = np.triu(H) + np.triu(H, 1).T
            G = np.asarray(pin.computeGeneralizedGravity(robot.model, data, q)) + spring_force(robot, None, q)
        np.testing.assert_allclose(Hm, H, atol=TOL, rtol=0)
        np.testing.assert_allclose(gg + gs, G, atol=TOL, rtol=0)
        if robot.springs:
            assert np.abs(gs).max() > 1e-3  # the springs do act


def test_ur5_with_springs_against_toolkit_dynamics():
    from linearity.dynamics import build_dynamics

    r = load_robot("ur5")
    r.springs = [Spring(2, [0.1, 0.05, 0.2], [0.3, 0.0, 0.1], 200.0),
                 Spring(1, [0.05, 0.0, 0.3], [0.0, 0.1, 0.0], 50.0),
                 Spring(3, [0.0, 0.0, 0.0], [0.2, 0.0, 0.05], 80.0)]
    _compare(r, dyn=build_dynamics(r, engine="regressor"))


def test_spring_with_free_length_against_direct_spring_force():
    """l0 > 0: MuJoCo's ``springlength`` against :func:`spring_force` (Pinocchio Jacobians).
    (The closed-form engines assume l0 = 0, report §2.2.)"""
    r = load_robot("ur5")
    r.springs = [Spring(3, [0.0, 0.0, 0.0], [0.2, 0.0, 0.05], 80.0, free_length=0.1),
                 Spring(2, [0.1, 0.05, 0.2], [0.3, 0.0, 0.1], 200.0, free_length=0.05)]
    _compare(r)


def test_panda():
    _compare(load_robot("panda"))


def test_odtu_needs_repair_then_agrees():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", P.PhysicalConsistencyWarning)
        r = load_robot("odtu_aselsan")
    with pytest.raises(UserError, match="A \\+ B >= C"):
        load_mjcf(mjcf_text(r))
    from linearity.dynamics import build_dynamics
    rr = load_robot("odtu_aselsan", repair_inertia=True)
    rr.springs = [Spring(2, [0.1, 0.05, 0.0], [0.15, 0.0, 0.0], 300.0)]
    r.springs = rr.springs
    _compare(rr, dyn=build_dynamics(r, engine="regressor"))  # the published robot's H and G


def test_non_adjacent_spring_uses_from_link():
    """A spring from the base to link 3 (H2's generalisation: ``from_link``); duck-typed so that
    this runs before and after that change."""
    from dataclasses import dataclass

    r = load_robot("planar_3r")

    @dataclass(frozen=True)
    class FarSpring:
        link: int
        point_prev: np.ndarray
        point: np.ndarray
        stiffness: float
        free_length: float = 0.0
        from_link: int = 0

    s = FarSpring(3, np.array([0.1, 0.2, 0.0]), np.array([0.1, 0.0, 0.0]), 40.0)
    import linearity.present.export.mjcf as mj
    text = mj.mjcf_text(_with_springs_unchecked(r, [s]), check=False)
    root = ET.fromstring(text)
    world_sites = [e.get("name") for e in root.find("worldbody").findall("site")]
    assert world_sites == ["spring1_a"]
    m, d = load_mjcf(text)
    rng = np.random.default_rng(2)
    for _ in range(4):
        q = rng.uniform(-np.pi, np.pi, 3)
        _, _, gs = mujoco_dynamics(m, d, q)
        # reference: k dᵀ(J_D − J_A) with A fixed in the base
        data = r.model.createData()
        pin.computeJointJacobians(r.model, data, q)
        M = data.oMi[3]
        pD = M.translation + M.rotation @ s.point
        J = np.asarray(pin.getJointJacobian(r.model, data, 3, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
        rv = M.rotation @ s.point
        JD = J[:3] - np.array([[0, -rv[2], rv[1]], [rv[2], 0, -rv[0]], [-rv[1], rv[0], 0]]) @ J[3:]
        np.testing.assert_allclose(gs, s.stiffness * (pD - s.point_prev) @ JD, atol=TOL, rtol=0)


def _with_springs_unchecked(robot, springs):
    import copy
    out = copy.copy(robot)
    out.springs = springs
    return out


def test_design_folder_with_springs_cli(design_dir, tmp_path, capsys):
    from linearity.cli.main import main

    out = tmp_path / "d"
    shutil.copytree(design_dir, out)
    (out / "springs.toml").write_text("[[spring]]\nlink = 3\npoint_prev = [0.1, 0.0, 0.05]\n"
                                      "point = [0.1, 0.0, 0.0]\nstiffness = 150.0\n")
    assert main(["export", str(out), "--output", str(tmp_path / "a.xml")]) == 2   # link 1 needs the repair
    assert "--repair-inertia" in capsys.readouterr().err.strip().splitlines()[-1]
    assert not (tmp_path / "a.xml").exists()
    assert main(["export", str(out), "--output", str(tmp_path / "a.xml"), "--repair-inertia", "--json"]) == 0
    import json
    rep = json.loads(capsys.readouterr().out)
    assert rep["check"]["H"] < TOL and rep["check"]["G"] < TOL and len(rep["springs"]) == 1
    assert rep["repairs"][0]["link"] == 1
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "a.xml"))
    assert m.ntendon == 1 and m.tendon_stiffness[0] == 150.0
    # against the design's own robot (published link 1, springs added)
    from linearity.design.folder import load_design_folder
    from linearity.dynamics import build_dynamics
    f = load_design_folder(out)
    md = mujoco.MjData(m)
    dyn = build_dynamics(f.robot_after, engine="regressor")
    for q in np.random.default_rng(5).uniform(-1, 1, (4, 3)):
        Hm, gg, gs = mujoco_dynamics(m, md, q)
        np.testing.assert_allclose(Hm, dyn.H(q), atol=TOL, rtol=0)
        np.testing.assert_allclose(gg + gs, dyn.G(q), atol=TOL, rtol=0)


def test_mjcf_structure_limits_gravity():
    r = load_robot("ur5", gravity=[0.0, 0.0, -9.5])
    root = ET.fromstring(mjcf_text(r))
    assert root.find("option").get("gravity") == "0.0 0.0 -9.5"
    joints = root.iter("joint")
    for j, name in zip(joints, r.joint_names):
        assert j.get("name") == name
    m, _ = load_mjcf(mjcf_text(r))
    k = list(r.continuous).index(False) if not all(r.continuous) else None
    if k is not None:
        np.testing.assert_allclose(m.jnt_range[k], [r.lower[k], r.upper[k]])
    np.testing.assert_allclose(m.body_mass[1:].sum(), r.pi[9::10].sum(), rtol=1e-14)


def test_missing_mujoco_is_one_line_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(UserError, match=r'pip install -e "\.\[mujoco\]"'):
        require_mujoco()


def test_cli_mjcf_without_mujoco(monkeypatch, tmp_path, capsys):
    from linearity.cli.main import main
    monkeypatch.setitem(sys.modules, "mujoco", None)
    assert main(["export", "ur5", "--output", str(tmp_path / "u.xml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("linearity: error:") and "[mujoco]" in err[-1]
    assert not (tmp_path / "u.xml").exists()


# ---------------------------------------------------------------------- a MuJoCo model that runs
#: PD gains and steps (deg from home) of studies/ur5_balancing.py and studies/panda_balancing.py
PD_CASES = {
    "ur5": ([200.0, 200.0, 100.0, 20.0, 20.0, 5.0], [40.0, 40.0, 20.0, 4.0, 4.0, 1.0],
            [30.0, -45.0, 60.0, 30.0, 30.0, 30.0]),
    "panda": ([200.0, 200.0, 100.0, 100.0, 20.0, 20.0, 5.0], [40.0, 40.0, 20.0, 20.0, 4.0, 4.0, 1.0],
              [30.0, 30.0, 30.0, -60.0, 30.0, 60.0, 30.0]),
}


def _mujoco_pi(m, d, perm, kp, kv, qd, t_final: float, dt: float) -> float:
    """PI = Σ ∫ e² dt of a PD run in MuJoCo: the control is written to ``data.ctrl`` (motor side,
    ``τ/gear``) from a control callback, which MuJoCo calls at every RK4 stage, so the PD law
    acts continuously as in the toolkit's ODE; e² is integrated by the trapezoidal rule."""
    kpm, kvm, qdm = np.asarray(kp)[perm], np.asarray(kv)[perm], np.asarray(qd)[perm]
    gear = m.actuator_gear[:, 0].copy()

    def ctrl(m_, d_):
        d_.ctrl[:] = (kpm * (qdm - d_.qpos) - kvm * d_.qvel) / gear
    n = int(round(t_final / dt))
    e2 = np.empty(n + 1)
    e2[0] = np.sum((qdm - d.qpos) ** 2)
    mujoco.set_mjcb_control(ctrl)
    try:
        for i in range(n):
            mujoco.mj_step(m, d)
            e2[i + 1] = np.sum((qdm - d.qpos) ** 2)
    finally:
        mujoco.set_mjcb_control(None)
    return float(np.sum(0.5 * (e2[1:] + e2[:-1])) * dt)


@pytest.mark.parametrize("name,actuated", [("ur5", False), ("panda", False), ("panda", True)])
def test_exported_model_driven_through_ctrl_gives_the_toolkit_pi(name, actuated, tmp_path):
    """The exported MJCF (written with its meshes) driven by the toolkit's PD gains through
    data.ctrl reproduces ``linearity simulate``'s PI to 1e-3 relative (measured: 2e-9 ur5,
    2e-7 panda, 5e-10 and 3e-10 with actuators).  Switched off in MuJoCo for this comparison,
    because the toolkit's run has none of them: contacts (at home panda's convex hulls of
    links 5 and 7 touch), control clamping (the run is unsaturated) and joint-limit forces
    (panda starts at q4 = 0, above its upper limit −0.07; the toolkit only watches limits).
    RK4 at 1 ms against LSODA at rtol 1e-10.  With actuators the MJCF carries gear, armature
    and damping, and the toolkit simulates the same drive."""
    from linearity.model.actuators import from_tables
    from linearity.present.export.mjcf import write_mjcf
    from linearity.simulation import PD, simulate

    kp, kv, step = PD_CASES[name]
    robot = load_robot(name)
    if actuated:
        robot.actuators = from_tables(robot.joint_names, {
            jn: {"gear_ratio": 100.0, "rotor_inertia": 2e-5, "viscous": 0.5} for jn in robot.joint_names})
    qd = np.radians(step)
    ref = simulate(robot, PD(kp, kv), qd, t_final=2.0, rtol=1e-10, atol=1e-12, watch_limits=False)
    path = tmp_path / f"{name}.xml"
    write_mjcf(robot, path)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    assert m.nu == robot.n
    if actuated:
        np.testing.assert_allclose(m.dof_armature, 2e-5 * 100.0 ** 2)
        np.testing.assert_allclose(m.dof_damping, 0.5)
        np.testing.assert_allclose(m.actuator_gear[:, 0], 100.0)
    off = mujoco.mjtDisableBit
    m.opt.disableflags |= off.mjDSBL_CONTACT | off.mjDSBL_CLAMPCTRL | off.mjDSBL_LIMIT
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    m.opt.timestep = 1e-3
    pi = _mujoco_pi(m, d, joint_order(robot, m), kp, kv, qd, 2.0, 1e-3)
    assert abs(pi - ref.PI) <= 1e-3 * ref.PI, (pi, ref.PI)


@pytest.mark.parametrize("name", ["ur5", "panda", "planar_3r", "double_pendulum"])
def test_every_exported_mjcf_loads_and_steps(name, tmp_path):
    """The written output set (MJCF + meshes) compiles from its file, has one motor per joint
    with ctrlrange = ±effort where the URDF gives one, meshes where the URDF has them, adjacent
    bodies excluded from contacts, contacts enabled, and steps without NaN."""
    from linearity.present.export.mjcf import write_mjcf

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(name)
    path = tmp_path / "out" / f"{name}.xml"
    info = write_mjcf(robot, path)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    assert m.nu == robot.n and m.njnt == robot.n
    assert not (m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT)
    effort = np.asarray(robot.model.effortLimit)
    for k in range(robot.n):
        if effort[k] > 0:
            np.testing.assert_allclose(m.actuator_ctrlrange[k], [-effort[k], effort[k]])
    assert m.nexclude == robot.n
    assert m.nmesh == len(info["meshes"]) and all(p.startswith(str(path.parent)) for p in info["meshes"])
    if name in ("ur5", "panda"):
        assert m.nmesh > 0 and (m.geom_contype > 0).any()
    d.qpos[:] = np.clip(0.0, m.jnt_range[:, 0], m.jnt_range[:, 1]) if m.jnt_limited.any() else 0.0
    for _ in range(50):
        mujoco.mj_step(m, d)
    assert np.isfinite(d.qpos).all() and np.isfinite(d.qacc).all()


def test_missing_mesh_is_a_warning_with_capsules(tmp_path):
    from linearity.present.view.meshes import MeshWarning
    text = (ROOT_MODELS / "planar_3r.urdf").read_text()
    text = text.replace('<link name="link2">', '<link name="link2"><visual><geometry><mesh filename='
                        '"package://nowhere/link2.dae"/></geometry></visual>'
                        '<collision><geometry><mesh filename="gone.stl"/></geometry></collision>', 1)
    f = tmp_path / "m.urdf"
    f.write_text(text)
    robot = load_robot(str(f))
    with pytest.warns(MeshWarning, match="package://nowhere/link2.dae not found"):
        text_x = mjcf_text(robot, meshes=True)
    root = ET.fromstring(text_x)
    assert root.find("asset") is None
    assert any(g.get("type") == "capsule" for g in root.iter("geom"))
    m, d = load_mjcf(text_x)
    mujoco.mj_step(m, d)


def test_primitive_collision_geometry_and_exclusions(tmp_path):
    """A box collision on link 3 becomes a colliding box at its URDF pose; links 1 and 3 (not
    adjacent) may touch, links 2 and 3 may not."""
    text = (ROOT_MODELS / "planar_3r.urdf").read_text()
    text = text.replace('<link name="link3">', '<link name="link3"><collision><origin xyz="0.1 0 0" rpy="0 0 0.5"/>'
                        '<geometry><box size="0.2 0.04 0.02"/></geometry></collision>', 1)
    f = tmp_path / "b.urdf"
    f.write_text(text)
    robot = load_robot(str(f))
    m, d = load_mjcf(mjcf_text(robot, meshes=True))
    box = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX]
    assert len(box) == 1 and m.geom_contype[box[0]] == 1
    np.testing.assert_allclose(m.geom_size[box[0]], [0.1, 0.02, 0.01])
    pairs = {(int(m.exclude_signature[i]) >> 16, int(m.exclude_signature[i]) & 0xFFFF) for i in range(m.nexclude)}
    assert (2, 3) in pairs and (1, 3) not in pairs
