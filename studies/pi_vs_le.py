#!/usr/bin/env python
"""The PI question: does the control performance index PI follow LE, or the torque index LE_τ?

For each design it computes the report's LE (exact, over the joint limits), the torque index
LE_τ = E‖τ − τ_lin‖² (exact, N²·m², over q in the joint limits, |q̇| ≤ the URDF speed limits,
|q̈| ≤ ``--amax``; ``docs/torque_index.md``) and the performance index PI = Σ∫e² dt of a step
response under two controllers:

* PD, independent joints (the report's ch. 3: Kp = 10, Kv = 1 on ODTÜ-ASELSAN);
* the linear-model controller ``τ = H̄ (q̈_d + Kp e + Kv ė) + Ḡ`` (H̄, Ḡ the region means,
  i.e. the feedforward of τ_lin, plus PD at acceleration level).

Groups of designs:

1. ODTÜ-ASELSAN: the original (Table 3.1), the attachment-optimised design (rail and sliders,
   ``studies/designs/odtu_aselsan_attachment.toml``) and the fully linear design of eq. 2.50;
2. the m3 sweep of Fig. 3.5 (link 3's mass 0 → 10 kg, inertia scaled with the mass);
3. any further designs given with ``--designs`` (URDFs, ``linearity optimize`` report.json
   files, or folders of them, e.g. the UR5 spring designs), grouped by robot, each group with
   its original robot as the first design.

For each group and controller it prints the Spearman rank correlation of PI with LE and with
LE_τ, and draws PI against both.  It reports whichever way the numbers fall.

Usage::

    python studies/pi_vs_le.py [--out out/studies/pi_vs_le] [--json] [--values 0:10:0.5] [--amax 5]
        [--attachment TOML|none] [--designs DIR_OR_FILE …] [--step-deg 20] [--kp 200] [--kv 20]
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import warnings
from pathlib import Path

import numpy as np

from linearity._util.errors import UserError
from linearity._util.atomic import atomic_write
from linearity.cli._common import jsonable, table
from linearity.index.le import LinearityIndex
from linearity.index.torque import TorqueIndex
from linearity.model.robot import load_robot
from linearity.simulation import PD, LinearModelControl, simulate
from linearity.simulation.sweep import parse_values, spearman, vary

HERE = Path(__file__).resolve().parent
ODTU_STEPS_DEG = (30.0, 45.0, 60.0)          # report ch. 3
ODTU_KP, ODTU_KV = 10.0, 1.0                 # N·m/rad, N·m·s/rad (report ch. 3)
LIN_KP, LIN_KV = 100.0, 20.0                 # 1/s², 1/s (linear-model controller, as the control study)
T_FINAL, DT = 5.0, 0.1
CONTROLLERS = ("PD", "linear model")


def _quiet(fn, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*a, **k)


def _control_study():
    """``studies/odtu_aselsan_control.py`` (the eq. 2.50 design and the attachment solve)."""
    spec = importlib.util.spec_from_file_location("odtu_aselsan_control", HERE / "odtu_aselsan_control.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class Measures:
    """LE and LE_τ of every design of one robot (same kinematics, joint limits, gravity): one
    Q and one Q_τ, evaluated at each design's π; a design with springs (they change G's
    π-independent part) gets its own."""

    def __init__(self, robot, amax: float, vmax=None):
        self.amax, self.vmax = amax, vmax
        self.le = _quiet(LinearityIndex, robot)
        self.tau = _quiet(TorqueIndex, robot, vmax=vmax, amax=amax, dynamics=self.le.dynamics)

    def __call__(self, design) -> dict:
        le, tau = self.le, self.tau
        if getattr(design, "springs", None):
            le = _quiet(LinearityIndex, design)
            tau = _quiet(TorqueIndex, design, vmax=self.vmax, amax=self.amax, dynamics=le.dynamics)
        return {"LE": le.value(design.pi), "LE_tau": tau.value(design.pi), "rms_tau": tau.rms(design.pi).tolist(),
                "springs": len(getattr(design, "springs", None) or [])}


def _pi(robot, controller, steps) -> float | None:
    try:
        res = _quiet(simulate, robot, controller, steps, t_final=T_FINAL, dt=DT)
    except UserError:
        return None
    return float(res.PI) if np.isfinite(res.PI) else None


def evaluate(designs, measures: Measures, steps, kp: float, kv: float, progress=None) -> list[dict]:
    """Rows ``{design, LE, LE_tau, rms_tau, PI_PD, PI_linear_model}`` for ``(label, robot)`` pairs."""
    rows = []
    for k, (label, d) in enumerate(designs):
        if progress:
            progress(k, len(designs), label)
        row = {"design": label, **measures(d)}
        row["PI_PD"] = _pi(d, PD([kp] * d.n, [kv] * d.n), steps)
        row["PI_linear_model"] = _pi(d, _quiet(LinearModelControl, d, [LIN_KP] * d.n, [LIN_KV] * d.n), steps)
        rows.append(row)
    return rows


def correlations(rows: list[dict]) -> dict:
    """Spearman ρ of PI (each controller) with LE and with LE_τ."""
    out = {}
    for ctrl, key in (("PD", "PI_PD"), ("linear model", "PI_linear_model")):
        pi = [np.nan if r[key] is None else r[key] for r in rows]
        out[ctrl] = {"LE": spearman([r["LE"] for r in rows], pi),
                     "LE_tau": spearman([r["LE_tau"] for r in rows], pi)}
    return out


def design_paths(items) -> list[Path]:
    out: list[Path] = []
    for it in items or []:
        p = Path(it)
        if p.is_dir():
            out += sorted(list(p.glob("*.urdf")) + list(p.glob("**/report.json")))
        elif p.is_file():
            out.append(p)
        else:
            raise UserError(f"--designs: {it} is neither a file nor a folder")
    return out


def load_extra(path: Path) -> tuple[str, object, object]:
    """``(model key, original robot, design robot)`` from a URDF or an optimize report.json.

    A report gives its model, locked joints and the ``after`` parameters; a ``springs`` list
    in it (tables of :class:`linearity.model.springs.Spring`) is attached to the design.  A URDF is
    its own robot; its original is the longest ``_``-separated prefix of its robot name that
    names a model with as many joints, else the URDF itself."""
    if path.suffix.lower() == ".json":
        try:
            rep = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise UserError(f"cannot read design {path}: {e}") from None
        if not isinstance(rep, dict) or "model" not in rep or "parameters" not in rep:
            raise UserError(f"{path}: not a linearity optimize report (needs 'model' and 'parameters')")
        src = rep.get("model_source") or rep["model"]
        base = _quiet(load_robot, src, lock=rep.get("locked"))
        pi = np.array([p["after"] for p in rep["parameters"]], dtype=float)
        design = base.with_pi(pi, name=rep.get("design", path.parent.name))
        if rep.get("springs"):
            from linearity.model.springs import check_springs, load_springs
            design.springs = check_springs(design, load_springs(rep["springs"]))
        return base.name, base, design
    design = _quiet(load_robot, str(path))
    words = design.name.split("_")
    for k in range(len(words) - 1, 0, -1):       # "ur5_springs" → ur5, "odtu_aselsan_x" → odtu_aselsan
        try:
            base = _quiet(load_robot, "_".join(words[:k]))
        except UserError:
            continue
        if base.n == design.n:
            return base.name, base, design
    return design.name, design, design


def plot(groups: dict, path: Path) -> None:
    from linearity.present.figures import pyplot, save_figure
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    for g, (name, rows) in enumerate(groups.items()):
        for i, (ctrl, key) in enumerate((("PD", "PI_PD"), ("linear model", "PI_linear_model"))):
            for j, (meas, lab) in enumerate((("LE", "LE"), ("LE_tau", "LE_τ (N²·m²)"))):
                ax = axes[i, j]
                pts = [(r[meas], r[key], r["design"]) for r in rows if r[key] is not None]
                if not pts:
                    continue
                x = np.array([p[0] for p in pts])
                y = np.array([p[1] for p in pts])
                ax.plot(np.maximum(x, 1e-16), y, "o-" if name == "m3 sweep" else "s", label=name, ms=4)
                if name != "m3 sweep":
                    for xx, yy, t in pts:
                        ax.annotate(t[:18], (max(xx, 1e-16), yy), fontsize=6)
                ax.set_xscale("log")
                ax.set_xlabel(lab)
                ax.set_ylabel(f"PI under {ctrl} (rad²·s)")
    for ax in axes.ravel():
        if ax.lines:
            ax.legend(fontsize=7)
    fig.suptitle("PI against LE and against LE_τ (exact zeros drawn at 1e-16)")
    save_figure(fig, path)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out/studies/pi_vs_le", help="folder for the figure and summary.json")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    ap.add_argument("--values", default="0:10:0.5", help="m3 values of the sweep, kg (default 0:10:0.5)")
    ap.add_argument("--amax", type=float, default=5.0,
                    help="joint acceleration bound of the LE_τ envelope, rad/s² or m/s² (default 5)")
    ap.add_argument("--attachment", default=str(HERE / "designs" / "odtu_aselsan_attachment.toml"),
                    metavar="TOML", help="attachment design to optimise, or 'none' to skip")
    ap.add_argument("--designs", nargs="*", metavar="DIR_OR_FILE",
                    help="more designs: URDFs or optimize report.json files, or folders of them "
                         "(e.g. the UR5 spring designs), grouped by robot")
    ap.add_argument("--step-deg", type=float, default=20.0,
                    help="step on every joint for the --designs groups, degrees (m×100 for prismatic)")
    ap.add_argument("--kp", type=float, default=200.0, help="PD Kp for the --designs groups, N·m/rad")
    ap.add_argument("--kv", type=float, default=20.0, help="PD Kv for the --designs groups, N·m·s/rad")
    args = ap.parse_args(argv)
    try:
        return run(args)
    except UserError as e:
        print(f"pi_vs_le: error: {e}", file=sys.stderr)
        return 2


def run(args) -> int:
    out = Path(args.out)
    say = (lambda *a: None) if args.json else print
    prog = None if args.json or not sys.stderr.isatty() else (
        lambda i, n, lab: (sys.stderr.write(f"\r  {i}/{n} {lab:<28.28}"), sys.stderr.flush()))
    extra_paths = design_paths(args.designs)       # bad paths fail before any work
    study = _control_study()
    robot = _quiet(load_robot, "odtu_aselsan")
    meas = Measures(robot, args.amax)
    steps = np.radians(ODTU_STEPS_DEG)
    # ---------------------------------------------------------------- 1. ODTÜ-ASELSAN designs
    designs = [("original (Table 3.1)", robot)]
    attachment = None
    if args.attachment and args.attachment.lower() != "none":
        d, attachment = study.attachment_design(Path(args.attachment))
        designs.append(("attachment-optimised", d))
    designs.append(("fully linear (eq. 2.50)", study.fully_linear_design(robot)))
    groups = {"odtu_aselsan designs": evaluate(designs, meas, steps, ODTU_KP, ODTU_KV, prog)}
    # ---------------------------------------------------------------- 2. the m3 sweep
    sweep = []
    for v in parse_values(args.values):
        try:
            sweep.append((f"m3={v:g}", vary(robot, "M3", v, "scale")))
        except UserError:
            pass                                  # m3 = 0 removes link 3 under 'scale': skipped
    groups["m3 sweep"] = evaluate(sweep, meas, steps, ODTU_KP, ODTU_KV, prog)
    # ---------------------------------------------------------------- 3. more designs (e.g. UR5)
    extra: dict[str, list] = {}
    for p in extra_paths:
        key, base, design = load_extra(p)
        extra.setdefault(key, [("original", base)]).append((p.parent.name if p.name == "report.json" else p.stem,
                                                           design))
    for key, ds in extra.items():
        base = ds[0][1]
        step = np.array([np.radians(args.step_deg) if t == "revolute" else args.step_deg / 100
                         for t in base.joint_types])
        m = Measures(base, args.amax)
        groups[f"{key} designs"] = evaluate(ds, m, step, args.kp, args.kv, prog)
    if prog:
        sys.stderr.write("\r" + " " * 40 + "\r")
    corr = {name: correlations(rows) for name, rows in groups.items()}
    # ---------------------------------------------------------------- report
    say(f"PI against LE and LE_τ (LE_τ envelope: |q̇| ≤ URDF limits, |q̈| ≤ {args.amax:g} rad/s²; "
        f"PD Kp = {ODTU_KP:g}, Kv = {ODTU_KV:g} on ODTÜ-ASELSAN, steps {ODTU_STEPS_DEG} deg, {T_FINAL:g} s; "
        f"linear-model controller Kp = {LIN_KP:g}/s², Kv = {LIN_KV:g}/s)")
    fmt = lambda x: "-" if x is None else x
    for name, rows in groups.items():
        say(f"\n{name}:")
        say(table(["design", "LE", "LE_τ (N²·m²)", "RMS τ missed (N·m)", "PI (PD)", "PI (linear model)"],
                  [[r["design"], r["LE"], r["LE_tau"], ", ".join(f"{x:.3g}" for x in r["rms_tau"]),
                    fmt(r["PI_PD"]), fmt(r["PI_linear_model"])] for r in rows]))
        for ctrl in CONTROLLERS:
            c = corr[name][ctrl]
            rho = lambda d: "n/a (fewer than 3 distinct points)" if d["rho"] is None else f"{d['rho']:+.3f} (n = {d['n']})"
            say(f"  Spearman under {ctrl:<12}: PI vs LE {rho(c['LE'])};  PI vs LE_τ {rho(c['LE_tau'])}")
    out.mkdir(parents=True, exist_ok=True)
    fig = out / "pi_vs_le.png"
    plot(groups, fig)
    summary = {"setup": {"amax": args.amax, "vmax": "URDF velocity limits", "odtu_steps_deg": ODTU_STEPS_DEG,
                         "odtu_pd": [ODTU_KP, ODTU_KV], "linear_model": [LIN_KP, LIN_KV],
                         "t_final_s": T_FINAL, "extra_step_deg": args.step_deg, "extra_pd": [args.kp, args.kv]},
               "groups": groups, "spearman": corr, "attachment": attachment,
               "files": [str(fig), str(out / "summary.json")]}
    atomic_write(out / "summary.json", json.dumps(jsonable(summary), indent=2) + "\n")
    if args.json:
        json.dump(jsonable(summary), sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        say(f"\nwrote {fig} and {out / 'summary.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
