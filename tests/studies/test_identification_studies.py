"""The identification studies with friction: the ODTÜ-ASELSAN constant-voltage
experiment as run, and the panda with friction and armature; short runs of the same code."""
from __future__ import annotations

import importlib.util
import sys
import warnings

import numpy as np
import pytest
from _support import ROOT

from linearity.dynamics.baseparams import base_parameters
from linearity.model.robot import load_robot


def _load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "studies" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_odtu_constant_voltage_stalls_and_fourier_recovers():
    study = _load("odtu_aselsan_identification")
    panda = _load("panda_identification")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("odtu_aselsan")
    bp = base_parameters(robot)
    traj = panda.random_excitation(robot, seed=1, period=4.0)
    fr = study.friction_experiment(robot, bp, traj, duration=8.0, noise_tau=0.05, seeds=1,
                                   say=lambda m: None, sweep_duration=20.0)
    assert 3 in fr["stalled_links"] and fr["still_fraction"][2] > 0.05
    plain = fr["constant_voltage"]["no friction model (the report's)"]
    assert plain["cond"] > 1e3 and (plain["negative_axial_inertia"] or plain["max_rel_error_big6"] > 1)
    vc = fr["constant_voltage"]["viscous + Coulomb identified"]
    assert vc.get("error") or vc["cond"] > 1e5
    f = fr["fourier"]
    assert f["cond"] < 1e4 and f["cond"] < plain["cond"] / 10            # a random, not optimised, excitation
    assert f["rms_z"] < 2.0 and f["max_rel_error_big6"] < 0.05
    for row in f["friction_seed0"]:
        for key in ("Fv", "Fc"):
            assert abs(row[key] - row["reference"][key]) < 5 * row[f"{key}_std"] + 1e-9


@pytest.mark.slow
def test_panda_recovers_friction_and_armature():
    panda = _load("panda_identification")
    res = panda.run(duration=5.0, dt=0.025, noise_tau=0.05, period=3.5)
    assert res["cond"] < 1e4 and res["rms_z"] < 2.0    # a short, random (not optimised) excitation
    for k, row in enumerate(res["friction"]):
        for key in ("Fv", "Fc", "offset", "armature"):
            if row[key] is not None:
                assert abs(row[key] - row["reference"][key]) < 5 * row[f"{key}_std"]
    noise = 0.05   # 150 samples for 69 parameters: the held-out error sits somewhat above the noise
    assert np.all(np.array(res["holdout_rms"]) < 1.5 * noise)
    assert np.all(np.array(res["holdout_rms_true"]) < 1.5 * noise)   # 50 held-out samples per joint
