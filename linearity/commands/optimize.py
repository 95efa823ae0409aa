"""``linearity optimize DESIGN.toml --out DIR [--json]``: minimise the Linearity Index over a
design specification with IPOPT; write the report (JSON), the optimised URDF and the plots."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from ._common import emit, jsonable
from ._parallel import add_parallel_args


def add_parser(sub) -> None:
    p = sub.add_parser("optimize", help="design for linear dynamics: minimise LE over a TOML design "
                                        "(free link parameters, bolt-on bodies) with IPOPT")
    p.add_argument("design", metavar="DESIGN.toml", help="design specification (see studies/designs/README.md)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="folder for report.json, the optimised URDF and the plots (default out/<design>)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--multistart", type=int, default=None, metavar="K",
                   help="number of starts when positions are free (default: the design's solve.multistart)")
    p.add_argument("--html", action="store_true",
                   help="also write DIR/report.html: tables, contributions, 3D view (one offline file)")
    p.add_argument("--json", action="store_true", help="machine-readable report on stdout")
    add_parallel_args(p, "starts")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..design import load_design
    from ..errors import UserError
    from ..files import output_folder

    quiet = bool(args.json)

    def say(msg: str) -> None:
        if not quiet:
            print(f"linearity optimize: {msg}", file=sys.stderr, flush=True)

    spec = load_design(args.design)
    if args.multistart is not None:
        if args.multistart < 1:
            raise UserError("--multistart must be a positive integer")
        spec.multistart = args.multistart
    out = Path(args.out) if args.out else Path("out") / spec.name
    # the folder is a unit: staged, locked against a concurrent run, moved into place at the
    # end with a manifest; files of the previous optimize run there are replaced or removed
    with output_folder(out, "optimize") as run:
        return _run(args, spec, out, run, say, quiet)


def _run(args, spec, out: Path, run, say, quiet) -> int:
    from ..design.spec import build_index
    from ..design.report import report_dict, report_text
    from ..design.solve import solve_design
    from ..design.urdf_out import write_urdf
    from ..files import atomic_write
    from ..design.variables import build_problem
    from ..errors import UserError
    from ..models import load_robot
    say(f"loading {spec.model}")
    robot = load_robot(spec.model, lock=spec.lock, gravity=spec.gravity)
    say("building the Linearity Index")
    index = build_index(spec, robot)
    problem = build_problem(spec, robot, index)
    say(f"solving: {problem.n_vars} variables, {len(problem.constraints)} constraints"
        + ("" if problem.convex else f", {spec.multistart} starts"))
    from ..progress import Progress
    with Progress("linearity optimize", enabled=False if quiet else None) as bar:  # TTY only
        res = solve_design(problem, progress=bar.note if bar.enabled else None, jobs=args.jobs,
                           scheduler=args.scheduler, force=args.force)
    rep = report_dict(res)
    # the optimised URDF, and its check: reload, recompute LE
    from ..files import safe_name
    urdf_name = safe_name(f"{robot.name}_{spec.name}", "URDF name (model and design name)")
    staged_urdf = run.path(f"{urdf_name}.urdf")
    urdf_path = run.final(staged_urdf)
    write_urdf(robot, res.pi_after, staged_urdf, name=urdf_name)
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        back = load_robot(str(staged_urdf), lock=robot.locked, gravity=robot.gravity)
    le_back = build_index(spec, back, region=index.region).value()
    rep["urdf"] = {"path": str(urdf_path), "load_with_lock": list(robot.locked), "LE_reloaded": le_back,
                   "difference": le_back - res.le_after}
    if abs(le_back - res.le_after) > 1e-9 * max(1.0, abs(res.le_after)):
        raise UserError(f"the written URDF {urdf_path} gives LE = {le_back:.12g}, not the optimum "
                        f"{res.le_after:.12g}; report this as a bug")
    figs = []
    if not args.no_plots:
        from ..design.plots import contributions_plot, parameters_plot
        for fn, name in ((contributions_plot, "contributions.png"), (parameters_plot, "parameters.png")):
            p = fn(rep, run.path(name))
            if p is not None:
                figs.append(str(run.final(p)))
    rep["figures"] = figs
    atomic_write(run.path("report.json"), json.dumps(jsonable(rep), indent=2) + "\n")
    rep["report"] = str(out / "report.json")
    if args.html:  # presentation hook (linearity.view.design_report)
        from ..view.design_report import write_html_report
        figs.append(str(write_html_report(jsonable(rep), robot, res.robot_after, out / "report.html", spec=spec)))
    return emit(args, rep, lambda: report_text(rep) + f"\n\nwrote {out / 'report.json'}, {urdf_path}"
                + "".join(f", {f}" for f in figs))
