"""Smooth (tanh) Coulomb and Stribeck friction recovered from simulated data that has that
friction: the widths by the 1-D searches, the coefficients within a few standard deviations;
the --friction vocabulary and its errors; --consistent with every term."""
from __future__ import annotations

import json

import numpy as np
import pytest

from linearity._util.errors import UserError
from linearity._util.pin import pin
from linearity.cli import main
from linearity.identification import FourierTrajectory, Measurements, identify, joint_limits, write_csv
from linearity.identification.excitation import _feasible_start, fourier_basis
from linearity.identification.friction import check_width, parse_friction
from linearity.identification.regressor import FrictionShape
from linearity.model.robot import load_robot

FV = np.array([0.05, 0.08, 0.03])
FC = np.array([0.4, 0.3, 0.2])
FST = np.array([0.3, 0.2, 0.15])


@pytest.fixture(scope="module")
def robot():
    return load_robot("planar_3r")


def data(robot, vs=None, vst=None, n=6000, dt=2e-3, seed=0, noise=0.005) -> Measurements:
    lim = joint_limits(robot)
    tt = np.arange(100) * 0.06
    Bq, Bv, Ba = fourier_basis(tt, robot.n, 4, 6.0)
    x = _feasible_start(np.random.default_rng(seed), robot.n, 4, 6.0, lim, Bq, Bv, Ba)
    traj = FourierTrajectory.from_vector(x, robot.n, 4, 6.0)
    t = np.arange(n) * dt
    Q, V, A = traj.sample(t)
    d = robot.model.createData()
    tau = np.array([pin.rnea(robot.model, d, Q[i], V[i], A[i]) for i in range(n)])
    s = np.tanh(V / vs) if vs else np.sign(V)
    tau += FV * V + FC * s
    if vst:
        tau += FST * s * np.exp(-(V / vst) ** 2)
    tau += noise * np.random.default_rng(seed + 1).normal(size=tau.shape)
    return Measurements(t, Q, tau, V, A, source="sim")


def coeffs(ident, prefix):
    names = ident.bp.names
    i = [names.index(f"{prefix}{k}") for k in (1, 2, 3)]
    return ident.estimate.beta[i], ident.estimate.std[i]


def test_smooth_recovered(robot):
    m = data(robot, vs=0.05)
    ident = identify(robot, m, terms=("viscous", "coulomb"), shape=FrictionShape(width=1e-2),
                     smooth=True, holdout=0.0, reference_is_truth=True)
    assert ident.friction_shape["searched"] == ["smooth_width"]
    assert ident.friction_shape["smooth_width"] == pytest.approx(0.05, rel=0.05)
    fc, s = coeffs(ident, "Fc")
    assert np.allclose(fc, FC, atol=max(5 * s.max(), 0.01))
    fv, s = coeffs(ident, "Fv")
    assert np.allclose(fv, FV, atol=max(5 * s.max(), 0.01))
    sign = identify(robot, m, terms=("viscous", "coulomb"), holdout=0.0)   # sign: a worse fit
    assert ident.estimate.sigma_joint.max() < 0.5 * sign.estimate.sigma_joint.max()


def test_stribeck_recovered(robot):
    m = data(robot, vs=0.02, vst=0.2)
    ident = identify(robot, m, terms=("viscous", "coulomb", "stribeck"),
                     shape=FrictionShape(width=1e-2), smooth=True, holdout=0.0)
    sh = ident.friction_shape
    assert sh["stribeck_velocity"] == pytest.approx(0.2, rel=0.1)
    assert sh["smooth_width"] == pytest.approx(0.02, rel=0.2)
    for prefix, truth in (("Fc", FC), ("Fst", FST), ("Fv", FV)):
        got, s = coeffs(ident, prefix)
        assert np.allclose(got, truth, atol=max(5 * s.max(), 0.02)), (prefix, got, truth)
    assert ident.estimate.sigma_joint.max() < 0.01     # the noise, 0.005 N·m, not friction misfit


def test_friction_words():
    assert parse_friction("all") == (["viscous", "stribeck", "offset", "coulomb"], True, True)
    assert parse_friction("viscous,coulomb") == (["viscous", "coulomb"], False, False)
    with pytest.raises(UserError, match="unknown --friction term 'stiction'"):
        parse_friction("stiction")
    with pytest.raises(UserError, match="must be a positive rate"):
        check_width(0.0)


def test_cli_all_consistent_and_bad_width(robot, tmp_path, capsys):
    f, g = tmp_path / "a.csv", tmp_path / "b.csv"
    write_csv(data(robot, vs=0.03, vst=0.2, n=3000, dt=4e-3), f)
    write_csv(data(robot, vs=0.03, vst=0.2, n=3000, dt=4e-3, seed=5), g)
    rc = main(["identify", "planar_3r", "--data", str(f), "--validate", str(g), "--friction", "all",
               "--consistent", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    d = json.loads(out)
    assert d["consistent"]["validation"][0]["nrmse"] and max(d["consistent"]["validation"][0]["nrmse"]) < 0.05
    models = [c["model"] for c in d["friction_comparison"]]
    assert models[0] == "none" and models[-1].startswith("chosen")
    nr = {c["model"]: max(c["files"][0]["nrmse"]) for c in d["friction_comparison"]}
    assert nr[models[-1]] < nr["none"]
    rc = main(["identify", "planar_3r", "--data", str(f), "--friction", "smooth", "--friction-width", "0"])
    out, err = capsys.readouterr()
    assert rc == 2 and "--friction-width must be a positive rate" in err.strip().splitlines()[-1]
