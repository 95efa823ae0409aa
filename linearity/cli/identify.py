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
from .._util.inputs import per_joint
from ._common import add_deprecated_alias, add_model_args, emit, robot_from_args, table


def add_parser(sub) -> None:
    p = sub.add_parser(
        "identify",
        help="identify the base inertial parameters from joint torques (report ch. 4)",
        description="Least-squares identification of the base inertial parameters (tau = W_B beta, "
                    "report eq. 4.14 reduced to base parameters) from measured CSV data or a "
                    "simulated experiment, with condition number, standard deviations, held-out "
                    "torque error, and optionally a physically consistent estimate.")
    add_model_args(p, payload=True)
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
    p.add_argument("--validate", metavar="FILE", action="append",
                   help="another experiment with the same columns as --data (repeatable, each "
                        "reported on its own): its torques are predicted by the estimates, every "
                        "sample counted; per joint RMS error, NRMSE, R², largest error")
    p.add_argument("--columns", metavar="MAP",
                   help="names of the file's columns, for headerless or foreign logs: comma list of "
                        "names, stemA:B ranges and skip[:K], e.g. t,q1:6,dq1:6,i1:6,skip:12 "
                        "(docs/data.md)")
    p.add_argument("--time-unit", choices=("s", "ms", "us"),
                   help="unit of the t column (default s; a median step outside 10 µs … 0.1 s is "
                        "then an error)")
    p.add_argument("--decimate", type=int, metavar="K",
                   help="keep every K-th filtered sample (default 1, all): the filtered noise is "
                        "correlated, so with all samples the standard deviations are optimistic; "
                        "K = fs/(2 cut-off) makes them honest and drops most of the data")
    p.add_argument("--friction-width", type=float, metavar="V",
                   help="smooth friction: the tanh width v_s, rad/s (default: a 1-D search on the data)")
    p.add_argument("--deadband-rate", type=float, metavar="V",
                   help="deadband friction: |q'| below this (rad/s, default 0.01) counts as at rest")
    p.add_argument("--payload-estimate", metavar="LINK",
                   help="estimate a payload on LINK (name or number) from --data, keeping MODEL "
                        "and --actuators fixed: mass, centre of mass and, where excited, inertia, "
                        "with standard deviations")
    p.add_argument("--kt-estimate", metavar="LOADED",
                   help="estimate the drive gains (N·m/A, per joint) from --data (one unloaded "
                        "current log) and LOADED (the same robot carrying the known --payload "
                        "mass), least squares with positive gains (Gautier & Briot)")
    p.add_argument("--out", metavar="DIR",
                   help="write the identified robot: DIR/identified.urdf (consistent estimate), "
                        "DIR/actuators.toml (friction, armature, kt), DIR/report.json, figures")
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
                   help="identify joint friction too: comma list of viscous, coulomb, smooth "
                        "(Fc tanh(q'/v_s) for sign), stribeck (static level above Coulomb, "
                        "decaying with |q'|), offset, deadband (stiction rule at rest), or all "
                        "(docs/identification.md)")
    p.add_argument("--armature", action="store_true",
                   help="identify each joint's reflected rotor inertia (armature, I_r G²) too")
    p.add_argument("--plot", metavar="FILE",
                   help="figure of held-out torques, measured vs predicted (png/pdf/svg); a "
                        "parameter chart is written next to it (FILE stem + '_params')")
    p.add_argument("--csv", metavar="FILE", help="simulated: write the data used as CSV")
    add_deprecated_alias(p, "--save-data", "--csv")
    p.set_defaults(func=run)


def _numbers(text: str, what: str, n: int) -> np.ndarray:
    from ..model.robot import parse_list
    arr = per_joint(parse_list(text, what), n, what, lower=0.0)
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
            "resistance": res, "drop_nan": args.drop_nan, "max_gap": args.max_gap,
            "columns": args.columns, "time_unit": args.time_unit}


