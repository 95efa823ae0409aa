"""``linearity baseparams MODEL``: the base inertial parameters and their groupings (eq. 2.18)."""
from __future__ import annotations

import argparse

from ..baseparams import base_parameters
from ..errors import UserError
from ._common import add_model_args, emit, robot_from_args


def add_parser(sub) -> None:
    p = sub.add_parser(
        "baseparams",
        help="base inertial parameters: which appear, which group (Gautier-Khalil, eq. 2.18)",
        description="Numeric base parameters from the rank and a greedy QR of the joint-torque "
                    "regressor over random samples: each base parameter is a kept parameter plus "
                    "a linear combination of the ones that only act grouped with it, in the "
                    "report's names (XXR1 = XX1 + YY2 + ...). Parameters that never appear are "
                    "listed as absent.")
    add_model_args(p)
    p.add_argument("--samples", type=int, default=None, metavar="N",
                   help="random (q, q', q'') samples stacked (default 40)")
    p.add_argument("--seed", type=int, default=0, help="seed of the samples (default 0)")
    p.add_argument("--rtol", type=float, default=1e-9,
                   help="relative singular-value tolerance of the rank decision (default 1e-9)")
    p.set_defaults(func=run)


def _symbolic(robot) -> list[str] | None:
    """Lines of the symbolic Gautier-Khalil grouped set, when ``linearity.ld.grouping`` exists."""
    try:
        from ..ld import grouping  # noqa: F401
    except ImportError:
        return None
    fn = getattr(grouping, "grouping_lines", None) or getattr(grouping, "grouped_text", None)
    if fn is None:
        return None
    try:
        out = fn(robot)
    except UserError:
        return None
    if isinstance(out, str):
        return out.splitlines()
    return [str(x) for x in out]


def run(args: argparse.Namespace) -> int:
    if args.samples is not None and args.samples < 1:
        raise UserError(f"--samples must be a positive integer, got {args.samples}")
    if not (0 < args.rtol < 1):
        raise UserError(f"--rtol must be between 0 and 1, got {args.rtol:g}")
    robot = robot_from_args(args)
    bp = base_parameters(robot, n_samples=args.samples, seed=args.seed, rtol=args.rtol)
    data = {"model": robot.name, **bp.to_dict()}
    symbolic = None if args.json else _symbolic(robot)

    def text() -> str:
        lines = [f"{robot.name}: {bp.rank} of {bp.n_full} parameters are base parameters "
                 f"({len(bp.absent)} never appear, {len(bp.dependent)} only appear grouped)",
                 f"(numeric: rank and greedy QR of the regressor over random samples, seed "
                 f"{args.seed}; check |Y π − Y_B β| / |Y π| = {bp.check_error:.1e})", ""]
        lines += bp.text()
        lines += ["", "absent: " + (", ".join(bp.absent) if bp.absent else "none")]
        if symbolic:
            lines += ["", "symbolic grouping (Gautier-Khalil):"] + ["  " + s for s in symbolic]
        return "\n".join(lines)

    return emit(args, data, text)
