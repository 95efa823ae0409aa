#!/usr/bin/env python
"""Serial against ``--jobs 2`` and Dask: a 200-point parameter sweep and a 32-start design.

Each workload runs four ways, and each parallel way is reported in seconds, as its speed-up
over the serial run (serial / parallel: 2 on two free cores is the ideal) and with the
overhead per task that :func:`linearity._util.parallel.parallel_stats` measures, and the
seconds the tasks took on the workers over the serial seconds ("work/serial": above 1, the
same work ran slower there, because other work shared the cores):

* serial (in this process);
* ``jobs=2``: two local worker processes (the forkserver and its imports included);
* a ``dask.distributed.LocalCluster`` with 2 worker processes of 1 thread each;
* a ``dask scheduler`` and a ``dask worker --nworkers 2 --nthreads 1`` started here as
  separate processes and reached through their scheduler file, as on a real cluster.

The design is ``panda_springs_nonadjacent`` (``--design`` for another): see :data:`DESIGN` for why.
Last, the machinery's own cost: 50, then 250 tasks that do nothing give the overhead per task
(the slope of the wall time, in worker-seconds) and the fixed cost.
Before and after, :func:`capacity` measures what the machine gives two processes at all, and
:func:`design_halves` what it gives the design's own work: two independent processes solving
every other start at once, no machinery between them.
Sweep points and design starts are batched into tasks of at least about 0.1 s
(``MIN_TASK_S``); every parallel result is checked to equal the serial one.  Timings on a
machine shared with other work are inflated: the load average is printed with them.
``--json`` for machine output.
"""
from __future__ import annotations

import argparse
import contextlib
import functools
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from linearity._util import parallel as P
from linearity._util.parallel import parallel_stats
from linearity.design import load_design
from linearity.design.solve import solve_design
from linearity.design.spec import build_index
from linearity.design.variables import build_problem
from linearity.model.robot import load_robot
from linearity.simulation import sweep as S
from linearity.simulation.controllers import make_controller

ROOT = Path(__file__).resolve().parents[1]
#: The design workload: the Panda with three springs across non-adjacent joints.  Its starts
#: take about 1.2 s each (32 starts: ~38 s serially, almost all of it in IPOPT), so the
#: parallel part dominates.  ``ur5_balance_both`` (used before) spends ~1 s of its 3-7 s in the
#: starts and the rest building the problem, so two workers cannot give it much (1.12x on a free
#: machine); the ODTÜ attachment design solves a start in ~7 ms: no parallel run pays off there.
DESIGN = "panda_springs_nonadjacent"


@contextlib.contextmanager
def local_cluster(n: int):
    """The address of a LocalCluster with ``n`` single-threaded worker processes."""
    import distributed
    with distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as c:
        yield c.scheduler_address


@contextlib.contextmanager
def scheduler_and_worker(n: int):
    """A ``dask scheduler`` and a ``dask worker`` with ``n`` processes, as separate commands;
    yields the scheduler file, stops both at the end."""
    with tempfile.TemporaryDirectory() as d:
        sf = os.path.join(d, "scheduler.json")
        dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
        procs = [subprocess.Popen(dask + ["--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                          "--scheduler-file", sf], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)]
        try:
            while not (os.path.isfile(sf) and os.path.getsize(sf)):
                time.sleep(0.1)
            procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker",
                                           "--scheduler-file", sf, "--nworkers", str(n), "--nthreads", "1",
                                           "--no-dashboard"], stdout=subprocess.DEVNULL,
                                          stderr=subprocess.DEVNULL))
            from distributed import Client
            with Client(scheduler_file=sf, timeout="30s") as c:
                c.wait_for_workers(n, timeout=120)
            yield sf
        finally:
            for p in reversed(procs):
                p.terminate()
            for p in procs:
                with contextlib.suppress(subprocess.TimeoutExpired):
                    p.wait(20)


_SPIN = "import time\nt = time.perf_counter()\nx = 0\nfor i in range(8_000_000): x += i\nprint(time.perf_counter() - t)"


