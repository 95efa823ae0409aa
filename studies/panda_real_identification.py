#!/usr/bin/env python
"""The Franka Emika Panda identified from a real robot log, next to its authors' published model.

Data: Gaz, Cognetti, Oliva, Robuffo Giordano & De Luca, "Dynamic Identification of the Franka
Emika Panda Robot With Retrieval of Feasible Parameters Using Penalty-Based Optimization",
IEEE RA-L 2019, whose repository ``marcocognetti/FrankaEmikaPandaDynModel`` (GPL-3.0) holds
the logged exciting trajectory (``matlab/data/Exciting_Traj/Trajectory_1/rbt_log``: time,
positions and measured joint torques, one value a line, 7 per sample; 20,544 samples over
21 s, time steps 0.7–8.8 ms) and their identified model as generated MATLAB functions
(``matlab/dyn_model_panda/get_{MassMatrix,CoriolisVector,GravityVector,FrictionTorque}.m``).
Nothing of it is shipped here: the study reads a local copy at run time (``--data-dir``) and
skips, with a note on how to get one, when it is absent.

What it does, with the toolkit's own front door (:func:`linearity.identification.identify`, as
``linearity identify panda --data LOG --friction viscous,coulomb,offset --consistent``):

1. the log as recorded: irregular time stamps resampled onto a uniform 1 kHz grid, rates from
   the positions by zero-phase filtering (default 5 Hz cut-off), τ and the Coulomb column
   filtered alike;
2. example-robot-data's Panda kinematics (fingers locked); its 43 base inertial parameters plus
   viscous, Coulomb and offset friction per joint (64), ordinary and physically consistent
   least squares on the first 60 %;
3. the held-out last 40 %: per-joint torque mean square error of both estimates and of the
   published model, evaluated on the same samples (``M(q) q̈ + c(q, q̇) + g(q) + τ_f(q̇)``) by
   :mod:`_matlab_expr`, a small reader of those generated expressions;
4. the published link masses beside the identified ones (only combinations of the inertial
   parameters are identifiable from joint torques; the rest comes from the prior);
5. a figure of measured against predicted held-out torques per joint;
6. the Linearity Index of the identified robot next to example-robot-data's Panda: LE depends
   on H, C, G only, hence on the base parameters only, so the consistent estimate's π (the
   unidentifiable part from the prior) gives it exactly; the identified robot is also written
   as a URDF for ``linearity index``.

Usage::

    python studies/panda_real_identification.py --data-dir DIR [--holdout 0.4] [--cutoff HZ]
        [--out DIR] [--write-log FILE.npz] [--no-plot] [--json]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from linearity.cli._common import jsonable, table  # noqa: E402
from linearity._util.errors import UserError  # noqa: E402
from linearity.identification import Measurements, identify  # noqa: E402
from linearity.identification.regressor import build_regression  # noqa: E402
from linearity.identification.solve import predict  # noqa: E402
from linearity.model.robot import load_robot  # noqa: E402

REPOSITORY = "marcocognetti/FrankaEmikaPandaDynModel"
HOW_TO_GET = f"git clone https://github.com/{REPOSITORY} DIR"
LOG = "matlab/data/Exciting_Traj/Trajectory_1/rbt_log/exciting_traj_{}.txt"
MODEL = "matlab/dyn_model_panda/get_{}.m"
#: Link masses of the published model (kg), joint 1 … 7 (the paper's feasible parameters).
PUBLISHED_MASSES = [4.9707, 0.6469, 3.2286, 3.5879, 1.2259, 1.6666, 0.7355]
TERMS = ("viscous", "coulomb", "offset")
N = 7


def missing_files(data_dir) -> list[str]:
    """The files of the repository the study needs that are not under ``data_dir``."""
    d = Path(data_dir)
    need = [LOG.format(k) for k in ("time", "positions", "torques")]
    need += [MODEL.format(k) for k in ("MassMatrix", "CoriolisVector", "GravityVector", "FrictionTorque")]
    return [p for p in need if not (d / p).is_file()]


def read_log(data_dir) -> Measurements:
    """The logged experiment: t (s), q (rad) and measured τ (N·m), time stamps as recorded."""
    d = Path(data_dir)
    t = np.loadtxt(d / LOG.format("time"))
    q = np.loadtxt(d / LOG.format("positions"))
    tau = np.loadtxt(d / LOG.format("torques"))
    if q.size != N * t.size or tau.size != N * t.size:
        raise UserError(f"{d / LOG.format('*')}: expected {N} positions and torques per time stamp")
    return Measurements(t, q.reshape(-1, N), tau.reshape(-1, N), source=str(d / LOG.format("*")))


def write_log(m: Measurements, path) -> Path:
    """The log as a NumPy ``.npz`` with the columns ``identify --data`` reads (t, q, tau)."""
    path = Path(path)
    np.savez(path, t=m.t, q=m.q, tau=m.tau)
    return path


def published_torques(data_dir, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The authors' model ``M(q) q̈ + c(q, q̇) + g(q) + τ_f(q̇)`` (S, 7) N·m at S samples, read
    from their MATLAB files.  Their friction (the paper's eq.): per joint
    ``τ_f = φ1/(1 + exp(−φ2 (q̇ + φ3))) − φ1/(1 + exp(−φ2 φ3))`` with φ1, φ3, φ2 the rows 1, 3, 4
    of the matrix ``fp`` in ``get_FrictionTorque.m`` (row 2 is unused there)."""
    from _matlab_expr import evaluate
    d = Path(data_dir)
    qs, vs, as_ = (np.asarray(x, float).T for x in (q, v, a))
    M = evaluate(d / MODEL.format("MassMatrix"), "MassMatrix", {"q": qs})
    c = evaluate(d / MODEL.format("CoriolisVector"), "cqdq", {"q": qs, "dq": vs})
    g = evaluate(d / MODEL.format("GravityVector"), "g_li_hat", {"q": qs})
    fp = evaluate(d / MODEL.format("FrictionTorque"), "fp", {})
    if M.shape[:2] != (N, N) or c.shape[:2] != (N, 1) or g.shape[:2] != (N, 1) or fp.shape[:2] != (4, N):
        raise UserError(f"{d / MODEL.format('*')}: unexpected shapes {M.shape}, {c.shape}, {g.shape}, "
                        f"{fp.shape}")
    phi1, phi3, phi2 = fp[0].reshape(N, 1), fp[2].reshape(N, 1), fp[3].reshape(N, 1)
    tau_f = phi1 / (1 + np.exp(-phi2 * (vs + phi3))) - phi1 / (1 + np.exp(-phi2 * phi3))
    tau = np.einsum("ijs,js->is", M, as_) + c[:, 0] + g[:, 0] + tau_f
    return tau.T


