"""Friction, armature, saturation, voltage drive and work bounds of the simulator."""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from linearity import cli
from linearity.model.actuators import from_tables
from linearity.model.robot import load_robot
from linearity.simulation import PD, ConstantInput, Controller, WorkLimitError, simulate

M, L, IC = 1.3, 0.4, 2e-3
J = IC + M * L * L
G0 = 9.81


def pendulum(tmp_path, effort=100.0):
    text = f"""<?xml version="1.0"?>
<robot name="pendulum">
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="0 0 {-L}"/><mass value="{M}"/>
      <inertia ixx="{IC}" ixy="0" ixz="0" iyy="{IC}" iyz="0" izz="{IC}"/></inertial>
  </link>
  <joint name="swing" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="{effort}" velocity="10"/>
  </joint>
</robot>"""
    p = tmp_path / "pendulum.urdf"
    p.write_text(text)
    return load_robot(str(p))


class Const(Controller):
    name = "const"

    def __init__(self, u):
        super().__init__(len(u))
        self.u = np.asarray(u, float)

    def torque(self, t, q, v, qd, vd, ad, z):
        return self.u


def odtu_actuators(robot):
    joints = {jn: {"gear_ratio": 30.0, "rotor_inertia": 2e-5 * (k + 1), "viscous": 0.05 + 0.02 * k,
                   "coulomb": 0.2 + 0.05 * k, "offset": 0.03 * (k - 1), "kt": 0.03, "ke": 0.03,
                   "resistance": 2.0}
              for k, jn in enumerate(robot.joint_names)}
    return from_tables(robot.joint_names, joints)


def test_held_at_rest_under_torque_below_coulomb(tmp_path):
    """Pendulum at 0.2 rad: gravity torque m g L sin 0.2 ≈ 1.01 N·m; with Fc = 1.2 it stays put,
    exactly (no creep); with Fc = 0.8 it slides and comes to rest with |gravity torque| ≤ Fc."""
    robot = pendulum(tmp_path)
    q0 = [0.2]
    g_torque = M * G0 * L * math.sin(0.2)
    robot.actuators = from_tables(robot.joint_names, {"swing": {"coulomb": 1.2}})
    res = simulate(robot, Const([0.0]), [0.2], t_final=5.0, q0=q0, watch_limits=False)
    assert np.all(res.q[:, 0] == 0.2) and np.all(res.v == 0)
    assert res.solver["mode_changes"] == 0 and res.solver["stuck_at_end"] == [1]
    # an extra torque that keeps the total below Fc still holds it; above, it moves
    res = simulate(robot, Const([0.15]), [0.2], t_final=2.0, q0=q0, watch_limits=False)
    assert np.all(res.q[:, 0] == 0.2)
    res = simulate(robot, Const([-0.3]), [0.2], t_final=2.0, q0=q0, watch_limits=False)
    assert res.q[-1, 0] < 0.2 - 1e-3
    robot.actuators = from_tables(robot.joint_names, {"swing": {"coulomb": 0.8, "viscous": 0.05}})
    res = simulate(robot, Const([0.0]), [0.2], t_final=10.0, q0=q0, watch_limits=False)
    qf = res.q[-1, 0]
    assert abs(M * G0 * L * math.sin(qf)) <= 0.8 + 1e-9 and abs(qf) < 0.2
    assert res.solver["stuck_at_end"] == [1]
    assert res.solver["mode_changes"] < 30          # no chattering: a few swings, then stuck
    assert np.all(res.v[res.t > res.t[-1] - 1.0] == 0)
    assert g_torque > 0.8


def independent_voltage_run(robot, act, V, t_final):
    """The same ODE written by hand: armature in the model, joint torque of the DC motors,
    friction Fv q̇ + Fc sign(q̇) + offset, Pinocchio's ABA; SciPy's DOP853."""
    model = robot.model.copy()
    model.armature = act.rotor_inertia * act.gear ** 2
    data = model.createData()
    n = robot.n

    def f(t, x):
        q, v = x[:n], x[n:]
        tau = act.gear * act.kt * (V - act.ke * act.gear * v) / act.R
        tau = tau - (act.Fv * v + act.Fc * np.sign(v) + act.offset)
        return np.concatenate([v, pin.aba(model, data, q, v, tau)])

    return solve_ivp(f, (0, t_final), np.zeros(2 * n), method="DOP853", rtol=1e-11, atol=1e-12,
                     dense_output=True)


