"""``linearity identify MODEL``: inertial (base) parameters from joint torques (report ch. 4).

Either measured data (``--data FILE.csv``: t, q1…qN and tau1…tauN, or motor currents
i1…iN with ``--kt``/``--gear``, or shunt voltages u1…uN with ``--shunt`` ohms as in the
report) or a simulated experiment (``--simulate``: the robot tracks an optimised Fourier
excitation, or the report's constant-voltage sweep, under computed torque; Gaussian noise on
τ and q).  Logs are taken as recorded (``docs/identification.md``): CSV, whitespace text or
``.npz``; irregular time stamps resampled before filtering (``--rate``), gaps (``--max-gap``)
and missing values (``--drop-nan``) refused or dropped; several ``--data`` files are separate
experiments; ``--validate`` predicts another one.  Prints the base parameters next to the true
(simulated) or model values, standard deviations, the condition number with a warning when it
is large, the held-out torque RMS, and, with ``--consistent``, the physically consistent
estimate.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from .._util.errors import UserError
from ._common import add_model_args, emit, robot_from_args, table


def add_parser(sub) -> None:
    p = sub.add_parser(
        "identify",
        help="identify the base inertial parameters from joint torques (report ch. 4)",
        description="Least-squares identification of the base inertial parameters (tau = W_B beta, "
                    "report eq. 4.14 reduced to base parameters) from measured CSV data or a "
                    "simulated experiment, with condition number, standard deviations, held-out "
                    "torque error, and optionally a physically consistent estimate.")
    add_model_args(p)
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--data", metavar="FILE", nargs="+",
                     help="measurements (CSV, whitespace-separated text or NumPy .npz): columns t, "
                          "q1..qN and tau1..tauN (or i1..iN currents, u1..uN shunt voltages, or "
                          "volt1..voltN motor voltages with kt, ke, resistance from --actuators); "
                          "optional dq1..dqN, ddq1..ddqN; several files are separate experiments, "
                          "each filtered on its own, then stacked")
    src.add_argument("--simulate", action="store_true",
                     help="simulate the experiment on the model itself (its parameters are the truth)")
    p.add_argument("--excitation", default="fourier", choices=("fourier", "constant-velocity"),
                   help="simulated motion: optimised Fourier series (default) or the report's "
                        "constant-voltage sweep (nearly constant rates, accelerations ~ 0)")
    p.add_argument("--noise-tau", metavar="SIGMA", default="0.05",
                   help="std dev of the torque noise, N·m (one or one per joint; default 0.05)")
    p.add_argument("--noise-q", metavar="SIGMA", default="0",
                   help="std dev of the position noise, rad (default 0)")
    p.add_argument("--positions-only", action="store_true",
                   help="simulated: discard the exact rates and estimate q', q'' from q by filtering")
    p.add_argument("--duration", type=float, default=20.0, metavar="T",
                   help="simulated run time, s (default 20 = two Fourier periods)")
    p.add_argument("--dt", type=float, default=0.01, metavar="DT", help="sampling interval, s (default 0.01)")
    p.add_argument("--seed", type=int, default=0, help="seed of the noise and of the excitation search")
    p.add_argument("--harmonics", type=int, default=5, help="Fourier harmonics per joint (default 5)")
    p.add_argument("--period", type=float, default=10.0, help="Fourier period, s (default 10)")
    p.add_argument("--vmax", metavar="V", help="joint rate limit(s), rad/s (default 1.5)")
    p.add_argument("--amax", metavar="A", help="joint acceleration limit(s), rad/s² (default 6)")
    p.add_argument("--starts", type=int, default=1,
                   help="random starts of the excitation search (default 1; each start is about "
                        "80 SLSQP iterations, ~20 s on Panda; more may find a better-conditioned motion)")
    p.add_argument("--kt", metavar="KT", help="motor torque constant(s), N·m/A (current or shunt data)")
    p.add_argument("--gear", metavar="G", help="gear ratio(s), motor turns per joint turn (default 1)")
    p.add_argument("--shunt", type=float, metavar="OHM",
                   help="shunt resistance for u1..uN columns, Ω (the report used 4.7)")
    p.add_argument("--cutoff", type=float, metavar="HZ",
                   help="low-pass cut-off for estimating rates from positions (default min(5 Hz, fs/10))")
    p.add_argument("--validate", metavar="FILE",
                   help="another experiment with the same columns as --data: its torques are "
                        "predicted by the estimates (RMS and mean square error per joint)")
    p.add_argument("--rate", type=float, metavar="HZ",
                   help="resample the data onto a uniform grid of HZ before filtering (default: "
                        "irregular time stamps are resampled at one over the median step)")
    p.add_argument("--max-gap", type=float, default=10.0, metavar="STEPS",
                   help="longest time step accepted, in median steps (default 10); a longer gap is "
                        "an error: split the file there")
    p.add_argument("--drop-nan", action="store_true",
                   help="drop rows with missing (empty or NaN) values instead of refusing the file")
    p.add_argument("--holdout", type=float, default=0.25,
                   help="fraction of the samples (the last, in time) held out for validation (default 0.25)")
    p.add_argument("--weighted", action="store_true",
                   help="weighted least squares, rows scaled by each joint's estimated noise level")
    p.add_argument("--consistent", action="store_true",
                   help="also solve least squares with every link's pseudo-inertia >= 0 (IPOPT)")
    p.add_argument("--prior", default="model", choices=("model", "zero"),
                   help="consistent variant: values for the unidentifiable parameter directions")
    p.add_argument("--friction", metavar="TERMS",
                   help="identify joint friction too: comma list of viscous, coulomb, offset "
                        "(tau_f = Fv q' + Fc sign(q') + offset per joint)")
    p.add_argument("--armature", action="store_true",
                   help="identify each joint's reflected rotor inertia (armature, I_r G²) too")
    p.add_argument("--plot", metavar="FILE",
                   help="figure of held-out torques, measured vs predicted (png/pdf/svg); a "
                        "parameter chart is written next to it (FILE stem + '_params')")
    p.add_argument("--save-data", metavar="FILE.csv", help="simulated: write the data used as CSV")
    p.set_defaults(func=run)


def _numbers(text: str, what: str, n: int) -> np.ndarray:
    from ..model.robot import parse_list
    arr = parse_list(text, what)
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n:
        raise UserError(f"{what} needs one number or {n} (one per joint), got {arr.size}")
    if (arr < 0).any():
        raise UserError(f"{what} must be >= 0, got {arr.tolist()}")
    from .._util.numbers import MAX_LENGTH, check_magnitude
    check_magnitude(arr, what, MAX_LENGTH)  # noise levels and rate limits: beyond, the fit is noise
    return arr


def _check_log_options(args: argparse.Namespace) -> None:
    """``--rate``, ``--max-gap``, ``--validate`` checked before any work."""
    if args.rate is not None and not (np.isfinite(args.rate) and args.rate > 0):
        raise UserError(f"--rate must be a positive number of Hz, got {args.rate:g}")
    if not (np.isfinite(args.max_gap) and args.max_gap >= 1):
        raise UserError(f"--max-gap must be a number of median steps >= 1, got {args.max_gap:g}")
    if args.simulate and args.rate is not None:
        raise UserError("--rate is for --data files; a simulation is sampled every --dt")


def _read_options(args: argparse.Namespace, robot) -> dict:
    """Keywords of ``read_csv``: motor constants from the options, else from ``--actuators``."""
    kt, gear, ke, res = args.kt, args.gear, None, None
    act = robot.actuators
    if act is not None:   # motor constants from --actuators where the options are not given
        if kt is None and np.isfinite(act.kt).all():
            kt = act.kt
        if gear is None:
            gear = act.gear
        ke = act.ke if np.isfinite(act.ke).all() else None
        res = act.R if np.isfinite(act.R).all() else None
    return {"torque_constant": kt, "gear_ratio": gear, "shunt": args.shunt, "back_emf": ke,
            "resistance": res, "drop_nan": args.drop_nan, "max_gap": args.max_gap}


def _validation_data(args: argparse.Namespace, robot, read: dict, first):
    """The ``--validate`` experiment, with the same used columns as the first --data file (a
    one-line error naming the difference otherwise); None without ``--validate``."""
    from ..identification import read_csv
    from ..identification.data import used_columns
    if args.validate is None:
        return None
    if first is None:
        return read_csv(args.validate, robot.n, **read)
    mine, theirs = used_columns(args.validate, robot.n), first.meta["used_columns"]
    if set(mine) != set(theirs):
        missing = [c for c in theirs if c not in mine]
        extra = [c for c in mine if c not in theirs]
        raise UserError(f"--validate {args.validate}: its columns differ from those of --data "
                        f"{first.source} ("
                        + "; ".join(w for w in (("missing " + ", ".join(missing)) if missing else "",
                                                ("other " + ", ".join(extra)) if extra else "") if w)
                        + "): give the same columns (t, q*, the same torque family, rates alike)")
    return read_csv(args.validate, robot.n, **read)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .._util.files import outputs
    with outputs("identify") as files:  # all files or none, checked before the work
        paths = {"save_data": files.file(args.save_data, "--save-data", stdout=True),
                 "plot": files.file(args.plot, "--plot")}
        if args.plot:
            pp = Path(args.plot)
            paths["params"] = files.file(pp.with_name(pp.stem + "_params" + (pp.suffix or ".png")),
                                         "--plot (its parameter chart)")
        from .._util.parallel import single_threaded_blas
        with single_threaded_blas():   # many small factorisations: BLAS threads only cost
            return _run(args, paths, files)


def _run(args: argparse.Namespace, paths: dict, outs) -> int:
    from ..identification import identify, read_csv, simulated_identification, write_csv
    from ..identification.plots import plot_parameters, plot_torques

    quiet = args.json

    def say(msg: str) -> None:
        if not quiet:
            print(f"linearity identify: {msg}", file=sys.stderr, flush=True)

    _check_log_options(args)
    for nm in ("duration", "dt", "period"):
        v = getattr(args, nm)
        if not (np.isfinite(v) and v > 0):
            raise UserError(f"--{nm} must be a positive number, got {v}")
    if args.harmonics < 1 or args.starts < 1:
        raise UserError("--harmonics and --starts must be positive integers")
    if args.simulate and not args.force and args.duration / args.dt + 1 > 1e6:
        raise UserError(f"--duration {args.duration:g} s at --dt {args.dt:g} s gives "
                        f"{args.duration / args.dt + 1:.3g} samples, over the cap of 1e+06: raise --dt, "
                        "shorten --duration, or add --force")
    robot = robot_from_args(args)
    if args.simulate and args.excitation == "fourier":
        from ..dynamics.guard import check_excitation
        check_excitation(robot.n, args.harmonics, args.starts)
    from ..dynamics.baseparams import base_parameters
    from ..identification.regressor import check_terms
    requested = list(check_terms(args.friction or ""))
    if args.friction is not None and not requested:
        raise UserError("--friction needs terms: viscous, coulomb, offset (comma list)")
    if any(t == "armature" for t in (args.friction or "").split(",")):
        raise UserError("--friction takes viscous, coulomb, offset; the armature has its own flag --armature")
    if args.armature:
        requested.append("armature")
    terms = check_terms(requested)
    bp = base_parameters(robot)
    read = _read_options(args, robot)
    if args.simulate:
        vmax = None if args.vmax is None else _numbers(args.vmax, "--vmax", robot.n)
        amax = None if args.amax is None else _numbers(args.amax, "--amax", robot.n)
        ident = simulated_identification(
            robot, excitation=args.excitation, duration=args.duration, dt=args.dt,
            noise_tau=_numbers(args.noise_tau, "--noise-tau", robot.n),
            noise_q=_numbers(args.noise_q, "--noise-q", robot.n), seed=args.seed,
            positions_only=args.positions_only, bp=bp, harmonics=args.harmonics, period=args.period,
            vmax=vmax, amax=amax, starts=args.starts, holdout=args.holdout, weighted=args.weighted,
            consistent=args.consistent, prior=args.prior, cutoff=args.cutoff, progress=say,
            terms=terms, max_gap=args.max_gap, validate=_validation_data(args, robot, read, None))
    else:
        data = [read_csv(f, robot.n, **read) for f in args.data]
        for f, m in zip(args.data, data):
            say(f"read {m.n_samples} samples from {f}"
                + (f" ({m.meta['dropped_nan_rows']} rows with missing values dropped)"
                   if m.meta.get("dropped_nan_rows") else ""))
        validate = _validation_data(args, robot, read, data[0])
        ident = identify(robot, data, bp=bp, holdout=args.holdout, weighted=args.weighted,
                         consistent=args.consistent, prior=args.prior, cutoff=args.cutoff,
                         progress=say, terms=terms, rate=args.rate, max_gap=args.max_gap,
                         validate=validate)
    files = []
    if args.save_data:
        if not args.simulate or ident.raw is None:
            raise UserError("--save-data is only for --simulate")
        files.append(str(outs.final(write_csv(ident.raw, paths["save_data"]))))
    if args.plot:
        if ident.test is None:
            raise UserError("--plot needs held-out data (--holdout > 0)")
        files.append(str(outs.final(plot_torques(robot, ident.test, ident, paths["plot"]))))
        files.append(str(outs.final(plot_parameters(ident, paths["params"]))))
    result = ident.to_dict()
    result["files"] = files
    return emit(args, result, lambda: text(ident, files))


def text(ident, files=()) -> str:
    est = ident.estimate
    truth = ident.reference_is_truth
    ref_label = "true" if truth else "model"
    rows = []
    for k, nm in enumerate(est.names):
        rel = est.rel_std[k]
        row = [nm, ident.reference_beta[k], est.beta[k], est.std[k],
               f"{100 * rel:.3g}" if np.isfinite(rel) else "inf"]
        if truth:
            z = ident.z[k]
            row.append(f"{z:+.2f}" if np.isfinite(z) else "-")
        if ident.consistent is not None:
            row.append(ident.consistent.beta[k])
        rows.append(row)
    headers = ["parameter", ref_label, "estimate", "std", "rel std %"]
    if truth:
        headers.append("err/std")
    if ident.consistent is not None:
        headers.append("consistent")
    src = ident.data_meta.get("source", "")
    lines = [f"{ident.robot}: {ident.bp.rank} base parameters from {ident.n_train} samples "
             f"({est.method.upper()}, {src}); {ident.n_test} samples held out",
             f"condition number of the base regressor: {est.cond:.4g} (column-scaled {est.cond_scaled:.4g})",
             "", table(headers, rows, floatfmt="{:.6g}"), ""]
    lines += _log_lines(ident)
    lines.append("noise level per joint (residual std): " + ", ".join(f"{s:.4g}" for s in est.sigma_joint) + " N·m")
    if ident.holdout_rms is not None:
        lines.append("held-out torque RMS error: " + ", ".join(f"{s:.4g}" for s in ident.holdout_rms)
                     + f" N·m  ({ref_label} parameters: "
                     + ", ".join(f"{s:.4g}" for s in ident.holdout_rms_reference) + ")")
    bad = [l for l in ident.implied_links if l["problems"]]
    lines.append("links implied by the estimate (unidentifiable parts from the model): "
                 + ("all physically consistent" if not bad else
                    "; ".join(f"{l['link']} inconsistent"
                              + (" (as in the model itself)" if l.get("inconsistent_in_model") else "")
                              + f": {l['problems'][0]}" for l in bad)))
    ref_m = [float(x) for x in ident.reference_masses]
    lines.append("the report's unreduced regression (eq. 4.14, all "
                 f"{ident.bp.n_full} parameters, minimum-norm LS) gives masses "
                 + ", ".join(f"{x:.4g}" for x in ident.report_style_masses) + f" kg ({ref_label}: "
                 + ", ".join(f"{x:.4g}" for x in ref_m) + " kg): without the reduction to base "
                 "parameters the individual masses are not identifiable from joint torques")
    if ident.consistent is not None:
        c = ident.consistent
        lines.append(f"consistent estimate ({c.status}): masses "
                     + ", ".join(f"{l['mass']:.4g}" for l in c.links) + " kg, pseudo-inertia min eig "
                     + ", ".join(f"{l['pseudo_inertia_min_eig']:.3g}" for l in c.links)
                     + f"; chi² increase over the plain fit {ident.chi2_increase():.3g}"
                     + (" (plain estimate is physically feasible)" if ident.feasible()
                        else " (plain estimate is NOT physically feasible)"))
        if ident.consistent_holdout_rms is not None:
            lines.append("held-out torque RMS error (consistent): "
                         + ", ".join(f"{s:.4g}" for s in ident.consistent_holdout_rms) + " N·m")
    fr = ident.friction()
    if fr:
        def num(v: float | None) -> str:
            return "-" if v is None else f"{v:.5g}"

        rows = []
        for r in fr:
            row = [r["joint"]]
            for key in ("Fv", "Fc", "offset", "armature"):
                if r[key] is not None:
                    row.append(f"{r[key]:.5g} ± {r[key + '_std']:.2g}")
                elif r.get(key + "_grouped_in"):
                    row.append(f"in {r[key + '_grouped_in']}")
                else:
                    row.append("-")
            row.append(", ".join(f"{k} {num(v)}" for k, v in r["reference"].items()) or "-")
            rows.append(row)
        lines += ["", "friction and armature per joint (estimate ± std; 'in X': grouped into base "
                  "parameter X; units N·m·s/rad, N·m, N·m, kg·m²):",
                  table(["joint", "Fv", "Fc", "offset", "armature", ref_label], rows)]
    for f in est.flags:
        lines.append(f"WARNING: {f}")
    for f in files:
        lines.append(f"wrote {f}")
    return "\n".join(lines)


def _log_lines(ident) -> list[str]:
    """The report's lines on resampling and on the --validate experiment."""
    out = []
    for e in ident.data_meta.get("experiments", []):
        r = e.get("resampled")
        if r:
            how = "irregular" if r.get("irregular", True) else "uniform"
            out.append(f"resampled {e['source'] or 'the data'}: {how} time stamps (steps "
                       f"{1e3 * r['step_min_s']:.3g} … {1e3 * r['step_max_s']:.3g} ms, median "
                       f"{1e3 * r['step_median_s']:.3g} ms) interpolated linearly onto a uniform "
                       f"{r['rate_hz']:.6g} Hz grid ({r['n_in']} → {r['n_out']} samples) before filtering")
        if e.get("dropped_nan_rows"):
            out.append(f"dropped {e['dropped_nan_rows']} rows with missing values from {e['source']}")
    v = ident.validation
    ref = "true" if ident.reference_is_truth else "model"
    if v:
        def nums(key: str) -> str:
            return ", ".join(f"{x:.4g}" for x in v[key])

        out.append(f"validation on {v['source']} ({v['n_samples']} samples): torque RMS error "
                   f"{nums('rms')} N·m, mean square {nums('mse')} N²·m² ({ref}: {nums('reference_rms')} N·m)")
        if v.get("consistent_rms"):
            out.append(f"validation, consistent estimate: RMS {nums('consistent_rms')} N·m, mean "
                       f"square {nums('consistent_mse')} N²·m²")
    return out

