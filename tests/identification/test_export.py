"""``identify --out DIR``: the identified robot as files.  identified.urdf reloads to the
consistent estimate's torques (1e-9), actuators.toml reads back as the identified friction,
``index`` runs on the URDF, the set is written whole or not at all."""
from __future__ import annotations

import json
import os

import numpy as np
import pytest

from linearity._util.pin import pin
from linearity.cli import main
from linearity.identification import FourierTrajectory, Measurements, joint_limits, write_csv
from linearity.identification.excitation import _feasible_start, fourier_basis
from linearity.identification.regressor import stacked_regressor
from linearity.model.actuators import load_actuators
from linearity.model.regressor import random_states
from linearity.model.robot import load_robot


def log(robot, path, seed=0):
    lim = joint_limits(robot)
    tt = np.arange(100) * 0.06
    Bq, Bv, Ba = fourier_basis(tt, robot.n, 4, 6.0)
    x = _feasible_start(np.random.default_rng(seed), robot.n, 4, 6.0, lim, Bq, Bv, Ba)
    traj = FourierTrajectory.from_vector(x, robot.n, 4, 6.0)
    t = np.arange(3000) * 4e-3
    Q, V, A = traj.sample(t)
    d = robot.model.createData()
    tau = np.array([pin.rnea(robot.model, d, Q[i], V[i], A[i]) for i in range(t.size)])
    tau += np.array([0.05, 0.04, 0.03]) * V + np.array([0.3, 0.2, 0.1]) * np.sign(V)
    tau += 0.005 * np.random.default_rng(seed).normal(size=tau.shape)
    return write_csv(Measurements(t, Q, tau, V, A), path)


def test_out_dir_round_trip(tmp_path, capsys):
    robot = load_robot("planar_3r")
    f = log(robot, tmp_path / "a.csv")
    out = tmp_path / "ident"
    rc = main(["identify", "planar_3r", "--data", str(f), "--friction", "viscous,coulomb",
               "--consistent", "--out", str(out), "--json"])
    o, err = capsys.readouterr()
    assert rc == 0, err
    d = json.loads(o)
    names = sorted(p.name for p in out.iterdir())
    assert names[1:5] == ["actuators.toml", "identified.urdf", "report.json", "torques.png"]
    assert names[0] == ".linearity-identify.json"   # the folder's manifest, written last
    assert not [n for n in os.listdir(tmp_path) if n.startswith(".")]   # no staging folder left
    assert json.loads((out / "report.json").read_text())["consistent"]["pi"] == d["consistent"]["pi"]
    text = (out / "identified.urdf").read_text()
    assert "null space of K" in text and "from the prior" in text
    ident = load_robot(str(out / "identified.urdf"))
    pi = np.asarray(d["consistent"]["pi"])
    states = random_states(robot, 20, np.random.default_rng(3))
    Q, V, A = (np.array([s[k] for s in states]) for k in range(3))
    want = (stacked_regressor(robot, Q, V, A) @ pi[:30]).reshape(20, 3)
    dd = ident.model.createData()
    got = np.array([pin.rnea(ident.model, dd, Q[i], V[i], A[i]) for i in range(20)])
    assert np.abs(got - want).max() <= 1e-9 * max(1.0, np.abs(want).max())
    act = load_actuators(out / "actuators.toml", robot.joint_names)
    assert np.allclose(act.Fv, pi[30:33], rtol=1e-12) and np.allclose(act.Fc, pi[33:36], rtol=1e-12)
    assert np.allclose(act.Fc, [0.3, 0.2, 0.1], atol=0.02)
    rc = main(["index", str(out / "identified.urdf"), "--json"])
    o, err = capsys.readouterr()
    assert rc == 0, err


def test_out_needs_consistent_and_writes_nothing(tmp_path, capsys):
    robot = load_robot("planar_3r")
    f = log(robot, tmp_path / "a.csv")
    out = tmp_path / "ident"
    rc = main(["identify", "planar_3r", "--data", str(f), "--out", str(out)])
    _, err = capsys.readouterr()
    assert rc == 2 and "add --consistent" in err.strip().splitlines()[-1]
    assert not out.exists() or not any(p for p in out.iterdir() if not p.name.startswith("."))


@pytest.mark.parametrize("flag", ["--save-data", "--csv"])
def test_csv_and_deprecated_save_data(tmp_path, capsys, flag):
    rc = main(["identify", "planar_3r", "--simulate", "--duration", "4", flag, str(tmp_path / "s.csv"),
               "--json"])
    _, err = capsys.readouterr()
    assert rc == 0, err
    assert (tmp_path / "s.csv").stat().st_size > 0
    assert ("linearity: note: --save-data is deprecated; use --csv" in err) == (flag == "--save-data")