def linearity_indices(robot, pi: np.ndarray) -> dict:
    """LE of ``robot`` (example-robot-data's Panda) and of the same kinematics with the
    identified ``pi`` (70, report order), default region (the joint limits) and weights."""
    from linearity.index.le import LinearityIndex
    li = LinearityIndex(robot)
    le_model, le_ident = li.value(robot.pi), li.value(pi)
    return {"LE_example_robot_data": le_model, "LE_identified": le_ident,
            "ratio_identified_to_model": le_ident / le_model}


def run(data_dir, holdout: float = 0.4, cutoff: float | None = None, out=None, plot: bool = True,
        progress=None) -> dict:
    """The study (module docstring); files go to ``out`` (figure, identified URDF)."""
    robot = load_robot("panda")
    m = read_log(data_dir)
    if progress:
        progress(f"log: {m.n_samples} samples over {m.t[-1] - m.t[0]:.4g} s, steps "
                 f"{1e3 * np.diff(m.t).min():.3g} … {1e3 * np.diff(m.t).max():.3g} ms")
    ident = identify(robot, m, holdout=holdout, consistent=True, terms=TERMS, cutoff=cutoff,
                     progress=progress)
    T = ident.test
    reg = build_regression(robot, T.q, T.v, T.a, T.tau, ident.bp, terms=ident.terms, check=False,
                           keep_all=True, sign_v=T.sign_v)
    pred = {"plain": predict(reg, ident.estimate.beta), "consistent": predict(reg, ident.consistent.beta),
            "published": published_torques(data_dir, T.q, T.v, T.a)}
    mse = {k: np.mean((T.tau - p) ** 2, axis=0) for k, p in pred.items()}
    cons = ident.consistent
    res = {"n_samples_log": m.n_samples, "data": ident.data_meta, "n_base_parameters": ident.bp.rank,
           "n_inertial_base_parameters": ident.bp.rank - N * len(TERMS),
           "n_train": ident.n_train, "n_test": ident.n_test, "holdout": holdout,
           "condition_number": ident.estimate.cond, "consistent_status": cons.status,
           "heldout_mse": {k: v.tolist() for k, v in mse.items()},
           "consistent_no_worse_than_published": bool(np.all(mse["consistent"] <= mse["published"])),
           "masses_published": PUBLISHED_MASSES,
           "masses_consistent": [lk["mass"] for lk in cons.links],
           "masses_model_prior": robot.pi[9::10].tolist(),
           "friction": ident.friction(),
           "index": linearity_indices(robot, cons.pi[:10 * N]), "files": []}
    if out is not None:
        outd = Path(out)
        outd.mkdir(parents=True, exist_ok=True)
        urdf = write_identified_urdf(robot, cons.pi[:10 * N], outd / "panda_identified.urdf")
        res["files"].append(str(urdf))
        res["index"]["command"] = (f"linearity index {urdf} --lock panda_finger_joint1,panda_finger_joint2"
                                   "  # and: linearity index panda")
        if plot:
            res["files"].append(str(plot_torques(T, pred, outd / "heldout_torques.png")))
    return res


