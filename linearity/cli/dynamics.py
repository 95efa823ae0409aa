"""``linearity dynamics MODEL --q …``: H, C (report layout) and G at a configuration."""
from __future__ import annotations

import argparse

from .._util.errors import UserError
from ..present.tables import DISPLAY_ZERO
from ._common import add_model_args, emit, matrix_text, robot_from_args

#: ``--engine`` values: ``auto`` and :data:`linearity.dynamics.ENGINES` (written out: the options are
#: parsed without importing the dynamics and Pinocchio; a test checks that they agree)
ENGINE_CHOICES = ("auto", "casadi", "regressor", "ld")


def add_engine_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--engine", choices=ENGINE_CHOICES, default="auto",
                   help="casadi (pinocchio.casadi), regressor (exact, from Pinocchio's numeric "
                        "Jacobians) or ld (Lipkin-Duffy); auto = casadi when available")


def add_parser(sub) -> None:
    p = sub.add_parser("dynamics", help="H, C and G at a configuration, in SI units; tau by RNEA",
                       description="The equations of motion H(q) q'' + C(q) q'^2 + G(q) = tau at one "
                                   "configuration: H, C in the report's layout (one column per rate "
                                   "product q'_i q'_j) or the standard Coriolis matrix C(q, q'), G, "
                                   "and with --dq/--ddq the joint torques by Pinocchio's RNEA.")
    add_model_args(p, payload=True)
    p.add_argument("--q", required=True, metavar="Q1,Q2,…",
                   help="joint positions, rad or m (numbers, expressions in pi, or 30deg / 0.5rad)")
    p.add_argument("--dq", metavar="V1,V2,…",
                   help="joint rates, rad/s or m/s (default 0): with it, tau and C(q, q') are printed")
    p.add_argument("--ddq", metavar="A1,A2,…",
                   help="joint accelerations, rad/s² or m/s² (default 0): with it, tau is printed")
    p.add_argument("--coriolis", choices=("report", "matrix"), default="report",
                   help="report (default): C as the report's N × N(N+1)/2 coefficients of q'_i q'_j; "
                        "matrix: the standard Coriolis matrix C(q, q') (N × N, Christoffel symbols, "
                        "Pinocchio's computeCoriolisMatrix) with C(q, q') q' the velocity torques, "
                        "H' - 2C skew-symmetric; needs --dq")
    add_engine_arg(p)
    p.set_defaults(func=run)


UNITS = ("units: H in kg·m²; C in kg·m² (report layout, multiplies q'_i q'_j) or kg·m²/s (matrix, "
         "multiplies q'); G and tau in N·m (kg, N and m for prismatic joints); entries below "
         f"{DISPLAY_ZERO:g} of a matrix's largest print as 0 (--json: every digit)")


