#!/usr/bin/env python
"""ODTÜ-ASELSAN identification: the report's chapter-4 lesson, reproduced in simulation.

The report (ch. 4, docs/method.md §7) tried to identify the inertial parameters of the ODTÜ-ASELSAN
robot by least squares on ``τ = K Ψ`` (eq. 4.14).  Without a controller only a constant voltage
could be applied: the joints turned at almost constant speed, the accelerations were ≈ 0, the
regression was ill-conditioned and some identified masses came out negative.  Here, on the
shipped model (its parameters are the truth), with the same torque-noise level throughout:

(a) the report's experiment: a constant-voltage-like sweep (every joint from its lower to its upper
    limit at a nearly constant rate, 2 % speed ripple, ``q̈ ≈ 0``);
(b) an optimised Fourier excitation (Swevers et al. 1997; 5 harmonics, 10 s period, within the
    joint limits and 1.5 rad/s, 6 rad/s²), with exact rates, and (b′) the report's situation
    of positions only (rates by zero-phase filtering and differentiation of noisy positions);
(c) the physically consistent variant (least squares with every link's pseudo-inertia ⪰ 0) on
    the data of (a) and (b).

Each case is repeated over ``--seeds`` noise realisations.  Reported per case: the condition
number of the base regressor, the errors in units of the reported standard deviations
(RMS z ≈ 1 when the standard deviations are honest), the relative errors of the six largest
base parameters, how often a moment of inertia about a joint axis (ZZR1, ZZR2, ZZ3 — positive
for any real robot) came out negative, how often the links implied by the estimate are
physically inconsistent, and held-out torque RMS errors.

The reduction to base parameters (15 of 30 for this robot, ``linearity baseparams``) is what
makes the problem well posed at all: masses M2, M3 only act in groups (e.g. MXR2 = MX2 + 0.3 M3)
and link 1 only through ZZR1, so individual masses are not identifiable from joint torques;
the report's unreduced 30-parameter regression is ill-posed even with perfect data.

(d) the experiment **with friction and motors**, as it was run: DC motors driven at constant
    voltage (``--drive voltage`` physics, τ = G·kt·(V − ke·G·q̇)/R), gearbox friction and rotor
    inertia.  There are no published ODTÜ-ASELSAN friction or motor values; the magnitudes here
    are chosen and stated (:data:`FRICTION`): gear 100, rotor 5e-6 kg·m² (armature 0.05 kg·m²),
    kt = ke = 0.05, R = 2 Ω, Fv = 0.5 N·m·s/rad, Fc = 1, 2, 3 N·m on joints 1–3.  Each motor gets
    the no-load voltage of the report-style sweep rate (``ke·G·rate``); the run stops when a
    joint reaches a limit.  Friction and gravity stall link 3; least squares without friction
    (the report's model) gives wrong and negative estimates, and with friction columns the
    problem is hopelessly ill-conditioned.  Then (e) the optimised Fourier excitation tracked
    under computed torque, with viscous and Coulomb friction, offsets and armature identified
    with the base parameters: everything is recovered within its standard deviations.

Usage::

    python studies/odtu_aselsan_identification.py [--out out/studies/odtu_aselsan_identification]
        [--json] [--seeds 20] [--noise-tau 0.05] [--noise-q 0.001] [--duration 20]
        [--friction-seeds 5] [--only-friction]
"""
from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np

from linearity import base_parameters, load_robot
from linearity._util.errors import UserError
from linearity._util.atomic import atomic_write
from linearity.present.figures import pyplot, save_figure
from linearity.identification import (
    build_regression,
    constant_velocity,
    joint_limits,
    optimise_fourier,
    prediction_rms,
    simulated_identification,
    trajectory_condition,
)
from linearity.present.identification_plots import plot_torques
from linearity.present import jsonable, table

#: Moments of inertia about a joint axis: positive for every physical robot.
AXIAL = ("ZZR1", "ZZR2", "ZZ3")

#: Chosen actuator and friction magnitudes for case (d)/(e) (no published ODTÜ values).
FRICTION = {"gear_ratio": 100.0, "rotor_inertia": 5e-6, "viscous": 0.5, "kt": 0.05, "ke": 0.05,
            "resistance": 2.0}
