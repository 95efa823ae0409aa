"""``linearity dynamics MODEL --q …``: H, C (report layout) and G at a configuration."""
from __future__ import annotations

import argparse

from ..dynamics import ENGINES, build_dynamics
from ..model.robot import parse_list
from ._common import add_model_args, emit, matrix_text, robot_from_args


def add_engine_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--engine", choices=("auto",) + ENGINES, default="auto",
                   help="casadi (pinocchio.casadi), regressor (exact, from Pinocchio's numeric "
                        "Jacobians) or ld (Lipkin-Duffy); auto = casadi when available")


def add_parser(sub) -> None:
    p = sub.add_parser("dynamics", help="H, C and G at a configuration, in SI units")
    add_model_args(p, payload=True)
    p.add_argument("--q", required=True, metavar="Q1,Q2,…",
                   help="joint positions, rad or m (numbers or expressions in pi)")
    add_engine_arg(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    robot = robot_from_args(args, coupled_ok=True)
    cp = robot.coupling
    if cp is None:
        q = robot.check_q(parse_list(args.q, "--q"), "--q")
        dyn = build_dynamics(robot, args.engine)
        H, C, G = dyn.H(q), dyn.C(q), dyn.G(q)
        pairs = [[i + 1, j + 1] for i, j in dyn.pairs]
        data = {"model": robot.name, "engine": dyn.engine, "q": q, "H": H, "C": C, "G": G, "pairs": pairs}
    else:
        q, H, C, G, pairs, dyn = _coupled(robot, args)
        data = {"model": robot.name, "engine": dyn.engine, "q": q, "H": H, "C": C, "G": G, "pairs": pairs,
                "joints": cp.names, "coupling": cp.describe()}

    def text() -> str:
        head = "columns of C (q̇_i q̇_j): " + " ".join(f"{i}{j}" for i, j in pairs)
        return "\n".join([f"{robot.name} at q = {q.tolist()}  (engine {dyn.engine})",
                          matrix_text("H", H), head, matrix_text("C", C), matrix_text("G", G[None, :].T)])
    return emit(args, data, text)


def _coupled(robot, args: argparse.Namespace):
    """H, C, G in the independent coordinates of ``--mimic couple`` (q = A q_r + b)."""
    from ..model.robot import ModelError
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
