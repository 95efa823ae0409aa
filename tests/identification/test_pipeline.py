"""Identification (report ch. 4): exact recovery without noise, standard deviations that match
the scatter of the errors, excitation vs the report's constant-velocity motion, the
physically consistent variant, CSV errors and the CLI."""
from __future__ import annotations

import json
import warnings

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
    constant_velocity,
    estimate_derivatives,
    identify,
    implied_parameters,
    joint_limits,
    least_squares,
    link_report,
    optimise_fourier,
    read_csv,
    synthetic,
    trajectory_condition,
    write_csv,
)
from linearity.identification.data import DataError
from linearity.identification.excitation import _feasible_start, _LogCondition, fourier_basis
from linearity.model.robot import load_robot


@pytest.fixture(scope="module")
def robots():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # odtu_aselsan's link 1 is inconsistent as published
        out = {name: load_robot(name) for name in ("odtu_aselsan", "planar_3r")}
    return {name: (r, base_parameters(r)) for name, r in out.items()}


def random_fourier(robot, seed=0, L=4, period=6.0) -> FourierTrajectory:
    """A feasible (within the limits) but not optimised Fourier trajectory."""
    lim = joint_limits(robot)
    t = np.arange(100) * period / 100
    Bq, Bv, Ba = fourier_basis(t, robot.n, L, period)
    x = _feasible_start(np.random.default_rng(seed), robot.n, L, period, lim, Bq, Bv, Ba)
    return FourierTrajectory.from_vector(x, robot.n, L, period)


# --------------------------------------------------------------------------- regressor
def test_fourier_derivatives_and_limits(robots):
    robot, _ = robots["odtu_aselsan"]
    tr = random_fourier(robot, seed=3)
    t = np.linspace(0, 6, 601)
    q, v, a = tr.sample(t)
    assert np.allclose(np.gradient(q, t, axis=0)[1:-1], v[1:-1], atol=2e-3)
    assert np.allclose(np.gradient(v, t, axis=0)[1:-1], a[1:-1], atol=1e-2)
    assert np.allclose(tr.sample([6.0])[0], tr.sample([0.0])[0])  # periodic
    lim = joint_limits(robot)
    assert (q >= lim.lower - 1e-9).all() and (q <= lim.upper + 1e-9).all()
    assert (np.abs(v) <= lim.vmax + 1e-9).all() and (np.abs(a) <= lim.amax + 1e-9).all()


@pytest.mark.parametrize("name", ["odtu_aselsan", "planar_3r"])
def test_regressor_reproduces_rnea(robots, name):
    robot, bp = robots[name]
    q, v, a = random_fourier(robot).sample(np.linspace(0, 6, 7))
    tau = np.array([pin.rnea(robot.model, robot.model.createData(), *s) for s in zip(q, v, a)])
    reg = build_regression(robot, q, v, a, tau, bp)
    assert np.allclose(reg.W_full @ robot.pi, reg.y, rtol=0, atol=1e-12 * np.abs(tau).max())
    assert np.allclose(reg.W @ bp.beta(robot.pi), reg.y, rtol=0, atol=1e-12 * np.abs(tau).max())


@pytest.mark.parametrize("name", ["odtu_aselsan", "planar_3r"])
def test_noise_free_simulation_recovers_base_parameters(robots, name):
    robot, bp = robots[name]
    m = synthetic(robot, random_fourier(robot, seed=1), duration=6.0, dt=0.02)
    reg = build_regression(robot, m.q, m.v, m.a, m.tau, bp)
    est = least_squares(reg)
    true = bp.beta(robot.pi)
    assert not est.ill_conditioned and est.cond < 1e3
    assert np.max(np.abs(est.beta - true)) <= 1e-8 * np.max(np.abs(true))
    # and through the pipeline, with a held-out part
    ident = identify(robot, m, bp=bp, reference_is_truth=True)
    assert np.max(np.abs(ident.error)) <= 1e-8 * np.max(np.abs(true))
    assert np.all(ident.holdout_rms <= 1e-8 * np.abs(m.tau).max())


