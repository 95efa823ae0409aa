"""Shared plumbing of the design studies: arguments, tables, running a design, figures."""
from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
DESIGNS = HERE / "designs"


def parse_args(name: str, doc: str) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog=f"studies/{name}.py", description=doc.strip().splitlines()[0])
    p.add_argument("--out", default=f"out/studies/{name}", help=f"folder for the figures (default out/studies/{name})")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary")
    return p.parse_args()


def quiet_load(*a, **k):
    from linearity.model.robot import load_robot
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_robot(*a, **k)


def table(headers, rows) -> str:
    from linearity.present import table as t
    return t(headers, rows, floatfmt="{:.8g}")


def design_index(spec, robot):
    """The index a design minimises (its measure, region, weights, targets and springs)."""
    from linearity.design.spec import build_index
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_index(spec, robot)


def run_design(spec, robot=None, index=None, **overrides):
    """Solve a design (path or DesignSpec) quietly with the library pipeline
    (:func:`linearity.design.optimize`); returns (result, report dict)."""
    from linearity.design import load_design, optimize
    if not hasattr(spec, "bodies"):
        spec = load_design(spec)
    for k, v in overrides.items():
        setattr(spec, k, v)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = optimize(spec, robot=robot, index=index)
    return run.result, run.report


def design_figures(rep: dict, out: Path, stem: str) -> list[str]:
    from linearity.present.design_plots import contributions_plot, parameters_plot
    figs = []
    for fn, suffix in ((contributions_plot, "contributions"), (parameters_plot, "parameters")):
        p = fn(rep, out / f"{stem}_{suffix}.png")
        if p:
            figs.append(str(p))
    return figs


def emit(args, summary: dict, text: str) -> None:
    from linearity.present import jsonable
    if args.json:
        json.dump(jsonable(summary), sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(text)


def design_summary(res, rep) -> dict:
    return {"LE_before": res.le_before, "LE_after": res.le_after, "reduction_pct": res.reduction_pct,
            "status": res.status, "iterations": res.iterations, "time_s": res.time_s,
            "global_optimum": rep["global_optimum"], "spread": res.spread, "bodies": rep["bodies"],
            "active_constraints": rep["active_constraints"]}


def design_text(title: str, res, rep) -> str:
    lines = [f"{title}: LE {res.le_before:.6g} -> {res.le_after:.6g} ({res.reduction_pct:.2f} % reduction); "
             f"IPOPT {res.status}, {res.iterations} iterations, {res.time_s:.3g} s; {rep['optimality_note']}"]
    if res.spread and len(res.starts) > 1:
        s = res.spread
        lines.append(f"  multistart {s['converged']}/{s['starts']}: best {s['best']:.8g}, worst {s['worst']:.8g}")
    if rep["bodies"]:
        lines.append(table(["body", "link", "mass each (kg)", "count", "x (m)", "y (m)", "z (m)"],
                           [[b["name"], b["link"], b["mass_each"], b["count"], *b["position"]] for b in rep["bodies"]]))
    lines.append("  active: " + ("; ".join(rep["active_constraints"]) or "none"))
    return "\n".join(lines)


def savefig(fig, path: Path) -> str:
    import matplotlib.pyplot as plt

    from linearity.present.design_plots import _save
    p = _save(fig, path)
    plt.close(fig)
    return str(p)
