#!/usr/bin/env python
"""Wall time of identifying the panda with friction and armature (target: ≤ 5 s for
2,000 samples).

Data: 2,000 samples (20 s at 100 Hz) of a random feasible Fourier excitation, torques from
Pinocchio's RNEA plus the friction law and armature (no simulation, so only identification is
timed), 0.05 N·m noise.  Timed: :func:`linearity.identification.identify` with
``terms = viscous, coulomb, offset, armature`` (base parameters of the extended set, stacked
regressor, OLS with standard deviations, held-out check), median of ``--repeat`` runs; and, as
the reference workload in the same run, the same call without friction terms.  BLAS runs
single-threaded (set OPENBLAS_NUM_THREADS to override).

Second workload (target: ≤ 10 s wall): a Panda log as recorded, 20,544 samples over 21 s at a
jittered 1 kHz (steps 0.7–1.3 ms, a few of 8 ms) — the published real log with ``--log-dir``
(a local copy of the Gaz et al. repository, see ``studies/panda_real_identification.py``),
else a synthetic one of that size (RNEA + friction + 0.05 N·m noise) — identified end to end
by the command ``linearity identify panda --data LOG.npz --friction viscous,coulomb,offset
--consistent --holdout 0.4`` in a fresh process (imports, reading, resampling, filtering,
64 base parameters, IPOPT), median of ``--repeat``; its ratio is to the reference above.

Third workload (target: ≤ 10 s wall on 2 cores, issue 30): a 6-joint log (example-robot-data's
UR5) of 50 s at 100 Hz with jittered time stamps, measured q̇ and torques (RNEA + viscous,
smooth Coulomb and Stribeck friction + 0.05 N·m noise), and three validation logs of other
motions; the command ``linearity identify ur5 --data LOG --validate V1 --validate V2 --validate
V3 --friction all --consistent --holdout 0.2 --json`` in a fresh process (reading, resampling,
filtering every sample, the 1-D width searches, the friction models compared, IPOPT, every
validation sample predicted), median of ``--repeat``.
"""
from __future__ import annotations

import os

# One BLAS thread: on a shared machine multi-threaded BLAS makes these timings erratic (an SVD
# of 10,500 × 69 took 0.1 s single-threaded and 2-6 s with oversubscribed threads).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "studies"))

from panda_identification import TERMS, panda_with_actuators, random_excitation  # noqa: E402

from linearity._util.pin import pin  # noqa: E402
from linearity.identification import Measurements, identify  # noqa: E402


def data(robot, n_samples: int = 2000, dt: float = 0.01, noise: float = 0.05):
    t = np.arange(n_samples) * dt
    Q, V, A = random_excitation(robot, 0).sample(t)
    model = robot.model.copy()
    d = model.createData()
    act = robot.actuators
    tau = np.array([pin.rnea(model, d, Q[i], V[i], A[i]) for i in range(t.size)])
    tau = tau + act.armature * A + act.friction_torque(V)
    tau += noise * np.random.default_rng(0).normal(size=tau.shape)
    return Measurements(t, Q, tau, V, A, source="benchmark")


def jittered_log(robot, n_samples: int = 20544, noise: float = 0.05, seed: int = 0) -> Measurements:
    """A synthetic Panda log shaped like the real one: positions and measured torques only."""
    rng = np.random.default_rng(seed)
    d = 1e-3 * rng.uniform(0.7, 1.3, n_samples - 1)
    d[rng.choice(n_samples - 1, 4, replace=False)] = 8e-3
    t = np.concatenate([[0.0], np.cumsum(d)])
    Q, V, A = random_excitation(robot, seed).sample(t)
    model = robot.model.copy()
    dm = model.createData()
    act = robot.actuators
    tau = np.array([pin.rnea(model, dm, Q[i], V[i], A[i]) for i in range(t.size)])
    tau = tau + act.friction_torque(V) + noise * rng.normal(size=(t.size, robot.n))
    return Measurements(t, Q, tau, source="synthetic log")


def time_log_command(robot, log_dir, repeat: int) -> dict:
    """Wall time of ``linearity identify`` on the 20,544-sample log in a fresh process."""
    import subprocess
    import tempfile
    if log_dir:
        from panda_real_identification import read_log
        m, kind = read_log(log_dir), "real (Gaz et al. 2019)"
    else:
        m, kind = jittered_log(robot), "synthetic, jittered 1 kHz"
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "log.npz"
        np.savez(f, t=m.t, q=m.q, tau=m.tau)
        cmd = [sys.executable, "-m", "linearity", "identify", "panda", "--data", str(f), "--friction",
               "viscous,coulomb,offset", "--consistent", "--holdout", "0.4", "--json"]
        times, res = [], {}
        for _ in range(repeat):
            t0 = time.perf_counter()
            run = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ))
            times.append(time.perf_counter() - t0)
            if run.returncode != 0:
                raise SystemExit(f"identify failed: {run.stderr.strip().splitlines()[-1]}")
            res = json.loads(run.stdout)
    c = res["consistent_holdout_rms"]
    return {"wall_s": statistics.median(times), "min_s": min(times), "log": kind,
            "n_samples": m.n_samples, "n_base": res["n_base_parameters"],
            "cond": res["condition_number"], "resampled": res["data"]["resampled"] is not None,
            "consistent": res["consistent"]["status"], "consistent_holdout_rms_max": max(c)}