# --------------------------------------------------------------------------- statistics
def _chi2(robot, bp, weighted, sig, seeds=30):
    q, v, a = random_fourier(robot, seed=2).sample(np.arange(300) * 6.0 / 300)
    tau0 = np.array([pin.rnea(robot.model, robot.model.createData(), *s) for s in zip(q, v, a)])
    true = bp.beta(robot.pi)
    chi2, zs, stds = 0.0, [], []
    for seed in range(seeds):
        rng = np.random.default_rng(100 + seed)
        reg = build_regression(robot, q, v, a, tau0 + rng.normal(size=tau0.shape) * sig, bp)
        est = least_squares(reg, weighted=weighted)
        e = est.beta - true
        chi2 += float(e @ np.linalg.solve(est.cov, e))
        zs.append(e / est.std)
        stds.append(est.std)
    return chi2, np.array(zs), np.array(stds)


@pytest.mark.parametrize("weighted", [False, True])
def test_errors_match_reported_standard_deviations(robots, weighted):
    robot, bp = robots["odtu_aselsan"]
    sig = np.array([0.02, 0.1, 0.05]) if weighted else 0.05
    chi2, z, _ = _chi2(robot, bp, weighted, sig)
    dof = 30 * bp.rank  # chi-square with 450 dof: mean 450, std 30
    assert dof - 5 * np.sqrt(2 * dof) < chi2 < dof + 5 * np.sqrt(2 * dof)
    assert np.mean(np.abs(z) < 4) > 0.99


def test_weighting_helps_with_unequal_noise(robots):
    robot, bp = robots["odtu_aselsan"]
    sig = np.array([0.01, 0.2, 0.05])
    _, _, s_ols = _chi2(robot, bp, False, sig, seeds=3)
    _, _, s_wls = _chi2(robot, bp, True, sig, seeds=3)
    assert np.median(s_wls / s_ols) < 0.8


def test_synthetic_noise_level_is_seen_in_residuals(robots):
    robot, bp = robots["planar_3r"]
    m = synthetic(robot, random_fourier(robot, seed=4), 6.0, 0.01, noise_tau=[0.01, 0.02, 0.04], seed=5)
    est = least_squares(build_regression(robot, m.q, m.v, m.a, m.tau, bp), weighted=True)
    assert np.allclose(est.sigma_joint, [0.01, 0.02, 0.04], rtol=0.15)


# --------------------------------------------------------------------------- excitation
def test_optimised_excitation_beats_constant_velocity(robots):
    robot, bp = robots["odtu_aselsan"]
    res = optimise_fourier(robot, bp, harmonics=3, period=6.0, n_eval=24, n_check=80, starts=1,
                           maxiter=12, seed=0)
    assert res.cond < res.cond_start
    q, v, a = res.trajectory.sample(np.arange(80) * 6.0 / 80)
    lim = res.limits
    assert (q >= lim.lower - 1e-7).all() and (q <= lim.upper + 1e-7).all()
    assert (np.abs(v) <= lim.vmax + 1e-7).all() and (np.abs(a) <= lim.amax + 1e-7).all()
    cv = constant_velocity(robot, 20.0)
    t = np.linspace(0, 20, 200)
    cond_cv = trajectory_condition(robot, cv, t, bp)
    assert np.abs(cv.sample(t)[2]).max() < 0.02 * np.abs(cv.sample(t)[1]).max()
    assert res.cond < 30 and cond_cv > 100 * res.cond


@pytest.mark.parametrize("name", ["odtu_aselsan", "panda"])   # panda: armature, 7 joints
def test_log_condition_gradient_equals_central_differences(robots, name):
    """The exact gradient of log cond(W_B) (RNEA derivatives with the singular vectors as
    parameters) against central differences of the objective, at a random feasible start."""
    if name in robots:
        robot, bp = robots[name]
    else:
        robot = load_robot(name)
        robot.model.armature[:] = 0.1   # rotor inertia: in RNEA, not in W; it must cancel
        bp = base_parameters(robot)
    n, L, T = robot.n, 3, 6.0
    f = _LogCondition(robot, bp, np.arange(24) * T / 24, n, L, T)
    lim = joint_limits(robot)
    x = _feasible_start(np.random.default_rng(3), n, L, T, lim, *fourier_basis(np.arange(60) * T / 60, n, L, T))
    g = f.gradient(x)
    h = 1e-6
    fd = np.array([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(x.size)])
    assert np.abs(g - fd).max() <= 1e-6 * np.abs(fd).max()
    assert f(x) == pytest.approx(np.log(trajectory_condition(
        robot, FourierTrajectory.from_vector(x, n, L, T), np.arange(24) * T / 24, bp)), rel=1e-12)


