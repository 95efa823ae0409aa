#!/usr/bin/env python
"""Wall time of identifying the panda with friction and armature (target: ≤ 5 s for
2,000 samples).

Data: 2,000 samples (20 s at 100 Hz) of a random feasible Fourier excitation, torques from
Pinocchio's RNEA plus the friction law and armature (no simulation, so only identification is
timed), 0.05 N·m noise.  Timed: :func:`linearity.identification.identify` with
``terms = viscous, coulomb, offset, armature`` (base parameters of the extended set, stacked
regressor, OLS with standard deviations, held-out check), median of ``--repeat`` runs; and, as
the reference workload in the same run, the same call without friction terms.  BLAS runs single-threaded (set OPENBLAS_NUM_THREADS to
override).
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--samples", type=int, default=2000)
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
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    else:
        print(f"panda identification from {args.samples} samples, median of {args.repeat}")
        for label, r in out.items():
            print(f"  {label:<27} {r['wall_s']:6.2f} s (min {r['min_s']:.2f} s), {r['n_base']} base "
                  f"parameters, cond {r['cond']:.4g}, max |z| {r['max_abs_z']:.2f}"
                  + (f"  ratio {r['ratio_to_reference']:.2f}; target ≤ 5 s: {'PASS' if r['pass'] else 'FAIL'}"
                     if "pass" in r else ""))
    return 0 if fr["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
