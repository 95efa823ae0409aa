"""``linearity index MODEL``: the exact Linearity Index, its contributions, and a heatmap;
``--torque``: the torque index LE_τ (N²·m²) over a motion envelope (``docs/torque_index.md``)."""
from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from ._common import add_model_args, emit, robot_from_args
from .dynamics import add_engine_arg

if TYPE_CHECKING:
    from ..index.le import LinearityIndex
    from ..model.robot import Robot

#: the target choices of :mod:`linearity.index.quadratic` (written out: the options are parsed
#: without importing the index, the dynamics and Pinocchio; a test checks that they agree)
H_TARGETS = ("constant", "diagonal")
C_TARGETS = ("zero", "constant")
G_TARGETS = ("constant", "zero")


def add_index_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--region", metavar="LO:HI,…",
                   help="one interval per joint (rad or m; expressions in pi allowed, e.g. -pi/2:pi/4; * for "
                        "the joint's own limits); default: the joint limits (refused if one is a placeholder "
                        "wider than 1e3)")
    p.add_argument("--weights", metavar="FILE", help="JSON or TOML table with H (N×N, upper triangle "
                   "used), C (N×N(N+1)/2), G (N); missing parts are 1")
    p.add_argument("--h-target", choices=H_TARGETS, default="constant",
                   help="diagonal: off-diagonal H entries target 0 instead of their mean")
    p.add_argument("--c-target", choices=C_TARGETS, default="zero",
                   help="what the C (Coriolis/centrifugal) entries are compared with: zero (default, the "
                        "report's eq. 2.39: any C is a nonlinearity) or constant (their mean over the region)")
    p.add_argument("--g-target", choices=G_TARGETS, default="constant",
                   help="what the G (gravity) entries are compared with: constant (default: their mean "
                        "over the region) or zero (any gravity torque counts)")
    p.add_argument("--max-memory", metavar="SIZE",
                   help="refuse builds estimated above SIZE (e.g. 4G, 500M); default: half of "
                        "the machine's memory")
    add_engine_arg(p)


def add_torque_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--torque", action="store_true",
                   help="the torque index LE_τ = E‖τ − τ_lin‖² (N²·m²) over q in the region, |q̇| ≤ vmax, "
                        "|q̈| ≤ amax (uniform, independent), with the per-joint RMS torque it misses")
    p.add_argument("--vmax", metavar="V|V1,…",
                   help="with --torque: joint speed bound, one or one per joint (rad/s, m/s); default: "
                        "the URDF velocity limits")
    p.add_argument("--amax", metavar="A|A1,…",
                   help="with --torque (required): joint acceleration bound, one or one per joint (rad/s², m/s²)")


def check_torque_args(args: argparse.Namespace) -> None:
    """``--vmax``/``--amax`` only with ``--torque``; ``--torque`` refuses options it has no use for."""
    from .._util.errors import UserError
    if not args.torque:
        for flag in ("vmax", "amax"):
            if getattr(args, flag) is not None:
                raise UserError(f"--{flag} applies only to the torque index; add --torque")
        return
    if args.weights:
        raise UserError("--weights does not apply with --torque: the torque index weighs the entries by "
                        "the motion moments (E q̈², E q̇², E q̇⁴), in N·m")


def torque_index_from_args(args: argparse.Namespace, robot):
    from ..dynamics.guard import parse_memory
    from ..index.le import parse_region
    from ..index.torque import TorqueIndex, envelope
    region = parse_region(args.region, robot) if args.region else None
    v, a = envelope(robot, args.vmax, args.amax, flags=("--vmax", "--amax"))   # errors name the flags
    show = robot.n >= 5 and not args.json and sys.stderr.isatty()

    def progress(k, n):
        print(f"\rintegrating rows {k}/{n}", end="", file=sys.stderr, flush=True)
    ti = TorqueIndex(robot, vmax=None if args.vmax is None else v, amax=a, region=region, h_target=args.h_target,
                     c_target=args.c_target, g_target=args.g_target, engine=args.engine,
                     progress=progress if show else None,
                     max_memory=parse_memory(getattr(args, "max_memory", None)))
    if show:
        print("\r" + " " * 40 + "\r", end="", file=sys.stderr)
    return ti


