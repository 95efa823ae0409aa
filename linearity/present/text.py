"""Readable text of the library's objects (what ``str()`` of them and the CLI print).

Each function takes the object (or its ``to_dict()``) and returns lines joined by newlines;
units are SI and indices 1-based, as in the report.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .labels import entry_label
from .tables import table

if TYPE_CHECKING:
    from ..index.conditions import Conditions
    from ..index.le import LinearityIndex
    from ..model.robot import Robot


def robot_text(robot: Robot, default_engine: str | None = None) -> str:
    """Joints and limits, the inertial parameters (report names), consistency warnings."""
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
    if robot.consistency:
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
           f"shares: H {tot['H']:.6g}, C {tot['C']:.6g}, G {tot['G']:.6g}", ""]
    out.append(table(["largest entries", "contribution", "% of LE"], largest_entries(contrib, le, count)))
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
