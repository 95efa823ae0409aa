"""Argument and output helpers shared by the subcommands."""
from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any, Callable

import numpy as np

from ..models import Robot, load_robot, parse_list


def add_model_args(p: argparse.ArgumentParser, gravity: bool = True) -> None:
    """MODEL, --lock, --strict, --gravity, --json."""
    p.add_argument("model", metavar="MODEL",
                   help="a name from models/ (odtu_aselsan, planar_3r, puma560), an "
                        "example-robot-data name (ur5, panda, …) or a URDF path")
    p.add_argument("--lock", metavar="J1,J2",
                   help="joints to lock at 0 (comma list); 'none' locks nothing; default: the "
                        "robot's own (e.g. panda's fingers)")
    p.add_argument("--strict", action="store_true",
                   help="physically inconsistent links are an error, not a warning")
    if gravity:
        p.add_argument("--gravity", metavar="GX,GY,GZ",
                       help="gravity vector in the base frame, m/s² (default 0,0,-9.81)")
    p.add_argument("--springs", metavar="FILE",
                   help="TOML [[spring]] tables (link, point_prev, point, stiffness, free_length): "
                        "linear springs between two links of a branch (docs/springs.md), added to G")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")


def robot_from_args(args: argparse.Namespace) -> Robot:
    lock = None
    if getattr(args, "lock", None):
        lock = [] if args.lock.strip().lower() == "none" else [s.strip() for s in args.lock.split(",") if s.strip()]
    g = None
    if getattr(args, "gravity", None):
        g = parse_list(args.gravity, "--gravity", 3)
    robot = load_robot(args.model, lock=lock, strict=getattr(args, "strict", False), gravity=g)
    if getattr(args, "springs", None):
        from ..springs import check_springs, load_springs
        robot.springs = check_springs(robot, load_springs(args.springs))
    return robot


def jsonable(x: Any) -> Any:
    """numpy → plain Python, non-finite floats → None."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def emit(args: argparse.Namespace, data: dict, text: Callable[[], str]) -> int:
    """Print ``data`` as JSON with ``--json``, else the human text."""
    if getattr(args, "json", False):
        json.dump(jsonable(data), sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(text().rstrip("\n") + "\n")
    return 0


def table(headers: list[str], rows: list[list[Any]], floatfmt: str = "{:.6g}") -> str:
    """A plain fixed-width table."""
    def fmt(v: Any) -> str:
        if isinstance(v, (float, np.floating)):
            return floatfmt.format(float(v))
        return str(v)
    cells = [[fmt(v) for v in r] for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(headers)]
    line = "  ".join(h.ljust(w) for h, w in zip(headers, widths))
    out = [line, "  ".join("-" * w for w in widths)]
    out += ["  ".join(c.rjust(w) if _numeric(c) else c.ljust(w) for c, w in zip(r, widths)) for r in cells]
    return "\n".join(out)


def _numeric(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def matrix_text(name: str, m: np.ndarray, fmt: str = "{:12.6g}") -> str:
    m = np.atleast_2d(m)
    rows = [" ".join(fmt.format(v) for v in r) for r in m]
    return f"{name} =\n" + "\n".join("  " + r for r in rows)
