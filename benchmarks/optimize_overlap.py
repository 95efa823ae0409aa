#!/usr/bin/env python
"""What ``linearity optimize`` would take on an idle 2-core machine, from the CPU seconds of
its processes: a load-independent companion to ``benchmarks/commands.py``, whose wall times
on a shared machine measure the other users as much as the command.

The command runs in this process (fork start method, Linux) with the figure worker's steps
timed by each process's own CPU clock: the caller's CPU at the fork, at the hand-over of the
report and at the end; the child's CPU to import matplotlib (ready), and to draw each figure
(the second in a fork of the child).  On two idle cores each process has a core, so the
estimate is ``max(caller at hand-over, fork + child ready) + max(draws)``, or the caller's own
work if that is longer, plus the caller's work after the wait; interpreter start-up before
``main`` is included in the caller's CPU.  The in-process cost (the same command drawing in
one process) is the caller's CPU plus the child's, for comparison.  ``--repeat`` runs; prints
the median.  ``--first-run``: from a copy of the package without bytecode, none written (the
first run after ``pip install -e .``; see ``benchmarks/commands.py``).
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DESIGN = ROOT / "studies" / "designs" / "ur5_springs_nonadjacent.toml"


def _traced_run(out: Path, log: Path) -> list[list]:
    import linearity.present.plot_worker as pw
    from linearity.cli.main import main

    def mark(tag: str) -> None:
        with open(log, "a") as f:
            f.write(json.dumps([os.getpid(), tag, time.process_time()]) + "\n")

    def wrap(fn, before: str, after: str | None = None):
        def inner(*a, **k):
            mark(before)
            r = fn(*a, **k)
            if after:
                mark(after)
            return r
        return inner
    saved = (pw._warm_up, pw._draw, pw.FigureWorker.submit, pw.FigureWorker._wait, pw.FigureWorker._fork)
    pw._warm_up = wrap(pw._warm_up, "child-start", "child-ready")
    pw._draw = wrap(pw._draw, "draw-start", "draw-end")
    pw.FigureWorker.submit = wrap(pw.FigureWorker.submit, "submit")
    pw.FigureWorker._wait = wrap(pw.FigureWorker._wait, "wait-start", "wait-end")
    pw.FigureWorker._fork = wrap(pw.FigureWorker._fork, "fork")
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            rc = main(["optimize", str(DESIGN), "--out", str(out), "--json"])
    finally:
        (pw._warm_up, pw._draw, pw.FigureWorker.submit, pw.FigureWorker._wait, pw.FigureWorker._fork) = saved
    mark("end")
    if rc != 0:
        raise SystemExit(f"optimize failed (exit {rc})")
    return [json.loads(line) for line in open(log)]


def estimate(rows: list[list]) -> dict:
    me = os.getpid()
    caller = {tag: t for pid, tag, t in rows if pid == me}
    others: dict[int, dict] = {}
    for pid, tag, t in rows:
        if pid != me:
            others.setdefault(pid, {})[tag] = t
    child = next(d for d in others.values() if "child-start" in d)
    draws = [d["draw-end"] - d["draw-start"] for d in others.values() if "draw-start" in d]
    ready = caller["fork"] + child["child-ready"] - child["child-start"]
    drawn = max(ready, caller["submit"]) + max(draws)
    idle = max(caller["wait-start"], drawn) + caller["end"] - caller["wait-end"]
    child_cpu = child["child-ready"] - child["child-start"] + sum(draws)
    return {"idle_2_cores_s": idle, "one_process_s": caller["end"] + child_cpu,
            "caller_cpu_s": caller["end"], "child_ready_s": ready, "submit_s": caller["submit"],
            "draws_s": draws}


def _cpu_of(cmd: list[str]) -> float:
    import resource
    import subprocess

    def cpu() -> float:
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime
    c0 = cpu()
    subprocess.run(cmd, check=True)
    return cpu() - c0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--first-run", action="store_true", help="no bytecode of the package")
    args = ap.parse_args(argv)
    if not sys.platform.startswith("linux"):
        raise SystemExit("the estimate needs the fork start method (Linux)")
    import shutil
    import subprocess
    est = []
    src = Path(tempfile.mkdtemp(prefix="linearity-overlap-"))
    env = dict(os.environ, MPLBACKEND="Agg")
    if args.first_run:
        skip = shutil.ignore_patterns("__pycache__", "*.pyc")
        for name in ("linearity", "models"):
            shutil.copytree(ROOT / name, src / name, ignore=skip)
        env.update(PYTHONPATH=str(src), PYTHONDONTWRITEBYTECODE="1")
    for _ in range(args.repeat):   # each run in a fresh interpreter: imports count
        with tempfile.TemporaryDirectory() as d:
            code = (f"import sys; sys.path.insert(0, {str(ROOT / 'benchmarks')!r}); import optimize_overlap as o; "
                    f"import json; print(json.dumps(o.estimate(o._traced_run(__import__('pathlib').Path({d!r}) "
                    f"/ 'o', __import__('pathlib').Path({d!r}) / 'log'))))")
            p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               cwd=src if args.first_run else ROOT, check=True, env=env)
            est.append(json.loads(p.stdout.strip().splitlines()[-1]))
    shutil.rmtree(src, ignore_errors=True)
    idle = statistics.median(e["idle_2_cores_s"] for e in est)
    one = statistics.median(e["one_process_s"] for e in est)
    ref = statistics.median(_cpu_of([sys.executable, "-c", "import numpy, pinocchio"]) for _ in range(args.repeat))
    print(f"optimize ur5_springs_nonadjacent{' (first run)' if args.first_run else ''}, from CPU seconds "
          f"(median of {len(est)}; load average {os.getloadavg()[0]:.2f}; a busy virtual machine inflates CPU "
          f"seconds too, hence the ratio):\n"
          f"  reference (python -c 'import numpy, pinocchio'): {ref:.2f} s CPU\n"
          f"  idle 2 cores, figure process: {idle:.2f} s  ({idle / ref:.2f} × reference; target ≤ 1.5 s: "
          f"{'PASS' if idle <= 1.5 else 'FAIL'})\n"
          f"  all in one process:           {one:.2f} s  ({one / ref:.2f} × reference)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