def capacity() -> float:
    """What the machine gives two processes now, in units of one: a pure-Python loop run alone,
    then twice at once in two processes; 2 × alone / together (2.0 on two free cores, about 1.0
    when other work leaves one core's worth).  No parallel run can beat it."""
    def run(n: int) -> float:
        procs = [subprocess.Popen([sys.executable, "-c", _SPIN], stdout=subprocess.PIPE, text=True)
                 for _ in range(n)]
        return max(float(p.communicate()[0]) for p in procs)
    return 2 * run(1) / run(2)


_HALF = """
import sys, time, pathlib
sys.path.insert(0, {root!r})
from linearity.design import load_design
from linearity.design.solve import Solver, _starts
from linearity.design.spec import build_index
from linearity.design.variables import build_problem
from linearity.model.robot import load_robot
spec = load_design({path!r})
arm = load_robot(spec.model, lock=spec.lock, gravity=spec.gravity)
problem = build_problem(spec, arm, build_index(spec, arm))
solver = Solver(problem)
mine = _starts(problem, {starts}, 1)[{k}::2]
pathlib.Path({ready!r}).touch()
while not pathlib.Path({go!r}).exists():
    time.sleep(0.01)
t = time.perf_counter()
for x0 in mine:
    solver.run(x0)
print(time.perf_counter() - t)
"""


def design_halves(starts: int, design_name: str = DESIGN) -> list[float]:
    """What two processes do with the design's own work, with no machinery between them: two
    independent processes (each builds the problem first, untimed), then each solves every
    other start at the same moment; each one's seconds.  Their mean is what a perfectly
    balanced split would take on this machine now (two IPOPT processes at once may each iterate
    slower than one alone: shared caches, memory, a host's other tenants); the larger is what
    this static split took."""
    path = str(ROOT / "studies" / "designs" / f"{design_name}.toml")
    with tempfile.TemporaryDirectory() as d:
        go = os.path.join(d, "go")
        procs = []
        for k in (0, 1):
            code = _HALF.format(root=str(ROOT), path=path, starts=starts, k=k, ready=os.path.join(d, f"r{k}"), go=go)
            procs.append(subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                                          stderr=subprocess.DEVNULL))
        while not all(os.path.exists(os.path.join(d, f"r{k}")) for k in (0, 1)):
            if any(p.poll() is not None for p in procs):
                raise RuntimeError("a half of the design split failed")
            time.sleep(0.01)
        open(go, "w").close()
        return [float(p.communicate()[0].split()[-1]) for p in procs]


def _timed(fn, **kw):
    parallel_stats(reset=True)
    t = time.perf_counter()
    out = fn(**kw)
    return time.perf_counter() - t, out, parallel_stats()


def workloads(points: int, duration: float, starts: int, design_name: str = DESIGN):
    robot = load_robot("odtu_aselsan")
    make = functools.partial(make_controller, "pd", kp=[10.0] * 3, kv=[1.0] * 3)
    values = np.linspace(0.0, 10.0, points)
    steps = np.radians([30, -45, -60])

    def sweep(**kw):
        return S.sweep_parameter(robot, "M3", values, make, steps, t_final=duration, force=True, **kw).rows

    spec = load_design(str(ROOT / "studies" / "designs" / f"{design_name}.toml"))
    arm = load_robot(spec.model, lock=spec.lock, gravity=spec.gravity)
    problem = build_problem(spec, arm, build_index(spec, arm))

    def design(**kw):
        res = solve_design(problem, multistart=starts, seed=1, **kw)
        return [(o.le, o.status, o.iterations, o.x.tobytes()) for o in res.starts]
    return [(f"sweep: {points} points x {duration:g} s PD, odtu_aselsan", sweep),
            (f"design: {starts} starts, {design_name}", design)]


