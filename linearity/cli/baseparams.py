"""``linearity baseparams MODEL``: the base inertial parameters and their groupings (eq. 2.18)."""
from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from .._util.errors import UserError
from ._common import add_model_args, emit, robot_from_args

if TYPE_CHECKING:
    from ..model.robot import Robot


#: Most --samples without --force.
MAX_SAMPLES = 10000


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
    p.add_argument("--seed", type=int, default=0, help="seed of the samples (default 0; 0 ≤ seed < 2**63)")
    p.add_argument("--force", action="store_true",
                   help=f"allow more than {MAX_SAMPLES} samples (memory grows as samples × N × 10N)")
    p.add_argument("--rtol", type=float, default=1e-9,
                   help="relative singular-value tolerance of the rank decision (default 1e-9)")
    p.add_argument("--numeric-only", action="store_true",
                   help="skip the symbolic Gautier-Khalil grouping (printed after the numeric set)")
    p.set_defaults(func=run)


def _symbolic(robot: Robot) -> list[str]:
    """Lines of the symbolic Gautier-Khalil grouped set (``linearity.dynamics.ld.grouping``), or one
    line saying why there are none."""
    try:
        from ..dynamics.ld import grouping
    except ImportError:
        return ["(symbolic grouping not available: linearity.dynamics.ld is not installed)"]
    fn = getattr(grouping, "grouping_lines", None)
    if fn is None:
        return ["(symbolic grouping not available in this version of linearity.dynamics.ld)"]
    try:
        out = fn(robot)
    except UserError as e:
        return [f"(no symbolic grouping: {e})"]
    lines = out.splitlines() if isinstance(out, str) else [str(x) for x in out]
    return lines + ["  (symbolic: kinematics numeric, gravity of any direction and parameters in "
                    "the DH frames, so near the base and for URDFs not built in modified DH the "
                    "counts and names can differ from the numeric set above)"]


def run(args: argparse.Namespace) -> int:
    if args.samples is not None and args.samples < 1:
        raise UserError(f"--samples must be a positive integer, got {args.samples}")
    if args.samples is not None and args.samples > MAX_SAMPLES and not args.force:
        raise UserError(f"--samples {args.samples} is more than {MAX_SAMPLES} (the regressor would need "
                        f"about {args.samples * 8e-5:.3g} MB times N²); the rank needs far fewer, "
                        "or add --force")
    if not 0 <= args.seed < 2 ** 63:
        raise UserError(f"--seed must be an integer with 0 ≤ seed < 2**63, got {args.seed}")
    if not (0 < args.rtol < 1):
        raise UserError(f"--rtol must be between 0 and 1, got {args.rtol:g}")
    from ..dynamics.baseparams import base_parameters
    robot = robot_from_args(args)
    bp = base_parameters(robot, n_samples=args.samples, seed=args.seed, rtol=args.rtol)
    data = {"model": robot.name, **bp.to_dict()}
    symbolic = None if (args.json or args.numeric_only) else _symbolic(robot)

    def text() -> str:
        lines = [f"{robot.name}: {bp.rank} of {bp.n_full} parameters are base parameters "
                 f"({len(bp.absent)} never appear, {len(bp.dependent)} only appear grouped)",
                 f"(numeric: rank and greedy QR of the regressor over random samples, seed "
                 f"{args.seed}; check |Y π − Y_B β| / |Y π| = {bp.check_error:.1e})", ""]
        lines += bp.text()
        lines += ["", "absent: " + (", ".join(bp.absent) if bp.absent else "none")]
        if symbolic:
            lines += [""] + symbolic
        return "\n".join(lines)

    return emit(args, data, text)
