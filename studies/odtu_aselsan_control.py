#!/usr/bin/env python
"""ODTÜ-ASELSAN under independent-joint PD control: the report's chapter-3 study, rebuilt.

1. The report's run (ch. 3, Fig. 3.4): steps of 30°, 45°, 60° on joints 1–3 from home,
   Kp = 10, 10, 10 N·m/rad, Kv = 1, 1, 1 N·m·s/rad, 5 s, output every 0.1 s (``OUT.DYN``).
2. The m3 sweep (Fig. 3.5): link 3's mass 0 → 10 kg in 0.5 kg steps (inertia moved with the
   mass, rule ``--rule``), PI and LE for each, and whether PI falls as LE falls (Spearman).
3. Designs: the original, the fully linear design of report eq. 2.50 (built here), and any
   URDFs given with ``--designs`` (e.g. the attachment-optimised design from
   ``linearity optimize``); PI under the report's PD and under computed torque with a
   deliberately wrong model (``--model-error``), and under the same law with the best
   constant-coefficient model ``τ = H̄ q̈_cmd + Ḡ`` (exact exactly when LE = 0).

LE is the exact Linearity Index over the shipped model's joint limits, which are the
report's LE region (θ1 ∈ [0, 2π], θ2 ∈ [−π/2, π/4], θ3 ∈ [−5π/4, π/4]).

Usage::

    python studies/odtu_aselsan_control.py [--out out/studies/odtu_aselsan_control] [--json]
        [--designs DIR_OR_URDF …] [--rule scale|com-inertia] [--model-error 0.2]
"""
from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np

from linearity import PD, ComputedTorque, LinearModelControl, load_robot, simulate, sweep_parameter
from linearity._util.errors import UserError
from linearity._util.atomic import atomic_write
from linearity._util.progress import is_tty
from linearity.model import params as P
from linearity.model.robot import parse_list
from linearity.present import jsonable, table
from linearity.simulation.output import write_csv
from linearity.present.simulation_plots import plot_pi_le, plot_response

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _fully_linear import fully_linear_design  # noqa: E402
from linearity.simulation.sweep import load_design_robot, parse_values, sweep_designs
from linearity.testing import reference as ref

STEPS_DEG = ref.STEP_DEG                       # the report's experiment (ch. 3)
KP, KV = ref.STEP_KP, ref.STEP_KV
T_FINAL, DT = ref.STEP_T_FINAL, ref.STEP_DT


DEFAULT_ATTACHMENT = Path(__file__).resolve().parent / "designs" / "odtu_aselsan_attachment.toml"


def attachment_design(spec_path: Path):
    """The attachment-optimised design: minimise LE over the report's rail-and-slider
    attachment (docs/method.md §8) with :func:`linearity.design.optimize`. Returns
    ``(robot, facts)``."""
    from linearity import optimize
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = optimize(spec_path)
    facts = {"spec": str(spec_path), "status": res.status, "le_before": res.le_before,
             "le_after": res.le_after, "bodies": res.bodies()}
    return res.robot_after, facts


def design_paths(items) -> list[Path]:
    out: list[Path] = []
    for it in items or []:
        p = Path(it)
        if p.is_dir():
            out += sorted(list(p.glob("*.urdf")) + list(p.glob("*.json")))
        elif p.is_file():
            out.append(p)
        else:
            raise UserError(f"--designs: {it} is neither a URDF file nor a folder")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out/studies/odtu_aselsan_control", help="folder for figures and tables")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    ap.add_argument("--designs", nargs="*", metavar="DIR_OR_FILE",
                    help="more designs to simulate: URDFs, JSON π vectors or optimize reports, or "
                         "folders of them")
    ap.add_argument("--attachment", default=str(DEFAULT_ATTACHMENT), metavar="TOML",
                    help="design spec of the attachment to optimise (default studies/designs/"
                         "odtu_aselsan_attachment.toml); 'none' to skip")
    ap.add_argument("--rule", default="scale", choices=("scale", "com-inertia"),
                    help="how link 3's inertia moves with its mass in the sweep (default scale)")
    ap.add_argument("--values", default="0:10:0.5", help="m3 values, kg (default 0:10:0.5)")
    ap.add_argument("--model-error", default="0.2",
                    help="computed-torque model error: one fraction or one per link (default 0.2)")
    ap.add_argument("--ct-kp", type=float, default=100.0, help="computed-torque Kp, 1/s² (default 100)")
    ap.add_argument("--ct-kv", type=float, default=20.0, help="computed-torque Kv, 1/s (default 20)")
    args = ap.parse_args(argv)
    try:
        return run(args)
    except UserError as e:
        print(f"odtu_aselsan_control: error: {e}", file=sys.stderr)
        return 2