COULOMB = (1.0, 2.0, 3.0)
ALL_TERMS = ("viscous", "coulomb", "offset", "armature")


def with_friction(robot):
    """``robot`` carrying the chosen actuators (:data:`FRICTION`, :data:`COULOMB`)."""
    from linearity.model.actuators import from_tables
    r = robot.with_pi(robot.pi)
    r.actuators = from_tables(r.joint_names, {jn: dict(FRICTION, coulomb=c)
                                              for jn, c in zip(r.joint_names, COULOMB)})
    return r


def friction_experiment(robot, bp, traj, duration, noise_tau, seeds, say,
                        sweep_duration: float | None = None) -> dict:
    """Cases (d) and (e) of the module docstring; a JSON-ready summary.  ``duration``: length
    of the Fourier runs; ``sweep_duration`` (default ``duration``): the constant-voltage sweep's
    nominal length, which sets its rates and so the voltages."""
    from linearity.identification import Measurements, identify
    from linearity.simulation import ConstantInput, simulate
    r = with_friction(robot)
    act = r.actuators
    lim = joint_limits(r)
    sweep_duration = duration if sweep_duration is None else sweep_duration
    cv = constant_velocity(r, sweep_duration, lim)
    volts = act.ke * act.gear * cv.rate
    say(f"(d) constant voltages {np.round(volts, 3).tolist()} V with friction, until a joint limit")
    run = simulate(r, ConstantInput(volts), np.zeros(r.n), q0=lim.lower, t_final=sweep_duration, dt=0.01,
                   drive="voltage", stop_at_limits=True)
    still = (run.v == 0).mean(axis=0)
    stalled = [k + 1 for k in range(r.n) if still[k] > 0.05]   # stuck for more than 5 % of the run
    out: dict = {"actuators": act.summary(), "coulomb": list(COULOMB), "voltages": volts.tolist(),
                 "run_time": float(run.t_final), "stopped": run.stopped,
                 "still_fraction": still.tolist(), "stalled_links": stalled,
                 "mean_rate": run.v.mean(axis=0).tolist(), "max_abs_acc": np.abs(run.a).max(axis=0).tolist(),
                 "note": "no published ODTÜ-ASELSAN friction or motor values: magnitudes chosen"}
    rng = np.random.default_rng(0)
    m = Measurements(run.t, run.q, run.tau + noise_tau * rng.normal(size=run.tau.shape), run.v, run.a,
                     source="constant-voltage simulation")
    cases = {}
    for label, terms in (("no friction model (the report's)", ()), ("viscous + Coulomb identified", ("viscous", "coulomb")),
                         ("all terms identified", ALL_TERMS)):
        try:
            i = identify(r, m, terms=terms, reference_is_truth=True)
            names = i.bp.names
            ax = [names.index(a) for a in AXIAL if a in names]
            cases[label] = {"cond": i.estimate.cond, "names": names, "beta": i.estimate.beta.tolist(),
                            "true": i.reference_beta.tolist(),
                            "negative_axial_inertia": [names[k] for k in ax if i.estimate.beta[k] < 0],
                            "max_rel_error_big6": _big6(i), "friction": i.friction(), "error": None}
        except UserError as e:
            cases[label] = {"error": str(e)}
    out["constant_voltage"] = cases
    say(f"(e) optimised Fourier with friction identified, {seeds} seeds")
    runs = []
    for seed in range(seeds):
        runs.append(simulated_identification(r, trajectory=traj, duration=duration, dt=0.01,
                                             noise_tau=noise_tau, seed=seed, terms=ALL_TERMS))
    z = np.array([x.z for x in runs])
    i0 = runs[0]
    out["fourier"] = {"cond": float(np.median([x.estimate.cond for x in runs])), "names": i0.bp.names,
                      "true": i0.reference_beta.tolist(), "beta_seed0": i0.estimate.beta.tolist(),
                      "std_seed0": i0.estimate.std.tolist(),
                      "rms_z": float(np.sqrt(np.mean(z ** 2))), "within_2_std": float(np.mean(np.abs(z) < 2)),
                      "max_rel_error_big6": float(np.max([_big6(x) for x in runs])),
                      "friction_seed0": i0.friction(),
                      "holdout_rms": np.median([x.holdout_rms for x in runs], axis=0).tolist(),
                      "holdout_rms_true": np.median([x.holdout_rms_reference for x in runs], axis=0).tolist()}
    return out


