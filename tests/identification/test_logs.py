"""Identification from logs as recorded: jittered 1 kHz time stamps resampled before filtering
(uniform data untouched, bit for bit), gaps and backwards time refused, NaN rows refused or
dropped, several experiments, a validation experiment, text and .npz files, column aliases."""
from __future__ import annotations

import json

import numpy as np
import pytest

from linearity._util.pin import pin
from linearity.dynamics.baseparams import base_parameters
from linearity.cli import main
from linearity.identification import FourierTrajectory, Measurements, estimate_derivatives, identify, joint_limits, read_csv, write_csv
from linearity.identification.data import DataError, check_times, resample, stack
from linearity.identification.excitation import _feasible_start, fourier_basis
from linearity.model.robot import load_robot

TERMS = ("viscous", "coulomb", "offset")
FV, FC, OFF = np.array([0.05, 0.08, 0.03]), np.array([0.2, 0.15, 0.1]), np.array([0.02, -0.03, 0.01])


@pytest.fixture(scope="module")
def p3r():
    robot = load_robot("planar_3r")
    return robot, base_parameters(robot)


def excitation(robot, seed=0, period=8.0) -> FourierTrajectory:
    lim = joint_limits(robot)
    t = np.arange(100) * period / 100
    Bq, Bv, Ba = fourier_basis(t, robot.n, 4, period)
    x = _feasible_start(np.random.default_rng(seed), robot.n, 4, period, lim, Bq, Bv, Ba)
    return FourierTrajectory.from_vector(x, robot.n, 4, period)


def log(robot, t, seed=0, noise=0.02, traj=None) -> Measurements:
    """A robot log at the time stamps ``t``: exact positions, measured torques = RNEA +
    viscous, Coulomb and offset friction + Gaussian noise (N·m); no rates (filtered later)."""
    Q, V, A = (traj or excitation(robot)).sample(t)
    d = robot.model.createData()
    tau = np.array([pin.rnea(robot.model, d, Q[i], V[i], A[i]) for i in range(t.size)])
    tau += FV * V + FC * np.sign(V) + OFF
    tau += noise * np.random.default_rng(seed).normal(size=tau.shape)
    return Measurements(np.asarray(t, float), Q, tau, source="log")


def jittered_times(n, dt=1e-3, seed=1) -> np.ndarray:
    """Steps of 0.7–1.3 ms with a few of 8 ms, as in a real 1 kHz controller log."""
    rng = np.random.default_rng(seed)
    d = dt * rng.uniform(0.7, 1.3, n - 1)
    d[rng.choice(n - 1, 5, replace=False)] = 8 * dt
    return np.concatenate([[0.0], np.cumsum(d)])


# --------------------------------------------------------------------------- resampling
def test_uniform_data_pass_through_bit_identical(p3r, tmp_path):
    robot, _ = p3r
    t = np.arange(3000) * 1e-3
    m = log(robot, t)
    assert resample(m) is m and resample(m, rate=1000.0) is m
    # through a file (t written as text: steps equal to ~1e-16 s) and the filter
    back = read_csv(write_csv(m, tmp_path / "u.csv"), 3)
    a, b = back.complete(), estimate_derivatives(back)
    assert "resampled" not in a.meta
    for x, y in ((a.t, b.t), (a.q, b.q), (a.v, b.v), (a.a, b.a), (a.tau, b.tau), (a.sign_v, b.sign_v)):
        assert x.tobytes() == y.tobytes()


def test_resampled_grid_interpolates(p3r):
    robot, _ = p3r
    t = jittered_times(2000)
    m = log(robot, t, noise=0.0)
    r = resample(m)
    info = r.meta["resampled"]
    assert info["rate_hz"] == pytest.approx(1.0 / np.median(np.diff(t)))
    assert np.allclose(np.diff(r.t), 1.0 / info["rate_hz"], rtol=0, atol=1e-12)
    assert r.t[0] == t[0] and r.t[-1] <= t[-1] and info["n_in"] == 2000 and info["n_out"] == r.n_samples
    # linear interpolation of the columns: exact for the time itself, O(h²) for smooth q
    Q, _, _ = excitation(robot).sample(r.t)
    assert np.abs(r.q - Q).max() < 1e-4
    r2 = resample(m, rate=500.0)
    assert r2.meta["resampled"]["rate_hz"] == 500.0 and np.allclose(np.diff(r2.t), 2e-3)