def index_from_args(args: argparse.Namespace, robot: Robot) -> LinearityIndex:
    from ..dynamics.guard import parse_memory
    from ..index.le import LinearityIndex, parse_region
    max_memory = parse_memory(getattr(args, "max_memory", None))
    coords = robot
    if robot.coupling is not None:   # the region is over the independent joints
        from ..index.coupled import CoupledCoordinates
        coords = CoupledCoordinates(robot)  # type: ignore[assignment]
    region = parse_region(args.region, coords) if args.region else None
    show = robot.n >= 5 and not args.json and sys.stderr.isatty()

    def progress(k, n):
        print(f"\rintegrating entries {k}/{n}", end="", file=sys.stderr, flush=True)
    li = LinearityIndex(robot, region=region, weights=args.weights, h_target=args.h_target,
                        c_target=args.c_target, g_target=args.g_target, engine=args.engine,
                        progress=progress if show else None, max_memory=max_memory)
    if show:
        print("\r" + " " * 40 + "\r", end="", file=sys.stderr)
    return li


def add_parser(sub) -> None:
    p = sub.add_parser("index", help="the exact Linearity Index (report eq. 2.39) over a box",
                       description="The exact Linearity Index LE (report eq. 2.39): how far H, C, G are "
                                   "from constants over a box of joint space (default: the joint limits), "
                                   "in closed form, with its largest contributions; or with --torque the "
                                   "torque index LE_τ (N²·m²) and the RMS torque per joint a constant "
                                   "model misses.  docs/method.md §5, docs/torque_index.md.")
    add_model_args(p, payload=True)
    add_index_args(p)
    add_torque_args(p)
    p.add_argument("--plot", metavar="FILE.png", help="heatmap of the contributions")
    p.set_defaults(func=run)


def run_torque(args: argparse.Namespace, robot, plot_path=None) -> int:
    ti = torque_index_from_args(args, robot)
    data = ti.to_dict()
    if args.plot:
        from ..present.plots import contributions_heatmap
        contributions_heatmap(ti.contributions(), plot_path or args.plot,
                              title=f"{robot.name}: LE_τ = {data['LE_tau']:.6g} N²·m²",
                              label="share of LE_τ, N²·m² (grey: ≤ 0)")
        data["plot"] = args.plot

    def text() -> str:
        from ..present.text import torque_index_text
        out = torque_index_text(ti, data)
        return out + (f"\n\nheatmap written to {args.plot}" if args.plot else "")
    return emit(args, data, text)


def run(args: argparse.Namespace) -> int:
    check_torque_args(args)
    from .._util.outputs import outputs
    with outputs("index") as files:
        return _run(args, files.file(args.plot, "--plot"))


def _run(args: argparse.Namespace, plot_path) -> int:
    robot = robot_from_args(args, coupled_ok=True)
    if robot.coupling is not None and (args.torque or getattr(robot, "springs", None)):
        robot.require_uncoupled("linearity index --torque" if args.torque else "linearity index --springs")
    if args.torque:
        return run_torque(args, robot, plot_path)
    if any(not sp.polynomial for sp in getattr(robot, "springs", None) or []):
        return _run_real_springs(args, robot, plot_path)
    li = index_from_args(args, robot)
    data = li.to_dict()
    if args.plot:
        from ..present.plots import contributions_heatmap
        contributions_heatmap(li.contributions(), plot_path, title=f"{robot.name}: LE = {li.value():.6g}")
        data["plot"] = args.plot

    def text() -> str:
        from ..present.text import index_text
        out = index_text(li)
        return out + (f"\nheatmap written to {args.plot}" if args.plot else "")
    return emit(args, data, text)


def _run_real_springs(args: argparse.Namespace, robot, plot_path) -> int:
    """Springs with a free length or real parts: exact where their pull is k_eff·l over the
    region, else with a numerical correction and its error estimate (index/real_springs.py)."""
    from ..dynamics.guard import parse_memory
    from ..index.le import parse_region
    from ..index.real_springs import spring_index
    region = parse_region(args.region, robot) if args.region else None
    res = spring_index(robot, region=region, weights=args.weights, h_target=args.h_target,
                       c_target=args.c_target, g_target=args.g_target, engine=args.engine,
                       max_memory=parse_memory(getattr(args, "max_memory", None)))
    data = res.to_dict()
    if args.plot:
        from ..present.plots import contributions_heatmap
        contributions_heatmap(res.exact.contributions(), plot_path,
                              title=f"{robot.name}: LE = {res.value:.6g} (exact part shown)")
        data["plot"] = args.plot

    def text() -> str:
        return str(res) + (f"\nheatmap written to {args.plot}" if args.plot else "")
    return emit(args, data, text)
