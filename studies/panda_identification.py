#!/usr/bin/env python
"""Panda identification with joint friction and armature: the report's chapter-4 pipeline on a
modern 7-joint arm.

The panda (example-robot-data, fingers locked) is given actuators with chosen magnitudes (its
maker publishes no friction or rotor data; the values are of the order reported for such arms):
viscous ``Fv``, Coulomb ``Fc``, a small offset and a reflected rotor inertia per joint
(:data:`ACTUATORS`).  It tracks a Fourier excitation (5 harmonics, 10 s period, within the
joint limits and 1.5 rad/s, 6 rad/s²; a random feasible one, or optimised with ``--optimise``)
under computed torque with friction feed-forward, for 20 s sampled at 100 Hz, with Gaussian
torque noise (0.05 N·m).  The simulator integrates the friction with its stick phase and the
armature in the forward dynamics.  The base parameters, ``Fv, Fc, offset`` and armature of
every joint are identified by least squares from the first 75 % and checked on the last 25 %.

Printed: the condition number, every identified friction and armature value next to the truth
with its standard deviation, the errors in standard deviations (RMS z ≈ 1 when honest), the
largest relative error among the biggest base parameters, and the held-out torque RMS next to
the noise level and to the true parameters' RMS.

Usage::

    python studies/panda_identification.py [--duration 20] [--dt 0.01] [--noise-tau 0.05]
        [--seed 0] [--optimise] [--json]
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from linearity._util.errors import UserError
from linearity.cli._common import jsonable, table
from linearity.dynamics.baseparams import base_parameters
from linearity.identification import FourierTrajectory, joint_limits, optimise_fourier, simulated_identification
from linearity.identification.excitation import _feasible_start, fourier_basis
from linearity.model.actuators import from_tables
from linearity.model.robot import load_robot

#: Chosen per-joint magnitudes (joint 1 … 7): Fv N·m·s/rad, Fc N·m, offset N·m, armature kg·m².
ACTUATORS = {
    "viscous": [0.06, 0.20, 0.07, 0.25, 0.10, 0.12, 0.03],
    "coulomb": [0.30, 0.60, 0.25, 0.55, 0.40, 0.30, 0.20],
    "offset": [-0.02, 0.05, 0.01, -0.03, 0.02, 0.01, -0.01],
    "armature": [0.30, 0.30, 0.30, 0.30, 0.10, 0.10, 0.10],
}
TERMS = ("viscous", "coulomb", "offset", "armature")


def panda_with_actuators():
    robot = load_robot("panda")
    robot.actuators = from_tables(robot.joint_names, {
        jn: {key: ACTUATORS[key][k] for key in TERMS} for k, jn in enumerate(robot.joint_names)})
    return robot


def random_excitation(robot, seed: int = 0, harmonics: int = 5, period: float = 10.0) -> FourierTrajectory:
    """A random Fourier series scaled to the joint, rate and acceleration limits."""
    lim = joint_limits(robot)
    t = np.arange(200) * period / 200
    Bq, Bv, Ba = fourier_basis(t, robot.n, harmonics, period)
    x = _feasible_start(np.random.default_rng(seed), robot.n, harmonics, period, lim, Bq, Bv, Ba)
    return FourierTrajectory.from_vector(x, robot.n, harmonics, period)


def run(duration: float = 20.0, dt: float = 0.01, noise_tau: float = 0.05, seed: int = 0,
        optimise: bool = False, progress=None, period: float = 10.0) -> dict:
    robot = panda_with_actuators()
    bp = base_parameters(robot)
    if optimise:
        traj = optimise_fourier(robot, bp, starts=1, maxiter=40, seed=seed, period=period,
                                progress=progress).trajectory
    else:
        traj = random_excitation(robot, seed, period=period)
    ident = simulated_identification(robot, trajectory=traj, duration=duration, dt=dt,
                                     noise_tau=noise_tau, seed=seed, bp=bp, terms=TERMS,
                                     progress=progress)
    true = ident.reference_beta
    big = np.argsort(-np.abs(true))[:10]
    z = ident.z
    return {"robot": robot.name, "n_base_parameters": ident.bp.rank, "duration": duration, "dt": dt,
            "noise_tau": noise_tau, "excitation": "optimised" if optimise else "random feasible",
            "n_train": ident.n_train, "n_test": ident.n_test, "cond": ident.estimate.cond,
            "rms_z": float(np.sqrt(np.mean(z ** 2))), "within_2_std": float(np.mean(np.abs(z) < 2)),
            "max_rel_error_big10": float(np.max(np.abs(ident.error[big]) / np.abs(true[big]))),
            "friction": ident.friction(), "holdout_rms": ident.holdout_rms.tolist(),
            "holdout_rms_true": ident.holdout_rms_reference.tolist(),
            "base_parameters": ident.bp.names, "beta": ident.estimate.beta.tolist(),
            "std": ident.estimate.std.tolist(), "true": true.tolist(),
            "note": "actuator magnitudes chosen (ACTUATORS); no maker's friction or rotor data"}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=20.0, help="experiment length, s (default 20)")
    ap.add_argument("--dt", type=float, default=0.01, help="sampling interval, s (default 0.01 = 100 Hz)")
    ap.add_argument("--noise-tau", type=float, default=0.05, help="torque noise std, N·m (default 0.05)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--optimise", action="store_true", help="optimise the excitation (slower)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if not (args.duration > 0 and args.dt > 0 and args.noise_tau >= 0):
        raise UserError("--duration and --dt must be > 0 and --noise-tau >= 0")
    say = (lambda m: None) if args.json else (lambda m: print(f"[panda] {m}", file=sys.stderr, flush=True))
    res = run(args.duration, args.dt, args.noise_tau, args.seed, args.optimise, progress=say)
    if args.json:
        json.dump(jsonable(res), sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print(f"panda, {res['n_base_parameters']} base parameters (inertial + friction + armature), "
          f"{res['duration']:g} s at {1 / res['dt']:g} Hz, torque noise {res['noise_tau']:g} N·m, "
          f"{res['excitation']} Fourier excitation; {res['n_train']} samples for estimation, "
          f"{res['n_test']} held out")
    print(f"condition number {res['cond']:.4g}; RMS z {res['rms_z']:.2f} (1 = honest std devs), "
          f"{100 * res['within_2_std']:.0f} % of errors within 2 std; largest relative error of the "
          f"10 biggest base parameters {100 * res['max_rel_error_big10']:.2g} %\n")
    rows = []
    for row in res["friction"]:
        cells = [row["joint"]]
        for key in ("Fv", "Fc", "offset", "armature"):
            ref = row["reference"].get(key)
            cells.append(f"in {row.get(key + '_grouped_in')}" if row[key] is None
                         else f"{row[key]:.4g} ± {row[key + '_std']:.2g} (true {ref:.4g})")
        rows.append(cells)
    print(table(["joint", "Fv N·m·s/rad", "Fc N·m", "offset N·m", "armature kg·m²"], rows))
    print("\nheld-out torque RMS " + ", ".join(f"{v:.4f}" for v in res["holdout_rms"])
          + " N·m; with the true parameters " + ", ".join(f"{v:.4f}" for v in res["holdout_rms_true"])
          + f" (noise {res['noise_tau']:g})")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except UserError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