def test_jittered_log_identifies_like_clean(p3r):
    """The same experiment logged at a uniform and at a jittered 1 kHz: both estimates agree
    within their standard deviations (noise), and both are near the truth.  Decimated to twice
    the 5 Hz cut-off (every 100th sample), so that the standard deviations are honest."""
    robot, bp = p3r
    traj = excitation(robot, seed=3)
    clean = identify(robot, log(robot, np.arange(16000) * 1e-3, seed=0, traj=traj), bp=bp,
                     terms=TERMS, reference_is_truth=True, decimate=100)
    jit = identify(robot, log(robot, jittered_times(16000, seed=2), seed=1, traj=traj), bp=bp,
                   terms=TERMS, reference_is_truth=True, decimate=100)
    assert clean.data_meta["resampled"] is None and jit.data_meta["resampled"]["rate_hz"] > 900
    s = np.hypot(clean.estimate.std, jit.estimate.std)
    z = (jit.estimate.beta - clean.estimate.beta) / s
    assert np.sqrt(np.mean(z ** 2)) < 2.0 and np.abs(z).max() < 5
    fr = dict(zip(jit.bp.names, jit.estimate.beta))
    truth = np.concatenate([FV, FC, OFF])
    got = np.array([fr[f"{p}{k}"] for p in ("Fv", "Fc", "off") for k in (1, 2, 3)])
    assert np.allclose(got, truth, atol=0.03)
    inertial = [k for k, nm in enumerate(jit.bp.names) if not nm.startswith(("Fv", "Fc", "off"))]
    assert len(inertial) == bp.rank and np.abs(jit.z[inertial]).max() < 4   # the truth, within noise


def test_coulomb_column_is_filtered_like_tau(p3r):
    """A torque that is pure Coulomb friction, Fc·sign(q̇): after the parallel filter the
    filtered column reproduces the filtered torque, where sign(filtered q̇) leaves a step error
    of up to 2 Fc at every reversal."""
    robot, _ = p3r
    t = np.arange(6000) * 1e-3
    Q, V, _ = excitation(robot).sample(t)
    m = estimate_derivatives(Measurements(t, Q, FC * np.sign(V)), decimate=1)
    assert m.sign_v is not None and m.sign_v.shape == m.q.shape
    err_filtered = np.abs(m.tau - FC * m.sign_v).max(axis=0)
    err_sign = np.abs(m.tau - FC * np.sign(m.v)).max(axis=0)
    assert (err_filtered < 0.05 * FC).all() and (err_sign > 0.5 * FC).all()


# --------------------------------------------------------------------------- faults
def test_time_faults_name_the_row(tmp_path):
    with pytest.raises(DataError, match=r"goes backwards at sample 2"):
        check_times(np.array([0.0, 0.1, 0.05]))
    with pytest.raises(DataError, match=r"repeats at sample 1"):
        check_times(np.array([0.0, 0.0, 0.1]))
    t = np.r_[np.arange(10) * 0.01, 1.0 + np.arange(10) * 0.01]
    with pytest.raises(DataError, match=r"gap of 0.91 s between sample 9 \(t = 0.09 s\) and sample 10"):
        check_times(t)
    assert check_times(t, max_gap=100) == pytest.approx(0.01)
    assert check_times(t, max_gap=None) == pytest.approx(0.01)


def _write(path, header, rows):
    path.write_text(",".join(header) + "\n" + "\n".join(",".join(str(x) for x in r) for r in rows) + "\n")
    return path


H3 = ["t", "q1", "q2", "q3", "tau1", "tau2", "tau3"]


def test_nan_rows_refused_or_dropped(tmp_path):
    rows = [[0.01 * k, 0, 0, 0, 1, 1, 1] for k in range(6)]
    rows[2][2] = "nan"
    rows[4][5] = ""
    p = _write(tmp_path / "n.csv", H3, rows)
    with pytest.raises(DataError, match=r"row 4, column 'q2' is missing \(NaN\) \(and 1 more rows.*--drop-nan"):
        read_csv(p, 3)
    m = read_csv(p, 3, drop_nan=True)
    assert m.n_samples == 4 and m.meta["dropped_nan_rows"] == 2
    assert np.allclose(m.t, [0, 0.01, 0.03, 0.05])
    # NaN in a column that is not used is ignored
    p2 = _write(tmp_path / "e.csv", H3 + ["e1"], [r[:1] + [0, 0, 0, 1, 1, 1, "nan"] for r in rows])
    assert read_csv(p2, 3).n_samples == 6