def _big6(ident) -> float:
    true = ident.reference_beta
    big = np.argsort(-np.abs(true))[:6]
    return float(np.max(np.abs(ident.estimate.beta[big] - true[big]) / np.abs(true[big])))


def print_friction(fr: dict) -> None:
    print("\n(d) the experiment as run, with friction and DC motors at constant voltage "
          "(no published ODTÜ friction or motor values: chosen magnitudes gear 100, rotor 5e-6 kg·m², "
          "kt = ke = 0.05, R = 2 Ω, Fv = 0.5 N·m·s/rad, Fc = "
          + ", ".join(f"{c:g}" for c in fr["coulomb"]) + " N·m)")
    print(f"voltages {', '.join(f'{v:.3g}' for v in fr['voltages'])} V (no-load voltage of the sweep rate); "
          f"run {fr['run_time']:.3g} s" + (f" ({fr['stopped']})" if fr["stopped"] else ""))
    print("fraction of the run at rest per link: " + ", ".join(f"{x:.0%}" for x in fr["still_fraction"])
          + "; stalled links: " + (", ".join(map(str, fr["stalled_links"])) or "none")
          + "; mean rates " + ", ".join(f"{v:.3g}" for v in fr["mean_rate"]) + " rad/s")
    rows = []
    for label, c in fr["constant_voltage"].items():
        if c.get("error"):
            rows.append([label, "-", "-", "-", c["error"]])
        else:
            rows.append([label, f"{c['cond']:.3g}", f"{100 * c['max_rel_error_big6']:.3g}",
                         ", ".join(c["negative_axial_inertia"]) or "none", ""])
    print(table(["constant-voltage data", "cond", "max rel err % (6 largest)", "axial inertia < 0", "refused"], rows))
    f = fr["fourier"]
    print(f"\n(e) optimised Fourier, friction + armature identified: cond {f['cond']:.3g}, RMS z {f['rms_z']:.2f}, "
          f"{100 * f['within_2_std']:.0f} % of errors within 2 std, max rel err of the 6 largest "
          f"{100 * f['max_rel_error_big6']:.2g} %")
    rows = []
    for row in f["friction_seed0"]:
        cells = [row["joint"]]
        for key in ("Fv", "Fc", "offset", "armature"):
            ref = row["reference"].get(key)
            if row[key] is None:
                cells.append(f"in {row.get(key + '_grouped_in')}")
            else:
                cells.append(f"{row[key]:.4g} ± {row[key + '_std']:.2g} (true {ref:.4g})")
        rows.append(cells)
    print(table(["joint", "Fv N·m·s/rad", "Fc N·m", "offset N·m", "armature kg·m²"], rows))
    print("held-out torque RMS " + ", ".join(f"{v:.4f}" for v in f["holdout_rms"]) + " N·m (true parameters "
          + ", ".join(f"{v:.4f}" for v in f["holdout_rms_true"]) + ")")


def case_runs(robot, bp, traj, seeds, duration, noise_tau, noise_q=0.0, positions_only=False):
    runs = []
    for seed in range(seeds):
        runs.append(simulated_identification(robot, trajectory=traj, duration=duration, dt=0.01,
                                             noise_tau=noise_tau, noise_q=noise_q, seed=seed,
                                             positions_only=positions_only, bp=bp, consistent=True))
    return runs


