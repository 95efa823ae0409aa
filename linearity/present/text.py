"""Readable text of the library's objects (what ``str()`` of them and the CLI print).

Each function takes the object (or its ``to_dict()``) and returns lines joined by newlines;
units are SI and indices 1-based, as in the report.  Each result class names its function here
as its ``str()`` (``Result.text_renderer``, :mod:`linearity._util.result`); importing this module
registers the design's writers.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .._util.result import register_writer
from .labels import entry_label
from .tables import display_zero_map, table

if TYPE_CHECKING:
    from ..design.pipeline import DesignRun
    from ..design.solve import DesignResult
    from ..dynamics.ld.dh import DHTable
    from ..identification.pipeline import Identification
    from ..index.conditions import Conditions
    from ..index.le import LinearityIndex
    from ..index.real_springs import SpringIndex
    from ..index.torque import TorqueIndex
    from ..model.robot import Robot
    from ..simulation.run import SimResult
    from ..simulation.sweep import SweepResult


def robot_text(robot: Robot, default_engine: str | None = None, consistency: bool = True) -> str:
    """Joints and limits, the inertial parameters (report names), consistency warnings
    (``consistency=False``: left out, when they were already given as warnings on stderr)."""
    from ..model.params import PARAM_NAMES
    out = [f"model {robot.name}: {robot.n} joints  (source {robot.source})"]
    engine = f"default engine: {default_engine}   " if default_engine else ""
    out.append(f"{engine}gravity (base frame): {robot.gravity.tolist()} m/s²")
    if robot.locked:
        out.append("locked joints: " + ", ".join(robot.locked))
    if robot.springs:
        out.append(f"springs: {len(robot.springs)}")
    if robot.coupling is not None:
        out.append(f"coupled mimic joints ({robot.coupling.n} independent): " + "; ".join(robot.coupling.describe()))
    rows = [[k + 1, robot.joint_names[k], robot.joint_types[k] + (" (continuous)" if robot.continuous[k] else ""),
             robot.link_names[k], float(robot.lower[k]), float(robot.upper[k])] for k in range(robot.n)]
    out += ["", table(["#", "joint", "type", "link (frame B_j)", "lower", "upper"], rows)]
    pi = robot.pi.reshape(robot.n, len(PARAM_NAMES))
    rows = [[f"link {j + 1}", *(float(v) for v in pi[j])] for j in range(robot.n)]
    out += ["", "inertial parameters (SI; about the joint-frame origin, in the joint frame):",
            table(["", *PARAM_NAMES], rows, floatfmt="{:.6g}")]
    out += ["", actuators_text(robot)]
    if robot.consistency and consistency:
        out.append("")
        for link, probs in robot.consistency.items():
            out.append(f"warning: link '{link}' is not physically consistent: " + "; ".join(probs))
    return "\n".join(out)


def actuators_text(robot: Robot) -> str:
    """The per-joint gearbox, rotor, friction and motor table (or that there is none)."""
    act = robot.actuators
    if act is None:
        return "actuators: none given (ideal direct drive, no friction; --actuators FILE)"

    def nz(x: float | None) -> str:
        return "-" if x is None else f"{x:.4g}"
    rows = [[k + 1, r["joint"], r["gear_ratio"], r["rotor_inertia"], r["armature"], r["Fv"],
             r["Fc"], r["offset"], nz(r["kt"]), nz(r["ke"]), nz(r["R"])]
            for k, r in enumerate(act.rows())]
    return "\n".join([f"actuators ({act.source}; armature = I_r·G², friction τ_f = Fv q' + Fc sign(q') + offset):",
                      table(["#", "joint", "G", "I_r kg·m²", "armature", "Fv N·m·s/rad", "Fc N·m",
                             "offset N·m", "kt N·m/A", "ke V·s/rad", "R Ω"], rows, floatfmt="{:.4g}")])


def largest_entries(contributions: dict[str, np.ndarray], le: float, count: int = 12,
                    signed: bool = False) -> list[list]:
    """Rows ``[label, contribution, % of LE]`` of the ``count`` largest positive contributions
    (largest by magnitude, either sign, when ``signed``: the torque index's shares)."""
    n = len(contributions["G"])
    rows = []
    for kind in ("H", "C", "G"):
        arr = np.asarray(contributions[kind], dtype=float)
        rows += [(float(arr[idx]), kind, idx) for idx in np.ndindex(arr.shape)]
    rows.sort(key=lambda r: -abs(r[0]) if signed else -r[0])
    return [[entry_label(k, i, n), v, 100.0 * v / max(le, 1e-300)] for v, k, i in rows[:count]
            if v != 0 and (signed or v > 0)]


def index_text(index: LinearityIndex, pi: np.ndarray | None = None, count: int = 12) -> str:
    """LE, region, options, shares per matrix and the largest contributions."""
    contrib = index.contributions(pi)
    le = index.value(pi)
    tot = {k: float(np.sum(v)) for k, v in contrib.items()}
    out = [f"{index.robot.name}: LE = {le:.10g}   (engine {index.dynamics.engine}; volume {index.volume:.6g})",
           "region: " + ", ".join(f"[{lo:.6g}, {hi:.6g}]" for lo, hi in index.region),
           f"options: H {index.h_target}, C {index.c_target}, G {index.g_target}",
           "shares: " + ", ".join(f"{k} {v:.6g}"
                                  for k, v in display_zero_map({k: float(tot[k]) for k in "HCG"}).items()),
           ""]
    out.append(table(["largest entries", "contribution", "% of LE"], largest_entries(contrib, le, count)))
    return "\n".join(out)


def spring_index_text(res: SpringIndex) -> str:
    """LE of a robot with real springs (± the error of its numerical part, the method), the
    notes, and the exact part's index text."""
    head = [f"LE = {res.value:.6g}" + ("" if res.is_exact else f" ± {res.error:.2g}") + f"  ({res.method})"]
    head += [f"  {n}" for n in res.notes]
    if not res.is_exact:
        head.append(f"  the exact part below ({res.exact.value():.6g}) leaves out the G terms of "
                    + ", ".join(res.numeric_springs))
    return "\n".join(head) + "\n\n" + index_text(res.exact)


def torque_index_text(ti: TorqueIndex, data: dict | None = None) -> str:
    """LE_τ, region, envelope, the linear model, RMS missed per joint, the split by motion and
    the largest shares (``data``: ``ti.to_dict()`` when already computed)."""
    data = ti.to_dict() if data is None else data
    names = ti.robot.joint_names
    env, parts, tot = data["envelope"], data["parts"], data["totals"]
    unit = data["units"]["rms_tau"]
    model = (f"linear model: τ_lin = {'diag(H̄)' if ti.h_target == 'diagonal' else 'H̄'} q̈"
             + (" + C̄ q̇²" if ti.c_target == "constant" else "")
             + (" + Ḡ" if ti.g_target == "constant" else "") + "  (region means)")
    out = [(f"{ti.robot.name}: LE_τ = {data['LE_tau']:.10g} N²·m²   total RMS √(LE_τ/N) = "
            f"{data['rms_tau_total']:.6g}   (engine {ti.dynamics.engine})"),
           "region: " + ", ".join(f"[{lo:.6g}, {hi:.6g}]" for lo, hi in ti.region),
           (f"envelope: q uniform on the region; |q̇_j| ≤ vmax_j ({env['vmax_source']}), |q̈_j| ≤ amax_j, "
            "uniform and independent"),
           model, ""]
    rows = ti.row_values()
    out.append(table(["joint", "name", "vmax", "amax", "RMS missed", "unit", "% of LE_τ"],
                     [[k + 1, names[k], f"{env['vmax'][k]:.6g} {env['vmax_units'][k]}",
                       f"{env['amax'][k]:.6g} {env['amax_units'][k]}", data["rms_tau"][k], unit[k],
                       100.0 * rows[k] / max(data["LE_tau"], 1e-300)] for k in range(ti.n)]))
    parts = display_zero_map({k: float(parts[k]) for k in ("H", "C", "G", "CG")})  # rounding shows as 0
    tot = display_zero_map({k: float(tot[k]) for k in ("H", "C", "G")})
    out += ["", (f"by motion (N²·m²): acceleration H {parts['H']:.6g}, velocity C {parts['C']:.6g}, "
                 f"gravity G {parts['G']:.6g}, velocity×gravity {parts['CG']:.6g}"),
            f"shares by matrix (N²·m²): H {tot['H']:.6g}, C {tot['C']:.6g}, G {tot['G']:.6g}", ""]
    out.append(table(["largest entries", "share (N²·m²)", "% of LE_τ"],
                     largest_entries(ti.contributions(), data["LE_tau"], signed=True)))
    return "\n".join(out)


def conditions_text(cond: Conditions, robot_name: str = "", constant_equations: Sequence[str] = ()) -> str:
    """The equations for LE = 0 (or the least LE and where it is reached), and the constant
    equations of motion they leave when given."""
    head = f"{robot_name}: " if robot_name else ""
    out = [f"{head}LE = {cond.le_now:.10g} now; free: {', '.join(cond.parameters)}"]
    if cond.linearisable:
        out.append(f"LE = 0 exactly when these {len(cond.equations)} linear equations hold:")
        out += ["  " + e for e in cond.equations]
        if constant_equations:
            out += ["", "and then the equations of motion are linear with constant coefficients:"]
            out += ["  " + e for e in constant_equations]
    else:
        out.append(f"no choice of the free parameters gives LE = 0; the least LE reachable is "
                   f"{cond.le_min:.10g} ({100 * (1 - cond.le_min / max(cond.le_now, 1e-300)):.2f}% below now)")
        out.append("it is reached where these equations hold:")
        out += ["  " + e for e in cond.equations]
    if cond.absent:
        out.append("LE does not depend on: " + ", ".join(cond.absent))
    return "\n".join(out)


def dh_text(dh: DHTable) -> str:
    """The modified DH table (α, a, S, θ offset per joint)."""
    rows = [[r["joint"], r["type"], r["alpha"], r["a"], r["S"], r["theta"]] for r in dh.rows()]
    return f"modified DH table of {dh.name}:\n" + table(
        ["joint", "type", "alpha (rad)", "a (m)", "S (m)", "theta (rad)"], rows)


def simulation_text(res: SimResult) -> str:
    """One line: the robot, the time span, PI and the final errors."""
    err = ", ".join(f"{e:.4g}" for e in np.asarray(res.final_error, dtype=float))
    stop = f"; stopped: {res.stopped}" if res.stopped else ""
    return (f"simulation of {res.robot} over {res.t_final:g} s: PI = {float(res.PI):.6g} rad²·s, "
            f"final errors [{err}] rad or m{stop}")


def sweep_text(res: SweepResult) -> str:
    """One line: what was swept, how many points, Spearman ρ(PI, LE)."""
    rho = res.correlation.get("rho") if isinstance(res.correlation, dict) else None
    what = f"sweep of {res.param}" if res.param else "design sweep"
    return f"{what}: {len(res.rows)} points" + (f", Spearman ρ(PI, LE) = {rho:.4f}" if rho is not None else "")


def identification_text(ident: Identification) -> str:
    """One line: base parameters, samples, conditioning, the largest error."""
    est = ident.estimate
    worst = float(np.max(np.abs(ident.error)) / max(np.max(np.abs(ident.reference_beta)), 1e-300))
    return (f"identification of {ident.robot}: {ident.bp.rank} base parameters from {ident.n_train} samples, "
            f"condition number {est.cond:.4g}" + (" (ill-conditioned)" if est.ill_conditioned else "")
            + f", largest error {100 * worst:.3g} % of the largest parameter")


def design_run_text(run: DesignRun) -> str:
    """The design report of an :func:`~linearity.optimize` run (its ``report.json``)."""
    from .design_text import report_text
    return report_text(run.report)


def design_text(res: DesignResult) -> str:
    """The design report (:func:`linearity.design.report.report_text`)."""
    from ..design.report import report_dict
    from .design_text import report_text
    return report_text(report_dict(res))


def _design_figures(rep: dict, path_of, drawings=()) -> list:
    """The two design figures (contributions, changed parameters) at ``path_of(name)`` and the
    mounting ``drawings`` at ``path_of(d.file)``; the paths written
    (:mod:`linearity.present.design_plots`, :mod:`linearity.present.drawings`)."""
    from .design_plots import FIGURES
    out = []
    for fn, name in FIGURES:
        p = fn(rep, path_of(name))
        if p is not None:
            out.append(p)
    if drawings:
        from .drawings import write_drawings
        out += write_drawings(drawings, path_of)
    return out


def _design_drawings(res, rep: dict) -> list:
    """The mounting drawings' data of a design with catalogue parts (none without); records
    their file names in ``rep["drawings"]`` (:func:`linearity.present.drawings.design_drawings`)."""
    from .drawings import design_drawings
    return design_drawings(res, rep)


def _design_html(rep: dict, robot, robot_after, path, spec=None):
    """The design's HTML report (:mod:`linearity.present.view.design_report`)."""
    from .view.design_report import write_html_report
    return write_html_report(rep, robot, robot_after, path, spec=spec)


register_writer("design.figures", _design_figures)
register_writer("design.drawings", _design_drawings)
register_writer("design.html", _design_html)
