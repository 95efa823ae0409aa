"""The identification's text: the parameter table, the held-out and validation metrics, the
friction found, the payload and drive-gain estimates (what ``linearity identify`` prints)."""
from __future__ import annotations

import numpy as np

from .tables import table


def payload_text(res: dict) -> str:
    """The report of ``--payload-estimate``."""
    sd = res["std"]
    lines = [f"payload on {res['link']} from {res['samples']} samples (MODEL and --actuators fixed):",
             f"  mass {res['mass']:.5g} ± {sd['mass']:.2g} kg",
             "  centre of mass " + ", ".join(f"{c:.4g} ± {e:.2g}" for c, e in zip(res["com"], sd["com"]))
             + f" m (in {res['link']}'s frame)"]
    if res["inertia"] is not None:
        lines.append("  inertia about the CoM (xx, xy, xz, yy, yz, zz) "
                     + ", ".join(f"{c:.4g} ± {e:.2g}" for c, e in zip(res["inertia"], sd["inertia"])) + " kg·m²")
    elif res.get("inertia_note"):
        lines.append(f"  {res['inertia_note']}")
    else:
        lines.append(f"  inertia not excited (condition number {res['condition_number_inertia']:.3g} "
                     "with it): taken as a point mass")
    lines.append(f"  condition number (mass, first moments, column-scaled): {res['condition_number']:.3g}")
    return "\n".join(lines)


def identify_text(ident, files=()) -> str:
    """The whole report of an identification (``files``: the paths written)."""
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
    if ident.holdout is not None:
        lines += ["", f"held out: the last {ident.n_test} samples"]
        lines.append(metrics_table(ident.holdout, ident.joint_names, ref_label))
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
    fr = ident.friction()
    if fr:
        def num(v: float | None) -> str:
            return "-" if v is None else f"{v:.5g}"

        rows = []
        for r in fr:
            row = [r["joint"]]
            for key in ("Fv", "Fc", "Fst", "offset", "armature"):
                if r[key] is not None:
                    row.append(f"{r[key]:.5g} ± {r[key + '_std']:.2g}")
                elif r.get(key + "_grouped_in"):
                    row.append(f"in {r[key + '_grouped_in']}")
                else:
                    row.append("-")
            row.append(", ".join(f"{k} {num(v)}" for k, v in r["reference"].items()) or "-")
            rows.append(row)
        lines += ["", "friction and armature per joint (estimate ± std; 'in X': grouped into base "
                  "parameter X; Fst the Stribeck excess; units N·m·s/rad, N·m, N·m, N·m, kg·m²):",
                  table(["joint", "Fv", "Fc", "Fst", "offset", "armature", ref_label], rows)]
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
        if e.get("n_rows_read") is not None:
            d = e.get("derivatives") or {}
            out.append(f"{e['source']}: {e['n_samples']} samples used of {e['n_rows_read']} rows read"
                       + (f" ({r['n_out']} on the uniform grid)" if r else "")
                       + (f"; filter trim {d['trim']} per end" if d else "")
                       + (f", every {d['decimate']}th kept" if d.get("decimate", 1) > 1 else ""))
        if e.get("dropped_nan_rows"):
            out.append(f"dropped {e['dropped_nan_rows']} rows with missing values from {e['source']}")
    out += validation_lines(ident)
    return out


def metrics_table(v: dict, joints, ref_label: str) -> str:
    """Per joint and estimate: RMS error (N·m), NRMSE (%), R², largest error (N·m)."""
    rows = []
    for label, name in (("ols", "LS"), ("consistent", "consistent"), ("reference", ref_label)):
        if label not in v:
            continue
        m = v[label]
        for k, jn in enumerate(joints):
            rows.append([name if k == 0 else "", jn, f"{m['rms'][k]:.4g}", f"{100 * m['nrmse'][k]:.3g}",
                         f"{m['r2'][k]:.3f}", f"{m['max_abs'][k]:.4g}"])
    return table(["estimate", "joint", "RMS N·m", "NRMSE %", "R²", "max |err| N·m"], rows)


def validation_lines(ident) -> list[str]:
    """A table per --validate file, the friction shape and the friction models compared."""
    ref = "true" if ident.reference_is_truth else "model"
    out = []
    for v in ident.validation or []:
        grid = f", resampled onto a uniform grid of {v['grid']}" if v.get("grid") else ""
        out += ["", f"validation on {v['file']}: {v['samples']} samples used of {v['samples_read']} rows read"
                f"{grid} (every filtered sample; the filter's start-up transients trimmed at both ends)",
                metrics_table(v, ident.joint_names, ref)]
    fs = ident.friction_shape
    if fs:
        bits = []
        if fs.get("smooth_width") is not None:
            bits.append(f"smooth Coulomb width v_s {fs['smooth_width']:.4g} rad/s"
                        + (" (1-D search on the data)" if "smooth_width" in fs["searched"] else " (given)"))
        if "stribeck" in ident.terms:
            bits.append(f"Stribeck velocity {fs['stribeck_velocity']:.4g} rad/s (1-D search)")
        if fs.get("deadband_rate") is not None:
            bits.append(f"deadband below {fs['deadband_rate']:.3g} rad/s")
        if bits:
            out += ["", "friction shape: " + "; ".join(bits)]
    comp = ident.friction_comparison
    if comp:
        names = [f["file"] for f in comp[0]["files"]]
        rows = []
        for c in comp:
            for i, f in enumerate(c["files"]):
                rows.append([c["model"] if i == 0 else "", names[i]] + [f"{100 * x:.3g}" for x in f["nrmse"]])
        out += ["", "friction models compared (least squares on the same training data), NRMSE % per joint:",
                table(["friction", "file"] + list(ident.joint_names), rows)]
    if ident.payload:
        d = ident.payload["declared"]
        out.append(f"declared payload {d['mass']:g} kg on {ident.payload['link_name']} at "
                   + ", ".join(f"{x:g}" for x in d["point"]) + " m: its torques subtracted as known")
    return out