def summarise(name, runs, bp) -> dict:
    true = runs[0].reference_beta
    big = np.argsort(-np.abs(true))[:6]
    ax = [bp.names.index(a) for a in AXIAL if a in bp.names]
    z = np.array([r.z for r in runs])
    rel = np.array([np.abs(r.error[big] / true[big]) for r in runs])
    rel_c = np.array([np.abs((r.consistent.beta - true)[big] / true[big]) for r in runs])
    neg = [bool((r.estimate.beta[ax] < 0).any()) for r in runs]
    incon = [bool(any(l["problems"] for l in r.implied_links[1:])) for r in runs]  # link 1: see note
    infeasible = [not r.feasible() for r in runs]
    cons_ok = [r.consistent.success and all(l["mass"] > 0 and l["pseudo_inertia_min_eig"] >= -1e-9
                                            for l in r.consistent.links) for r in runs]
    return {
        "case": name, "runs": len(runs), "n_train": runs[0].n_train,
        "cond": float(np.median([r.estimate.cond for r in runs])),
        "rms_z": float(np.sqrt(np.mean(z ** 2))), "max_abs_z": float(np.max(np.abs(z))),
        "median_rel_error_big6": float(np.median(rel)), "max_rel_error_big6": float(np.max(rel)),
        "median_rel_error_big6_consistent": float(np.median(rel_c)),
        "big6": [bp.names[k] for k in big],
        "negative_axial_inertia_runs": int(sum(neg)),
        "inconsistent_implied_links_2_3_runs": int(sum(incon)),
        "plain_infeasible_runs": int(sum(infeasible)),
        "consistent_valid_runs": int(sum(cons_ok)),
        "holdout_rms": np.median([r.holdout_rms for r in runs], axis=0).tolist(),
        "holdout_rms_consistent": np.median([r.consistent_holdout_rms for r in runs], axis=0).tolist(),
        "holdout_rms_true": np.median([r.holdout_rms_reference for r in runs], axis=0).tolist(),
        "first_run": runs[0].to_dict(),
    }


def plot_trajectories(cases, path):
    plt = pyplot()
    fig, axes = plt.subplots(3, len(cases), figsize=(5 * len(cases), 6.5), sharex="col", squeeze=False)
    for c, (label, traj, T) in enumerate(cases):
        t = np.linspace(0, T, 600)
        q, v, a = traj.sample(t)
        for r, (y, lab) in enumerate(((q, "q (rad)"), (v, "q̇ (rad/s)"), (a, "q̈ (rad/s²)"))):
            ax = axes[r, c]
            for k in range(y.shape[1]):
                ax.plot(t, y[:, k], label=f"joint {k + 1}")
            ax.set_ylabel(lab)
        axes[0, c].set_title(label)
        axes[-1, c].set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=7)
    return save_figure(fig, path)