def test_constant_velocity_is_flagged_ill_conditioned(robots):
    robot, bp = robots["odtu_aselsan"]
    m = synthetic(robot, constant_velocity(robot, 20.0), 20.0, 0.02, noise_tau=0.05, seed=0)
    est = least_squares(build_regression(robot, m.q, m.v, m.a, m.tau, bp))
    assert est.cond > 1e3 and est.ill_conditioned
    assert "condition number" in est.flags[0] and "exciting trajectory" in est.flags[0]


# --------------------------------------------------------------------------- consistent LS
def test_consistent_noise_free_recovers_truth(robots):
    robot, bp = robots["odtu_aselsan"]
    m = synthetic(robot, random_fourier(robot, seed=1), 6.0, 0.02)
    ce = consistent_least_squares(build_regression(robot, m.q, m.v, m.a, m.tau, bp), robot)
    true = bp.beta(robot.pi)
    assert ce.success
    assert np.max(np.abs(ce.beta - true)) <= 1e-6 * np.max(np.abs(true))
    # link 1 is inconsistent as published (triangle inequality); the fit is not
    assert all(l["pseudo_inertia_min_eig"] >= -1e-9 and l["mass"] > 0 for l in ce.links)


def test_consistent_fixes_an_inconsistent_plain_estimate(robots):
    robot, bp = robots["odtu_aselsan"]
    zz3 = bp.names.index("ZZ3")
    found = None
    for seed in range(6):
        m = synthetic(robot, constant_velocity(robot, 20.0), 20.0, 0.02, noise_tau=0.05, seed=seed)
        reg = build_regression(robot, m.q, m.v, m.a, m.tau, bp)
        est = least_squares(reg)
        if est.beta[zz3] < 0:  # a negative moment of inertia about joint 3's axis
            found = (reg, est)
            break
    assert found is not None, "constant-velocity data never gave a negative ZZ3 in 6 seeds"
    reg, est = found
    plain = link_report(implied_parameters(bp, est.beta, robot.pi), robot.link_names)
    assert plain[2]["problems"] and plain[2]["pseudo_inertia_min_eig"] < 0
    ce = consistent_least_squares(reg, robot)
    assert ce.success and ce.cost >= ce.cost_plain * (1 - 1e-9)
    for l in ce.links:
        assert l["mass"] > 0 and l["pseudo_inertia_min_eig"] >= -1e-9
    assert ce.beta[zz3] > 0


# --------------------------------------------------------------------------- derivatives
def test_positions_only_derivatives(robots):
    robot, _ = robots["planar_3r"]
    tr = random_fourier(robot, seed=6)
    t = np.arange(0, 12, 0.01)
    q, v, a = tr.sample(t)
    m = estimate_derivatives(Measurements(t, q, q.copy()), cutoff=5.0)
    qe, ve, ae = tr.sample(m.t)
    assert np.abs(m.v - ve).max() < 1e-3 * np.abs(v).max()
    assert np.abs(m.a - ae).max() < 1e-3 * np.abs(a).max()
    assert m.t[0] > 0 and m.t[-1] < t[-1]  # ends trimmed