def write_identified_urdf(robot, pi: np.ndarray, path) -> Path:
    """``robot``'s URDF with each moving body carrying the identified ``pi`` (70, report order)
    on its joint's child link, and the links merged into it (the hand and fingers on link 7,
    the base) massless: the identified link 7 is whatever the experiment carried."""
    import logging
    import tempfile
    import warnings
    import xml.etree.ElementTree as ET

    from linearity.design.urdf_out import write_urdf
    path = Path(path)
    root = ET.fromstring(Path(robot.source).read_text(encoding="utf-8"))
    for link in root.iter("link"):
        ine = link.find("inertial")
        if link.get("name") not in robot.link_names and ine is not None:
            link.remove(ine)
    with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
        bare = Path(tmp) / "bare.urdf"
        bare.write_text(ET.tostring(root, encoding="unicode"), encoding="utf-8")
        quiet = logging.getLogger("yourdfpy")   # meshes are not needed (nor resolvable) here
        level = quiet.level
        quiet.setLevel(logging.ERROR)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the bare links are consistent; only noise here
                base = load_robot(str(bare), lock=robot.locked)
                return write_urdf(base, pi, path, name="panda_identified")
        finally:
            quiet.setLevel(level)


def plot_torques(T: Measurements, pred: dict, path) -> Path:
    """Measured against predicted held-out torques, one panel per joint."""
    from linearity.present.figures import pyplot, save_figure
    plt = pyplot()
    fig, axes = plt.subplots(4, 2, figsize=(11, 10), sharex=True)
    for k, ax in enumerate(axes.flat[:N]):
        ax.plot(T.t, T.tau[:, k], "k", lw=1.6, label="measured (filtered)")
        ax.plot(T.t, pred["consistent"][:, k], "tab:blue", lw=1, label="identified, consistent")
        ax.plot(T.t, pred["published"][:, k], "tab:orange", lw=1, ls="--", label="published model")
        ax.set_ylabel(f"τ{k + 1} (N·m)")
    axes.flat[N].axis("off")
    axes.flat[0].legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    fig.suptitle("Panda, held-out torques of the logged experiment")
    return save_figure(fig, path)


