"""Design multistarts on local processes and on a Dask cluster equal the serial run, start by
start; past the cap they are refused with an estimate."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from _support import DESIGNS

from linearity._util.errors import UserError
from linearity.design import load_design
from linearity.design.multistart import check_starts, run_starts
from linearity.design.solve import Solver, _starts, solve_design
from linearity.design.variables import build_problem
from linearity.index.le import LinearityIndex
from linearity.model.robot import load_robot


@pytest.fixture(scope="module")
def problem():
    spec = load_design(DESIGNS / "odtu_aselsan_attachment.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(spec.model, lock=spec.lock, gravity=spec.gravity)
        return build_problem(spec, robot, LinearityIndex(robot, **spec.index_options()))


def _key(res):
    return [(o.le, o.status, o.iterations, o.max_violation, o.x.tobytes()) for o in res.starts]


def _solve(problem, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return solve_design(problem, multistart=6, seed=3, **kw)


@pytest.fixture(scope="module")
def serial(problem):
    return _solve(problem)


def test_jobs_equal_serial_start_by_start(problem, serial):
    assert not problem.convex and len(serial.starts) == 6
    par = _solve(problem, jobs=2)
    assert _key(par) == _key(serial)
    assert par.le_after == serial.le_after and np.array_equal(par.pi_after, serial.pi_after)


def test_dask_cluster_equals_serial(problem, serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as c:
        par = _solve(problem, scheduler=c.scheduler_address)
    assert _key(par) == _key(serial)


def test_progress_lines_in_start_order_serially(problem):
    lines = []
    _solve(problem, progress=lines.append)
    assert [ln.split(":")[0] for ln in lines] == [f"start {k}/6" for k in range(1, 7)]


def test_too_many_starts_are_refused_with_an_estimate(problem):
    solver = Solver(problem)
    with pytest.raises(UserError, match=r"5 starts is past the cap of 3: the first took .* s, so "
                                        r"all would take about .*--force"):
        check_starts(solver, problem.x0, 5, max_starts=3)
    check_starts(solver, problem.x0, 5, max_starts=3, force=True)
    check_starts(solver, problem.x0, 3, max_starts=3)
    with pytest.raises(UserError, match="even with --force"):
        check_starts(solver, problem.x0, 2 ** 63 - 1, force=True)


def test_solve_design_refuses_a_million_starts_quickly(problem):
    import time
    t = time.perf_counter()
    with pytest.raises(UserError, match="1000000 starts is past the cap of 1000"):
        _solve_n(problem, 1_000_000)
    assert time.perf_counter() - t < 5
    assert len(run_starts(Solver(problem), _starts(problem, 3, 0))) == 3


def _solve_n(problem, n):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return solve_design(problem, multistart=n)