def test_friction_voltage_drive_matches_independent_integration(odtu):
    """Constant voltages, every joint slipping forwards from t = 0 (no reversal in 0.3 s): the
    simulator agrees with a hand-written RHS integrated independently."""
    robot = odtu.with_pi(odtu.pi)
    act = odtu_actuators(robot)
    robot.actuators = act
    V = np.array([8.0, 9.0, 7.0])
    T = 0.3
    res = simulate(robot, ConstantInput(V), np.zeros(3), t_final=T, dt=0.01, rtol=1e-11, atol=1e-12,
                   drive="voltage", watch_limits=False)
    ref = independent_voltage_run(robot, act, V, T)
    X = ref.sol(res.t).T
    assert np.all(res.v[1:] > 0)            # all slipping forwards: sign(q̇) = 1 after t = 0
    assert np.abs(res.q - X[:, :3]).max() < 1e-8
    assert np.abs(res.v - X[:, 3:]).max() < 1e-7
    assert res.solver["mode_changes"] == 0
    # the armature matters: without it the run differs clearly
    act0 = odtu_actuators(robot)
    act0.rotor_inertia[:] = 0
    ref0 = independent_voltage_run(robot, act0, V, T)
    assert np.abs(ref0.sol(T)[:3] - res.q[-1]).max() > 1e-3


