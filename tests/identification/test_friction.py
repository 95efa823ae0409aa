"""Identification with joint friction and armature: exact recovery from data made by
plain Pinocchio RNEA plus the friction law, honest standard deviations, the base reduction of
the actuator columns, the consistent variant's bounds, and the CLI."""
from __future__ import annotations

import json

import numpy as np
import pytest

from linearity._util.errors import UserError
from linearity._util.pin import pin
from linearity.cli.main import main
from linearity.dynamics.baseparams import base_parameters
from linearity.identification import (
    FourierTrajectory,
    Measurements,
    build_regression,
    consistent_least_squares,
    identify,
    joint_limits,
    least_squares,
    write_csv,
)
from linearity.identification.excitation import _feasible_start, fourier_basis
from linearity.identification.regressor import actuator_columns, extended_base, stacked_regressor
from linearity.model.actuators import from_tables
from linearity.model.robot import load_robot

ALL = ("viscous", "coulomb", "offset", "armature")


def fourier(robot, seed=0, L=4, period=6.0) -> FourierTrajectory:
    lim = joint_limits(robot)
    t = np.arange(100) * period / 100
    Bq, Bv, Ba = fourier_basis(t, robot.n, L, period)
    x = _feasible_start(np.random.default_rng(seed), robot.n, L, period, lim, Bq, Bv, Ba)
    return FourierTrajectory.from_vector(x, robot.n, L, period)


def actuated(robot):
    """A copy carrying known friction and armature (ODTÜ has none published: chosen values)."""
    r = robot.with_pi(robot.pi)
    joints = {jn: {"viscous": 0.08 + 0.03 * k, "coulomb": 0.25 + 0.07 * k, "offset": 0.04 * (k - 1),
                   "armature": 0.015 * (k + 1)} for k, jn in enumerate(r.joint_names)}
    r.actuators = from_tables(r.joint_names, joints)
    return r


def rnea_data(robot, traj, t):
    """τ = RNEA (no armature in the model) + I_a q̈ + Fv q̇ + Fc sign(q̇) + offset: the toolkit's
    forward path is not used."""
    Q, V, A = traj.sample(t)
    model = robot.model.copy()
    model.armature = np.zeros(robot.n)
    data = model.createData()
    act = robot.actuators
    tau = np.array([pin.rnea(model, data, Q[i], V[i], A[i]) for i in range(t.size)])
    tau = tau + act.armature * A + act.Fv * V + act.Fc * np.sign(V) + act.offset
    return Q, V, A, tau


@pytest.fixture(scope="module")
def odtu_act(odtu):
    return actuated(odtu), base_parameters(odtu)


@pytest.fixture(scope="module")
def ur5_actuated():
    r = load_robot("ur5")
    return actuated(r), base_parameters(r)


def truth(robot, bp):
    return bp.beta(np.concatenate([robot.pi, robot.actuators.vector(ALL)]))


@pytest.mark.parametrize("name", ["odtu_act", "ur5_actuated"])
def test_noise_free_recovered_to_1e9(request, name):
    robot, bp0 = request.getfixturevalue(name)
    bp = extended_base(robot, bp0, ALL)
    t = np.arange(1200) * 0.01     # two periods: the estimation part (75 %) reverses every joint
    Q, V, A, tau = rnea_data(robot, fourier(robot, seed=3), t)
    reg = build_regression(robot, Q, V, A, tau, bp, terms=ALL)
    est = least_squares(reg)
    true = truth(robot, bp)
    assert np.max(np.abs(est.beta - true)) <= 1e-9 * np.max(np.abs(true))
    ident = identify(robot, Measurements(t, Q, tau, V, A), bp=bp0, terms=ALL, reference_is_truth=True)
    fr = ident.friction()
    act = robot.actuators
    for k, row in enumerate(fr):
        for key, arr in (("Fv", act.Fv), ("Fc", act.Fc), ("offset", act.offset), ("armature", act.armature)):
            if row[key] is None:     # grouped: the combination carries it
                assert row[f"{key}_grouped_in"] in ident.bp.names
            else:
                assert abs(row[key] - arr[k]) <= 1e-9 * max(1.0, abs(arr[k]))
    assert np.all(ident.holdout_rms <= 1e-9 * np.abs(tau).max())