def run(args) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    say = (lambda *a: None) if args.json else print
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = load_robot("odtu_aselsan")
    notes = sorted({str(w.message) for w in caught})
    steps = np.radians(STEPS_DEG)
    pd = lambda r: PD(KP, KV, r.n)
    model_error = parse_list(args.model_error, "--model-error")
    if model_error.size == 1:
        model_error = float(model_error[0])
    ct = lambda r: ComputedTorque(r, [args.ct_kp] * 3, [args.ct_kv] * 3, model_error=model_error)
    lin = lambda r: LinearModelControl(r, [args.ct_kp] * 3, [args.ct_kv] * 3)
    from linearity import LinearityIndex
    index = LinearityIndex(robot)

    # ---------------------------------------------------------------- 1. the report's run
    base = simulate(robot, pd(robot), steps, t_final=T_FINAL, dt=DT)
    write_csv(base, out / "out_dyn.csv")
    plot_response(base, out / "fig3_4_response.png",
                  title="ODTÜ-ASELSAN, PD Kp=10, Kv=1: steps 30°, 45°, 60° (Fig. 3.4)")
    say(f"ODTÜ-ASELSAN, report set-up: PD Kp = {KP}, Kv = {KV}, steps {STEPS_DEG} deg, {T_FINAL} s")
    say(f"  LE = {index.value(robot.pi):.6g}   PI = {base.PI:.6g} rad²·s   "
        f"final errors (deg) = {np.round(np.degrees(base.final_error), 3).tolist()}")
    for v in base.limit_violations:
        say(f"  joint {v['joint']} past its {v['side']} limit {np.degrees(v['limit']):.4g}° from "
            f"t = {v['time']:.3f} s (worst {np.degrees(v['value']):.4g}°)")

    # ---------------------------------------------------------------- 2. the m3 sweep
    values = parse_values(args.values)
    prog = None if args.json or not is_tty(sys.stderr) else (lambda i, n, lab: (sys.stderr.write(
        f"\r  sweep {i}/{n} {lab:<12}" + ("\n" if i >= n else "")), sys.stderr.flush()))
    sw = sweep_parameter(robot, "M3", values, pd, steps, le_fn=lambda r: index.value(r.pi),
                         rule=args.rule, progress=prog, t_final=T_FINAL, dt=DT)
    rows = [[r["value"], r["LE"] if r["LE"] is not None else "-", r["PI"] if r["PI"] is not None else "-",
             r["limit_violations"], "not simulable (massless link)" if r["PI"] is None else ""]
            for r in sw.rows]
    say(f"\nm3 sweep (rule '{args.rule}'):")
    say(table(["m3 (kg)", "LE", "PI (rad²·s)", "limit viol.", "note"], rows))
    c = sw.correlation
    falls = c["rho"] is not None and c["rho"] > 0
    say(f"Spearman rank correlation (LE, PI) = {c['rho']:.4f} (p = {c['p_value']:.3g}, n = {c['n']}): "
        + ("PI falls as LE falls, as the report found (Fig. 3.5)" if falls else
           "PI does NOT fall as LE falls"))
    plot_pi_le(sw.le, sw.pi, out / "fig3_5_pi_le.png",
               labels=[f"{v:g}" for v in values], title="PI against LE, m3 = 0…10 kg (Fig. 3.5)")
    atomic_write(out / "m3_sweep.csv", "m3_kg,LE,PI\n" + "".join(
        f"{r['value']:.6g},{'' if r['LE'] is None else repr(r['LE'])},{'' if r['PI'] is None else repr(r['PI'])}\n"
        for r in sw.rows))

    # ---------------------------------------------------------------- 3. designs
    designs = [("original (Table 3.1)", robot), ("fully linear (eq. 2.50)", fully_linear_design(robot))]
    attachment = None
    if args.attachment and args.attachment.lower() != "none":
        try:
            d, attachment = attachment_design(Path(args.attachment))
            designs.insert(1, ("attachment-optimised", d))
        except (UserError, ImportError, OSError) as e:
            attachment = {"spec": args.attachment, "error": str(e)}
            say(f"note: attachment design skipped: {e}")
    for p in design_paths(args.designs):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            designs.append((p.stem, load_design_robot(p, robot)))
    le_d = lambda r: LinearityIndex(r).value(r.pi)
    res_pd = sweep_designs(designs, pd, steps, le_fn=le_d, t_final=T_FINAL, dt=DT)
    res_ct = sweep_designs(designs, ct, steps, le_fn=le_d, t_final=T_FINAL, dt=DT)
    res_lin = sweep_designs(designs, lin, steps, le_fn=le_d, t_final=T_FINAL, dt=DT)
    drows, djson = [], []
    for (label, d), rp, rc, rl in zip(designs, res_pd.rows, res_ct.rows, res_lin.rows):
        cons = {nm: P.consistency_problems(p) for nm, p in zip(d.link_names, d.pi.reshape(3, 10))}
        bad = [nm for nm, pr in cons.items() if pr]
        masses = d.pi.reshape(3, 10)[:, 9]
        fe = np.degrees(np.max(np.abs(rp["final_error"]))) if rp["final_error"] else float("nan")
        drows.append([label, rp["LE"], rp["PI"], fe, rc["PI"], rl["PI"],
                      "ok" if not bad else "inconsistent: " + ",".join(bad),
                      ", ".join(f"{m:.3g}" for m in masses)])
        djson.append({"design": label, "LE": rp["LE"], "PI_pd": rp["PI"], "PI_computed_torque": rc["PI"],
                      "PI_linear_model": rl["PI"],
                      "final_error_pd_deg": np.degrees(rp["final_error"]).tolist() if rp["final_error"] else None,
                      "final_error_ct_deg": np.degrees(rc["final_error"]).tolist() if rc["final_error"] else None,
                      "limit_violations_pd": rp["limit_violations"], "masses_kg": masses.tolist(),
                      "inconsistent_links": bad, "pi": d.pi.tolist(), "error": rp["error"] or rc["error"]})
    say(f"\ndesigns: PD as above; computed torque (CT) Kp = {args.ct_kp:g}/s², Kv = {args.ct_kv:g}/s "
        f"with model error {model_error}; the same gains with the best constant model "
        "τ = H̄ a + Ḡ (means over the LE region)")
    say(table(["design", "LE", "PI (PD)", "max |e(T)| PD (deg)", "PI (CT, wrong model)",
               "PI (constant model)", "consistency", "m1, m2, m3 (kg)"], drows))
    cd = res_pd.correlation
    if cd["rho"] is not None:
        say(f"designs: Spearman (LE, PI under PD) = {cd['rho']:.3f} over {cd['n']} designs")
    plot_pi_le(res_pd.le, res_pd.pi, out / "designs_pi_le.png", labels=[d[0] for d in designs],
               title="designs: PI (PD) against LE")
    summary = {
        "setup": {"steps_deg": STEPS_DEG, "kp": KP, "kv": KV, "t_final_s": T_FINAL, "dt_s": DT,
                  "region": index.region.tolist(), "rule": args.rule},
        "report_run": {"LE": index.value(robot.pi), **base.to_dict()},
        "m3_sweep": {"rows": [{k: r[k] for k in ("value", "LE", "PI", "limit_violations", "error")}
                              for r in sw.rows], "spearman": c, "pi_falls_as_le_falls": bool(falls)},
        "designs": djson,
        "designs_spearman_pd": res_pd.correlation,
        "attachment": attachment,
        "computed_torque": {"kp": args.ct_kp, "kv": args.ct_kv, "model_error": model_error},
        "model_notes": notes,
        "files": sorted({str(p) for p in out.iterdir() if not p.name.startswith(".")}
                        | {str(out / "summary.json")}),
    }
    atomic_write(out / "summary.json", json.dumps(jsonable(summary), indent=2) + "\n")
    if args.json:
        json.dump(jsonable(summary), sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        say(f"\nwrote {out}/: fig3_4_response.png, out_dyn.csv, fig3_5_pi_le.png, m3_sweep.csv, "
            "designs_pi_le.png, summary.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