def overhead_probe(kw: dict, short: int = 50, long: int = 250) -> dict:
    """The cost of the machinery itself: ``short`` then ``long`` tasks that do nothing
    (``time.sleep(0)``, one a task, not batched) on the processes or the cluster.  The wall time
    grows with the task count: the slope times the workers is the overhead per task in
    worker-seconds, what is left at zero tasks the fixed cost (workers starting, a client)."""
    walls = []
    for n in (short, long):
        t = time.perf_counter()
        if "jobs" in kw:
            P._process_map(time.sleep, [0.0] * n, P._NO_SHARED, kw["jobs"], None, None)
        else:
            P._dask_map(time.sleep, [0.0] * n, P._NO_SHARED, kw["scheduler"], None, None)
        walls.append(time.perf_counter() - t)
    per_task = (walls[1] - walls[0]) / (long - short) * 2
    return {"per_task_s": per_task, "fixed_s": walls[0] - per_task / 2 * short}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=200, help="sweep points (default 200)")
    ap.add_argument("--duration", type=float, default=5.0, help="simulated seconds per point (default 5)")
    ap.add_argument("--starts", type=int, default=32, help="design starts (default 32)")
    ap.add_argument("--design", default=DESIGN, help=f"design of studies/designs/ (default {DESIGN})")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    os.environ["LINEARITY_MIN_PARALLEL_S"] = "0"   # measure the workers even where they would not pay
    out = {"cores": os.cpu_count(), "load_average": os.getloadavg()[0], "capacity": capacity(), "cases": []}
    cases = workloads(a.points, a.duration, a.starts, a.design)
    serial = []
    for name, fn in cases:
        t1, r1, _ = _timed(fn)
        row = {"case": name, "serial_s": t1, "ways": {}}
        if name.startswith("design"):
            row["halves_s"] = design_halves(a.starts, a.design)
        out["cases"].append(row)
        serial.append(r1)
    out["overhead"] = {}
    # each way alone on the machine: an idle Dask cluster's processes (heartbeats, monitors)
    # slowed the other ways' IPOPT starts by about a fifth when they ran beside it
    for way, cluster in (("jobs 2", None), ("LocalCluster 2", local_cluster), ("scheduler + worker",
                                                                           scheduler_and_worker)):
        with contextlib.ExitStack() as stack:
            kw = {"jobs": 2} if cluster is None else {"scheduler": stack.enter_context(cluster(2))}
            for row, (_name, fn), r1 in zip(out["cases"], cases, serial):
                t, r, st = _timed(fn, **kw)
                row["ways"][way] = {"s": t, "speedup": row["serial_s"] / t, "equal": r == r1,
                                    "tasks": st and st["tasks"],
                                    "overhead_per_task_s": st and st["overhead_per_task_s"],
                                    # > 1: the same work took longer on the workers (cores shared)
                                    "work_over_serial": st and st["work_s"] / row["serial_s"]}
            out["overhead"][way] = overhead_probe(kw)
    out["load_average_after"] = os.getloadavg()[0]
    out["capacity_after"] = capacity()
    if a.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    else:
        print(f"{out['cores']} cores, load average {out['load_average']:.2f} before, "
              f"{out['load_average_after']:.2f} after (timings on a busy machine are inflated)")
        print(f"two processes get {out['capacity']:.2f}x one process's throughput before, "
              f"{out['capacity_after']:.2f}x after (2 on two free cores): no speed-up can beat that")
        print(f"{'case':<46} {'way':<20} {'seconds':>8} {'speed-up':>9} {'tasks':>6} {'ms/task':>8} "
              f"{'work/serial':>11}  equal")
        for c in out["cases"]:
            print(f"{c['case']:<46} {'serial':<20} {c['serial_s']:>8.2f} {1.0:>9.2f}")
            if "halves_s" in c:
                h = c["halves_s"]
                print(f"{'':<46} {'two halves at once':<20} {max(h):>8.2f} {c['serial_s'] / max(h):>9.2f}   "
                      f"(two processes, every other start, no machinery: {h[0]:.2f} s and {h[1]:.2f} s; "
                      f"balanced {c['serial_s'] / (sum(h) / 2):.2f}x)")
            for way, w in c["ways"].items():
                print(f"{'':<46} {way:<20} {w['s']:>8.2f} {w['speedup']:>9.2f} {w['tasks']:>6} "
                      f"{1e3 * w['overhead_per_task_s']:>8.1f} {w['work_over_serial']:>11.2f}  {w['equal']}")
        print("overhead of the machinery (50, then 250 tasks that do nothing, on 2 workers):")
        for way, o in out["overhead"].items():
            print(f"  {way:<20} {1e3 * o['per_task_s']:6.1f} ms per task, {o['fixed_s']:5.2f} s fixed "
                  "(workers starting, shared data)")
    return 0 if all(w["equal"] for c in out["cases"] for w in c["ways"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