def ur_log(robot, seed: int, duration: float = 50.0, dt: float = 0.01, noise: float = 0.05) -> Measurements:
    """A 6-joint controller-like log: jittered 100 Hz stamps, q, measured q̇, τ with smooth
    Coulomb (width 0.02 rad/s) and Stribeck (0.2 rad/s) friction."""
    from linearity.identification import FourierTrajectory, joint_limits
    from linearity.identification.excitation import _feasible_start, fourier_basis
    rng = np.random.default_rng(seed)
    n = int(duration / dt)
    t = np.concatenate([[0.0], np.cumsum(dt * rng.uniform(0.8, 1.2, n - 1))])
    lim = joint_limits(robot)
    tt = np.arange(100) * 0.1
    Bq, Bv, Ba = fourier_basis(tt, robot.n, 5, 10.0)
    x = _feasible_start(rng, robot.n, 5, 10.0, lim, Bq, Bv, Ba)
    Q, V, A = FourierTrajectory.from_vector(x, robot.n, 5, 10.0).sample(t)
    d = robot.model.createData()
    tau = np.array([pin.rnea(robot.model, d, Q[i], V[i], A[i]) for i in range(n)])
    s = np.tanh(V / 0.02)
    tau += 0.5 * V + 2.0 * s + 1.0 * s * np.exp(-(V / 0.2) ** 2) + noise * rng.normal(size=tau.shape)
    return Measurements(t, Q, tau, V, source=f"ur5 log {seed}")


def time_six_joint_command(repeat: int) -> dict:
    """Wall time of the third workload (module docstring) in a fresh process."""
    import subprocess
    import tempfile

    from linearity.identification import write_csv
    from linearity.model.robot import load_robot
    robot = load_robot("ur5")
    with tempfile.TemporaryDirectory() as tmp:
        files = [str(write_csv(ur_log(robot, k), Path(tmp) / f"log{k}.csv")) for k in range(4)]
        cmd = [sys.executable, "-m", "linearity", "identify", "ur5", "--data", files[0]]
        for f in files[1:]:
            cmd += ["--validate", f]
        cmd += ["--friction", "all", "--consistent", "--holdout", "0.2", "--json"]
        times, res = [], {}
        for _ in range(repeat):
            t0 = time.perf_counter()
            run = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ))
            times.append(time.perf_counter() - t0)
            if run.returncode != 0:
                raise SystemExit(f"identify failed: {run.stderr.strip().splitlines()[-1]}")
            res = json.loads(run.stdout)
    worst = max(max(v["nrmse"]) for v in res["consistent"]["validation"])
    return {"wall_s": statistics.median(times), "min_s": min(times), "log": "synthetic 6-joint, 50 s at 100 Hz",
            "n_samples": res["n_train_samples"], "n_base": res["n_base_parameters"],
            "cond": res["condition_number"], "consistent": res["consistent"]["status"],
            "consistent_holdout_rms_max": max(res["consistent_holdout_rms"]), "worst_validation_nrmse": worst}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--log-dir", metavar="DIR",
                    help="local copy of the Gaz et al. repository (default: a synthetic log)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    robot = panda_with_actuators()
    m = data(robot, args.samples)
    out = {}
    for label, terms in (("inertial only (reference)", ()), ("friction + armature", TERMS)):
        times, ident = [], None
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            ident = identify(robot, m, terms=terms, reference_is_truth=True)
            times.append(time.perf_counter() - t0)
        out[label] = {"wall_s": statistics.median(times), "min_s": min(times),
                      "n_base": ident.bp.rank, "cond": ident.estimate.cond,
                      "max_abs_z": float(np.max(np.abs(ident.z)))}
    fr = out["friction + armature"]
    fr["ratio_to_reference"] = fr["wall_s"] / out["inertial only (reference)"]["wall_s"]
    fr["target_s"], fr["pass"] = 5.0, fr["wall_s"] <= 5.0
    lg = out["log, 20,544 samples, --consistent (CLI)"] = time_log_command(robot, args.log_dir, args.repeat)
    lg["ratio_to_reference"] = lg["wall_s"] / out["inertial only (reference)"]["wall_s"]
    lg["target_s"], lg["pass"] = 10.0, lg["wall_s"] <= 10.0
    six = out["6-joint 50 s log, --friction all --consistent, 3 validation files (CLI)"] = \
        time_six_joint_command(args.repeat)
    six["ratio_to_reference"] = six["wall_s"] / out["inertial only (reference)"]["wall_s"]
    six["target_s"], six["pass"] = 10.0, six["wall_s"] <= 10.0
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    else:
        print(f"panda identification from {args.samples} samples, median of {args.repeat}")
        for label, r in out.items():
            extra = (f"max |z| {r['max_abs_z']:.2f}" if "max_abs_z" in r else
                     f"{r['log']} log, consistent {r['consistent']}, held-out RMS ≤ "
                     f"{r['consistent_holdout_rms_max']:.3g} N·m")
            print(f"  {label:<40} {r['wall_s']:6.2f} s (min {r['min_s']:.2f} s), {r['n_base']} base "
                  f"parameters, cond {r['cond']:.4g}, {extra}"
                  + (f"  ratio {r['ratio_to_reference']:.2f}; target ≤ {r['target_s']:g} s: "
                     f"{'PASS' if r['pass'] else 'FAIL'}" if "pass" in r else ""))
    return 0 if fr["pass"] and lg["pass"] and six["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
