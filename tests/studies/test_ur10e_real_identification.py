"""The UR10e study's pipeline on a simulated arm whose truth is known: example-robot-data's UR10
(no UR10e model can ship: the real one's URDF has no licence), logs made with RNEA plus
viscous, smooth Coulomb and Stribeck friction and noise, a 2.805 kg payload on the last link.
The pipeline recovers the friction, predicts the validation logs to the noise, and finds the
payload within its standard deviation.  Also: the study skips without data, and reads the
published parameters' file format."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from linearity._util.pin import pin
from linearity.identification import FourierTrajectory, Measurements, joint_limits
from linearity.identification.excitation import _feasible_start, fourier_basis
from linearity.model.payload import make_payload, with_payload
from linearity.model.robot import load_robot

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "studies"))
import ur10e_real_identification as study  # noqa: E402

FV = np.array([17.0, 7.0, 11.0, 3.4, 2.7, 3.0])
FC = np.array([30.0, 27.0, 7.0, 2.9, 3.3, 2.9])
FST = np.array([5.0, 4.0, 2.0, 1.0, 1.0, 1.0])
VS, VST = 0.013, 0.36
NOISE = 0.2


def log(robot, carried, seed, duration=24.0, dt=0.01) -> Measurements:
    rng = np.random.default_rng(seed)
    lim = joint_limits(robot)
    tt = np.arange(100) * 0.12
    Bq, Bv, Ba = fourier_basis(tt, robot.n, 4, 12.0)
    x = _feasible_start(rng, robot.n, 4, 12.0, lim, Bq, Bv, Ba)
    t = np.arange(int(duration / dt)) * dt
    Q, V, A = FourierTrajectory.from_vector(x, robot.n, 4, 12.0).sample(t)
    d = carried.model.createData()
    tau = np.array([pin.rnea(carried.model, d, Q[i], V[i], A[i]) for i in range(t.size)])
    s = np.tanh(V / VS)
    tau += FV * V + FC * s + FST * s * np.exp(-(V / VST) ** 2) + NOISE * rng.normal(size=tau.shape)
    return Measurements(t, Q, tau, V, source=f"simulated {seed}")


@pytest.mark.slow
def test_pipeline_on_a_simulated_arm():
    robot = load_robot("ur10")
    pl = make_payload(robot, study.PAYLOAD_KG, robot.n, (0.0, 0.0, 0.05))
    loaded = with_payload(robot, pl)
    groups = {"harmonic": [log(robot, robot, 1), log(robot, robot, 2)]}
    res = study.pipeline(robot, log(robot, robot, 0), groups, log(robot, loaded, 3), log(robot, loaded, 4),
                         payload_link=robot.link_names[-1])
    fs = res["friction_shape"]
    assert fs["smooth_width"] == pytest.approx(VS, rel=0.3) and fs["stribeck_velocity"] == pytest.approx(VST, rel=0.3)
    fr = res["friction"]
    assert np.allclose([r["Fc"] for r in fr], FC, rtol=0.05, atol=0.3)
    assert np.allclose([r["Fv"] for r in fr], FV, rtol=0.05, atol=0.3)
    for row in res["validation"]:
        rms_tau = np.array(row["identified_rms"]) / np.array(row["identified"])
        assert np.all(np.array(row["identified_rms"]) < 2.5 * NOISE), row   # the noise, not misfit
        assert np.all(rms_tau > 0)
    assert res["targets"]["harmonic"]["met"]
    p = res["payload"]["estimate"]
    assert abs(p["mass"] - study.PAYLOAD_KG) <= max(3 * p["std"]["mass"], 0.02 * study.PAYLOAD_KG)
    v = res["payload"]["validation"]
    assert max(v["with_payload"]) < max(v["without_payload"])


def test_skips_without_data(capsys, tmp_path):
    assert study.main(["--data", str(tmp_path)]) == 0
    assert "skipped" in capsys.readouterr().out


def test_reads_published_parameter_format(tmp_path):
    nums = {"drvGains": 6, "pi_drvs": 6, "pi_frcn": 18, "pi_rgd": 60}
    text = "header line in another language\n\n" + "\n\n".join(
        f"{k} = [" + "\t".join(f"{0.5 * i + 1:.6g}" for i in range(n)) + "]" for k, n in nums.items())
    (tmp_path / "UR10E_parameters.txt").write_text(text, encoding="utf-8")
    par = study.published_parameters(tmp_path)
    assert {k: v.size for k, v in par.items()} == nums
    assert par["pi_frcn"][2] == pytest.approx(2.0)
    assert study.published_parameters(tmp_path / "nowhere") is None