def _validation_data(args: argparse.Namespace, robot, read: dict, first) -> list:
    """The ``--validate`` experiments, each with the same used columns as the first --data
    file (a one-line error naming the file and the difference otherwise)."""
    from ..identification import read_csv
    from ..identification.logfiles import parse_columns, used_columns
    out = []
    cmap = None if args.columns is None else parse_columns(args.columns)
    for f in args.validate or []:
        if first is not None:
            mine = used_columns(f, robot.n, cmap, read["torque_constant"] is not None)
            theirs = first.meta["used_columns"]
            if set(mine) != set(theirs):
                missing = [c for c in theirs if c not in mine]
                extra = [c for c in mine if c not in theirs]
                raise UserError(f"--validate {f}: its columns differ from those of --data "
                                f"{first.source} ("
                                + "; ".join(w for w in (("missing " + ", ".join(missing)) if missing else "",
                                                        ("other " + ", ".join(extra)) if extra else "") if w)
                                + "): give the same columns (t, q*, the same torque family, rates alike)")
        out.append(read_csv(f, robot.n, **read))
    return out


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .._util.outputs import outputs
    with outputs("identify") as files:  # all files or none, checked before the work
        if args.out:
            files.own_folder(args.out)   # --out DIR appears at once, swapped with an old one
        paths = {"save_data": files.file(args.csv, "--csv", stdout=True),
                 "plot": files.file(args.plot, "--plot")}
        if args.plot:
            pp = Path(args.plot)
            paths["params"] = files.file(pp.with_name(pp.stem + "_params" + (pp.suffix or ".png")),
                                         "--plot (its parameter chart)")
            for k, _ in enumerate(args.validate or []):
                paths[f"validate{k}"] = files.file(pp.with_name(f"{pp.stem}_validate{k + 1}{pp.suffix or '.png'}"),
                                                   f"--plot (validation figure {k + 1})")
        if args.out:
            d = Path(args.out)
            for name in OUT_FILES:
                if name != "torques.png" or args.holdout > 0:
                    paths[f"out:{name}"] = files.file(d / name, "--out")
            for k, _ in enumerate(args.validate or []):
                paths[f"out:validate{k}"] = files.file(d / f"validate{k + 1}.png", "--out")
        from .._util.parallel import single_threaded_blas
        with single_threaded_blas():   # many small factorisations: BLAS threads only cost
            return _run(args, paths, files)


#: The files of ``--out DIR``.
OUT_FILES = ("identified.urdf", "actuators.toml", "report.json", "torques.png")


def _friction_options(args: argparse.Namespace, robot):
    """(terms, FrictionShape or None, smooth?, width given?) from --friction, --armature,
    --friction-width, --deadband-rate."""
    from ..identification.friction import DEADBAND_RATE, check_width, parse_friction
    from ..identification.regressor import FrictionShape, check_terms
    requested, smooth, deadband = parse_friction(args.friction)
    if args.friction is not None and not requested:
        raise UserError("--friction needs terms: viscous, coulomb, smooth, stribeck, offset, deadband or all")
    width = check_width(args.friction_width)
    rate = check_width(args.deadband_rate, "--deadband-rate")
    if width is not None and not smooth:
        raise UserError("--friction-width is the width of the smooth Coulomb law: add smooth (or all) to --friction")
    if rate is not None and not deadband:
        raise UserError("--deadband-rate needs deadband (or all) in --friction")
    if args.armature:
        requested.append("armature")
    terms = check_terms(requested)
    shape = None
    if terms:
        shape = FrictionShape(width=width if width is not None else (1e-2 if smooth else None),
                              deadband=(rate or DEADBAND_RATE) if deadband else None)
    return terms, shape, smooth, width is not None


def _payload_options(args: argparse.Namespace):
    """Take --payload off ``args`` before the model is loaded (it is subtracted as known,
    not added to the prior); returns the text."""
    text, args.payload = args.payload, None
    return text


def _run(args: argparse.Namespace, paths: dict, outs) -> int:
    from ..identification import identify, read_csv, simulated_identification, write_csv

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
    if args.decimate is not None and args.decimate < 1:
        raise UserError(f"--decimate must be a whole number >= 1, got {args.decimate}")
    if args.simulate and not args.force and args.duration / args.dt + 1 > 1e6:
        raise UserError(f"--duration {args.duration:g} s at --dt {args.dt:g} s gives "
                        f"{args.duration / args.dt + 1:.3g} samples, over the cap of 1e+06: raise --dt, "
                        "shorten --duration, or add --force")
    payload_text = _payload_options(args)
    robot = robot_from_args(args)
    known_pi, payload, pl = None, None, None
    if payload_text:
        from ..model.payload import parse_payload, payload_direction
        pl = parse_payload(payload_text, robot)
        known_pi = pl.mass * payload_direction(robot, pl.link, pl.point)
        payload = {"declared": pl.to_dict(), "link_name": robot.link_names[pl.link - 1]}
    if args.kt_estimate is not None:
        return _kt_run(args, robot, pl, say)
    if args.payload_estimate is not None:
        return _payload_run(args, robot, known_pi, say)
    if args.simulate and args.excitation == "fourier":
        from ..dynamics.guard import check_excitation
        check_excitation(robot.n, args.harmonics, args.starts)
    from ..dynamics.baseparams import base_parameters
    terms, shape, smooth, width_given = _friction_options(args, robot)
    bp = base_parameters(robot)
    read = _read_options(args, robot)
    fkw = {"shape": shape, "smooth": smooth, "width_given": width_given, "decimate": args.decimate,
           "known_pi": known_pi}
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
            terms=terms, max_gap=args.max_gap, validate=_validation_data(args, robot, read, None), **fkw)
    else:
        data = [read_csv(f, robot.n, **read) for f in args.data]
        for f, m in zip(args.data, data):
            say(f"read {m.n_samples} samples from {f}"
                + (f" ({m.meta['dropped_nan_rows']} rows with missing values dropped)"
                   if m.meta.get("dropped_nan_rows") else ""))
            for note in m.meta.get("notes", []):
                say(f"note: {note}")
        validate = _validation_data(args, robot, read, data[0])
        ident = identify(robot, data, bp=bp, holdout=args.holdout, weighted=args.weighted,
                         consistent=args.consistent, prior=args.prior, cutoff=args.cutoff,
                         progress=say, terms=terms, rate=args.rate, max_gap=args.max_gap,
                         validate=validate, **fkw)
    ident.payload = payload
    return _finish(args, robot, ident, paths, outs, write_csv)