def test_gap_in_file_names_rows(tmp_path):
    rows = [[0.01 * k, 0, 0, 0, 1, 1, 1] for k in range(5)] + [[1.0 + 0.01 * k, 0, 0, 0, 1, 1, 1] for k in range(5)]
    p = _write(tmp_path / "g.csv", H3, rows)
    with pytest.raises(DataError, match=r"gap of 0.96 s between row 6 .* and row 7 .*--max-gap 10"):
        read_csv(p, 3)
    assert read_csv(p, 3, max_gap=1000).n_samples == 10


# --------------------------------------------------------------------------- formats
def test_text_npz_and_aliases_read_alike(p3r, tmp_path):
    robot, _ = p3r
    m = log(robot, jittered_times(300))
    csv_m = read_csv(write_csv(m, tmp_path / "a.csv"), 3)
    names = ["t"] + [f"q{k}" for k in (1, 2, 3)] + [f"tau{k}" for k in (1, 2, 3)]
    arr = np.column_stack([m.t, m.q, m.tau])
    txt = tmp_path / "a.txt"
    txt.write_text("# " + " ".join(names) + "\n# a comment\n"
                   + "\n".join("\t".join(repr(float(x)) for x in r) for r in arr) + "\n")
    np.savez(tmp_path / "cols.npz", **{nm: arr[:, k] for k, nm in enumerate(names)})
    np.savez(tmp_path / "blocks.npz", t=m.t, q=m.q, tau=m.tau)
    for other in (read_csv(txt, 3), read_csv(tmp_path / "cols.npz", 3), read_csv(tmp_path / "blocks.npz", 3)):
        assert np.array_equal(other.t, csv_m.t) and np.array_equal(other.q, csv_m.q)
        assert np.array_equal(other.tau, csv_m.tau)
    # simulate --csv spelling: t_s, qdot, qddot
    ali = ["t_s"] + [f"q{k}" for k in (1, 2, 3)] + [f"qdot{k}" for k in (1, 2, 3)] + \
        [f"qddot{k}" for k in (1, 2, 3)] + [f"tau{k}" for k in (1, 2, 3)]
    rows = [[0.01 * i] + [0.1] * 9 + [1, 2, 3] for i in range(4)]
    d = read_csv(_write(tmp_path / "s.csv", ali, rows), 3)
    assert d.v is not None and d.a is not None and np.allclose(d.tau[0], [1, 2, 3])
    with pytest.raises(DataError, match="cannot read .* as a NumPy .npz"):
        read_csv(_write(tmp_path / "bad.npz", H3, rows), 3)


def test_stack_keeps_time_increasing(p3r):
    robot, _ = p3r
    a, b = log(robot, np.arange(50) * 0.01), log(robot, np.arange(30) * 0.01, seed=2)
    s = stack([a, b])
    assert s.n_samples == 80 and (np.diff(s.t) > 0).all() and len(s.meta["experiments"]) == 2


# --------------------------------------------------------------------------- CLI
def test_cli_several_files_and_validation(p3r, tmp_path, capsys):
    robot, _ = p3r
    traj = excitation(robot, seed=5)
    files = []
    for k, t in enumerate((jittered_times(9000, seed=4), np.arange(9000) * 1e-3, jittered_times(6000, seed=6))):
        m = log(robot, t + 0.5 * k, seed=10 + k, traj=traj)
        files.append(str(write_csv(m, tmp_path / f"e{k}.csv")))
    rc = main(["identify", "planar_3r", "--data", files[0], files[1], "--validate", files[2],
               "--friction", "viscous,coulomb,offset", "--consistent", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    d = json.loads(out)
    exps = d["data"]["experiments"]
    assert len(exps) == 2 and exps[0]["resampled"] and exps[1]["resampled"] is None
    assert d["data"]["resampled"]["experiments"][0]["source"] == files[0]
    v = d["validation"][0]
    assert v["file"] == files[2] and len(v["ols"]["rms"]) == len(v["consistent"]["nrmse"]) == 3
    assert d["estimate"]["validation"][0]["rms"] == v["ols"]["rms"]
    assert d["consistent"]["validation"][0]["rms"] == v["consistent"]["rms"]
    assert max(v["ols"]["rms"]) < 0.05   # the noise is 0.02 N·m; the friction-free model is far off
    assert min(v["reference"]["rms"]) > 0.05
    rc = main(["identify", "planar_3r", "--data", files[0], "--validate", files[2], "--rate", "500"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert "uniform 500 Hz grid" in out and "validation on" in out
