"""The ordered map: serial, local processes and Dask give the same results in the same order;
errors as the serial loop raises them; Ctrl-C stops it."""
from __future__ import annotations

import builtins
import os

import _support.parallel_tasks as T
import pytest

from linearity._util import interrupts
from linearity._util.errors import UserError
from linearity._util.parallel import batch_size, check_jobs, dask_client, min_parallel_s, ordered_map, parallel_stats
from linearity.cli._parallel import parallel_text


def test_serial_and_processes_equal_the_loop():
    xs = [0.5 * k - 3 for k in range(13)]
    want = [T.square(x) for x in xs]
    assert ordered_map(T.square, xs) == want
    assert ordered_map(T.square, xs, jobs=2) == want
    shared = (2.0, -1.0)
    got = ordered_map(T.affine, xs, shared=shared, jobs=2)
    assert [v for _, v in got] == [2.0 * x - 1.0 for x in xs]
    assert len({pid for pid, _ in got}) >= 1
    assert ordered_map(T.square, [], jobs=2) == []


def test_progress_and_results_are_reported_in_this_process():
    seen, bar = {}, []
    out = ordered_map(T.square, range(6), jobs=2, on_result=lambda i, r: seen.__setitem__(i, r),
                      progress=lambda d, n: bar.append((d, n)))
    assert out == [k * k for k in range(6)]
    assert seen == {k: k * k for k in range(6)}
    assert [d for d, _ in bar] == list(range(1, 7)) and {n for _, n in bar} == {6}


def test_batch_size_aims_at_a_tenth_of_a_second_and_keeps_workers_busy():
    assert batch_size(0.001, 1000, 2) == 100        # 100 items of 1 ms: 0.1 s a task
    assert batch_size(0.001, 100, 2) == 25          # but at least two tasks a worker
    assert batch_size(0.5, 1000, 2) == 1            # slow items go one by one
    assert batch_size(0.0, 0, 2) == 1


def test_fast_items_go_in_batches_with_the_same_results_and_callbacks():
    xs = list(range(400))
    seen: dict = {}
    parallel_stats(reset=True)
    out = ordered_map(T.square, xs, jobs=2, on_result=lambda i, r: seen.__setitem__(i, r))
    assert out == [x * x for x in xs] and seen == {x: x * x for x in xs}
    st = parallel_stats()
    assert st is not None and st["items"] == 400 and st["workers"] == 2
    # 2 timed here; the last 2 taken as one task by one worker meanwhile (this process is the
    # other); the other 396 in batches of at most 396 / (2 x 2)
    assert st["tasks"] == 4 + 1 and st["batch"] == 99
    assert parallel_stats(reset=True) is None and parallel_stats() is None


def test_workers_take_the_last_items_while_the_first_are_timed_here():
    # 8 items of 0.4 s on 2 workers: items 0 and 1 are timed in this process; meanwhile one
    # worker takes 6 and 7 instead of waiting for that timing (this process is the other: no
    # more than 2 compute at once)
    out = ordered_map(T.timed_sleep, range(8), shared=0.4, jobs=2)
    here = os.getpid()
    assert [pid for pid, _, _ in out[:2]] == [here, here]
    assert all(pid != here for pid, _, _ in out[2:])
    head_end = out[1][2]
    early = [k for k in range(2, 8) if out[k][1] < head_end]
    assert set(early) == {6, 7}, early
    assert out[6][0] == out[7][0]                              # one worker took both
    assert all(out[k][1] >= head_end - 0.05 for k in range(2, 6))   # the others wait for the timing


def test_work_too_short_to_pay_runs_serially_with_a_note(monkeypatch):
    monkeypatch.delenv("LINEARITY_MIN_PARALLEL_S")   # the default: 1 s
    assert min_parallel_s() == 1.0
    seen, bar = {}, []
    parallel_stats(reset=True)
    out = ordered_map(T.affine, range(20), shared=(2.0, 1.0), jobs=2,
                      on_result=lambda i, r: seen.__setitem__(i, r), progress=lambda d, n: bar.append((d, n)))
    assert [v for _, v in out] == [2.0 * x + 1.0 for x in range(20)]
    assert {pid for pid, _ in out} == {os.getpid()}            # no worker was started
    assert sorted(seen) == list(range(20)) and bar == [(d, 20) for d in range(1, 21)]
    st = parallel_stats()
    assert st is not None and st["mode"] == "serial" and st["serial_items"] == 20 and st["asked"] == "processes"
    assert 0 <= st["estimate_s"] < 1.0
    line = parallel_text(st)
    assert line.startswith("parallel: not used for 20 items") and "\n" not in line and "serially" in line
    parallel_stats(reset=True)


def test_min_parallel_s_from_the_environment(monkeypatch):
    for text, want in (("0", 0.0), ("2.5", 2.5), ("-1", 1.0), ("nan", 1.0), ("x", 1.0), ("", 1.0)):
        monkeypatch.setenv("LINEARITY_MIN_PARALLEL_S", text)
        assert min_parallel_s() == want