def test_extended_base_groups_first_armature_into_zzr1(odtu_act):
    robot, bp0 = odtu_act
    bp = extended_base(robot, bp0, ALL)
    assert "Ia1" in bp.dependent and bp.combinations["ZZR1"]["Ia1"] == 1.0
    assert all(f"Fv{k}" in bp.names and f"Fc{k}" in bp.names and f"off{k}" in bp.names for k in (1, 2, 3))
    assert "Ia3" in bp.names
    # W θ = W_B K θ on fresh random states for random θ
    rng = np.random.default_rng(5)
    Q, V, A = rng.uniform(-3, 3, (30, 3)), rng.normal(size=(30, 3)), rng.normal(size=(30, 3))
    W = np.hstack([stacked_regressor(robot, Q, V, A), actuator_columns(V, A, ALL)])
    for _ in range(3):
        th = rng.normal(size=bp.n_full)
        assert np.allclose(W @ th, W[:, bp.base_index] @ (bp.K @ th), atol=1e-11 * np.abs(W @ th).max())


def test_errors_within_reported_std(odtu_act):
    """Gaussian noise on the torques: z = error/std is standard normal (95 % within 1.96) and
    the χ² of the errors matches its degrees of freedom."""
    robot, bp0 = odtu_act
    bp = extended_base(robot, bp0, ALL)
    t = np.arange(400) * 0.015
    Q, V, A, tau0 = rnea_data(robot, fourier(robot, seed=4), t)
    true = truth(robot, bp)
    zs, chi2, seeds = [], 0.0, 30
    for seed in range(seeds):
        rng = np.random.default_rng(200 + seed)
        reg = build_regression(robot, Q, V, A, tau0 + 0.05 * rng.normal(size=tau0.shape), bp, terms=ALL)
        est = least_squares(reg)
        e = est.beta - true
        zs.append(e / est.std)
        chi2 += float(e @ np.linalg.solve(est.cov, e))
    z = np.concatenate(zs)
    inside = np.mean(np.abs(z) < 1.96)
    assert 0.92 <= inside <= 0.98
    dof = seeds * bp.rank
    assert abs(chi2 - dof) < 4 * np.sqrt(2 * dof)


def test_consistent_keeps_friction_and_armature_non_negative(odtu_act):
    """True Fc3 = 0 and Ia3 = 0 with noise: the plain estimate may go negative, the consistent
    one stays ≥ 0 (and ≥ 0 for every Fv, Fc, Ia)."""
    robot, bp0 = odtu_act
    r = robot.with_pi(robot.pi)
    r.actuators = from_tables(r.joint_names, {jn: {"viscous": 0.1, "coulomb": 0.3 if k < 2 else 0.0,
                                                   "armature": 0.02 if k < 2 else 0.0}
                                              for k, jn in enumerate(r.joint_names)})
    terms = ("viscous", "coulomb", "armature")
    bp = extended_base(r, bp0, terms)
    t = np.arange(300) * 0.02
    Q, V, A, tau0 = rnea_data(r, fourier(r, seed=6), t)
    negative_seen = False
    for seed in range(6):
        rng = np.random.default_rng(seed)
        reg = build_regression(r, Q, V, A, tau0 + 0.2 * rng.normal(size=tau0.shape), bp, terms=terms)
        est = least_squares(reg)
        cons = consistent_least_squares(reg, r)
        plain = {nm: est.beta[i] for i, nm in enumerate(bp.names)}
        negative_seen |= plain["Fc3"] < 0 or plain["Ia3"] < 0
        xi = cons.pi[30:]
        assert cons.success and np.all(xi >= -1e-9)
    assert negative_seen