def report(res: dict) -> str:
    mse = res["heldout_mse"]
    rows = [[f"joint {k + 1}", mse["plain"][k], mse["consistent"][k], mse["published"][k],
             mse["consistent"][k] / mse["published"][k]] for k in range(N)]
    mrows = [[f"link {k + 1}", res["masses_published"][k], res["masses_consistent"][k],
              res["masses_model_prior"][k]] for k in range(N)]
    ix = res["index"]
    rs = (res["data"].get("resampled") or {"experiments": [{}]})["experiments"][0]
    lines = [f"Panda log: {res['n_samples_log']} samples, resampled onto a uniform "
             f"{rs.get('rate_hz', float('nan')):.6g} Hz grid ({rs.get('n_out', '-')} samples); "
             f"{res['n_base_parameters']} base parameters "
             f"({res['n_inertial_base_parameters']} inertial + friction), {res['n_train']} samples for "
             f"estimation, {res['n_test']} held out (last {100 * res['holdout']:.0f} %); condition "
             f"number {res['condition_number']:.4g}; consistent LS: {res['consistent_status']}", "",
             "held-out torque mean square error (N²·m²):",
             table(["joint", "plain", "consistent", "published", "consistent/published"], rows,
                   floatfmt="{:.4g}"),
             "consistent estimate no worse than the published model on every joint: "
             + ("yes" if res["consistent_no_worse_than_published"] else "NO"), "",
             "link masses (kg; from joint torques only combinations are identifiable, the rest "
             "comes from the prior):",
             table(["link", "published", "identified (consistent)", "prior (example-robot-data)"], mrows,
                   floatfmt="{:.4g}"), "",
             f"Linearity Index LE: identified {ix['LE_identified']:.6g}, example-robot-data's Panda "
             f"{ix['LE_example_robot_data']:.6g} (ratio {ix['ratio_identified_to_model']:.4g})"]
    if "command" in ix:
        lines.append(f"  the same with the CLI: {ix['command']}")
    lines += [f"wrote {f}" for f in res["files"]]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data-dir", metavar="DIR", help=f"local copy of {REPOSITORY}")
    ap.add_argument("--holdout", type=float, default=0.4, help="held-out fraction (default 0.4)")
    ap.add_argument("--cutoff", type=float, metavar="HZ", help="low-pass cut-off (default 5 Hz)")
    ap.add_argument("--out", default="out/studies/panda_real_identification",
                    help="folder for the figure and the identified URDF")
    ap.add_argument("--write-log", metavar="FILE.npz",
                    help="also write the log in the columns of identify --data (t, q, tau)")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    gone = ["the folder"] if not args.data_dir or not Path(args.data_dir).is_dir() else missing_files(args.data_dir)
    if gone:
        print(f"panda_real_identification: skipped: no local copy of {REPOSITORY} at "
              f"{args.data_dir or '(no --data-dir)'} ({gone[0]} missing); get it with: {HOW_TO_GET}")
        return 0
    say = (lambda s: None) if args.json else (lambda s: print(f"[panda-real] {s}", file=sys.stderr, flush=True))
    if args.write_log:
        say(f"wrote {write_log(read_log(args.data_dir), args.write_log)}")
    res = run(args.data_dir, holdout=args.holdout, cutoff=args.cutoff, out=args.out,
              plot=not args.no_plot, progress=say)
    if args.json:
        json.dump(jsonable(res), sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(report(res))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except UserError as e:
        print(f"panda_real_identification: error: {e}", file=sys.stderr)
        sys.exit(2)
