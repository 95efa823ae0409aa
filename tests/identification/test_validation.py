"""Validation that tells the truth: the figures on a case with known residuals, every sample
counted (joints at rest too), the deadband rule, several --validate files each reported, the
held-out figures, and --plot drawing every validation file."""
from __future__ import annotations

import json

import numpy as np
import pytest

from linearity._util.pin import pin
from linearity.cli import main
from linearity.dynamics.baseparams import base_parameters
from linearity.identification import FourierTrajectory, Measurements, identify, joint_limits, write_csv
from linearity.identification.excitation import _feasible_start, fourier_basis
from linearity.identification.regressor import FrictionShape, extended_base
from linearity.identification.validation import metrics, predict
from linearity.model.robot import load_robot


@pytest.fixture(scope="module")
def p3r():
    robot = load_robot("planar_3r")
    return robot, base_parameters(robot)


def fourier(robot, seed=0, L=4, period=6.0) -> FourierTrajectory:
    lim = joint_limits(robot)
    t = np.arange(100) * period / 100
    Bq, Bv, Ba = fourier_basis(t, robot.n, L, period)
    x = _feasible_start(np.random.default_rng(seed), robot.n, L, period, lim, Bq, Bv, Ba)
    return FourierTrajectory.from_vector(x, robot.n, L, period)


def rnea(robot, Q, V, A):
    d = robot.model.createData()
    return np.array([pin.rnea(robot.model, d, Q[i], V[i], A[i]) for i in range(Q.shape[0])])


def test_metrics_known_residuals():
    """Measured τ and a prediction off by a known residual: every figure by hand."""
    t = np.linspace(0, 1, 400, endpoint=False)
    tau = np.column_stack([3 + np.sin(2 * np.pi * t), 2 * np.cos(2 * np.pi * t)])
    e = np.column_stack([0.1 * np.sign(np.sin(6 * np.pi * t) + 1e-12), np.zeros_like(t)])
    e[17, 1] = -0.7          # one outlier on joint 2
    m = metrics(tau, tau - e)
    assert m["samples"] == 400
    rms = np.sqrt(np.mean(e ** 2, axis=0))
    assert np.allclose(m["rms"], rms, rtol=1e-12)
    assert m["rms"][0] == pytest.approx(0.1, rel=1e-12)
    assert m["rms"][1] == pytest.approx(0.7 / np.sqrt(400), rel=1e-12)
    ref = np.sqrt(np.mean(tau ** 2, axis=0))       # RMS of the measured torque: sqrt(9.5), sqrt(2)
    assert np.allclose(ref, [np.sqrt(9.5), np.sqrt(2.0)], rtol=1e-12)
    assert np.allclose(m["nrmse"], rms / ref, rtol=1e-12)
    var = np.array([0.5, 2.0])                       # variance about the mean
    assert np.allclose(m["r2"], 1 - rms ** 2 / var, rtol=1e-9)
    assert np.allclose(m["max_abs"], [0.1, 0.7], rtol=1e-12)
    perfect = metrics(tau, tau)
    assert perfect["rms"] == [0.0, 0.0] and perfect["r2"] == [1.0, 1.0] and perfect["nrmse"] == [0.0, 0.0]


def test_samples_at_rest_are_counted(p3r):
    """A log that rests for a third of its samples (one joint, then all): Coulomb friction in the
    model, and every sample is in the validation figures; the prediction at rest has no
    friction (sign 0) unless the deadband rule is on, which then fits the static torque within
    ±Fc exactly when the stiction there is within that band."""
    robot, bp0 = p3r
    terms = ("viscous", "coulomb")
    bp = extended_base(robot, bp0, terms)
    t = np.arange(900) * 0.01
    Q, V, A = fourier(robot, seed=2).sample(t)
    rest = slice(300, 600)
    Q[rest] = Q[300]
    V[rest] = 0.0
    A[rest] = 0.0
    V[100:200, 1] = 0.0
    fc = np.array([0.3, 0.2, 0.1])
    stick = 0.5 * fc * np.sin(np.arange(900))[:, None]          # stiction within the band
    tau = rnea(robot, Q, V, A) + fc * np.sign(V) + np.where(V == 0, stick, 0.0)
    m = Measurements(t, Q, tau, V, A, source="rest")
    beta = bp.beta(np.concatenate([robot.pi, np.zeros(3), fc]))
    plain = predict(robot, m, bp, terms, beta)
    assert plain.shape == tau.shape                              # every sample predicted
    err = tau - plain
    assert np.allclose(err[V != 0], 0, atol=1e-9) and np.allclose(err[V == 0], stick[V == 0], atol=1e-9)
    band = predict(robot, m, bp, terms, beta, FrictionShape(deadband=1e-6))
    assert np.allclose(band, tau, atol=1e-9)
    outside = tau + np.where(V == 0, 2 * fc, 0.0)                # beyond the band: the excess counts
    m2 = Measurements(t, Q, outside, V, A)
    err2 = outside - predict(robot, m2, bp, terms, beta, FrictionShape(deadband=1e-6))
    excess = np.abs(outside - (tau - np.where(V == 0, stick, 0.0)))  # |stiction| beyond the rigid body
    assert np.allclose(np.abs(err2)[V == 0], np.maximum(excess - fc, 0)[V == 0], atol=1e-9)
    ident = identify(robot, m, bp=bp0, terms=terms, holdout=0.3, validate=[m, m2])
    assert ident.validation[0]["samples"] == 900 and ident.holdout["samples"] == 270


def test_several_validate_files_each_reported(p3r, tmp_path, capsys):
    robot, _ = p3r
    files = []
    for k in range(4):
        t = np.arange(3000) * 2e-3
        Q, V, A = fourier(robot, seed=k).sample(t)
        tau = rnea(robot, Q, V, A) + 0.01 * np.random.default_rng(k).normal(size=Q.shape)
        files.append(str(write_csv(Measurements(t, Q, tau), tmp_path / f"v{k}.csv")))
    rc = main(["identify", "planar_3r", "--data", files[0], "--validate", files[1], "--validate",
               files[2], "--validate", files[3], "--json", "--plot", str(tmp_path / "fig.png")])
    out, err = capsys.readouterr()
    assert rc == 0, err
    d = json.loads(out)
    val = d["estimate"]["validation"]
    assert [v["file"] for v in val] == files[1:]
    for v in val:
        assert set(v) >= {"file", "samples", "rms", "nrmse", "r2", "max_abs"}
        assert len(v["nrmse"]) == 3 and max(v["nrmse"]) < 0.05 and min(v["r2"]) > 0.99
        assert v["samples"] == 3000 - 2 * int(np.ceil(4.0 / (5.0 * 2e-3)))   # all but the filter's trim
    assert d["estimate"]["holdout"]["samples"] == d["n_test_samples"]
    for k in (1, 2, 3):
        assert (tmp_path / f"fig_validate{k}.png").stat().st_size > 0
    rc = main(["identify", "planar_3r", "--data", files[0], "--validate", files[1], "--validate", files[2]])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert out.count("validation on ") == 2 and "NRMSE %" in out and files[2] in out