# --------------------------------------------------------------------------- CSV
def _csv(tmp_path, header, rows, name="d.csv"):
    p = tmp_path / name
    p.write_text(",".join(header) + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return p


def test_csv_round_trip_and_currents(tmp_path, robots):
    robot, _ = robots["planar_3r"]
    t = np.arange(5) * 0.1
    m = Measurements(t, np.outer(t, [1, 2, 3]), np.outer(t, [4, 5, 6]))
    back = read_csv(write_csv(m, tmp_path / "m.csv"), 3)
    assert np.array_equal(back.q, m.q) and np.array_equal(back.tau, m.tau) and back.v is None
    rows = [[0.0, 0, 0, 0, 0.47, 0.94, 1.41], [0.1, 0, 0, 0, 0.47, 0.94, 1.41]]
    d = read_csv(_csv(tmp_path, ["t", "q1", "q2", "q3", "u1", "u2", "u3"], rows), 3,
                 torque_constant=0.05, gear_ratio="100,50,20", shunt=4.7)
    assert np.allclose(d.tau[0], [0.1 * 0.05 * 100, 0.2 * 0.05 * 50, 0.3 * 0.05 * 20])
    d = read_csv(_csv(tmp_path, ["t", "q1", "q2", "q3", "i1", "i2", "i3"], rows), 3, torque_constant=2)
    assert np.allclose(d.tau[0], [0.94, 1.88, 2.82])


@pytest.mark.parametrize("header,rows,kw,msg", [
    (["t", "q1", "q2", "tau1", "tau2"], [[0, 0, 0, 0, 0]], {}, "the data have 2 joints"),
    (["t", "q1", "q2", "q3"], [[0, 0, 0, 0]], {}, "no torque columns"),
    (["t", "q1", "q2", "q3", "tau1", "tau3"], [[0, 0, 0, 0, 0, 0]], {}, "missing tau2"),
    (["q1", "q2", "q3", "tau1", "tau2", "tau3"], [[0] * 6], {}, "no 't' column"),
    (["t", "q1", "q2", "q3", "tau1", "tau2", "tau3"], [[0, 0, "abc", 0, 0, 0, 0]], {},
     "row 2, column 'q2': 'abc' is not a number"),
    (["t", "q1", "q2", "q3", "tau1", "tau2", "tau3"], [[0, 0, 0, 0, 0, 0]], {}, "row 2 has 6 fields"),
    (["t", "q1", "q2", "q3", "i1", "i2", "i3"], [[0] * 7], {}, "torque constant"),
    (["t", "q1", "q2", "q3", "u1", "u2", "u3"], [[0] * 7], {"torque_constant": 1}, "shunt resistance"),
    (["t", "q1", "q2", "q3", "tau1", "tau2", "tau3"], [[0] * 7, [0] * 7], {}, "increase strictly"),
])
def test_csv_errors_are_clear(tmp_path, header, rows, kw, msg):
    with pytest.raises(DataError, match=msg):
        read_csv(_csv(tmp_path, header, rows), 3, **kw)


def test_csv_missing_file(tmp_path):
    with pytest.raises(UserError, match="not found"):
        read_csv(tmp_path / "nope.csv", 3)


# --------------------------------------------------------------------------- CLI
def test_cli_json_keys(capsys, tmp_path):
    rc = main(["identify", "planar_3r", "--simulate", "--excitation", "constant-velocity",
               "--duration", "6", "--dt", "0.02", "--consistent", "--json",
               "--save-data", str(tmp_path / "sim.csv"), "--plot", str(tmp_path / "t.png")])
    out, err = capsys.readouterr()
    assert rc == 0, err
    d = json.loads(out)
    for key in ("model", "base_parameters", "condition_number", "ill_conditioned", "flags",
                "estimate", "reference", "error", "error_over_std", "holdout_rms", "consistent",
                "implied_links", "plain_physically_feasible", "files"):
        assert key in d
    for key in ("beta", "std", "rel_std", "cond", "sigma_joint"):
        assert key in d["estimate"]
    assert len(d["estimate"]["beta"]) == len(d["base_parameters"]) == 9
    assert d["reference"]["kind"].startswith("true")
    assert (tmp_path / "t.png").exists() and (tmp_path / "t_params.png").exists()
    # the saved data identify again from the file
    rc = main(["identify", "planar_3r", "--data", str(tmp_path / "sim.csv"), "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    d2 = json.loads(out)
    assert np.allclose(d2["estimate"]["beta"], d["estimate"]["beta"], rtol=1e-9, atol=1e-12)


def test_cli_bad_input_is_one_line(capsys, tmp_path):
    p = _csv(tmp_path, ["t", "q1", "q2", "tau1", "tau2"], [[0, 0, 0, 0, 0]])
    rc = main(["identify", "planar_3r", "--data", str(p)])
    _, err = capsys.readouterr()
    assert rc == 2 and err.strip().count("\n") == 0 and "the robot has 3" in err
    rc = main(["identify", "planar_3r", "--simulate", "--noise-tau", "0.1,0.2"])
    _, err = capsys.readouterr()
    assert rc == 2 and "--noise-tau" in err


def test_positions_only_standard_deviations_are_honest(robots):
    """Rates from filtered noisy positions (the report's situation): after decimation (to twice
    the cut-off, ``decimate=10`` here; the default keeps every sample, whose correlated noise
    makes the standard deviations optimistic) the reported standard deviations still describe
    the errors (RMS z near 1)."""
    from linearity.identification import simulated_identification
    robot, bp = robots["planar_3r"]
    tr = random_fourier(robot, seed=7, period=12.0)
    z = []
    for seed in range(4):
        ident = simulated_identification(robot, trajectory=tr, duration=24.0, dt=0.01, noise_tau=0.05,
                                         noise_q=1e-4, seed=seed, positions_only=True, bp=bp, decimate=10)
        assert ident.data_meta["derivatives"]["decimate"] == 10
        z.append(ident.z)
    z = np.array(z)
    assert 0.4 < np.sqrt(np.mean(z ** 2)) < 1.6
    assert np.abs(z).max() < 5


def test_csv_measured_rates_are_used(tmp_path, robots):
    robot, bp = robots["planar_3r"]
    m = synthetic(robot, random_fourier(robot, seed=1), duration=6.0, dt=0.02)
    back = read_csv(write_csv(m, tmp_path / "m.csv"), 3)
    assert np.array_equal(back.v, m.v) and np.array_equal(back.a, m.a)
    ident = identify(robot, back, bp=bp)
    assert np.max(np.abs(ident.error)) <= 1e-8 * np.max(np.abs(ident.reference_beta))


def test_regressor_is_block_upper_triangular(robots):
    """Report eq. 4.13: joint k's torque involves only the parameters of links k … N."""
    robot, bp = robots["odtu_aselsan"]
    q, v, a = random_fourier(robot).sample(np.linspace(0, 6, 9))
    W = build_regression(robot, q, v, a, np.zeros_like(q), bp).W_full.reshape(9, 3, 30)
    for k in range(3):
        assert np.all(W[:, k, :10 * k] == 0)
        assert np.abs(W[:, k, 10 * k:]).max() > 0


def test_motionless_data_are_rank_deficient(robots):
    robot, bp = robots["planar_3r"]
    q = np.tile([0.1, 0.2, 0.3], (50, 1))
    z = np.zeros_like(q)
    tau = np.array([pin.rnea(robot.model, robot.model.createData(), qq, zz, zz) for qq, zz in zip(q, z)])
    est = least_squares(build_regression(robot, q, z, z, tau, bp))
    assert est.cond == np.inf and np.isinf(est.std).all()
    assert "rank deficient" in est.flags[0] and "exciting trajectory" in est.flags[0]


def test_known_springs_are_subtracted(robots):
    import copy

    from linearity.model.springs import Spring
    robot, bp = robots["odtu_aselsan"]
    sprung = copy.copy(robot)
    sprung.springs = [Spring(2, [0.1, 0.0, 0.3], [0.35, 0.0, 0.05], 60.0)]
    m = synthetic(sprung, random_fourier(robot, seed=1), duration=6.0, dt=0.02)
    est = least_squares(build_regression(sprung, m.q, m.v, m.a, m.tau, bp))
    true = bp.beta(robot.pi)
    assert np.max(np.abs(est.beta - true)) <= 1e-8 * np.max(np.abs(true))
    # ignoring the spring would be visibly wrong
    wrong = least_squares(build_regression(robot, m.q, m.v, m.a, m.tau, bp))
    assert np.max(np.abs(wrong.beta - true)) > 1e-3 * np.max(np.abs(true))
