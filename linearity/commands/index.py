"""``linearity index MODEL``: the exact Linearity Index, its contributions, and a heatmap."""
from __future__ import annotations

import argparse
import sys

import numpy as np

from ..index import C_TARGETS, G_TARGETS, H_TARGETS, LinearityIndex, parse_region
from ._common import add_model_args, emit, robot_from_args, table
from .dynamics import add_engine_arg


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


def index_from_args(args: argparse.Namespace, robot) -> LinearityIndex:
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
    from ..files import outputs
    with outputs("index") as files:
        return _run(args, files.file(args.plot, "--plot"))


def _run(args: argparse.Namespace, plot_path) -> int:
    robot = robot_from_args(args)
    li = index_from_args(args, robot)
    data = li.summary()
    if args.plot:
        from ..plots import contributions_heatmap
        contributions_heatmap(li.contributions(), plot_path, title=f"{robot.name}: LE = {li.value():.6g}")
        data["plot"] = args.plot

    def text() -> str:
        tot = data["totals"]
        out = [f"{robot.name}: LE = {data['LE']:.10g}   (engine {li.dynamics.engine}; volume {li.volume:.6g})",
               "region: " + ", ".join(f"[{lo:.6g}, {hi:.6g}]" for lo, hi in li.region),
               f"options: H {li.h_target}, C {li.c_target}, G {li.g_target}",
               f"shares: H {tot['H']:.6g}, C {tot['C']:.6g}, G {tot['G']:.6g}", ""]
        contrib = li.contributions()
        rows = []
        for kind in ("H", "C", "G"):
            arr = contrib[kind]
            for idx in np.ndindex(arr.shape):
                rows.append((arr[idx], kind, idx))
        rows.sort(key=lambda r: -r[0])
        pairs = data["pairs"]
        def label(kind, idx):
            if kind == "H":
                return f"H({idx[0] + 1},{idx[1] + 1})"
            if kind == "C":
                i, j = pairs[idx[1]]
                return f"C({idx[0] + 1},{i}{j})"
            return f"G({idx[0] + 1})"
        top = [[label(k, i), float(v), 100.0 * v / max(data["LE"], 1e-300)] for v, k, i in rows[:12] if v > 0]
        out.append(table(["largest entries", "contribution", "% of LE"], top))
        if args.plot:
            out.append(f"\nheatmap written to {args.plot}")
        return "\n".join(out)
    return emit(args, data, text)
