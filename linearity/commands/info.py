"""``linearity info MODEL``: joints, limits, the parameter table in the report's names,
consistency warnings, and the default engine."""
from __future__ import annotations

import argparse


from ..dynamics import default_engine
from ..params import PARAM_NAMES
from ._common import add_model_args, emit, robot_from_args, table


def add_parser(sub) -> None:
    p = sub.add_parser("info", help="joints, limits, inertial parameters and consistency of a model")
    add_model_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    robot = robot_from_args(args)
    data = robot.summary()
    data["default_engine"] = default_engine()
    act = robot.actuators
    data["actuators"] = None if act is None else act.summary()

    def text() -> str:
        out = [f"model {robot.name}: {robot.n} joints  (source {robot.source})",
               f"default engine: {default_engine()}   gravity (base frame): {robot.gravity.tolist()} m/s²"]
        if robot.locked:
            out.append("locked joints: " + ", ".join(robot.locked))
        rows = [[k + 1, robot.joint_names[k], robot.joint_types[k] + (" (continuous)" if robot.continuous[k] else ""),
                 robot.link_names[k], float(robot.lower[k]), float(robot.upper[k])] for k in range(robot.n)]
        out += ["", table(["#", "joint", "type", "link (frame B_j)", "lower", "upper"], rows)]
        pi = robot.pi.reshape(robot.n, 10)
        rows = [[f"link {j + 1}"] + [float(v) for v in pi[j]] for j in range(robot.n)]
        out += ["", "inertial parameters (SI; about the joint-frame origin, in the joint frame):",
                table(["", *PARAM_NAMES], rows, floatfmt="{:.6g}")]
        out.append("")
        if act is None:
            out.append("actuators: none given (ideal direct drive, no friction; --actuators FILE)")
        else:
            nz = lambda x: "-" if x is None else f"{x:.4g}"
            rows = [[k + 1, r["joint"], r["gear_ratio"], r["rotor_inertia"], r["armature"], r["Fv"],
                     r["Fc"], r["offset"], nz(r["kt"]), nz(r["ke"]), nz(r["R"])]
                    for k, r in enumerate(act.rows())]
            out += [f"actuators ({act.source}; armature = I_r·G², friction τ_f = Fv q' + Fc sign(q') + offset):",
                    table(["#", "joint", "G", "I_r kg·m²", "armature", "Fv N·m·s/rad", "Fc N·m",
                           "offset N·m", "kt N·m/A", "ke V·s/rad", "R Ω"], rows, floatfmt="{:.4g}")]
        if robot.consistency:
            out.append("")
            for link, probs in robot.consistency.items():
                out.append(f"warning: link '{link}' is not physically consistent: " + "; ".join(probs))
        return "\n".join(out)
    return emit(args, data, text)
