#!/usr/bin/env python
"""Serial against ``--jobs N``: a parameter sweep and a design multistart.

The serial run of each workload is the reference; the parallel runs are reported in seconds
and as ratios to it, with the worker start-up (``cold``: the first parallel map of the
process, which starts the forkserver and imports the task's module once) and without it
(``warm``: the same map again).  Also checks that every parallel result equals the serial
one.  On a machine with N free cores expect a warm ratio near 1/N for tasks of more than
about 0.1 s each; on a busy or 2-core machine the ratio tells how much contention there is.
``--json`` for machine output.
"""
from __future__ import annotations

import argparse
import functools
import json
import os
import sys
import time
import warnings

import numpy as np

from linearity.design import load_design
from linearity.design.solve import solve_design
from linearity.design.variables import build_problem
from linearity.index.le import LinearityIndex
from linearity.model.robot import load_robot
from linearity.simulation import sweep as S
from linearity.simulation.controllers import make_controller

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _time(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--points", type=int, default=20, help="sweep points (default 20)")
    ap.add_argument("--time", type=float, default=20.0, help="simulated seconds per point")
    ap.add_argument("--starts", type=int, default=200, help="design starts (default 200)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    robot = load_robot("odtu_aselsan")
    make = functools.partial(make_controller, "pd", kp=[10.0] * 3, kv=[1.0] * 3)
    values = 0.5 * np.arange(1, a.points + 1)
    steps = np.radians([30, 45, 60])

    def sweep(jobs):
        return S.sweep_parameter(robot, "M3", values, make, steps, t_final=a.time, jobs=jobs).rows

    spec = load_design(os.path.join(ROOT, "studies", "designs", "odtu_aselsan_attachment.toml"))
    problem = build_problem(spec, robot, LinearityIndex(robot, **spec.index_options()))

    def starts(jobs):
        res = solve_design(problem, multistart=a.starts, seed=1, jobs=jobs)
        return [(o.le, o.status, o.iterations, o.x.tobytes()) for o in res.starts]

    out = {"cores": os.cpu_count(), "load_average": os.getloadavg()[0], "jobs": a.jobs, "cases": []}
    for name, fn, size in ((f"sweep: {a.points} points x {a.time:g} s PD, odtu_aselsan", sweep, a.points),
                           (f"optimize: {a.starts} starts, odtu_aselsan_attachment", starts, a.starts)):
        t1, r1 = _time(lambda: fn(1))
        tc, rc = _time(lambda: fn(a.jobs))
        tw, rw = _time(lambda: fn(a.jobs))
        out["cases"].append({"case": name, "tasks": size, "serial_s": t1, "parallel_cold_s": tc,
                             "parallel_warm_s": tw, "ratio_cold": tc / t1, "ratio_warm": tw / t1,
                             "equal": r1 == rc == rw})
    if a.json:
        json.dump(out, sys.stdout, indent=2)
        print()
        return 0
    print(f"{out['cores']} cores, load average {out['load_average']:.1f}, --jobs {a.jobs}")
    print(f"{'case':<52} {'serial':>8} {'cold':>8} {'warm':>8} {'cold/ser':>9} {'warm/ser':>9}  equal")
    for c in out["cases"]:
        print(f"{c['case']:<52} {c['serial_s']:>7.2f}s {c['parallel_cold_s']:>7.2f}s "
              f"{c['parallel_warm_s']:>7.2f}s {c['ratio_cold']:>9.2f} {c['ratio_warm']:>9.2f}  {c['equal']}")
    return 0 if all(c["equal"] for c in out["cases"]) else 1


if __name__ == "__main__":
    sys.exit(main())