def rnea_terms(robot, q, dq, ddq) -> dict:
    """``tau = RNEA(q, q', q'')`` (N·m), the velocity torques ``C(q, q') q'`` (RNEA with
    q'' = 0 minus gravity) and the standard Coriolis matrix ``C(q, q')`` (Pinocchio), with the
    robot's springs' torques added to tau like G (their potential is part of G)."""
    import numpy as np

    from .._util.pin import pin
    model = robot.model
    data = model.createData()
    tau = np.array(pin.rnea(model, data, q, dq, ddq))
    grav = np.array(pin.computeGeneralizedGravity(model, data, q))
    bias = np.array(pin.rnea(model, data, q, dq, np.zeros(robot.n))) - grav
    Cm = np.array(pin.computeCoriolisMatrix(model, data, q, dq))
    return {"tau": tau, "velocity_torque": bias, "coriolis_matrix": Cm, "gravity_pinocchio": grav}


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..dynamics import build_dynamics
    from ..model.robot import parse_list
    robot = robot_from_args(args, coupled_ok=True)
    cp = robot.coupling
    wants_rates = args.dq is not None or args.ddq is not None or args.coriolis == "matrix"
    if cp is not None and wants_rates:
        raise UserError("--dq, --ddq and --coriolis matrix are for independent joints: give them without "
                        "--mimic couple")
    units = {"H": "kg·m²", "C": "kg·m²", "C_matrix": "kg·m²/s", "G": "N·m", "tau": "N·m",
             "prismatic": "kg, N, m"}
    if cp is None:
        q = robot.check_q(parse_list(args.q, "--q"), "--q")
        dyn = build_dynamics(robot, args.engine)
        H, C, G = dyn.H(q), dyn.C(q), dyn.G(q)
        pairs = [[i + 1, j + 1] for i, j in dyn.pairs]
        data = {"model": robot.name, "engine": dyn.engine, "q": q, "H": H, "C": C, "G": G, "pairs": pairs,
                "units": units}
    else:
        q, H, C, G, pairs, dyn = _coupled(robot, args)
        data = {"model": robot.name, "engine": dyn.engine, "q": q, "H": H, "C": C, "G": G, "pairs": pairs,
                "joints": cp.names, "coupling": cp.describe(), "units": units}
    dq = None if args.dq is None else robot.check_q(parse_list(args.dq, "--dq"), "--dq")
    ddq = None if args.ddq is None else robot.check_q(parse_list(args.ddq, "--ddq"), "--ddq")
    if args.coriolis == "matrix" and dq is None:
        raise UserError("--coriolis matrix needs --dq (C(q, q') depends on the rates); give --dq V1,V2,…")
    torques = dq is not None or ddq is not None
    v = np.zeros(robot.n) if dq is None else dq
    acc = np.zeros(robot.n) if ddq is None else ddq
    if torques:
        t = rnea_terms(robot, q, v, acc)
        tau = t["tau"] + (G - t["gravity_pinocchio"])   # the springs' torques (zero without springs)
        data.update(dq=v, ddq=acc, tau=tau, velocity_torque=t["velocity_torque"])
        if args.coriolis == "matrix":
            data["C_matrix"] = t["coriolis_matrix"]

    def text() -> str:
        out = [f"{robot.name} at q = {q.tolist()} rad  (engine {dyn.engine})", matrix_text("H", H)]
        if args.coriolis == "matrix":
            out.append(f"C(q, q') at q' = {v.tolist()} rad/s (standard Coriolis matrix, C(q, q') q' = "
                       "velocity torques):")
            out.append(matrix_text("C", data["C_matrix"]))
        else:
            out.append("columns of C (q̇_i q̇_j): " + " ".join(f"{i}{j}" for i, j in pairs))
            out.append(matrix_text("C", C))
        out.append(matrix_text("G", G[None, :].T))
        if torques:
            out.append(f"tau = RNEA(q, q', q'') at q' = {v.tolist()} rad/s, q'' = "
                       f"{acc.tolist()} rad/s² (N·m):")
            out.append(matrix_text("tau", tau[None, :].T))
        out.append(UNITS)
        return "\n".join(out)
    return emit(args, data, text)


def _coupled(robot, args: argparse.Namespace):
    """H, C, G in the independent coordinates of ``--mimic couple`` (q = A q_r + b)."""
    from ..dynamics import build_dynamics
    from ..model.errors import ModelError
    from ..model.robot import parse_list
    cp = robot.coupling
    q = parse_list(args.q, "--q")
    if len(q) != cp.n:
        raise ModelError(f"--q has {len(q)} values; {robot.name} with coupled mimic joints has {cp.n} "
                         f"independent joints ({', '.join(cp.names)})")
    qf = robot.check_q(cp.full_q(q), "--q (expanded to all joints)")
    dyn = build_dynamics(robot, args.engine)
    n = cp.n
    pairs = [[a + 1, b + 1] for a in range(n) for b in range(a, n)]
    return (q, cp.reduce_H(dyn.H(qf)), cp.reduce_C(dyn.C(qf)), cp.reduce_G(dyn.G(qf)), pairs, dyn)