def test_consistent_noise_free_recovers_friction(ur5_actuated):
    """UR5's links are physically consistent, so the truth is feasible and is recovered (to the
    accuracy of the null-space regulariser, as without friction: 1.4e-5 there)."""
    robot, bp0 = ur5_actuated
    bp = extended_base(robot, bp0, ALL)
    t = np.arange(300) * 0.02
    Q, V, A, tau = rnea_data(robot, fourier(robot, seed=2), t)
    reg = build_regression(robot, Q, V, A, tau, bp, terms=ALL)
    cons = consistent_least_squares(reg, robot, prior="model")
    true = truth(robot, bp)
    assert cons.success
    assert np.max(np.abs(cons.beta - true)) <= 1e-5 * np.max(np.abs(true))
    assert np.all(cons.pi[60:66] >= 0) and np.all(cons.pi[66:72] >= 0) and np.all(cons.pi[78:] >= 0)


def test_still_joint_is_named(odtu_act):
    robot, bp0 = odtu_act
    t = np.arange(200) * 0.02
    Q, V, A, tau = rnea_data(robot, fourier(robot, seed=1), t)
    Q[:, 1], V[:, 1], A[:, 1] = 0.3, 0.0, 0.0
    with pytest.raises(UserError, match="joint 2 'joint2' does not move in the data"):
        build_regression(robot, Q, V, A, tau, terms=("viscous",))
    Q, V, A, tau = rnea_data(robot, fourier(robot, seed=1), t)
    V[:, 2] = np.abs(V[:, 2]) + 0.1
    with pytest.raises(UserError, match="joint 3 'joint3' moves in one direction only"):
        build_regression(robot, Q, V, A, tau, terms=("coulomb", "offset"))


def _write(tmp_path, robot, seed=3, freeze=None, currents=None):
    t = np.arange(1200) * 0.01
    Q, V, A, tau = rnea_data(robot, fourier(robot, seed=seed), t)
    if freeze is not None:
        Q[:, freeze], V[:, freeze], A[:, freeze] = 0.2, 0.0, 0.0
    p = write_csv(Measurements(t, Q, tau, V, A), tmp_path / "f.csv")
    if currents is not None:   # tau columns → i = tau / (G kt)
        lines = p.read_text().splitlines()
        head = lines[0].split(",")
        rows = [list(map(float, ln.split(","))) for ln in lines[1:]]
        n = robot.n
        for r in rows:
            for k in range(n):
                r[-n + k] /= currents[0][k] * currents[1][k]
        head = head[:-n] + [f"i{k + 1}" for k in range(n)]
        p.write_text(",".join(head) + "\n" + "\n".join(",".join(repr(x) for x in r) for r in rows) + "\n")
    return p


def _toml(tmp_path, robot, motor=False):
    a = robot.actuators
    lines = []
    for k, jn in enumerate(robot.joint_names):
        lines += [f"[joint.{jn}]", f"viscous = {float(a.Fv[k])!r}", f"coulomb = {float(a.Fc[k])!r}",
                  f"offset = {float(a.offset[k])!r}", f"armature = {float(a.armature[k])!r}"]
        if motor:
            lines += [f"gear_ratio = {50.0 + 10 * k}", "kt = 0.04", "ke = 0.04", "resistance = 1.5"]
    p = tmp_path / "act.toml"
    p.write_text("\n".join(lines) + "\n")
    return p


