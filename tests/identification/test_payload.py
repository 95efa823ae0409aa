"""Payloads: a simulated payload recovered by --payload-estimate within its standard deviation
(the model held fixed), a declared --payload subtracted as known, and the errors: a link that
does not exist, a log that does not excite the payload (naming the condition number)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from linearity._util.errors import UserError
from linearity._util.pin import pin
from linearity.cli import main
from linearity.identification import FourierTrajectory, Measurements, identify, joint_limits, write_csv
from linearity.identification.excitation import _feasible_start, fourier_basis
from linearity.identification.payload import estimate_payload
from linearity.model.payload import make_payload, with_payload
from linearity.model.robot import load_robot

MASS, POINT = 2.805, (0.01, -0.02, 0.05)


def log(robot, carried, n=2500, dt=8e-3, seed=0, noise=0.02) -> Measurements:
    lim = joint_limits(robot)
    tt = np.arange(100) * 0.1
    Bq, Bv, Ba = fourier_basis(tt, robot.n, 4, 10.0)
    x = _feasible_start(np.random.default_rng(seed), robot.n, 4, 10.0, lim, Bq, Bv, Ba)
    traj = FourierTrajectory.from_vector(x, robot.n, 4, 10.0)
    t = np.arange(n) * dt
    Q, V, A = traj.sample(t)
    d = carried.model.createData()
    tau = np.array([pin.rnea(carried.model, d, Q[i], V[i], A[i]) for i in range(n)])
    tau += noise * np.random.default_rng(seed + 1).normal(size=tau.shape)
    return Measurements(t, Q, tau, V, A, source="loaded")


def test_payload_estimate_recovers_simulated(ur5):
    pl = make_payload(ur5, MASS, ur5.n, POINT)
    m = log(ur5, with_payload(ur5, pl))
    res = estimate_payload(ur5, m, ur5.link_names[-1])
    sd = res["std"]
    assert abs(res["mass"] - MASS) <= 3 * sd["mass"] and sd["mass"] < 0.05
    assert np.all(np.abs(np.array(res["com"]) - POINT) <= 3 * np.array(sd["com"]) + 1e-12)
    assert res["inertia"] is None or np.all(np.abs(res["inertia"]) <= 3 * np.array(sd["inertia"]) + 1e-6)


def test_declared_payload_is_subtracted(ur5, tmp_path, capsys):
    pl = make_payload(ur5, MASS, ur5.n, POINT)
    f = write_csv(log(ur5, with_payload(ur5, pl)), tmp_path / "loaded.csv")
    known = identify(ur5, log(ur5, with_payload(ur5, pl)), holdout=0.0,
                     known_pi=with_payload(ur5, pl).pi - ur5.pi, reference_is_truth=True)
    assert np.abs(known.z).max() < 5          # the robot's own parameters, the payload taken off
    rc = main(["identify", "ur5", "--data", str(f), "--payload", f"{MASS}@{ur5.link_names[-1]}:0.01,-0.02,0.05",
               "--json"])
    o, err = capsys.readouterr()
    assert rc == 0, err
    d = json.loads(o)
    assert d["payload"]["declared"]["mass"] == MASS
    assert max(abs(z) for z in d["error_over_std"]) < 5
    rc = main(["identify", "ur5", "--data", str(f), "--payload-estimate", ur5.link_names[-1], "--json"])
    o, err = capsys.readouterr()
    assert rc == 0, err
    p = json.loads(o)["payload"]
    assert abs(p["mass"] - MASS) <= 3 * p["std"]["mass"]


def test_payload_errors(ur5, tmp_path, capsys):
    m = log(ur5, ur5, n=600)
    with pytest.raises(UserError, match=r"no link named 'gripper'"):
        estimate_payload(ur5, m, "gripper")
    p3r = load_robot("planar_3r")
    with pytest.raises(UserError, match=r"condition number (inf|[0-9.e+]+) > 1000"):
        estimate_payload(p3r, log(p3r, p3r, n=600), 3)
    f = write_csv(m, tmp_path / "m.csv")
    rc = main(["identify", "ur5", "--data", str(f), "--payload-estimate", "nowhere"])
    _, err = capsys.readouterr()
    assert rc == 2 and "no link named 'nowhere'" in err.strip().splitlines()[-1]


def test_drive_gains_from_loaded_and_unloaded(ur5, tmp_path, capsys):
    """Currents = τ / K: the gains come back (positive least squares) to 0.5 %, from an
    unloaded and a loaded log and the payload's mass alone (its CoM estimated alongside).
    Their standard deviations are positive but optimistic on the wrists (errors up to 4 σ:
    the current noise sits in the regressor, which the LS formula ignores), so they are only
    checked to be of the right order."""
    from linearity.identification.payload import estimate_drive_gains
    K = np.array([14.87, 13.26, 11.13, 10.62, 11.03, 11.47])
    pl = make_payload(ur5, MASS, ur5.n, POINT)
    un, lo = log(ur5, ur5, seed=2, noise=0.01), log(ur5, with_payload(ur5, pl), seed=3, noise=0.01)
    cur = [Measurements(m.t, m.q, m.tau / K, m.v, m.a) for m in (un, lo)]
    res = estimate_drive_gains(ur5, cur[0], cur[1], MASS, ur5.n)
    err, std = np.abs(np.array(res["kt"]) - K), np.array(res["std"])
    assert np.allclose(res["kt"], K, rtol=5e-3) and np.all(std > 0) and np.all(err <= 10 * std)
    assert np.allclose(res["payload_com"], POINT, atol=0.01)
    f = write_csv(un, tmp_path / "u.csv")
    rc = main(["identify", "ur5", "--data", str(f), "--kt-estimate", str(f)])
    _, err = capsys.readouterr()
    assert rc == 2 and "needs a loaded and an unloaded file and the payload" in err.strip().splitlines()[-1]
