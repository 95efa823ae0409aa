"""Argument and output helpers shared by the subcommands (formatting lives in :mod:`linearity.present`)."""
from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING

from .._util.errors import UserError
from .._util.run import stdout_taken
from ..present import dumps, jsonable, matrix_text, table

if TYPE_CHECKING:   # the model (Pinocchio) is imported when a command runs, not to parse its options
    from ..model.robot import Robot

__all__ = ["add_model_args", "robot_from_args", "emit", "jsonable", "table", "matrix_text",
           "add_deprecated_alias", "DeprecatedAlias"]


#: the model options of every command: (flag, argparse keywords); ``--gravity`` is optional
_MODEL_OPTIONS: list[tuple[str, dict]] = [
    ("model", {"metavar": "MODEL", "help": "a name from models/ (odtu_aselsan, planar_3r, puma560), an "
                                           "example-robot-data name (ur5, panda, …) or a URDF path"}),
    ("--lock", {"metavar": "J1,J2",
                "help": "joints to lock at 0 (comma list; their mimic followers are locked too); 'none' "
                        "locks nothing; default: the robot's own (e.g. panda's fingers) and every mimic "
                        "gripper, with a note"}),
    ("--mimic", {"choices": ("lock", "couple"), "default": None,
                 "help": "mimic joints: lock (every mimic gripper is locked at its reference position, "
                         "with a note) or couple (kept as coupled coordinates q = A q_r + b; index, "
                         "dynamics and info only); default: lock, except a URDF where only a mimic "
                         "gripper moves, which stays coupled"}),
    ("--xacro-arg", {"action": "append", "metavar": "NAME:=VALUE", "default": None,
                     "help": "argument of a .xacro model (repeatable); needs the xacro extra"}),
    ("--package-path", {"action": "append", "metavar": "DIR", "default": None,
                        "help": "folder holding ROS packages, for package:// files and $(find …) (repeatable; "
                                "ROS_PACKAGE_PATH is searched too)"}),
    ("--strict", {"action": "store_true", "help": "physically inconsistent links are an error, not a warning"}),
    ("--gravity", {"metavar": "GX,GY,GZ", "help": "gravity vector in the base frame, m/s² (default 0,0,-9.81)"}),
    ("--springs", {"metavar": "FILE",
                   "help": "TOML [[spring]] tables (link, point_prev, point, stiffness, free_length): "
                           "linear springs between two links of a branch (docs/springs.md), added to G"}),
    ("--actuators", {"metavar": "FILE",
                     "help": "per-joint gear ratio, rotor inertia, friction and motor constants: a TOML "
                             "file (docs/actuators.md), an SRDF with <rotor_params>, or 'srdf' for the "
                             "robot's own SRDF"}),
    ("--json", {"action": "store_true", "help": "machine-readable output on stdout"}),
]


class DeprecatedAlias(argparse._StoreAction):
    """An old spelling of an option (docs/cli.md): it stores into the new option's value and
    prints ``linearity: note: OLD is deprecated; use NEW`` on stderr; hidden from ``--help``."""

    def __init__(self, option_strings, dest, new: str = "", **kw):
        self.new = new
        super().__init__(option_strings, dest, **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"linearity: note: {option_string} is deprecated; use {self.new}", file=sys.stderr)
        super().__call__(parser, namespace, values, option_string)


def add_deprecated_alias(p: argparse.ArgumentParser, old: str, new: str) -> None:
    """``old`` keeps working for one release as a spelling of the already registered ``new``
    (same value, type and checks), with a one-line note when used."""
    act = p._option_string_actions[new]
    kw: dict = {"type": act.type} if act.type is not None else {}
    p.add_argument(old, action=DeprecatedAlias, new=new, dest=act.dest, choices=act.choices,
                   metavar=act.metavar, default=argparse.SUPPRESS, help=argparse.SUPPRESS, **kw)


def add_model_args(p: argparse.ArgumentParser, gravity: bool = True, payload: bool = False) -> None:
    """MODEL, --lock, --mimic, --xacro-arg, --package-path, --strict, --gravity, --springs,
    --actuators, --json (``payload``: --payload)."""
    for flag, kw in _MODEL_OPTIONS:
        if gravity or flag != "--gravity":
            p.add_argument(flag, **kw)
    if payload:
        p.add_argument("--payload", metavar="MASS[@LINK[:X,Y,Z]]",
                       help="a point mass (kg) carried by LINK (joint number or link name; default the "
                            "last link) at X,Y,Z (m, in that link's frame; default its origin), added to π")


