"""``linearity equations MODEL``: closed-form equations of motion by the native LD engine."""
from __future__ import annotations

import argparse
import sys

from .._util.errors import UserError
from ._common import add_model_args, emit, robot_from_args


def add_parser(sub) -> None:
    p = sub.add_parser(
        "equations",
        help="closed-form H, C, G and the equations of motion (Lipkin-Duffy derivation)",
        description="Derive H(q) q'' + C(q) q'^2 + G(q) = tau in closed form from Lagrange's "
                    "equations with the energies in Lipkin-Duffy form (report ch. 2, appendix "
                    "3-4). MODEL may also be a DH table (.toml/.json with [[joint]] type, alpha, "
                    "a, S, theta; 'sym' keeps an entry symbolic).")
    add_model_args(p)
    p.add_argument("--expand", choices=("full", "semi", "none"), default="full",
                   help="full: multiplied out in sines and cosines (default); semi: in LD terms; "
                        "none: in LD terms and their duals")
    p.add_argument("--grouping", action="store_true",
                   help="Gautier-Khalil grouping of the inertial parameters (eq. 2.18-2.19)")
    p.add_argument("--format", choices=("text", "latex", "python", "c"), default="text",
                   help="text: the report's listing (H(i,j) :=, C(i,j), GRPSP(i,1), EQUATION(i,1)); "
                        "latex; python / c: callable functions")
    p.add_argument("--symbolic", choices=("none", "kinematics", "inertia", "all"), default="none",
                   help="which parameters stay symbols (default none: the model's numbers)")
    p.add_argument("--output", "-o", metavar="FILE", help="write to FILE instead of stdout")
    p.set_defaults(func=run)


def _model(args):
    spec = args.model
    if spec.endswith((".toml", ".json")):
        from ..dynamics.ld.dh import load_dh_table
        return load_dh_table(spec)
    return robot_from_args(args)


def run(args: argparse.Namespace) -> int:
    from .._util.outputs import outputs
    with outputs("equations") as files:
        target = files.file(args.output, "--output", stdout=True)  # checked (and locked) before the derivation
        return _run(args, target, files)


def _run(args: argparse.Namespace, target, files) -> int:
    from .._util.atomic import atomic_write
    from ..dynamics.guard import check_equations
    from ..dynamics.ld.api import robot_equations
    model = _model(args)
    check_equations(int(model.n), args.expand)
    quiet = bool(args.json) or not sys.stderr.isatty()

    def progress(msg: str) -> None:
        if not quiet:
            print(f"\r\033[Klinearity equations: {msg}", end="", file=sys.stderr, flush=True)
    try:
        eq, pr = robot_equations(model, level=args.expand, grouping=args.grouping,
                                 symbolic=args.symbolic, progress=progress)
    except MemoryError:
        raise UserError("out of memory while expanding; use --expand semi or none") from None
    if not quiet:
        print("\r\033[K", end="", file=sys.stderr, flush=True)
    if args.json:
        import sympy as sp
        data = {"model": pr.name, "level": eq.level, "grouping": eq.grouping,
                "symbolic": args.symbolic, "term_count": eq.term_count(),
                "ld_terms": {str(s): sp.sstr(v) for s, v in pr.ld_terms()},
                "entries": {name: sp.sstr(pr.sym(e)) for name, e in eq.entries()}}
        return emit(args, data, lambda: "")
    out = pr.render(args.format)
    if target is not None:
        atomic_write(target, out)
        print(f"wrote {args.output} ({eq.term_count()} terms, level {eq.level})", file=sys.stderr)
    else:
        sys.stdout.write(out)
    return 0