def _finish(args: argparse.Namespace, robot, ident, paths: dict, outs, write_csv) -> int:
    """The output files (CSV, figures, --out set) and the report."""
    from ..present.identification_plots import plot_parameters, plot_torques, plot_validation
    files = []
    if args.csv:
        if not args.simulate or ident.raw is None:
            raise UserError("--csv is only for --simulate (the data used)")
        files.append(str(outs.final(write_csv(ident.raw, paths["save_data"]))))
    if args.plot:
        if ident.test is None:
            raise UserError("--plot needs held-out data (--holdout > 0)")
        files.append(str(outs.final(plot_torques(robot, ident.test, ident, paths["plot"]))))
        files.append(str(outs.final(plot_parameters(ident, paths["params"]))))
        for k, v in enumerate(ident.validation_data):
            files.append(str(outs.final(plot_validation(robot, v, ident, paths[f"validate{k}"]))))
    result = ident.to_dict()
    if args.out:
        from .._util.atomic import atomic_write
        from ..identification.export import write_identified
        from ..present.jsonable import dumps
        files += [str(outs.final(p)) for p in write_identified(robot, ident, paths)]
        if ident.test is not None:
            files.append(str(outs.final(plot_torques(robot, ident.test, ident, paths["out:torques.png"]))))
        for k, v in enumerate(ident.validation_data):
            files.append(str(outs.final(plot_validation(robot, v, ident, paths[f"out:validate{k}"]))))
        files.append(str(outs.final(paths["out:report.json"])))
        result["files"] = files
        atomic_write(paths["out:report.json"], dumps(result) + "\n")
    result["files"] = files
    from ..present.identification_text import identify_text
    return emit(args, result, lambda: identify_text(ident, files))


def _payload_run(args: argparse.Namespace, robot, known_pi, say) -> int:
    """``--payload-estimate LINK``: the payload from --data with MODEL and --actuators fixed."""
    from ..identification import read_csv
    from ..identification.payload import estimate_payload
    if not args.data:
        raise UserError("--payload-estimate needs --data (a log with the payload)")
    read = _read_options(args, robot)
    data = [read_csv(f, robot.n, **read).complete(cutoff=args.cutoff, rate=args.rate, max_gap=args.max_gap,
                                                  decimate=args.decimate) for f in args.data]
    from ..identification.data import stack
    res = estimate_payload(robot, stack(data), args.payload_estimate)
    say(f"payload on {res['link']}: {res['mass']:.4g} ± {res['std']['mass']:.2g} kg")
    out = {"model": robot.name, "data": [d.source for d in data], "payload": res, "files": []}
    from ..present.identification_text import payload_text as payload_report
    return emit(args, out, lambda: payload_report(res))


def _kt_run(args: argparse.Namespace, robot, pl, say) -> int:
    """``--kt-estimate LOADED``: drive gains from an unloaded (--data) and a loaded log."""
    from ..identification import read_csv
    from ..identification.payload import estimate_drive_gains
    if pl is None or not args.data or len(args.data) != 1:
        raise UserError("--kt-estimate needs a loaded and an unloaded file and the payload: --data "
                        "UNLOADED.csv --kt-estimate LOADED.csv --payload MASS@LINK")
    if args.kt is not None:
        raise UserError("--kt-estimate estimates the torque constants: drop --kt")
    terms, shape, _, _ = _friction_options(args, robot)
    read = _read_options(args, robot)
    read["torque_constant"] = 1.0
    logs = []
    for f in (args.data[0], args.kt_estimate):
        m = read_csv(f, robot.n, **read)
        if m.meta["torque_from"] != "i":
            raise UserError(f"--kt-estimate: {f} has no motor-current columns i1 … i{robot.n}")
        logs.append(m.complete(cutoff=args.cutoff, rate=args.rate, max_gap=args.max_gap, decimate=args.decimate))
    res = estimate_drive_gains(robot, logs[0], logs[1], pl.mass, pl.link, terms, shape)
    say("drive gains " + ", ".join(f"{k:.4g} ± {e:.2g}" for k, e in zip(res["kt"], res["std"])) + " N·m/A")
    out = {"model": robot.name, "data": [m.source for m in logs], "kt_estimate": res, "files": []}

    def text() -> str:
        return ("drive gains (joint torque per A of logged current, unloaded " + logs[0].source + ", loaded "
                + logs[1].source + f", payload {pl.mass:g} kg):\n"
                + table(["joint", "k_t N·m/A", "std"],
                        [[jn, f"{k:.5g}", f"{e:.2g}"] for jn, k, e in zip(robot.joint_names, res["kt"], res["std"])]))
    return emit(args, out, text)