def test_pd_with_stick_slip_matches_independent_integration_between_events(odtu):
    """A PD step with Coulomb friction: up to the first zero crossing of any rate the run equals
    the hand-written ODE; then joints stop and stay stopped (final rates exactly zero)."""
    robot = odtu.with_pi(odtu.pi)
    act = odtu_actuators(robot)
    robot.actuators = act
    kp, kv = np.array([10.0, 10, 10]), np.array([1.0, 1, 1])
    steps = np.radians([30, 45, 60])
    res = simulate(robot, PD(kp, kv, 3), steps, t_final=5.0, dt=0.005, rtol=1e-10, atol=1e-12,
                   watch_limits=False)
    model = robot.model.copy()
    model.armature = act.armature
    data = model.createData()

    def f(t, x):
        q, v = x[:3], x[3:]
        tau = kp * (steps - q) - kv * v - (act.Fv * v + act.Fc * np.sign(v) + act.offset)
        return np.concatenate([v, pin.aba(model, data, q, v, tau)])

    first = res.segments[1][0] if len(res.segments) > 1 else 5.0
    sol = solve_ivp(f, (0, first), np.zeros(6), method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    m = (res.t > 0) & (res.t < first)
    assert m.sum() > 10
    assert np.abs(res.q[m] - sol.sol(res.t[m])[:3].T).max() < 1e-7
    assert res.solver["mode_changes"] >= 1 and res.solver["stuck_at_end"] == [1, 2, 3]
    last = res.t > res.t[-1] - 0.5
    assert np.all(res.v[last] == 0)


def test_armature_changes_the_pendulum_period(tmp_path):
    """Small swings: ω² = m g L / (J + I_r G²)."""
    robot = pendulum(tmp_path)
    Ir, Gr = 2e-4, 10.0
    robot.actuators = from_tables(robot.joint_names, {"swing": {"rotor_inertia": Ir, "gear_ratio": Gr}})
    a0 = 1e-3
    w = math.sqrt(M * G0 * L / (J + Ir * Gr * Gr))
    res = simulate(robot, Const([0.0]), [a0], t_final=2.0, dt=0.01, q0=[a0], rtol=1e-10, atol=1e-13,
                   watch_limits=False)
    assert np.abs(res.q[:, 0] - a0 * np.cos(w * res.t)).max() < 2e-3 * a0


def test_saturate_clips_at_effort_limit(tmp_path):
    robot = pendulum(tmp_path, effort=2.0)
    res = simulate(robot, PD([500.0], [5.0], 1), [1.0], t_final=1.0, dt=0.01, saturate=True)
    assert np.abs(res.tau).max() <= 2.0 + 1e-12
    assert np.isclose(np.abs(res.tau).max(), 2.0)
    free = simulate(robot, PD([500.0], [5.0], 1), [1.0], t_final=1.0, dt=0.01)
    assert np.abs(free.tau).max() > 100


def test_voltage_drive_needs_motor_constants(tmp_path):
    robot = pendulum(tmp_path)
    robot.actuators = from_tables(robot.joint_names, {"swing": {"kt": 0.1, "ke": 0.1}})
    with pytest.raises(Exception, match="joint 1 'swing' lacks resistance"):
        simulate(robot, ConstantInput([1.0]), [0.0], t_final=0.1, drive="voltage")
    robot.actuators = None
    with pytest.raises(Exception, match="kt, ke, resistance"):
        simulate(robot, ConstantInput([1.0]), [0.0], t_final=0.1, drive="voltage")


def test_budget_names_the_stiff_gain(odtu):
    with pytest.raises(WorkLimitError, match=r"stiff: Kp 1e\+12 on joint \d .* time constant"):
        simulate(odtu, PD([1e12] * 3, [1.0] * 3, 3), np.radians([30, 45, 60]), t_final=1.0,
                 method="RK45", max_evaluations=3000)


@pytest.mark.parametrize("extra, words", [
    (["--duration", "1e9"], "--duration 1e+09 s at --dt 0.1 s gives 1e+10 output samples"),
    (["--dt", "1e-7"], "output samples"),
    (["--step", "1e300,0,0"], "past the cap of 100 turns"),
    (["--rtol", "1"], "--rtol must be below 1"),
    (["--kp", "1e12,1e12,1e12", "--method", "RK45", "--max-evaluations", "3000"], "stiff: Kp"),
    (["--voltage", "5,5,5"], "needs the motor constants"),
])
def test_cli_work_caps_are_one_line_errors(capsys, extra, words):
    args = ["simulate", "odtu_aselsan", "--step", "30,45,60", "--kp", "10,10,10", "--kv", "1,1,1"]
    if "--voltage" in extra:
        args = ["simulate", "odtu_aselsan"]
    for i in range(0, len(extra), 2):   # later options replace earlier ones
        if extra[i] in args:
            j = args.index(extra[i])
            del args[j:j + 2]
    rc = cli.main(args + extra)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and words in err[-1] and "Traceback" not in "\n".join(err)


def test_force_lifts_the_output_cap(odtu, monkeypatch):
    from linearity.simulation import run as R
    monkeypatch.setattr(R, "MAX_OUTPUT_SAMPLES", 50)
    args = (odtu, PD([10] * 3, [1] * 3, 3), np.radians([30, 45, 60]))
    with pytest.raises(WorkLimitError, match="101 output samples"):
        simulate(*args, t_final=1.0, dt=0.01)
    assert simulate(*args, t_final=1.0, dt=0.01, force=True).t.size == 101


def test_cli_voltage_run_json(tmp_path, capsys):
    p = tmp_path / "a.toml"
    p.write_text("[defaults]\ngear_ratio = 100\nrotor_inertia = 5e-6\nviscous = 0.5\ncoulomb = 3.0\n"
                 "kt = 0.05\nke = 0.05\nresistance = 2.0\n")
    import json
    rc = cli.main(["simulate", "odtu_aselsan", "--actuators", str(p), "--voltage", "1.5,0,0.2",
                   "--duration", "2", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    d = json.loads(out)
    assert d["solver"]["drive"] == "voltage" and d["controller"]["controller"] == "constant"
    assert 3 in d["solver"]["stuck_at_end"]     # 0.2 V: stall torque 0.5 N·m < Fc = 3 N·m
    assert d["final_q"][2] == 0.0
    rc = cli.main(["simulate", "odtu_aselsan", "--voltage", "1,1,1", "--kp", "1,1,1"])
    assert rc == 2 and "open loop" in capsys.readouterr().err
