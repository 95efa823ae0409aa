"""``linearity sweep``: vary a parameter (or step through designs), PI and LE for each (Fig. 3.5)."""
from __future__ import annotations

import argparse
from pathlib import Path

from .._util.errors import UserError
from .._util.progress import Progress
from ._common import add_model_args, emit, robot_from_args, table
from ._parallel import add_parallel_args, parallel_text
from .simulate import add_control_args, controller_factory, make_reference, sim_kwargs


def add_parser(sub) -> None:
    p = sub.add_parser("sweep", help="vary a model parameter (e.g. M3 0:10:0.5) or step through "
                                     "designs; PI and LE for each and their rank correlation")
    add_model_args(p, payload=True)
    p.add_argument("--param", metavar="NAME",
                   help="M3 (mass of link 3, kg), X3/Y3/Z3 (CoM, m), XX3 … MZ3 (π entry)")
    p.add_argument("--values", metavar="A:B:STEP|V1,V2,…", help="values of --param, e.g. 0:10:0.5")
    p.add_argument("--rule", default="scale", choices=("scale", "com-inertia"),
                   help="how a mass change moves the inertia: scale the whole link (default) or "
                        "keep the CoM inertia")
    p.add_argument("--designs", nargs="+", metavar="FILE",
                   help="instead of --param: simulate these designs: URDFs with MODEL's joints, or JSON "
                        "π vectors (a list, {\"pi\": …}, or a `linearity optimize --json` report)")
    add_control_args(p)
    p.add_argument("--plot", metavar="FILE", help="write PI against LE (png/pdf/svg)")
    add_parallel_args(p, "points")
    p.set_defaults(func=run)


def _short(s: str, n: int = 70) -> str:
    return s if len(s) <= n else s[: n - 1] + "…"


def _carry_payload(design, args: argparse.Namespace):
    """A design robot with the ``--payload`` of the command (the base robot already carries it)."""
    if not getattr(args, "payload", None):
        return design
    from ..model.payload import parse_payload, with_payload
    return with_payload(design, parse_payload(args.payload, design))


def run(args: argparse.Namespace) -> int:
    from .._util.outputs import outputs
    with outputs("sweep") as files:
        return _run(args, files.file(args.plot, "--plot"))


def _run(args: argparse.Namespace, plot_path) -> int:
    from .._util.parallel import parallel_stats
    from ..simulation.sweep import parse_values, sweep_designs, sweep_parameter
    parallel_stats(reset=True)
    robot = robot_from_args(args)
    make = controller_factory(args, robot.n)
    steps = make_reference(args, robot)
    par = dict(jobs=args.jobs, scheduler=args.scheduler, force=args.force)
    sim = {k: v for k, v in sim_kwargs(args).items() if k != "force"}  # one --force: par carries it
    with Progress("sweep", enabled=None if not args.json else False) as prog:
        if args.designs:
            if args.param:
                raise UserError("give either --param/--values or --designs, not both")
            from ..simulation.sweep import load_design_robot
            designs = [(Path(p).stem, _carry_payload(load_design_robot(p, robot), args)) for p in args.designs]
            res = sweep_designs(designs, make, steps, progress=prog, **par, **sim)
        else:
            if not args.param or not args.values:
                raise UserError("give --param NAME and --values A:B:STEP (or --designs URDF …)")
            values = parse_values(args.values)
            res = sweep_parameter(robot, args.param, values, make, steps, rule=args.rule,
                                  progress=prog, **par, **sim)
    if args.plot:
        from ..present.simulation_plots import plot_pi_le
        plot_pi_le(res.le, res.pi, plot_path,
                   labels=[r["label"] for r in res.rows] if args.designs else None,
                   title=f"{robot.name}: PI against LE")
    data = res.to_dict()
    data["plot"] = args.plot
    data["parallel"] = parallel_stats()

    def text() -> str:
        rows = [[r["label"], "-" if r["LE"] is None else r["LE"], "-" if r["PI"] is None else r["PI"],
                 r["limit_violations"], _short(r["error"] or "")] for r in res.rows]
        c = res.correlation
        out = [table(["variant", "LE", "PI", "limit viol.", "note"], rows)]
        if c["rho"] is None:
            out.append(f"Spearman rank correlation: not defined ({c['n']} usable points)")
        else:
            out.append(f"Spearman rank correlation of PI with LE: rho = {c['rho']:.4f} "
                       f"(p = {c['p_value']:.3g}, {c['n']} points); "
                       + ("PI falls as LE falls" if c["rho"] > 0 else "PI does not fall as LE falls"))
        if data["parallel"]:
            out.append(parallel_text(data["parallel"]))
        if args.plot:
            out.append(f"wrote {args.plot}")
        return "\n".join(out)

    return emit(args, data, text)
