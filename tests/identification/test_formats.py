"""Real log formats: a --columns map for headerless files, UR RTDE names, a cut-off last row,
``#`` comment lines, measured q̇ used (q̈ its filtered derivative), implausible sampling steps
naming --time-unit, currents without --kt naming --kt, every filtered sample used (decimation
an option), and the errors of a map or validation file that does not fit."""
from __future__ import annotations

import json

import numpy as np
import pytest

from linearity.cli import main
from linearity.identification import FourierTrajectory, Measurements, joint_limits, read_csv
from linearity.identification.data import DataError
from linearity.identification.excitation import _feasible_start, fourier_basis
from linearity.identification.logfiles import parse_columns
from linearity.model.robot import load_robot

KT = np.array([2.0, 1.5, 1.0])


@pytest.fixture(scope="module")
def robot():
    return load_robot("planar_3r")


def motion(robot, n=2000, dt=0.008, seed=0):
    lim = joint_limits(robot)
    tt = np.arange(100) * 0.06
    Bq, Bv, Ba = fourier_basis(tt, robot.n, 4, 6.0)
    x = _feasible_start(np.random.default_rng(seed), robot.n, 4, 6.0, lim, Bq, Bv, Ba)
    traj = FourierTrajectory.from_vector(x, robot.n, 4, 6.0)
    t = 838.465 + np.arange(n) * dt
    Q, V, A = traj.sample(t - t[0])
    from linearity._util.pin import pin
    d = robot.model.createData()
    tau = np.array([pin.rnea(robot.model, d, Q[i], V[i], A[i]) for i in range(n)])
    return t, Q, V, A, tau


def ur_like(path, robot, ragged=False, comments=False):
    """A headerless UR10e-style log: t, q, qd, i, then 2·N extra columns."""
    t, Q, V, A, tau = motion(robot)
    i = tau / KT
    extra = np.zeros((t.size, 2 * robot.n))
    rows = np.column_stack([t, Q, V, i, extra])
    lines = [",".join(f"{x:.9g}" for x in r) for r in rows]
    if ragged:
        lines[-1] = ",".join(lines[-1].split(",")[:7])
    if comments:
        lines = ["# logged by a test", "# second comment line"] + lines
    path.write_text("\n".join(lines) + "\n")
    return t, Q, V, A, tau


def test_parse_columns():
    assert parse_columns("t,q1:3,dq1:3,i1:3,skip:6") == (["t", "q1", "q2", "q3", "dq1", "dq2", "dq3",
                                                           "i1", "i2", "i3"] + ["skip"] * 6)
    with pytest.raises(DataError, match=r"'q3:1' is not of the form"):
        parse_columns("t,q3:1")
    with pytest.raises(DataError, match=r"names q1 twice"):
        parse_columns("t,q1,q1:2")


def test_headerless_with_map_measured_rates(robot, tmp_path):
    f = tmp_path / "ur.csv"
    t, Q, V, A, tau = ur_like(f, robot, ragged=True, comments=True)
    with pytest.raises(DataError, match=r"no header row .*--columns"):
        read_csv(f, 3, torque_constant=KT)
    cmap = "t,q1:3,dq1:3,i1:3,skip:6"
    with pytest.raises(DataError, match=r"need the motor torque constant: give --kt"):
        read_csv(f, 3, columns=cmap)
    with pytest.raises(DataError, match=r"--columns names 15 columns, the file's rows have 16"):
        read_csv(f, 3, columns="t,q1:3,dq1:3,i1:3,skip:5", torque_constant=KT)
    m = read_csv(f, 3, columns=cmap, torque_constant=KT)
    assert m.n_samples == t.size - 1 and m.meta["n_rows_read"] == t.size - 1
    assert any("dropped the last row" in n for n in m.meta["notes"])
    assert m.v is not None and m.a is None                   # measured q̇ used
    assert np.allclose(m.tau, tau[:-1], rtol=1e-6, atol=1e-6)
    full = m.complete()
    assert full.meta["derivatives"]["decimate"] == 1
    assert full.n_samples == m.n_samples - 2 * full.meta["derivatives"]["trim"]   # every filtered sample
    inner = slice(200, -200)
    k = full.meta["derivatives"]["trim"]
    assert np.abs(full.v - V[k:t.size - 1 - k])[inner].max() < 1e-3 * np.abs(V).max()
    assert np.abs(full.a - A[k:t.size - 1 - k])[inner].max() < 2e-2 * np.abs(A).max()
    dec = m.complete(decimate=5)
    assert dec.meta["derivatives"]["decimate"] == 5 and dec.n_samples == len(range(0, full.n_samples, 5))


def test_rtde_names_and_time_unit(robot, tmp_path):
    t, Q, V, A, tau = motion(robot, n=1500)
    names = (["timestamp"] + [f"actual_q_{k}" for k in range(3)] + [f"actual_qd_{k}" for k in range(3)]
             + [f"actual_current_{k}" for k in range(3)] + [f"target_moment_{k}" for k in range(3)])
    rows = np.column_stack([t, Q, V, tau / KT, tau])
    f = tmp_path / "rtde.csv"
    f.write_text(" ".join(names) + "\n" + "\n".join(" ".join(f"{x:.10g}" for x in r) for r in rows) + "\n")
    m = read_csv(f, 3)                                          # no kt: the torques
    assert m.meta["torque_from"] == "tau" and np.allclose(m.tau, tau, rtol=1e-8)
    m = read_csv(f, 3, torque_constant=KT)                       # kt: the currents
    assert m.meta["torque_from"] == "i" and np.allclose(m.tau, tau, rtol=1e-8, atol=1e-8)
    ms = tmp_path / "ms.csv"
    ms.write_text(" ".join(names) + "\n" + "\n".join(
        " ".join(f"{x:.10g}" for x in np.r_[r[0] * 1e3, r[1:]]) for r in rows) + "\n")
    with pytest.raises(DataError, match=r"median time step is 8 s .*--time-unit ms\|us\|s \(perhaps --time-unit ms\)"):
        read_csv(ms, 3)
    m = read_csv(ms, 3, time_unit="ms")
    assert np.allclose(np.diff(m.t), 0.008)


def test_cli_ur_log_and_bad_validation(robot, tmp_path, capsys):
    f, g = tmp_path / "a.csv", tmp_path / "b.csv"
    ur_like(f, robot)
    ur_like(g, robot)
    cmap = "t,q1:3,dq1:3,i1:3,skip:6"
    rc = main(["identify", "planar_3r", "--data", str(f), "--columns", cmap, "--kt", "2,1.5,1",
               "--validate", str(g), "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    d = json.loads(out)
    assert max(d["estimate"]["validation"][0]["nrmse"]) < 0.02
    assert d["data"]["derivatives"]["decimate"] == 1
    h = tmp_path / "c.csv"
    t, Q, V, A, tau = motion(robot)
    h.write_text("\n".join(",".join(f"{x:.9g}" for x in r) for r in np.column_stack([t, Q, tau])) + "\n")
    rc = main(["identify", "planar_3r", "--data", str(f), "--columns", cmap, "--kt", "2,1.5,1",
               "--validate", str(h)])
    out, err = capsys.readouterr()
    assert rc == 2 and f"--columns names 16 columns, the file's rows have 7" in err.strip().splitlines()[-1]
    assert str(h) in err.strip().splitlines()[-1]