def plot_estimates(summaries, runs_by_case, bp, path):
    """Estimate / true of every base parameter, median and 10–90 % band over the seeds."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(10, 4))
    x = np.arange(bp.rank)
    for i, (name, runs) in enumerate(runs_by_case.items()):
        true = runs[0].reference_beta
        e = np.array([r.estimate.beta / true for r in runs])
        med, lo, hi = np.median(e, 0), np.percentile(e, 10, 0), np.percentile(e, 90, 0)
        off = (i - (len(runs_by_case) - 1) / 2) * 0.25
        ax.errorbar(x + off, med, yerr=[med - lo, hi - med], fmt="o", ms=3, capsize=2, label=name)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.axhline(0.0, color="0.6", lw=0.6, ls=":")
    ax.set_yscale("symlog", linthresh=2)
    ax.set_xticks(x, bp.names, rotation=60)
    ax.set_ylabel("estimate / true (median, 10–90 %)")
    ax.set_title("ODTÜ-ASELSAN: identified base parameters over noise seeds")
    ax.legend(fontsize=7)
    return save_figure(fig, path)


def plot_z_histogram(runs_by_case, path):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    bins = np.linspace(-6, 6, 49)
    for name, runs in runs_by_case.items():
        z = np.clip(np.concatenate([r.z for r in runs]), -6, 6)
        ax.hist(z, bins=bins, histtype="step", density=True, label=name)
    g = np.linspace(-6, 6, 200)
    ax.plot(g, np.exp(-g ** 2 / 2) / np.sqrt(2 * np.pi), "k--", lw=0.8, label="N(0, 1)")
    ax.set_xlabel("(estimate − true) / reported σ")
    ax.legend(fontsize=7)
    return save_figure(fig, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out/studies/odtu_aselsan_identification")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    ap.add_argument("--seeds", type=int, default=20, help="noise realisations per case (default 20)")
    ap.add_argument("--noise-tau", type=float, default=0.05, help="torque noise std, N·m (default 0.05)")
    ap.add_argument("--noise-q", type=float, default=1e-3,
                    help="position noise std for case (b'), rad (default 0.001)")
    ap.add_argument("--duration", type=float, default=20.0, help="experiment length, s (default 20)")
    ap.add_argument("--friction-seeds", type=int, default=5,
                    help="noise realisations of case (e), friction identified (default 5)")
    ap.add_argument("--only-friction", action="store_true", help="run cases (d) and (e) only")
    args = ap.parse_args(argv)
    if args.seeds < 1 or not args.duration > 0 or args.noise_tau < 0 or args.noise_q < 0:
        raise UserError("--seeds >= 1, --duration > 0 and noise levels >= 0 please")
    say = (lambda m: None) if args.json else (lambda m: print(f"[identification] {m}", file=sys.stderr, flush=True))
    out = Path(args.out)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # link 1 of the published data is inconsistent (noted below)
        robot = load_robot("odtu_aselsan")
    bp = base_parameters(robot)
    lim = joint_limits(robot)
    say("optimising the Fourier excitation (3 starts)")
    ex = optimise_fourier(robot, bp, harmonics=5, period=10.0, limits=lim, seed=0, starts=3,
                          progress=say)
    if args.only_friction:
        fr = friction_experiment(robot, bp, ex.trajectory, args.duration, args.noise_tau,
                                 args.friction_seeds, say)
        atomic_write(out / "summary_friction.json", json.dumps(jsonable(fr), indent=2) + "\n")
        if args.json:
            json.dump(jsonable({"friction": fr}), sys.stdout, indent=2)
            sys.stdout.write("\n")
        else:
            print_friction(fr)
        return 0
    cv = constant_velocity(robot, args.duration, lim)
    t = np.arange(0, args.duration, 0.01)
    cond_cv = trajectory_condition(robot, cv, t, bp)
    cond_fo = trajectory_condition(robot, ex.trajectory, t, bp)

    runs = {}
    say(f"(a) constant-velocity sweep, {args.seeds} seeds")
    runs["(a) constant velocity"] = case_runs(robot, bp, cv, args.seeds, args.duration, args.noise_tau)
    say(f"(b) optimised Fourier, {args.seeds} seeds")
    runs["(b) Fourier"] = case_runs(robot, bp, ex.trajectory, args.seeds, args.duration, args.noise_tau)
    say(f"(b') optimised Fourier, positions only (sigma_q = {args.noise_q:g} rad), {args.seeds} seeds")
    runs["(b') Fourier, positions only"] = case_runs(robot, bp, ex.trajectory, args.seeds, args.duration,
                                                     args.noise_tau, args.noise_q, positions_only=True)
    sums = {k: summarise(k, v, bp) for k, v in runs.items()}

    files = [plot_trajectories([("(a) constant-velocity sweep", cv, args.duration),
                                ("(b) optimised Fourier excitation", ex.trajectory, args.duration)],
                               out / "trajectories.png"),
             plot_estimates(sums, runs, bp, out / "estimates.png"),
             plot_z_histogram({k: v for k, v in runs.items()}, out / "z_histogram.png")]
    for k, tag in (("(a) constant velocity", "a"), ("(b) Fourier", "b")):
        r0 = runs[k][0]
        files.append(plot_torques(robot, r0.test, r0, out / f"holdout_torques_{tag}.png",
                                  title=f"{k}: held-out torques (seed 0)"))
    summary = {"model": robot.name, "noise_tau": args.noise_tau, "noise_q_positions_only": args.noise_q,
               "duration": args.duration, "seeds": args.seeds, "base_parameters": bp.names,
               "true_beta": bp.beta(robot.pi).tolist(),
               "cond_constant_velocity": cond_cv, "cond_fourier": cond_fo,
               "excitation": ex.to_dict(), "cases": sums, "files": [str(f) for f in files],
               "note_link1": "link 1 of the published data (Table 3.1) violates the triangle "
                             "inequality; only ZZR1 of it is identifiable, so links 2-3 are "
                             "counted in 'inconsistent_implied_links_2_3_runs'"}
    ra, rb = runs["(a) constant velocity"][0], runs["(b) Fourier"][0]
    reg_b = build_regression(robot, rb.test.q, rb.test.v, rb.test.a, rb.test.tau, bp)
    summary["cross_prediction"] = {
        "what": "RMS torque error (N·m) of case (a)'s seed-0 estimates on case (b)'s held-out data",
        "ls": prediction_rms(reg_b, ra.estimate.beta).tolist(),
        "consistent": prediction_rms(reg_b, ra.consistent.beta).tolist(),
        "true": prediction_rms(reg_b, ra.reference_beta).tolist()}
    summary["friction"] = friction_experiment(robot, bp, ex.trajectory, args.duration, args.noise_tau,
                                              args.friction_seeds, say)
    atomic_write(out / "summary.json", json.dumps(jsonable(summary), indent=2) + "\n")
    if args.json:
        json.dump(jsonable(summary), sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    rows = []
    for k, s in sums.items():
        rows.append([k, f"{s['cond']:.3g}", f"{s['rms_z']:.2f}", f"{s['max_abs_z']:.2f}",
                     f"{100 * s['median_rel_error_big6']:.2g}", f"{100 * s['max_rel_error_big6']:.3g}",
                     f"{s['negative_axial_inertia_runs']}/{s['runs']}",
                     f"{s['inconsistent_implied_links_2_3_runs']}/{s['runs']}",
                     f"{s['plain_infeasible_runs']}/{s['runs']}",
                     f"{s['consistent_valid_runs']}/{s['runs']}",
                     f"{100 * s['median_rel_error_big6_consistent']:.2g}"])
    print(f"ODTÜ-ASELSAN identification, {bp.rank} base parameters, torque noise {args.noise_tau:g} N·m, "
          f"{args.duration:g} s at 100 Hz (75 % estimation, 25 % held out), {args.seeds} seeds")
    print(f"condition number of the base regressor over the whole run: constant-velocity sweep "
          f"{cond_cv:.3g}, optimised Fourier {cond_fo:.3g} (best random start {ex.cond_start:.3g}); "
          "the table's cond is that of the estimation part (first 75 %)\n")
    print(table(["case", "cond", "RMS z", "max |z|", "med rel err % (6 largest)", "max rel err %",
                 "ZZ<0", "links 2-3 inconsistent", "plain infeasible", "consistent valid",
                 "consistent med rel err %"], rows))
    print("\nz = (estimate − true)/reported σ; ZZ<0: a moment of inertia about a joint axis (ZZR1, "
          "ZZR2, ZZ3) came out negative; links inconsistent: the links implied by the estimate "
          "(unidentifiable parts from the model) violate pseudo-inertia ⪰ 0; plain infeasible: no "
          "physically consistent π fits the data as well (χ² increase ≥ 1).")
    for k, s in sums.items():
        print(f"held-out torque RMS {k}: LS " + ", ".join(f"{v:.4f}" for v in s["holdout_rms"])
              + " | consistent " + ", ".join(f"{v:.4f}" for v in s["holdout_rms_consistent"])
              + " | true " + ", ".join(f"{v:.4f}" for v in s["holdout_rms_true"]) + " N·m")
    r0 = runs["(a) constant velocity"][0]
    print("cross-check: (a)'s estimates predicting the held-out part of (b) (an exciting motion), "
          "seed 0: LS " + ", ".join(f"{v:.4f}" for v in summary["cross_prediction"]["ls"])
          + " | consistent " + ", ".join(f"{v:.4f}" for v in summary["cross_prediction"]["consistent"])
          + " | true " + ", ".join(f"{v:.4f}" for v in summary["cross_prediction"]["true"]) + " N·m")
    print("\nthe report's unreduced 30-parameter regression (eq. 4.14, minimum-norm LS) on (a), seed 0, "
          "gives masses " + ", ".join(f"{m:.3g}" for m in r0.report_style_masses) + " kg (true "
          + ", ".join(f"{m:.4g}" for m in r0.reference_masses) + " kg); on (b): "
          + ", ".join(f"{m:.3g}" for m in runs["(b) Fourier"][0].report_style_masses)
          + " kg — masses are not identifiable one by one from joint torques, whatever the excitation")
    print_friction(summary["friction"])
    print("\nwrote " + ", ".join(str(f) for f in files) + f", {out / 'summary.json'}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except UserError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
