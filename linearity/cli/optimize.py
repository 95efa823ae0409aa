"""``linearity optimize DESIGN.toml --out DIR [--json]``: minimise the Linearity Index (or the
torque index) over a design specification with IPOPT; write the report (JSON), the optimised
URDF, springs.toml (designs with springs), the plots and optionally report.html.  A thin
caller of :func:`linearity.design.optimize`."""
from __future__ import annotations

import contextlib
import re
import sys
import warnings
from pathlib import Path

from ._common import emit
from ._parallel import add_parallel_args, parallel_text


def add_parser(sub) -> None:
    p = sub.add_parser("optimize", help="design for linear dynamics: minimise LE over a TOML design "
                                        "(free link parameters, bolt-on bodies, springs) with IPOPT")
    p.add_argument("design", metavar="DESIGN.toml", help="design specification (see studies/designs/README.md)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="folder for report.json, the optimised URDF, springs.toml and the plots "
                        "(default out/<design>)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--multistart", type=int, default=None, metavar="K",
                   help="number of starts when positions are free (default: the design's solve.multistart)")
    p.add_argument("--html", action="store_true",
                   help="also write DIR/report.html: tables, contributions, 3D view (one offline file)")
    p.add_argument("--json", action="store_true", help="machine-readable report on stdout")
    add_parallel_args(p, "starts")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..present.plot_worker import FigureWorker

    with contextlib.ExitStack() as stack:
        # first of all: the figures' process imports matplotlib while this one loads the model and solves
        plots = False if args.no_plots else stack.enter_context(FigureWorker())
        return _run(args, plots)


#: the load-time consistency warning (model.params): "NAME: link 'L' is not physically consistent: DETAIL"
_LOAD_WARNING = re.compile(r"link '(?P<link>[^']+)' is not physically consistent: (?P<detail>.+)$")


def _replay(caught: list, rep: dict | None, in_report: bool) -> None:
    """The run's warnings on stderr, each once (docs/cli.md): leaving out those the text report
    prints (``in_report``) and a link's load-time consistency warning when the design's own
    warning about that link (what the design does with it) says the same."""
    texts = [str(w.message) for w in caught] + list((rep or {}).get("warnings", []))
    reported = set((rep or {}).get("warnings", [])) if in_report else set()
    for w in caught:
        msg = str(w.message)
        m = _LOAD_WARNING.search(msg)
        if msg in reported or (m and any(t != msg and f"({m['link']})" in t and m["detail"] in t for t in texts)):
            continue
        warnings.showwarning(w.message, w.category, w.filename, w.lineno)


def _run(args, plots) -> int:
    from .._util.errors import UserError
    from .._util.progress import Progress
    from ..design import load_design, optimize
    from ..present.design_text import report_text

    quiet = bool(args.json)

    def say(msg: str) -> None:
        if not quiet:
            print(f"linearity optimize: {msg}", file=sys.stderr, flush=True)

    if args.multistart is not None and args.multistart < 1:
        raise UserError("--multistart must be a positive integer")
    from .._util.parallel import parallel_stats
    parallel_stats(reset=True)
    caught: list[warnings.WarningMessage] = []
    rep: dict | None = None
    try:
        with warnings.catch_warnings(record=True) as caught:   # replayed once each, below
            warnings.simplefilter("always")
            spec = load_design(args.design)
            out = Path(args.out) if args.out else Path("out") / spec.name
            with Progress("linearity optimize", enabled=False if quiet else None) as bar:  # TTY only
                run_ = optimize(spec, out, multistart=args.multistart, plots=plots, html=args.html,
                                progress=None if quiet else say, bar=bar.note if bar.enabled else None,
                                jobs=args.jobs, scheduler=args.scheduler, force=args.force)
        rep = run_.report
    finally:
        _replay(caught, rep, in_report=not quiet)
    written = [rep["report"], *(f for k, f in run_.files.items() if k != "report"), *rep["figures"]]
    par = parallel_stats()
    data = {**rep, "parallel": par} if par else rep
    return emit(args, data, lambda: report_text(rep) + ("\n" + parallel_text(par) if par else "")
                + "\n\nwrote " + ", ".join(written))