def test_short_tasks_that_do_not_pay_get_a_note():
    st = {"mode": "processes", "workers": 2, "items": 40, "tasks": 20, "batch": 2, "wall_s": 0.5,
          "work_s": 0.4, "speedup": 0.8, "overhead_per_task_s": 0.02, "serial_maps": 0}
    lines = parallel_text(st).splitlines()
    assert len(lines) == 2 and "0.8" in lines[0] and "20 ms on average" in lines[1]
    assert len(parallel_text(dict(st, work_s=4.0, speedup=1.8)).splitlines()) == 1


@pytest.mark.parametrize("jobs", [1, 2])
def test_first_failure_in_order_is_raised(jobs):
    with pytest.raises(UserError, match="task 3 failed"):
        ordered_map(T.fail_from, range(8), shared=3, jobs=jobs)


def test_unpicklable_task_is_a_clear_error():
    with pytest.raises(UserError, match="not picklable"):
        ordered_map(lambda x: x, range(3), jobs=2)
    with pytest.raises(UserError, match="not picklable"):
        ordered_map(T.affine, range(3), shared=lambda: 0, jobs=2)


@pytest.mark.parametrize("jobs, scheduler", [(0, None), (-1, None), (True, None), (2.5, None), (2, "tcp://x:1")])
def test_bad_jobs(jobs, scheduler):
    with pytest.raises(UserError):
        check_jobs(jobs, scheduler)


def test_a_swallowed_interrupt_stops_the_serial_map():
    ran = []
    with pytest.raises(KeyboardInterrupt):
        ordered_map(T.swallow_sigint, range(5), on_result=lambda i, r: ran.append(i))
    assert ran == []                       # stopped right after the first task
    assert interrupts.received() is not None


def test_missing_dask_names_the_extra(monkeypatch):
    real = builtins.__import__

    def fake(name, *a, **k):
        if name.startswith(("dask", "distributed")):
            raise ImportError(name)
        return real(name, *a, **k)
    monkeypatch.setattr(builtins, "__import__", fake)
    with pytest.raises(UserError, match=r"linearity\[dask\]"):
        dask_client("tcp://127.0.0.1:1")


# ----------------------------------------------------------------------------- Dask
@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as c:
        yield c


def test_dask_equals_serial(cluster):
    xs = list(range(-4, 9))
    assert ordered_map(T.square, xs, scheduler=cluster.scheduler_address) == [x * x for x in xs]
    got = ordered_map(T.affine, xs, shared=(3.0, 1.0), scheduler=cluster.scheduler_address)
    assert [v for _, v in got] == [3.0 * x + 1.0 for x in xs]
    with pytest.raises(UserError, match="task 3 failed"):
        ordered_map(T.fail_from, range(8), shared=3, scheduler=cluster.scheduler_address)


def test_dask_workers_take_the_last_items_while_the_first_are_timed_here(cluster):
    out = ordered_map(T.timed_sleep, range(8), shared=0.4, scheduler=cluster.scheduler_address)
    head_end = out[1][2]
    early = [k for k in range(2, 8) if out[k][1] < head_end]
    assert set(early) == {6, 7}, early                   # one thread of the two
    assert all(out[k][1] >= head_end - 0.05 for k in range(2, 6))


def test_unreachable_scheduler_is_a_clear_error():
    pytest.importorskip("distributed")
    with pytest.raises(UserError, match="cannot reach"):
        dask_client("tcp://127.0.0.1:9", timeout=0.5)


def test_workers_preload_the_task_module_and_what_its_shared_data_needs():
    import functools
    import pickle

    import numpy as np

    from linearity._util import parallel as P
    from linearity.simulation import sweep as S
    task = functools.partial(P._batch_shared, T.affine)          # the batching wrapper hides the task
    mods = P._modules(task, pickle.dumps(np.zeros(3), protocol=pickle.HIGHEST_PROTOCOL))
    assert "_support.parallel_tasks" in mods and "numpy" in mods and "functools" not in mods
    mods = P._modules(functools.partial(P._batch_shared, S._point_row), None)
    assert "linearity.simulation.sweep" in mods and "scipy.integrate" in mods   # its WORKER_IMPORTS


def test_the_resource_tracker_started_by_a_pool_keeps_its_warnings_to_itself():
    """A pool puts the resource tracker's filter into PYTHONWARNINGS before the tracker starts
    (after an interrupt it unlinks the killed workers' semaphores once this process is gone, and
    warned below the command's last line); a Python started with that environment drops the
    tracker's warnings and keeps every other."""
    import subprocess
    import sys

    from linearity._util.parallel import TRACKER_FILTER
    xs = [0.5 * k for k in range(8)]
    assert ordered_map(T.square, xs, jobs=2) == [T.square(x) for x in xs]
    assert TRACKER_FILTER in os.environ.get("PYTHONWARNINGS", "").split(",")
    code = ("import warnings; warnings.warn(\"resource_tracker: '/mp-x': [Errno 2] No such file\"); "
            "warnings.warn('another warning')")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=dict(os.environ),
                       timeout=60)
    assert "resource_tracker" not in p.stderr and "another warning" in p.stderr
