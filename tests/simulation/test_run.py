"""Physics of the simulator against closed forms."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import ellipk

from linearity.model.robot import load_robot
from linearity.simulation import PD, PID, ComputedTorque, Controller, JointStep, QuinticJoint, simulate
from linearity.simulation.forward import ForwardDynamics, SingularInertiaError

M, L, IC = 1.3, 0.4, 2e-3          # pendulum mass (kg), CoM distance (m), CoM inertia (kg m²)
J = IC + M * L * L                 # inertia about the joint axis


def pendulum_urdf(tmp_path, lower=-3.0, upper=3.0) -> str:
    """One revolute joint about y; CoM L below the axis (hangs down at q = 0)."""
    text = f"""<?xml version="1.0"?>
<robot name="pendulum">
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="0 0 {-L}"/><mass value="{M}"/>
      <inertia ixx="{IC}" ixy="0" ixz="0" iyy="{IC}" iyz="0" izz="{IC}"/></inertial>
  </link>
  <joint name="swing" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="{lower}" upper="{upper}" effort="100" velocity="10"/>
  </joint>
</robot>"""
    p = tmp_path / "pendulum.urdf"
    p.write_text(text)
    return str(p)


class Zero(Controller):
    """No torque: the unactuated arm."""
    name = "zero"

    def torque(self, t, q, v, qd, vd, ad, z):
        return np.zeros(self.n)


def test_energy_conserved_unactuated_without_gravity(odtu):
    robot = odtu.with_gravity([0, 0, 0])
    q0, v0 = np.array([0.3, -0.4, -1.0]), np.array([1.5, -2.0, 3.0])
    res = simulate(robot, Zero(3), JointStep(q0), t_final=3.0, q0=q0, v0=v0,
                   rtol=1e-11, atol=1e-12, watch_limits=False)
    fd = ForwardDynamics(robot)
    e0 = fd.kinetic_energy(q0, v0)
    e = [fd.kinetic_energy(q, v) for q, v in zip(res.q, res.v)]
    assert e0 > 0.1
    assert np.max(np.abs(np.array(e) - e0)) < 1e-8 * e0
    # and the arm really moved (coupled, non-trivial motion)
    assert np.ptp(res.v[:, 0]) > 0.1


def test_total_energy_conserved_with_gravity(tmp_path):
    robot = load_robot("double_pendulum")
    q0 = np.array([1.0, -0.5])
    res = simulate(robot, Zero(2), JointStep(q0), t_final=3.0, q0=q0, rtol=1e-11, atol=1e-12,
                   watch_limits=False)
    fd = ForwardDynamics(robot)
    E = np.array([fd.kinetic_energy(q, v) + fd.potential_energy(q) for q, v in zip(res.q, res.v)])
    scale = np.max([fd.kinetic_energy(q, v) for q, v in zip(res.q, res.v)])
    assert scale > 0.01
    assert np.max(np.abs(E - E[0])) < 1e-8 * scale


def test_single_pendulum_small_angle_matches_closed_form(tmp_path):
    robot = load_robot(pendulum_urdf(tmp_path))
    th0 = 1e-3
    w = math.sqrt(M * 9.81 * L / J)
    res = simulate(robot, Zero(1), JointStep([0.0]), t_final=4.0, dt=0.01, q0=[th0],
                   rtol=1e-11, atol=1e-14)
    exact = th0 * np.cos(w * res.t)
    # nonlinearity shifts the frequency by θ0²/16 ≈ 6e-8 relative: far below this bound
    assert np.max(np.abs(res.q[:, 0] - exact)) < 1e-8


def test_single_pendulum_large_amplitude_exact_period(tmp_path):
    robot = load_robot(pendulum_urdf(tmp_path))
    th0 = 2.0
    w = math.sqrt(M * 9.81 * L / J)
    period = 4 * ellipk(math.sin(th0 / 2) ** 2) / w        # exact, complete elliptic integral
    res = simulate(robot, Zero(1), JointStep([0.0]), t_final=period, q0=[th0],
                   rtol=1e-11, atol=1e-13)
    assert res.q[-1, 0] == pytest.approx(th0, abs=1e-7)
    assert abs(res.v[-1, 0]) < 1e-6
    # and the small-angle period would be wrong by a lot here
    assert period > 1.2 * (2 * math.pi / w)


def analytic_pd_error(t, e0, kp, kv):
    wn = math.sqrt(kp / J)
    z = kv / (2 * math.sqrt(kp * J))
    wd = wn * math.sqrt(1 - z * z)
    return e0 * np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))


def test_pd_step_matches_second_order_response(tmp_path):
    robot = load_robot(pendulum_urdf(tmp_path)).with_gravity([0, 0, 0])
    kp, kv, step = 4.0, 0.2, 0.5
    res = simulate(robot, PD([kp], [kv]), [step], t_final=5.0, dt=0.01, rtol=1e-10, atol=1e-12)
    e = analytic_pd_error(res.t, step, kp, kv)
    assert np.max(np.abs(res.e[:, 0] - e)) < 1e-7
    assert np.max(np.abs(res.tau[:, 0] - (kp * res.e[:, 0] - kv * res.v[:, 0]))) < 1e-12


def test_pi_integrated_with_state_matches_fine_sampling_and_closed_form(tmp_path):
    robot = load_robot(pendulum_urdf(tmp_path)).with_gravity([0, 0, 0])
    kp, kv, step = 4.0, 0.2, 0.5
    res = simulate(robot, PD([kp], [kv]), [step], t_final=40.0, rtol=1e-10, atol=1e-12)
    fine = res.resample(1e-3)
    from scipy.integrate import simpson
    sampled = simpson(fine.e[:, 0] ** 2, x=fine.t)
    assert pytest.approx(sampled, rel=1e-7) == res.PI
    # ISE of x'' + a x' + b x = 0, x(0) = x0, x'(0) = 0 over [0, ∞): x0² (a² + b) / (2ab)
    a, b = kv / J, kp / J
    tail = analytic_pd_error(40.0, step, kp, kv) ** 2
    assert tail < 1e-12
    assert pytest.approx(step ** 2 * (a * a + b) / (2 * a * b), rel=1e-7) == res.PI


def test_pi_is_sum_of_joint_ise(odtu):
    res = simulate(odtu, PD([10] * 3, [1] * 3), np.radians([30, 45, 60]), t_final=2.0)
    assert pytest.approx(res.ise.sum(), rel=1e-14) == res.PI
    assert np.all(res.ise > 0)


def test_pd_with_gravity_settles_at_static_equilibrium_and_pid_removes_it(tmp_path):
    robot = load_robot(pendulum_urdf(tmp_path))
    kp, kv, target = 8.0, 2.0, 0.6
    pd = simulate(robot, PD([kp], [kv]), [target], t_final=30.0)
    # static balance: kp (target - θ) = m g L sin θ
    th = brentq(lambda x: kp * (target - x) - M * 9.81 * L * math.sin(x), -1, 1)
    assert pd.q[-1, 0] == pytest.approx(th, abs=1e-6)
    assert abs(pd.final_error[0]) > 0.1
    pid = simulate(robot, PID([kp], [kv], [4.0]), [target], t_final=30.0)
    assert abs(pid.final_error[0]) < 1e-3


def test_limit_violation_recorded_at_analytic_crossing(tmp_path):
    robot = load_robot(pendulum_urdf(tmp_path, lower=-1.0, upper=0.4)).with_gravity([0, 0, 0])
    kp, kv, step = 4.0, 0.2, 0.5
    res = simulate(robot, PD([kp], [kv]), [step], t_final=5.0, rtol=1e-10, atol=1e-12)
    f = lambda t: step - analytic_pd_error(t, step, kp, kv) - 0.4
    t_in = brentq(f, 0.01, 0.5 * math.pi / math.sqrt(kp / J) * 1.5)
    first = res.limit_violations[0]
    assert first["joint"] == 1 and first["side"] == "upper" and first["limit"] == 0.4
    assert first["time"] == pytest.approx(t_in, abs=1e-6)
    t_out = brentq(f, t_in + 1e-3, first["exit_time"] + 0.05)
    assert first["exit_time"] == pytest.approx(t_out, abs=1e-6)
    peak = step - np.min(analytic_pd_error(np.linspace(t_in, t_out, 20001), step, kp, kv))
    assert first["value"] == pytest.approx(peak, abs=1e-6)
    assert len(res.limit_violations) >= 2      # the oscillation re-enters the band later
    assert res.stopped is None and res.t_final == 5.0


def test_stop_at_limits_names_joint_and_time(odtu):
    res = simulate(odtu, PD([10] * 3, [1] * 3), np.radians([30, 45, 60]), t_final=5.0,
                   stop_at_limits=True)
    assert res.stopped is not None and "joint 3 'joint3'" in res.stopped and "upper" in res.stopped
    assert res.t_final < 1.0
    assert f"t = {res.t_final:.6g} s" in res.stopped
    assert res.q[-1, 2] == pytest.approx(odtu.upper[2], abs=1e-6)
    # recorded mode sees the same first crossing, and more
    rec = simulate(odtu, PD([10] * 3, [1] * 3), np.radians([30, 45, 60]), t_final=5.0)
    j3 = [v for v in rec.limit_violations if v["joint"] == 3][0]
    assert j3["time"] == pytest.approx(res.t_final, abs=1e-5)
    assert {v["joint"] for v in rec.limit_violations} >= {2, 3}


def test_start_on_limit_is_not_a_violation(odtu):
    # ODTÜ-ASELSAN's θ1 ∈ [0, 2π]: home sits on the lower limit
    res = simulate(odtu, PD([10] * 3, [1] * 3), np.radians([30, -20, -30]), t_final=1.0)
    assert not [v for v in res.limit_violations if v["joint"] == 1 and v["time"] == 0.0]


def test_computed_torque_exact_model_tracks_trajectory(odtu):
    q0, q1 = np.array([0.2, -0.3, -0.5]), np.array([1.2, 0.4, -1.8])
    ref = QuinticJoint(q0, q1, 1.5)
    ct = ComputedTorque(odtu, [100] * 3, [20] * 3)
    res = simulate(odtu, ct, ref, t_final=2.0, dt=0.01, rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(res.e)) < 1e-6
    assert np.max(np.abs(res.q[-1] - q1)) < 1e-6
    assert np.ptp(res.tau, axis=0).max() > 0.5          # it really had to work
    wrong = simulate(odtu, ComputedTorque(odtu, [100] * 3, [20] * 3, model_error=0.3), ref,
                     t_final=2.0, dt=0.01, rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(wrong.e)) > 1e-3


def test_computed_torque_exact_model_step_is_decoupled_second_order(odtu):
    # with the exact model every joint obeys e'' + Kv e' + Kp e = 0, whatever the arm
    kp, kv = 9.0, 1.2
    step = np.radians([30, -20, -40])
    res = simulate(odtu, ComputedTorque(odtu, [kp] * 3, [kv] * 3), step, t_final=3.0, dt=0.05,
                   rtol=1e-10, atol=1e-12)
    wn, z = 3.0, kv / 6.0
    wd = wn * math.sqrt(1 - z * z)
    e = step[None, :] * (np.exp(-z * wn * res.t) * (np.cos(wd * res.t) + z / math.sqrt(1 - z * z)
                                                     * np.sin(wd * res.t)))[:, None]
    assert np.max(np.abs(res.e - e)) < 1e-7


def test_massless_link_is_a_clear_error(odtu):
    pi = odtu.pi.copy()
    pi[20:30] = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bad = odtu.with_pi(pi)
    with pytest.raises(SingularInertiaError):
        simulate(bad, PD([1] * 3, [1] * 3), [0, 0, 0], t_final=1.0)


@pytest.mark.parametrize("method", ["RK45", "DOP853", "Radau", "BDF"])
def test_other_methods_agree_with_lsoda(odtu, method):
    args = dict(t_final=1.0, rtol=1e-9, atol=1e-11)
    a = simulate(odtu, PD([10] * 3, [1] * 3), np.radians([30, 45, 60]), **args)
    b = simulate(odtu, PD([10] * 3, [1] * 3), np.radians([30, 45, 60]), method=method, **args)
    assert b.solver["method"] == method
    assert pytest.approx(a.PI, rel=1e-6) == b.PI
    assert np.max(np.abs(a.q - b.q)) < 1e-6


def test_region_means_are_exact(odtu):
    import itertools

    from linearity.simulation import region_means
    H, G = region_means(odtu)
    x, w = np.polynomial.legendre.leggauss(16)
    fd = ForwardDynamics(odtu)
    grids = [(0.5 * (a + b) + 0.5 * (b - a) * x, 0.5 * w) for a, b in odtu.limits()]
    Hr, Gr, z = np.zeros((3, 3)), np.zeros(3), np.zeros(3)
    for (q1, w1), (q2, w2), (q3, w3) in itertools.product(*[list(zip(*g)) for g in grids]):
        q = np.array([q1, q2, q3])
        Hr += w1 * w2 * w3 * fd.mass_matrix(q)
        Gr += w1 * w2 * w3 * fd.inverse(q, z, z)
    assert np.allclose(H, Hr, atol=1e-13) and np.allclose(G, Gr, atol=1e-12)
