"""``linearity dynamics --dq --ddq``: τ by RNEA, and ``--coriolis matrix``: the standard C(q, q̇)."""
from __future__ import annotations

import json
import warnings

import numpy as np

from linearity._util.pin import pin
from linearity.cli import main

Q = [0.3, -0.7, 1.1, 0.4, -0.2, 0.9]
DQ = [0.5, -1.0, 0.8, 1.5, -0.3, 0.7]
DDQ = [1.0, 2.0, -1.5, 0.5, 3.0, -2.0]


def _run(capsys, *argv) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["dynamics", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_tau_is_the_equations_of_motion(capsys):
    """τ (RNEA) = H q̈ + Σ C_ij q̇_i q̇_j + G with H, C, G from the closed-form engine."""
    d = _run(capsys, "ur5", "--q", ",".join(map(str, Q)), "--dq", ",".join(map(str, DQ)),
             "--ddq", ",".join(map(str, DDQ)), "--engine", "regressor")
    H, C, G = np.array(d["H"]), np.array(d["C"]), np.array(d["G"])
    prods = np.array([DQ[i - 1] * DQ[j - 1] for i, j in d["pairs"]])
    want = H @ DDQ + C @ prods + G
    np.testing.assert_allclose(d["tau"], want, rtol=1e-10, atol=1e-10 * np.abs(want).max())
    np.testing.assert_allclose(d["velocity_torque"], C @ prods, rtol=1e-10, atol=1e-12)
    assert d["units"]["tau"] == "N·m"


def test_coriolis_matrix_skew_and_velocity_torque(capsys, ur5):
    """Ḣ − 2C is skew-symmetric (Ḣ by central differences of CRBA along q̇, step 1e-6 s:
    error ~1e-11) and C(q, q̇) q̇ is the RNEA bias minus gravity."""
    d = _run(capsys, "ur5", "--q", ",".join(map(str, Q)), "--dq", ",".join(map(str, DQ)),
             "--coriolis", "matrix")
    Cm = np.array(d["C_matrix"])
    model, data = ur5.model, ur5.model.createData()
    q, v = np.array(Q), np.array(DQ)
    h = 1e-6

    def crba(x):
        M = np.array(pin.crba(model, data, x))
        return np.triu(M) + np.triu(M, 1).T

    Hdot = (crba(q + h * v) - crba(q - h * v)) / (2 * h)
    S = Hdot - 2 * Cm
    np.testing.assert_allclose(S + S.T, 0, atol=1e-8 * np.abs(Hdot).max())
    bias = np.array(pin.rnea(model, data, q, v, np.zeros(6))) - np.array(pin.computeGeneralizedGravity(model, data, q))
    np.testing.assert_allclose(Cm @ v, bias, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(d["velocity_torque"], bias, rtol=1e-12, atol=1e-12)


def test_coriolis_matrix_needs_rates(capsys):
    assert main(["dynamics", "ur5", "--q", "0,0,0,0,0,0", "--coriolis", "matrix"]) == 2
    assert "--dq" in capsys.readouterr().err.strip().splitlines()[-1]


def test_text_has_units_and_no_noise(capsys):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["dynamics", "ur5", "--q", "0,0.1,0.2,0.3,0.4,0.5", "--dq", "30deg,0,0,0,0,0"]) == 0
    out = capsys.readouterr().out
    assert "units: H in kg·m²" in out and "tau =" in out and "e-16" not in out and "e-18" not in out
