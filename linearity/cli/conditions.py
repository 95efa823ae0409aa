"""``linearity conditions MODEL --free 2,3``: the exact linear equations for LE = 0."""
from __future__ import annotations

import argparse

from ._common import add_model_args, emit, robot_from_args
from .index import add_index_args, index_from_args


def add_parser(sub) -> None:
    p = sub.add_parser("conditions", help="exact linear conditions on free parameters for LE = 0")
    add_model_args(p)
    p.add_argument("--free", required=True, metavar="LINKS|NAMES",
                   help="free links (1-based, e.g. 2,3) and/or parameter names (e.g. MX2,M3)")
    add_index_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..index.conditions import constant_equations, free_indices, linear_conditions
    from ..model.errors import ModelError
    from ..present.text import conditions_text
    robot = robot_from_args(args)
    links, names = [], []
    toks = [t.strip() for t in args.free.split(",")]
    if "" in toks and toks != [""]:
        raise ModelError(f"--free: entry {toks.index('') + 1} of '{args.free}' is empty; give "
                         "comma-separated links or names without empty entries")
    for tok in (t for t in toks if t):
        if tok.isascii() and tok.isdigit():
            links.append(int(tok))
        else:
            names.append(tok)
    if not links and not names:
        raise ModelError("--free is empty: give links (2,3) or parameter names (MX2,M3)")
    free_indices(robot, links, names)  # validate before the (possibly slow) integration
    li = index_from_args(args, robot)
    cond = linear_conditions(li, links, names)
    data = cond.to_dict()
    if cond.linearisable:
        data["constant_equations"] = constant_equations(li, cond)

    def text() -> str:
        return conditions_text(cond, robot.name, data.get("constant_equations", ()))
    return emit(args, data, text)