def test_cli_friction_json(tmp_path, capsys, odtu_act):
    robot, _ = odtu_act
    data = _write(tmp_path, robot)
    act = _toml(tmp_path, robot)
    rc = main(["identify", "odtu_aselsan", "--data", str(data), "--friction", "viscous,coulomb,offset",
               "--armature", "--actuators", str(act), "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    d = json.loads(out)
    assert len(d["friction"]) == 3
    for k, row in enumerate(d["friction"]):
        for key in ("Fv", "Fv_std", "Fc", "Fc_std", "offset", "offset_std", "armature", "armature_std"):
            assert key in row
        assert abs(row["Fv"] - robot.actuators.Fv[k]) < 1e-9 and row["Fv_std"] >= 0
        assert abs(row["Fc"] - robot.actuators.Fc[k]) < 1e-9
    assert d["friction"][0]["armature"] is None and d["friction"][0]["armature_grouped_in"] == "ZZR1"
    assert abs(d["friction"][2]["armature"] - robot.actuators.armature[2]) < 1e-9
    rc = main(["identify", "odtu_aselsan", "--data", str(data), "--friction", "viscous,coulomb",
               "--actuators", str(act), "--plot", str(tmp_path / "h.png")])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert "friction and armature per joint" in out and (tmp_path / "h.png").exists()
    assert (tmp_path / "h_params.png").exists()


def test_cli_currents_use_actuator_constants(tmp_path, capsys, odtu_act):
    robot, _ = odtu_act
    act = _toml(tmp_path, robot, motor=True)
    gear, kt = [50.0, 60.0, 70.0], [0.04] * 3
    data = _write(tmp_path, robot, currents=(gear, kt))
    rc = main(["identify", "odtu_aselsan", "--data", str(data), "--friction", "viscous,coulomb,offset",
               "--armature", "--actuators", str(act), "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    d = json.loads(out)
    assert abs(d["friction"][1]["Fc"] - robot.actuators.Fc[1]) < 1e-8
    assert d["data"]["gear_ratio"] == gear


@pytest.mark.parametrize("extra, msg", [
    (["--friction", "viscous,stiction"], "unknown --friction term 'stiction'"),
    (["--friction", "armature"], "its own flag --armature"),
    (["--gear", "0", "--kt", "0.1"], "gear ratio must be > 0"),
])
def test_cli_bad_terms(tmp_path, capsys, odtu_act, extra, msg):
    robot, _ = odtu_act
    data = _write(tmp_path, robot)
    if "--gear" in extra:
        lines = data.read_text().replace("tau", "i")
        data.write_text(lines)
    rc = main(["identify", "odtu_aselsan", "--data", str(data), *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and msg in err[-1]


def test_cli_still_joint_exit_2(tmp_path, capsys, odtu_act):
    robot, _ = odtu_act
    data = _write(tmp_path, robot, freeze=2)
    rc = main(["identify", "odtu_aselsan", "--data", str(data), "--friction", "viscous,coulomb"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and "joint 3 'joint3' does not move in the data" in err[-1]


def test_cli_motor_voltages_use_ke_and_R(tmp_path, capsys, odtu_act):
    """volt1…voltN columns: τ = G kt (V − ke G q̇)/R with the constants of the --actuators file."""
    robot, _ = odtu_act
    act = _toml(tmp_path, robot, motor=True)
    gear, kt, ke, R = np.array([50.0, 60.0, 70.0]), 0.04, 0.04, 1.5
    p = _write(tmp_path, robot)
    lines = p.read_text().splitlines()
    head = lines[0].split(",")
    rows = np.array([list(map(float, ln.split(","))) for ln in lines[1:]])
    n = 3
    v = rows[:, 1 + n:1 + 2 * n]
    rows[:, -n:] = rows[:, -n:] * R / (gear * kt) + ke * gear * v   # torque → terminal voltage
    head = head[:-n] + [f"volt{k + 1}" for k in range(n)]
    p.write_text(",".join(head) + "\n" + "\n".join(",".join(repr(float(x)) for x in r) for r in rows) + "\n")
    rc = main(["identify", "odtu_aselsan", "--data", str(p), "--friction", "viscous,coulomb,offset",
               "--actuators", str(act), "--armature", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    d = json.loads(out)
    for k, row in enumerate(d["friction"]):
        assert abs(row["Fc"] - robot.actuators.Fc[k]) < 1e-8 and abs(row["Fv"] - robot.actuators.Fv[k]) < 1e-8
    rc = main(["identify", "odtu_aselsan", "--data", str(p)])
    assert rc == 2 and "torque constant" in capsys.readouterr().err
