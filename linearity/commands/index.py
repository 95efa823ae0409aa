"""``linearity index MODEL``: the exact Linearity Index, its contributions, and a heatmap."""
from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from ..index import C_TARGETS, G_TARGETS, H_TARGETS, LinearityIndex, parse_region
from ..present.text import index_text
from ._common import add_model_args, emit, robot_from_args
from .dynamics import add_engine_arg

if TYPE_CHECKING:
    from ..models import Robot


def add_index_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--region", metavar="LO:HI,…",
                   help="one interval per joint (rad or m; expressions in pi allowed, e.g. -pi/2:pi/4); "
                        "default: the joint limits")
    p.add_argument("--weights", metavar="FILE", help="JSON or TOML table with H (N×N, upper triangle "
                   "used), C (N×N(N+1)/2), G (N); missing parts are 1")
    p.add_argument("--h-target", choices=H_TARGETS, default="constant",
                   help="diagonal: off-diagonal H entries target 0 instead of their mean")
    p.add_argument("--c-target", choices=C_TARGETS, default="zero")
    p.add_argument("--g-target", choices=G_TARGETS, default="constant")
    add_engine_arg(p)


def index_from_args(args: argparse.Namespace, robot: Robot) -> LinearityIndex:
    region = parse_region(args.region, robot) if args.region else None
    show = robot.n >= 5 and not args.json and sys.stderr.isatty()

    def progress(k, n):
        print(f"\rintegrating entries {k}/{n}", end="", file=sys.stderr, flush=True)
    li = LinearityIndex(robot, region=region, weights=args.weights, h_target=args.h_target,
                        c_target=args.c_target, g_target=args.g_target, engine=args.engine,
                        progress=progress if show else None)
    if show:
        print("\r" + " " * 40 + "\r", end="", file=sys.stderr)
    return li


def add_parser(sub) -> None:
    p = sub.add_parser("index", help="the exact Linearity Index (report eq. 2.39) over a box")
    add_model_args(p)
    add_index_args(p)
    p.add_argument("--plot", metavar="FILE.png", help="heatmap of the contributions")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    robot = robot_from_args(args)
    li = index_from_args(args, robot)
    data = li.summary()
    if args.plot:
        from ..present.plots import contributions_heatmap
        contributions_heatmap(li.contributions(), args.plot, title=f"{robot.name}: LE = {li.value():.6g}")
        data["plot"] = args.plot

    def text() -> str:
        out = index_text(li)
        return out + (f"\nheatmap written to {args.plot}" if args.plot else "")
    return emit(args, data, text)
