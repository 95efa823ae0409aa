"""The starts of a design solve, serially or in parallel (``--jobs``, ``--scheduler``), with a cap.

:func:`run_starts` is the one hook :func:`~linearity.design.solve.solve_design` calls for its
loop over starts.  Serially it calls :meth:`Solver.run` per start, exactly as before.  In
parallel the IPOPT solver object itself is what travels: CasADi serialises an ``nlpsol``
``Function`` when it is pickled, so the shared payload (:class:`IpoptTask`: the solver and
its bounds) is sent once to each worker, which rebuilds the solver once and keeps it for all
its starts; a task is then one start vector.  The worker returns IPOPT's raw answer and this
process finishes it with :meth:`Solver.outcome` (clipping, violation, LE), so a parallel
multistart equals the serial one start by start, in the same order.

More than :data:`MAX_STARTS` starts are refused unless ``force`` (:func:`check_starts`, before
the start vectors are drawn): the first start is solved, timed, and the error gives the
estimated total time.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._util import interrupts
from .._util.errors import UserError
from .._util.native import limit_solver_threads, solver_malloc
from .._util.parallel import check_jobs, ordered_map

#: Starts allowed without ``force`` (``--force`` on the command line).
MAX_STARTS = 1000
#: Starts allowed at all.
MAX_STARTS_FORCED = 1_000_000

#: What a worker needs to rebuild the shared solver: imported before its first start.
WORKER_IMPORTS = ("casadi",)
_SOLVE_LOCK = threading.Lock()   # threads of one process (a threaded Dask worker) solve in turn


@dataclass
class IpoptTask:
    """What a worker needs to solve one start: the CasADi ``nlpsol`` and its bounds."""

    nlpsol: Any
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray


def solve_start(task: IpoptTask, x0: np.ndarray) -> tuple[dict, dict, float]:
    """One IPOPT solve from ``x0``: (solution arrays, ``{return_status, iter_count}``, seconds)."""
    limit_solver_threads()   # in a worker: one BLAS thread, as in the parent (same iterates)
    with _SOLVE_LOCK, solver_malloc():   # a Dask worker's fixed malloc threshold slowed IPOPT by a fifth
        t0 = time.perf_counter()
        sol = task.nlpsol(x0=x0, lbx=task.lbx, ubx=task.ubx, lbg=task.lbg, ubg=task.ubg)
        dt = time.perf_counter() - t0
        st = task.nlpsol.stats()
    sol = {k: np.asarray(v, dtype=float) for k, v in sol.items()}
    return sol, {"return_status": st.get("return_status", "?"), "iter_count": st.get("iter_count", -1)}, dt


def _run_here(solver, x0: np.ndarray):
    return solver.run(x0)


def _duration(s: float) -> str:
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


def check_starts(solver, x0: np.ndarray, count: int, *, jobs: int | None = 1, scheduler: Any = None,
                 force: bool = False, max_starts: int = MAX_STARTS) -> None:
    """Refuse ``count`` starts past ``max_starts`` unless ``force`` (never past
    :data:`MAX_STARTS_FORCED`), before any start vector is drawn: the start ``x0`` is solved
    and timed, and the one-line error gives the estimated total time."""
    if count > MAX_STARTS_FORCED:
        raise UserError(f"{count} starts: at most {MAX_STARTS_FORCED} even with --force; lower "
                        "solve.multistart (or --multistart)")
    if count <= max_starts or force:
        return
    jobs = check_jobs(jobs, scheduler)
    with interrupts.catching():
        t = solver.run(x0)[0].time_s
    where = "" if jobs == 1 and scheduler is None else (
        f" on {jobs} processes" if scheduler is None else " in one process (divide by the cluster's workers)")
    raise UserError(f"{count} starts is past the cap of {max_starts}: the first took {t:.3g} s, so "
                    f"all would take about {_duration(t * count / jobs)}{where}; lower "
                    "solve.multistart (or --multistart) or pass --force")


def run_starts(solver, starts: Sequence[np.ndarray], *, jobs: int | None = 1, scheduler: Any = None,
               progress: Callable[[str], None] | None = None,
               bar: Callable[[int, int], None] | None = None) -> list[tuple[Any, dict]]:
    """``[solver.run(x0) for x0 in starts]`` — ``(StartOutcome, duals)`` per start, in order —
    serially, on ``jobs`` local processes or on a Dask cluster at ``scheduler``.

    ``progress(message)`` gets one line per finished start; ``bar(done, total)`` a count."""
    starts = list(starts)
    jobs = check_jobs(jobs, scheduler)
    n = len(starts)
    out: list = [None] * n

    def done(i: int, r) -> None:
        if progress:
            o = r[0]
            progress(f"start {i + 1}/{n}: LE = {o.le:.6g} ({o.status}, {o.iterations} iterations)")

    if (jobs == 1 and scheduler is None) or n <= 1:
        return ordered_map(_run_here, starts, shared=solver, on_result=done, progress=bar)

    pr = solver.problem
    task = IpoptTask(solver.solver, np.asarray(pr.lbx, float), np.asarray(pr.ubx, float),
                     np.asarray(solver.lbg, float), np.asarray(solver.ubg, float))

    def finish(i: int, raw) -> None:
        out[i] = solver.outcome(*raw)
        done(i, out[i])

    ordered_map(solve_start, starts, shared=task, jobs=jobs, scheduler=scheduler,
                on_result=finish, progress=bar)
    return out
