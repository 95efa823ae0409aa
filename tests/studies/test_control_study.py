"""The ODTÜ-ASELSAN control study: the eq. 2.50 design and the PI-versus-LE finding."""
from __future__ import annotations

import importlib.util
import json
import warnings

import numpy as np
import pytest
from _support import ROOT

from linearity.simulation import PD, simulate
from linearity.simulation.sweep import sweep_parameter


def _study():
    spec = importlib.util.spec_from_file_location("odtu_study", ROOT / "studies" / "odtu_aselsan_control.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def linear(odtu):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return _study().fully_linear_design(odtu)


def test_report_finding_pi_falls_as_le_falls(odtu):
    """The report's Fig. 3.5 finding on a coarse m3 grid with the exact LE."""
    from linearity.index.le import LinearityIndex
    idx = LinearityIndex(odtu)
    res = sweep_parameter(odtu, "M3", [1.0, 3.0, 5.0, 7.0, 9.0], lambda r: PD([10] * 3, [1] * 3, 3),
                          np.radians([30, 45, 60]), le_fn=lambda r: idx.value(r.pi), t_final=5.0)
    assert res.correlation["rho"] == pytest.approx(1.0)
    assert np.all(np.diff(res.le) > 0) and np.all(np.diff(res.pi) > 0)


def test_pd_on_linear_design_is_decoupled_and_reaches_targets(linear):
    # with constant H and no gravity the PD loop is linear: the target is reached exactly
    res = simulate(linear, PD([10] * 3, [1] * 3), np.radians([30, 45, 60]), t_final=40.0,
                   watch_limits=False, rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(res.final_error)) < 1e-4


@pytest.mark.slow
def test_study_runs_and_writes_files(tmp_path, capsys):
    rc = _study().main(["--out", str(tmp_path), "--json", "--values", "1:3:1"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["m3_sweep"]["pi_falls_as_le_falls"] is True
    names = {x["design"] for x in d["designs"]}
    assert {"original (Table 3.1)", "fully linear (eq. 2.50)"} <= names
    if d["attachment"] and "error" not in d["attachment"]:
        att = [x for x in d["designs"] if x["design"] == "attachment-optimised"][0]
        assert att["LE"] == pytest.approx(d["attachment"]["le_after"], rel=1e-6)
        assert att["LE"] < d["report_run"]["LE"]
    for f in ("fig3_4_response.png", "out_dyn.csv", "fig3_5_pi_le.png", "m3_sweep.csv",
              "designs_pi_le.png", "summary.json"):
        assert (tmp_path / f).is_file(), f


def test_linear_model_control_is_exact_only_for_the_linear_design(odtu, linear):
    from linearity.simulation import LinearModelControl
    kp, kv = 9.0, 1.2
    step = np.radians([30, 45, 60])
    wn, z = 3.0, kv / 6.0
    wd = wn * np.sqrt(1 - z * z)

    def run(robot):
        return simulate(robot, LinearModelControl(robot, [kp] * 3, [kv] * 3), step, t_final=3.0,
                        dt=0.05, rtol=1e-10, atol=1e-12, watch_limits=False)
    res = run(linear)
    e = step[None, :] * (np.exp(-z * wn * res.t) * (np.cos(wd * res.t) + z / np.sqrt(1 - z * z)
                                                     * np.sin(wd * res.t)))[:, None]
    assert np.max(np.abs(res.e - e)) < 1e-7
    assert np.max(np.abs(run(odtu).e - e)) > 1e-2