def robot_from_args(args: argparse.Namespace, coupled_ok: bool = False) -> Robot:
    """The robot the model options name; ``coupled_ok``: the command supports ``--mimic couple``."""
    from ..model.packages import parse_xacro_args
    from ..model.robot import load_robot, parse_list

    lock = None
    if getattr(args, "lock", None):
        lock = [] if args.lock.strip().lower() == "none" else [s.strip() for s in args.lock.split(",") if s.strip()]
    g = None
    if getattr(args, "gravity", None):
        from ..model.robot import check_gravity
        g = check_gravity(parse_list(args.gravity, "--gravity", 3), "--gravity")
    robot = load_robot(args.model, lock=lock, strict=getattr(args, "strict", False), gravity=g,
                       mimic=getattr(args, "mimic", None),
                       xacro_args=parse_xacro_args(getattr(args, "xacro_arg", None)),
                       package_path=getattr(args, "package_path", None))
    if not coupled_ok:
        robot.require_uncoupled(f"linearity {getattr(args, 'command', None) or 'this command'}")
    if getattr(args, "springs", None):
        from ..model.springs import check_springs, load_springs
        robot.springs = check_springs(robot, load_springs(args.springs))
    if getattr(args, "actuators", None):
        from ..model.actuators import actuators_from_option
        robot.actuators = actuators_from_option(args.actuators, robot)
    if getattr(args, "payload", None):
        from ..model.payload import parse_payload, with_payload
        pl = parse_payload(args.payload, robot)
        robot = with_payload(robot, pl)
        args.payload_used = {**pl.to_dict(), "link_name": robot.link_names[pl.link - 1]}   # echoed by emit
    return robot


def payload_line(used: dict) -> str:
    """The payload a command used, one line: ``payload: 5 kg on link 6 (wrist_3_link) at (0, 0,
    0.05) m in that link's frame``."""
    from ..present.tables import display_zeros
    point = display_zeros(used["point"])     # 2e-13 m from merging a fixed frame is 0
    return (f"payload: {used['mass']:g} kg on link {used['link']} ({used['link_name']}) at "
            f"({', '.join(f'{v:g}' for v in point)}) m in that link's frame")


def emit(args: argparse.Namespace, data: dict, text: Callable[[], str]) -> int:
    """Print ``data`` as JSON with ``--json``, else the human text — on stderr when an output
    of the run is standard output (``--csv -``); the ``--payload`` used is echoed (a line
    after the first, ``payload`` in the JSON).  A NaN or infinite number in ``data`` is an
    error (:func:`check_finite`), never printed."""
    check_finite(data)
    out = sys.stderr if stdout_taken() else sys.stdout
    from .._util.text import printable
    used = getattr(args, "payload_used", None)
    if used is not None and isinstance(data, dict):   # every command taking --payload echoes it
        data.setdefault("payload", used)
    if getattr(args, "json", False):
        out.write(dumps(data) + "\n")
    else:
        body = text().rstrip("\n")
        if used is not None:   # after the headline; before a table that opens the text
            lines = body.split("\n")
            at = 0 if len(lines) > 1 and set(lines[1]) <= {"-", " "} else 1
            body = "\n".join(lines[:at] + [payload_line(used)] + lines[at:])
        out.write(printable(body, lines=True) + "\n")
    return 0


def check_finite(data, path: str = "") -> None:
    """Refuse (:class:`UserError`) a result holding NaN or ±inf (an LE, a parameter): the
    inputs are outside their plausible ranges; the message names the entry."""
    import math

    import numpy as np
    stack = [(path, data)]
    while stack:
        where, x = stack.pop()
        if isinstance(x, dict):
            stack += [(f"{where}.{k}" if where else str(k), v) for k, v in x.items()]
        elif isinstance(x, (list, tuple)):
            stack += [(f"{where}[{i}]", v) for i, v in enumerate(x)]
        elif isinstance(x, np.ndarray) and x.dtype.kind == "f":
            if not np.isfinite(x).all():
                raise UserError(f"the result {where} is not finite: an input (model, --region, --weights, "
                                "springs, gravity) is outside its plausible range (docs/errors.md)")
        elif isinstance(x, float) and not math.isfinite(x) and not _allowed_inf(where):
            raise UserError(f"the result {where} is {x}: an input (model, --region, --weights, springs, "
                            "gravity) is outside its plausible range (docs/errors.md)")


def _allowed_inf(where: str) -> bool:
    """Entries where inf is a documented value (an unidentifiable parameter's relative std, a
    condition number of a rank-deficient problem), not a broken result."""
    last = where.rsplit(".", 1)[-1].split("[", 1)[0]
    return last in ALLOWED_INF


#: Result keys whose value may be infinite by definition.
ALLOWED_INF = {"rel_std", "cond", "condition", "condition_number", "z", "std", "kappa", "ratio"}
