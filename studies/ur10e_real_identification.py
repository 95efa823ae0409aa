#!/usr/bin/env python
"""A Universal Robots UR10e identified from real current logs, validated on other motions,
next to its authors' published model.

Data: Mamedov & Mikhel, "Practical aspects of model-based collision detection", Frontiers in
Robotics and AI 7 (2020); repository ``shamilmamedov/dynamic_calibration``, folder
``dataset_ur10e/``: headerless CSV logs at about 125 Hz with jittered time stamps, columns t,
q1–6, q̇1–6, motor currents i1–6, then desired currents and torques (their
``utils/data_processing/parseURData.m``).  Drive gains 14.87, 13.26, 11.13, 10.62, 11.03,
11.47 N·m/A (their ``main.m``, from De Luca's paper).  The kinematics (and the CAD prior) are
their ``URe/urdf/ur10e.urdf`` (example-robot-data has no UR10e).  Their published model is
the numbers in their ``UR10E_parameters.txt`` (drive gains, rotor inertias, friction
Fv, Fc, F0 per joint, 60 link parameters in the report's order about each URDF link frame),
evaluated as their ``validate_dynamic_params.m`` does: ``Y(q, q̇, q̈)π + I_m q̈ + Fv q̇ + Fc
sign(q̇) + F0``, in current units with their own drive gains.  That repository has no licence:
nothing of it is shipped here; the study reads a local copy at run time (``--data``) and skips,
with a note, when it is absent.

What it does, with the toolkit's front door (:func:`linearity.identification.identify`, as
``linearity identify ur10e.urdf --data TRAIN --columns t,q1:6,dq1:6,i1:6,skip:12 --kt … --friction all
--consistent --validate …``):

1. train on one harmonic log (every filtered sample; measured q̇, q̈ its filtered derivative);
2. validate, every sample counted, on the other harmonic logs, the point-to-point log and the
   static-pose logs: NRMSE per joint next to the published model on the same samples;
3. estimate the 2.805 kg payload from a loaded harmonic log with the identified model fixed,
   and validate on the other loaded log with that payload.

Usage::

    python studies/ur10e_real_identification.py --data PATH/dataset_ur10e [--friction all] [--json]
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

from linearity._util.errors import UserError
from linearity.identification import identify, read_csv
from linearity.identification.friction import DEADBAND_RATE, parse_friction
from linearity.identification.regressor import FrictionShape, stacked_regressor
from linearity.identification.validation import metrics, predict

REPOSITORY = "shamilmamedov/dynamic_calibration"
KT = np.array([14.87, 13.26, 11.13, 10.62, 11.03, 11.47])
COLUMNS = "t,q1:6,dq1:6,i1:6,skip:12"
TRAIN = "identification_data/ur-20_02_19_14harm50sec.csv"
HARMONIC = ["identification_data/ur-20_02_19_15harm50sec.csv",
            "identification_data/ur-20_02_12-50sec_12harm.csv",
            "identification_data/ur-20_02_10-30sec_12harm.csv"]
PTP = ["validation_data/ur-20_01_17-ptp_10_points.csv"]
STATIC = [f"validation_data/ur-20_01_17-p{k}.csv" for k in range(1, 11)]
LOADED = "identification_data/ur-20_02_19_14harm50secLoad.csv"
LOADED_VALIDATION = "identification_data/ur-20_02_19_15harm50secLoad.csv"
#: Rows 2-10 of the loaded validation log hold corrupt numbers (up to 1e282): the study reads
#: that file from row :data:`LOADED_VALIDATION_FIRST_ROW` on (a temporary copy, not kept).
LOADED_VALIDATION_FIRST_ROW = 11
PAYLOAD_KG = 2.805
PAYLOAD_LINK = "wrist_3_link"
#: The issue's targets: (joints 1-3, wrists) NRMSE per group of validation logs.
TARGETS = {"harmonic": (0.10, 0.20), "point-to-point": (0.15, 0.30)}


def published_parameters(repo: Path) -> dict | None:
    """The numbers of ``UR10E_parameters.txt`` (``name = [ … ]`` lines), or None if absent."""
    p = repo / "UR10E_parameters.txt"
    if not p.is_file():
        return None
    out = {}
    for name, body in re.findall(r"(\w+)\s*=\s*\[([^\]]*)\]", p.read_text(encoding="utf-8", errors="replace")):
        out[name] = np.array([float(x) for x in body.split()])
    need = {"drvGains": 6, "pi_drvs": 6, "pi_frcn": 18, "pi_rgd": 60}
    if any(out.get(k, np.zeros(0)).size != n for k, n in need.items()):
        raise UserError(f"{p}: expected drvGains (6), pi_drvs (6), pi_frcn (18), pi_rgd (60)")
    return out


def published_torques(robot, m, par: dict) -> np.ndarray:
    """The published model's prediction on ``m`` (rates complete), in this study's torque units
    (their current prediction times :data:`KT`)."""
    W = stacked_regressor(robot, m.q, m.v, m.a)
    tau = (W @ par["pi_rgd"]).reshape(m.n_samples, robot.n) + par["pi_drvs"] * m.a
    fr = par["pi_frcn"].reshape(robot.n, 3)
    tau += fr[:, 0] * m.v + fr[:, 1] * np.sign(m.v) + fr[:, 2]
    return tau / par["drvGains"] * KT


def pipeline(robot, train, groups: dict, loaded=None, loaded_val=None, friction: str = "all",
             published=None, progress=None, payload_link: str = PAYLOAD_LINK) -> dict:
    """The study on Measurements: ``train`` (raw), ``groups`` ``{name: [raw validation logs]}``,
    a loaded log and a loaded validation log; ``published(m) → (M, N)`` the published model."""
    terms, smooth, deadband = parse_friction(friction)
    shape = FrictionShape(width=1e-2 if smooth else None, deadband=DEADBAND_RATE if deadband else None)
    logs = [v for vs in groups.values() for v in vs]
    ident = identify(robot, train, terms=terms, shape=shape, smooth=smooth, consistent=True, holdout=0.0,
                     validate=logs, progress=progress)
    rows, k = [], 0
    for g, vs in groups.items():
        for _ in vs:
            rep, vf = ident.validation[k], ident.validation_data[k]
            k += 1
            row = {"group": g, "file": rep["file"], "samples": rep["samples"], "samples_read": rep["samples_read"],
                   "grid": rep.get("grid"), "identified": rep["consistent"]["nrmse"],
                   "identified_ols": rep["ols"]["nrmse"], "cad": rep["reference"]["nrmse"],
                   "identified_no_deadband": rep["consistent"].get("no_deadband", rep["consistent"])["nrmse"],
                   "identified_rms": rep["consistent"]["rms"], "identified_r2": rep["consistent"]["r2"]}
            if published is not None:
                row["published"] = metrics(vf.tau, published(vf))["nrmse"]
            rows.append(row)
    res = {"terms": list(ident.terms), "friction_shape": ident.friction_shape, "n_train": ident.n_train,
           "train_read": train.meta.get("n_rows_read", train.n_samples), "validation": rows,
           "consistent_status": ident.consistent.status, "friction": ident.friction(),
           "friction_comparison": ident.friction_comparison}
    if loaded is not None:
        res["payload"] = payload_step(robot, ident, loaded, loaded_val, published, payload_link)
    res["targets"] = targets(rows)
    return res


def payload_step(robot, ident, loaded, loaded_val, published, link: str) -> dict:
    """The payload from ``loaded`` with the identified (consistent) model fixed, and the loaded
    validation log predicted with and without it."""
    from linearity.identification.payload import estimate_payload
    from linearity.model.payload import payload_vector, resolve_payload_link
    beta = ident.consistent.beta
    no_band = FrictionShape(width=ident.shape.width, stribeck=ident.shape.stribeck) if ident.shape else None
    lf = loaded.complete()
    base = predict(robot, lf, ident.bp, ident.terms, beta, no_band)
    est = estimate_payload(robot, lf, link, base=base, weights=1.0 / ident.estimate.sigma_joint,
                           rest_rate=DEADBAND_RATE)
    out = {"estimate": est, "target_kg": PAYLOAD_KG,
           "relative_error": (est["mass"] - PAYLOAD_KG) / PAYLOAD_KG}
    if loaded_val is not None:
        j, _ = resolve_payload_link(robot, link)
        known = np.zeros(10 * robot.n)
        phi = np.zeros(10)
        phi[:] = est["mass"] * payload_vector(est["com"])
        if est["inertia"] is not None:
            xx, xy, xz, yy, yz, zz = est["inertia"]
            phi[:6] += [xx, xy, xz, yy, yz, zz]
        known[10 * (j - 1):10 * j] = phi
        vf = loaded_val.complete()
        with_pl = predict(robot, vf, ident.bp, ident.terms, beta, ident.shape, known_pi=known)
        without = predict(robot, vf, ident.bp, ident.terms, beta, ident.shape)
        out["validation"] = {"file": vf.source, "with_payload": metrics(vf.tau, with_pl)["nrmse"],
                             "without_payload": metrics(vf.tau, without)["nrmse"]}
        if published is not None:
            out["validation"]["published_no_payload"] = metrics(vf.tau, published(vf))["nrmse"]
    return out


def kt_step(robot, d: Path, res: dict, par: dict | None) -> dict:
    """Drive gains from the unloaded training log and its loaded twin with the 2.805 kg payload
    (:func:`linearity.identification.payload.estimate_drive_gains`), next to the two published
    sets."""
    from linearity.identification.payload import estimate_drive_gains
    shape = FrictionShape(width=res["friction_shape"]["smooth_width"],
                          stribeck=res["friction_shape"]["stribeck_velocity"])
    logs = [read_csv(d / f, robot.n, torque_constant=1.0, columns=COLUMNS).complete() for f in (TRAIN, LOADED)]
    k = estimate_drive_gains(robot, logs[0], logs[1], PAYLOAD_KG, PAYLOAD_LINK, tuple(res["terms"]), shape)
    k["de_luca"] = KT.tolist()
    k["published_file"] = None if par is None else par["drvGains"].tolist()
    return k


def targets(rows: list) -> dict:
    """Worst NRMSE per group (joints 1-3, wrists) against :data:`TARGETS`, and whether the
    identified model beats the published one on every joint of every log."""
    out = {}
    for g, (t13, tw) in TARGETS.items():
        rs = [r for r in rows if r["group"] == g]
        if not rs:
            continue
        worst = np.max([r["identified"] for r in rs], axis=0)
        out[g] = {"worst_j1_3": float(worst[:3].max()), "worst_wrists": float(worst[3:].max()),
                  "target_j1_3": t13, "target_wrists": tw,
                  "met": bool(worst[:3].max() <= t13 and worst[3:].max() <= tw)}
    pub = [r for r in rows if "published" in r]
    if pub:
        out["beats_published_everywhere"] = bool(all(np.all(np.array(r["identified"]) < r["published"]) for r in pub))
    return out


def run(data_dir, friction: str = "all", progress=None) -> dict:
    """The study on the local copy ``data_dir`` (``…/dataset_ur10e``)."""
    from linearity.model.robot import load_robot
    d = Path(data_dir)
    repo = d.parent
    urdf = repo / "URe" / "urdf" / "ur10e.urdf"
    if not urdf.is_file():
        raise UserError(f"{urdf} not found: the study takes its UR10e kinematics from the same repository "
                        f"({REPOSITORY}); give --data inside a full copy")
    robot = load_robot(str(urdf))
    par = published_parameters(repo)

    def read(rel: str, first_row: int = 1):
        if first_row == 1:
            return read_csv(d / rel, robot.n, torque_constant=KT, columns=COLUMNS)
        import tempfile
        with tempfile.TemporaryDirectory() as tmp:
            lines = (d / rel).read_text(encoding="utf-8").splitlines()[first_row - 1:]
            f = Path(tmp) / Path(rel).name
            f.write_text("\n".join(lines) + "\n", encoding="utf-8")
            m = read_csv(f, robot.n, torque_constant=KT, columns=COLUMNS)
        m.source = f"{d / rel} (from row {first_row})"
        return m

    groups = {"harmonic": [read(f) for f in HARMONIC], "point-to-point": [read(f) for f in PTP],
              "static": [read(f) for f in STATIC if (d / f).is_file()]}
    pub = None if par is None else (lambda m: published_torques(robot, m, par))
    res = pipeline(robot, read(TRAIN), groups, read(LOADED),
                   read(LOADED_VALIDATION, LOADED_VALIDATION_FIRST_ROW), friction, pub, progress)
    res["drive_gains"] = kt_step(robot, d, res, par)
    res.update(model=str(urdf), train=str(d / TRAIN), published_source=None if par is None else
               str(repo / "UR10E_parameters.txt"))
    return res


def report(res: dict) -> str:
    from linearity.cli._common import table

    def pc(x) -> str:
        return f"{100 * x:.1f}"

    rows = []
    for r in res["validation"]:
        name = Path(r["file"]).name
        rows.append([r["group"], name, f"{r['samples']}/{r['samples_read']}", "identified"]
                    + [pc(x) for x in r["identified"]])
        if r["identified_no_deadband"] != r["identified"]:
            rows.append(["", "", "", "  no deadband"] + [pc(x) for x in r["identified_no_deadband"]])
        if "published" in r:
            rows.append(["", "", "", "published"] + [pc(x) for x in r["published"]])
        rows.append(["", "", "", "CAD (URDF)"] + [pc(x) for x in r["cad"]])
    fs = res["friction_shape"] or {}
    lines = [f"UR10e trained on {Path(res['train']).name if 'train' in res else 'the training log'}: "
             f"{res['n_train']} samples used of {res['train_read']} read; friction {'+'.join(res['terms'])}"
             + (f", tanh width {fs['smooth_width']:.3g} rad/s" if fs.get("smooth_width") else "")
             + (f", Stribeck velocity {fs['stribeck_velocity']:.3g} rad/s" if "stribeck" in res["terms"] else "")
             + f"; consistent LS {res['consistent_status']}", "",
             "NRMSE % per joint (RMS error / RMS measured torque), every sample counted (samples: "
             "used / rows read; the logs are resampled onto a uniform 100 Hz grid, then the filter's "
             "transients trimmed); 'identified' with the deadband rule at rest (a stiction band), "
             "'no deadband' the point prediction:",
             table(["logs", "file", "samples", "model", "j1", "j2", "j3", "j4", "j5", "j6"], rows)]
    for g, t in res["targets"].items():
        if isinstance(t, dict):
            lines.append(f"{g}: worst j1-3 {pc(t['worst_j1_3'])} % (target {pc(t['target_j1_3'])}), wrists "
                         f"{pc(t['worst_wrists'])} % (target {pc(t['target_wrists'])}): "
                         + ("met" if t["met"] else "NOT met"))
    if "beats_published_everywhere" in res["targets"]:
        lines.append("identified beats the published model on every joint of every log: "
                     + ("yes" if res["targets"]["beats_published_everywhere"] else "NO"))
    p = res.get("payload")
    if p:
        e = p["estimate"]
        lines.append(f"payload from {Path(LOADED).name}: {e['mass']:.4g} ± {e['std']['mass']:.2g} kg "
                     f"(target {PAYLOAD_KG} kg, {100 * p['relative_error']:+.1f} %), CoM "
                     + ", ".join(f"{c:.3g}" for c in e["com"]) + " m")
        k = res.get("drive_gains")
        if k:
            lines.append("drive gains from the unloaded and loaded 14harm logs and the 2.805 kg payload (N·m/A): "
                         + ", ".join(f"{x:.3g} ± {e:.2g}" for x, e in zip(k["kt"], k["std"]))
                         + "; De Luca's " + ", ".join(f"{x:.4g}" for x in k["de_luca"])
                         + ("; the authors' file " + ", ".join(f"{x:.4g}" for x in k["published_file"])
                            if k.get("published_file") else ""))
        v = p.get("validation")
        if v:
            lines.append(f"loaded validation {Path(v['file']).name}: NRMSE % with payload "
                         + ", ".join(pc(x) for x in v["with_payload"]) + "; without "
                         + ", ".join(pc(x) for x in v["without_payload"]))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", metavar="DIR", help=f"the dataset_ur10e folder of a local copy of {REPOSITORY}")
    ap.add_argument("--friction", default="all", help="--friction terms (default all)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if not args.data or not (Path(args.data) / TRAIN).is_file():
        print(f"ur10e_real_identification: skipped: no {TRAIN} under {args.data or '(no --data)'}; "
              f"get the repository {REPOSITORY} and give --data PATH/dataset_ur10e")
        return 0
    try:
        res = run(args.data, args.friction, progress=lambda s: print(s, file=sys.stderr, flush=True))
    except UserError as e:
        print(f"ur10e_real_identification: error: {e}", file=sys.stderr)
        return 2
    if args.json:
        from linearity.cli._common import jsonable
        print(json.dumps(jsonable(res)))
    else:
        print(report(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
