"""One ordered map for independent tasks: serial, on local processes, or on a Dask cluster.

``ordered_map(fn, items, shared=S, jobs=N, scheduler=ADDRESS)`` returns
``[fn(S, item) for item in items]`` (``[fn(item) …]`` without ``shared``) — the same values in
the same order whichever way it runs:

* serial (default, ``jobs=1``): in this process, a recorded Ctrl-C checked after every task;
* ``jobs=N``: N local worker processes (:class:`concurrent.futures.ProcessPoolExecutor`
  with a *forkserver* context, *spawn* where there is none: nothing is inherited from this
  process, so CasADi and Pinocchio start clean);
* ``scheduler="tcp://host:8786"`` (or a ``dask.distributed.Client``): an existing Dask cluster
  (``pip install 'linearity[dask]'``).

``fn`` must be a module-level function and ``shared`` and the items picklable.  ``shared``
holds what every task needs (a robot, an index, a serialised solver …): it is pickled once
and sent once to each worker (a process-pool initializer; a Dask ``scatter`` broadcast), so a
worker rebuilds it once and keeps it for all its tasks.

Ctrl-C (or SIGTERM) cancels the pending tasks, kills the local workers and re-raises
:class:`KeyboardInterrupt` (the CLI then exits 130).  Tasks already running on a Dask cluster
cannot be killed from here; they are cancelled and their results dropped.  An exception in a
task is raised as the serial loop would raise it: the one of the lowest-numbered failing task.
See ``docs/parallel.md``.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import pickle
import time
import uuid
from collections.abc import Callable, Sequence
from typing import Any

from . import interrupts
from .errors import UserError
from .native import solver_malloc

_NO_SHARED = object()
_POLL_S = 0.1   # how often a waiting parent looks for Ctrl-C (s)
#: The shared payload of this worker process (set by the pool initializer).
_WORKER_SHARED: Any = _NO_SHARED

ProgressFn = Callable[[int, int], None]
ResultFn = Callable[[int, Any], None]


class _Collector:
    """Results by task index, failures by task index, and the callbacks (``on_result(i, r)``,
    ``progress(done, total)``) in task order within a batch."""

    def __init__(self, total: int, on_result, progress):
        self.results: list = [None] * total
        self.failed: dict[int, BaseException] = {}
        self.total, self.done = total, 0
        self.on_result, self.progress = on_result, progress

    def add(self, i: int, error: BaseException | None, result) -> None:
        """Task ``i`` finished: with ``error``, or with ``result()`` as its value."""
        if error is not None:
            self.failed[i] = error
            return
        self.results[i] = result()
        self.done += 1
        if self.on_result:
            self.on_result(i, self.results[i])
        if self.progress:
            self.progress(self.done, self.total)

def check_jobs(jobs: int | None, scheduler: Any = None) -> int:
    """Validate ``jobs`` (None → 1); ``jobs`` and ``scheduler`` exclude each other."""
    if jobs is None:
        return 1
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise UserError(f"--jobs must be a positive integer, got {jobs!r}")
    if jobs > 1 and scheduler is not None:
        raise UserError("give either --jobs N (local processes) or --scheduler ADDRESS (Dask), not both")
    if isinstance(scheduler, str):
        check_scheduler(scheduler)
    if jobs > 256:
        raise UserError(f"--jobs {jobs}: at most 256 local processes (this machine has "
                        f"{os.cpu_count()} cores); use --scheduler for a cluster")
    return jobs


def ordered_map(fn: Callable, items: Sequence, *, shared: Any = _NO_SHARED, jobs: int | None = 1,
                scheduler: Any = None, progress: ProgressFn | None = None,
                on_result: ResultFn | None = None) -> list:
    """``[fn(shared, x) for x in items]`` (or ``[fn(x) …]``), serially, on ``jobs`` local
    processes or on the Dask cluster at ``scheduler``; same results, same order.

    ``progress(done, total)`` and ``on_result(i, result)`` are called in this process as
    tasks finish (in completion order when parallel)."""
    items = list(items)
    jobs = check_jobs(jobs, scheduler)
    with interrupts.catching():
        if scheduler is None and (jobs == 1 or len(items) <= 1):
            return _serial_map(fn, items, shared, progress, on_result)
        return _batched_map(fn, items, shared, jobs, scheduler, progress, on_result)


# ------------------------------------------------------------------------------- batches
#: A parallel task should run at least this long (s): Dask's own overhead is 0.2–1 ms a task and
#: a process pool's about as much, so shorter items are sent in batches (docs/parallel.md).
MIN_TASK_S = 0.1
#: Below this much estimated work (s, the timed first items × the item count) a parallel map
#: runs serially instead, with a note: starting processes or reaching a cluster and sending the
#: shared data cost about this much (docs/parallel.md).  ``LINEARITY_MIN_PARALLEL_S`` overrides
#: it (0: always use the workers).
MIN_PARALLEL_S = 1.0
#: A first item at least this long (s of CPU) is not timed again on a second one: even if most of
#: it were one-off costs, an item would still fill a task of :data:`MIN_TASK_S`.
LONG_ITEM_S = 10 * MIN_TASK_S
#: One record per parallel map of this command (:func:`parallel_stats`).
_STATS: list[dict] = []


def min_parallel_s() -> float:
    """:data:`MIN_PARALLEL_S`, or ``LINEARITY_MIN_PARALLEL_S`` when that is a number ≥ 0."""
    text = os.environ.get("LINEARITY_MIN_PARALLEL_S", "").strip()
    if text:
        try:
            v = float(text)
        except ValueError:
            v = -1.0
        if math.isfinite(v) and v >= 0:
            return v
    return MIN_PARALLEL_S


def batch_size(item_s: float, n: int, workers: int) -> int:
    """Items per task: enough for :data:`MIN_TASK_S` at ``item_s`` seconds an item, but
    at most ``n / (2 workers)`` (rounded up) so that every worker gets work to balance."""
    by_time = math.ceil(MIN_TASK_S / max(item_s, 1e-6))
    by_balance = math.ceil(n / (2 * max(workers, 1)))
    return max(1, min(by_time, by_balance))


def _batch_shared(fn: Callable, shared: Any, batch: list) -> tuple[list, float]:
    """One task on a worker: ``fn(shared, x)`` for each item, and the seconds it took; glibc's
    malloc on its own thresholds meanwhile (a Dask worker's fixed one slowed the work by a
    fifth: :func:`linearity._util.native.solver_malloc`)."""
    with solver_malloc():
        t = time.perf_counter()
        return [fn(shared, x) for x in batch], time.perf_counter() - t


def _batch_plain(fn: Callable, batch: list) -> tuple[list, float]:
    """:func:`_batch_shared` without shared data."""
    with solver_malloc():
        t = time.perf_counter()
        return [fn(x) for x in batch], time.perf_counter() - t


def _batched_map(fn, items, shared, jobs, scheduler, progress, on_result) -> list:
    """The first item (two of more than three, unless the first is :data:`LONG_ITEM_S`) here,
    timed, while the other workers take the last items (:func:`_ahead`); the rest in
    batches of :func:`batch_size` on the processes or the cluster; the same results, callbacks
    per item (index, done count), a record in :func:`parallel_stats`."""
    import functools
    _dumps(fn, "the task function")   # refused before any work, as the serial loop would not be
    blob = None if shared is _NO_SHARED else _dumps(shared, "the shared task data")
    client, owned = dask_client(scheduler) if scheduler is not None else (None, False)  # probed first
    task = functools.partial(_batch_plain if shared is _NO_SHARED else _batch_shared, fn)
    n_head = 2 if len(items) > 3 else 1
    if client is not None and len(items) > n_head:
        # the workers import what the tasks need, once, before anything is sent: importing in a
        # background thread while the shared data is unpickled raced (KeyError from a half-
        # imported package on the worker)
        with contextlib.suppress(Exception):
            client.run(_import_modules, _modules(task, blob))
    # the local workers start (forkserver, imports, shared data) while the first items run here,
    # and take the last items meanwhile: no core waits for the timing
    # (on a cluster: the shared data scattered and the last items submitted before the timing)
    early: tuple | None = None
    # (all workers but one: this process is the other while it times, so that no more processes
    # compute than were asked for: three on two cores slowed every one of them)
    ahead = _ahead(len(items), n_head, (jobs if client is None else _dask_threads(client)) - 1)
    pool = _start_pool(task, shared, min(jobs, len(items) - n_head), first=[[items[k] for k in b] for b in ahead]) \
        if client is None and len(items) > n_head else None
    try:
        if client is not None and ahead:
            early = _dask_early(client, task, shared, [[items[k] for k in b] for b in ahead])
        if not items:
            return []
        # the first item (two when there are more than three: the first pays one-off costs such
        # as a model's compilation, the second is the time an item takes) run here, timed
        # Sizes come from the item's CPU time (all of this process's threads): on a busy machine,
        # or while the workers start, its wall time is longer than the work it is.
        head: list = []
        item_s = local_s = 0.0
        for i in range(n_head):
            t0, c0 = time.perf_counter(), time.process_time()
            head.append(_apply(fn, shared, items[i]))
            wall_i, item_s = time.perf_counter() - t0, time.process_time() - c0
            item_s = min(item_s, wall_i) if item_s > 0 else wall_i
            local_s += wall_i
            interrupts.check()
            if on_result:
                on_result(i, head[-1])
            if progress:
                progress(i + 1, len(items))
            if item_s >= LONG_ITEM_S:   # one task an item whatever the one-off costs: the
                break                   # workers take the second too
        rest = items[len(head):]
        workers = max(1, sum(client.nthreads().values())) if client is not None else min(jobs, len(rest))
        estimate = item_s * len(items)
        if rest and estimate < min_parallel_s():   # the workers would cost more than they save
            if pool is not None:
                _kill_pool(pool)
                pool = None
            if early is not None:
                _dask_cancel(client, early[2])
                early = None
            t1 = time.perf_counter()
            tail = _serial_map(fn, rest, shared, progress, on_result, start=len(head), total=len(items))
            work = time.perf_counter() - t1
            _STATS.append({"mode": "serial", "workers": 1, "items": len(items), "tasks": len(rest),
                           "batch": 1, "local_s": local_s + work, "wall_s": local_s + work,
                           "work_s": local_s + work, "overhead_per_task_s": 0.0, "estimate_s": estimate,
                           "asked": "dask" if client is not None else "processes"})
            return head + tail
        middle = items[len(head):len(items) - sum(len(b) for b in ahead)]
        size = batch_size(item_s, len(middle) or 1, workers)
        firsts = [len(head) + k for k in range(0, len(middle), size)] + [b[0] for b in ahead]   # each task's first
        batches = [middle[k:k + size] for k in range(0, len(middle), size)] + [[items[k] for k in b] for b in ahead]
        done = [len(head)]

        def got(b: int, r) -> None:
            for j, v in enumerate(r[0]):
                if on_result:
                    on_result(firsts[b] + j, v)
                done[0] += 1
                if progress:
                    progress(done[0], len(items))
        t1 = time.perf_counter()
        if not batches:
            out: list = []
        elif client is not None:
            mine_early, early = early, None   # _dask_map cancels them on a failure
            out = _dask_map(task, batches, shared, client, None, got, early=mine_early)
        else:
            mine, pool = pool, None   # _process_map shuts it down, or kills it on a failure
            out = _process_map(task, batches, shared, workers, None, got, pool=mine,
                               ahead=len(batches) - len(ahead))
        wall = time.perf_counter() - t1
    finally:
        if pool is not None:   # not handed over: an error or an interrupt in the first items
            _kill_pool(pool)
        if early is not None:
            _dask_cancel(client, early[2])
        if client is not None and owned:
            with contextlib.suppress(Exception):
                client.close(timeout=SCHEDULER_TIMEOUT)
    work = sum(r[1] for r in out)
    _STATS.append({"mode": "dask" if client is not None else "processes", "workers": workers,
                   "items": len(items), "tasks": len(batches), "batch": size, "local_s": local_s,
                   "wall_s": local_s + wall, "work_s": local_s + work,
                   "overhead_per_task_s": max(0.0, (wall * workers - work) / max(len(batches), 1))})
    return head + [v for r in out for v in r[0]]


def parallel_stats(reset: bool = False) -> dict | None:
    """The parallel maps of this command so far, summed: workers, items, tasks, batch size,
    wall and work seconds (``local_s`` of them on the first items, run here), ``speedup``
    (work / wall: against the serial loop) and the overhead per task (worker-seconds not spent
    on the work, per task); None when none ran.

    Maps that ran serially because their estimated work was below :func:`min_parallel_s` are
    counted apart: ``serial_maps`` and ``serial_items``, ``estimate_s`` (the largest estimate
    among them) and ``asked`` (what was asked for: "processes" or "dask"); when every map ran
    serially, ``mode`` is "serial".  ``reset``: forget them (a new command)."""
    if reset:
        _STATS.clear()
        return None
    if not _STATS:
        return None
    par = [r for r in _STATS if r["mode"] != "serial"]
    ser = [r for r in _STATS if r["mode"] == "serial"]
    out: dict = {"serial_maps": len(ser), "serial_items": sum(r["items"] for r in ser),
                 "estimate_s": max((r["estimate_s"] for r in ser), default=None),
                 "asked": (par or ser)[-1].get("asked", (par or ser)[-1]["mode"])}
    if not par:
        work = sum(r["work_s"] for r in ser)
        out.update(mode="serial", workers=1, items=out["serial_items"], tasks=0, batch=1, wall_s=work,
                   work_s=work, speedup=None, overhead_per_task_s=None)
        return out
    tasks = sum(r["tasks"] for r in par)
    wall, work = sum(r["wall_s"] for r in par), sum(r["work_s"] for r in par)
    out.update(mode=par[-1]["mode"], workers=max(r["workers"] for r in par),
               local_s=sum(r["local_s"] for r in par),
               items=sum(r["items"] for r in par), tasks=tasks, batch=max(r["batch"] for r in par),
               wall_s=wall, work_s=work, speedup=work / wall if wall > 0 else None,
               overhead_per_task_s=sum(r["overhead_per_task_s"] * r["tasks"] for r in par) / max(tasks, 1))
    return out


# ------------------------------------------------------------------------------- serial
def _apply(fn: Callable, shared: Any, item: Any) -> Any:
    return fn(item) if shared is _NO_SHARED else fn(shared, item)


def _serial_map(fn, items, shared, progress, on_result, *, start: int = 0, total: int | None = None) -> list:
    """The loop; ``start``/``total``: these items are ``start…`` of ``total`` (for the callbacks)."""
    out = []
    total = len(items) if total is None else total
    for i, item in enumerate(items, start):
        r = _apply(fn, shared, item)
        interrupts.check()   # a Ctrl-C swallowed inside the task (CasADi) stops here
        out.append(r)
        if on_result:
            on_result(i, r)
        if progress:
            progress(i + 1, total)
    return out


# ------------------------------------------------------------------------------- payload
def _dumps(obj: Any, what: str) -> bytes:
    try:
        return pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError) as e:
        raise UserError(f"cannot send {what} to worker processes (not picklable: {e}); use "
                        "module-level functions and plain data, or run serially") from None


# ------------------------------------------------------------------------------- processes
def _init_worker(blob: bytes | None) -> None:
    global _WORKER_SHARED
    interrupts.ignore_in_worker()
    _WORKER_SHARED = _NO_SHARED if blob is None else pickle.loads(blob)


def _worker_call(fn: Callable, item: Any) -> Any:
    return _apply(fn, _WORKER_SHARED, item)


def _modules(fn: Callable, blob: bytes | None) -> list[str]:
    """The modules a worker will import to run ``fn`` on the pickled ``shared`` data: the module
    of the task function (inside a :func:`functools.partial`: its function and its callable
    arguments) and every module named in the pickle, those already imported here, and the
    names in the ``WORKER_IMPORTS`` tuple of any of them (the imports their code does lazily)."""
    import functools
    import pickletools
    import sys
    names: set[str] = set()
    todo: list = [fn]
    while todo:
        f = todo.pop()
        if isinstance(f, functools.partial):
            todo += [f.func, *(a for a in f.args if callable(a))]
        elif isinstance(getattr(f, "__module__", None), str):
            names.add(f.__module__)
    if blob is not None:
        strings: list = []
        memo: dict = {}
        with contextlib.suppress(Exception):   # only a list of imports to warm: best effort
            for op, arg, _ in pickletools.genops(blob):   # the last values pushed: str or None
                if op.name in ("SHORT_BINUNICODE", "BINUNICODE", "BINUNICODE8", "UNICODE"):
                    strings.append(arg)
                elif op.name == "MEMOIZE":
                    memo[len(memo)] = strings[-1] if strings else None
                elif op.name in ("BINGET", "LONG_BINGET", "GET"):
                    strings.append(memo.get(arg))
                elif op.name in ("FRAME", "PROTO"):
                    pass
                else:
                    if op.name == "STACK_GLOBAL" and len(strings) >= 2:
                        names.add(strings[-2])
                    elif op.name == "GLOBAL":
                        names.add(str(arg).split(" ")[0])
                    strings.append(None)
    found = sorted(n for n in names if isinstance(n, str) and n in sys.modules and n != "__main__"
                   and n not in sys.builtin_module_names and n not in ("copyreg", "functools"))
    # what those modules import lazily, where the tasks will need it (e.g. SciPy's integrators)
    extra = [m for n in found for m in getattr(sys.modules[n], "WORKER_IMPORTS", ()) if isinstance(m, str)]
    return found + [m for m in dict.fromkeys(extra) if m not in found]


def _context(fn: Callable, blob: bytes | None = None):
    """*forkserver* where there is one (POSIX): a clean server process that imports the task's
    modules (:func:`_modules`: the task function's, and those its shared data needs) once,
    then forks each worker from it, so workers start in milliseconds instead of each importing
    SciPy, Pinocchio and CasADi again; *spawn* elsewhere.  Never plain *fork* of this (possibly
    multi-threaded) process."""
    import multiprocessing as mp
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(list(dict.fromkeys(["linearity._util.parallel", *_modules(fn, blob)])))
        return ctx
    return mp.get_context("spawn")


def _import_modules(names: list[str]) -> None:
    """Import what the tasks will need (on a Dask worker, before its first task)."""
    import importlib
    for name in names:
        with contextlib.suppress(Exception):
            importlib.import_module(name)


def _warm() -> None:
    """A task that does nothing: submitted once per worker, so the workers start at once."""


def _ahead(n: int, n_head: int, workers: int) -> list[list[int]]:
    """The items ``workers`` workers take while the first ``n_head`` run here to time them: the
    last ones, in order, one task of ``n_head`` items per worker (as long as the timing takes;
    one task each, so that no other worker starts on them)."""
    k = max(0, min(n_head * workers, n - n_head))
    idx = list(range(n - k, n))
    return [idx[j:j + n_head] for j in range(0, len(idx), n_head)]


#: the warnings filter given to multiprocessing's resource tracker (:func:`_quiet_resource_tracker`)
TRACKER_FILTER = "ignore:resource_tracker:UserWarning"


def _quiet_resource_tracker() -> None:
    """After an interrupt the killed workers' queue semaphores are left to multiprocessing's
    resource tracker: a process that outlives this one and warns as it unlinks them, below the
    command's last line.  It reads ``PYTHONWARNINGS`` when it starts, so its own warnings (whose
    messages begin "resource_tracker") are filtered there, before the first pool; it still
    unlinks them."""
    cur = os.environ.get("PYTHONWARNINGS", "")
    if TRACKER_FILTER not in cur.split(","):
        os.environ["PYTHONWARNINGS"] = ",".join(x for x in (cur, TRACKER_FILTER) if x)


def _start_pool(fn, shared, jobs: int, first: Sequence = ()):
    """A process pool of ``jobs`` workers for ``fn`` on ``shared``, starting now: one
    :func:`_warm` task per worker, so that they fork, import and unpickle ``shared`` while this
    process does something else, then the tasks ``first`` (their futures, in order, are
    ``pool._linearity_first`` once :func:`_started`)."""
    from concurrent.futures import ProcessPoolExecutor
    _quiet_resource_tracker()
    blob = None if shared is _NO_SHARED else _dumps(shared, "the shared task data")
    import threading
    pool = ProcessPoolExecutor(max_workers=max(1, jobs), mp_context=_context(fn, blob),
                               initializer=_init_worker, initargs=(blob,))
    submitted: list = []

    def warm() -> None:
        with contextlib.suppress(Exception):   # a broken pool shows on the first real task
            for _ in range(max(1, jobs)):
                pool.submit(_warm)
            for item in first:
                submitted.append(pool.submit(_worker_call, fn, item))
    # in a thread: the first worker waits for the forkserver's imports, this process need not
    t = threading.Thread(target=warm, name="linearity-pool-start", daemon=True)
    t.start()
    pool._linearity_start = t   # type: ignore[attr-defined]  # joined before use or kill
    pool._linearity_first = submitted   # type: ignore[attr-defined]
    return pool


def _started(pool) -> None:
    """Wait until :func:`_start_pool`'s thread has submitted its tasks (its workers exist)."""
    t = getattr(pool, "_linearity_start", None)
    if t is not None:
        t.join()


def _process_map(fn, items, shared, jobs, progress, on_result, pool=None, ahead: int | None = None) -> list:
    """The tasks on ``pool`` (from :func:`_start_pool`, shut down here) or on a new one;
    ``ahead``: the tasks from that index on were submitted by :func:`_start_pool` (``first``)."""
    from concurrent.futures import FIRST_COMPLETED, wait

    _dumps(fn, "the task function")
    col = _Collector(len(items), on_result, progress)
    results, failed = col.results, col.failed
    clean = False
    k = len(items) if ahead is None else ahead
    try:
        if pool is None:
            pool = _start_pool(fn, shared, jobs)
        with interrupts.polling():   # a signal is checked between waits, never raised inside one
            # inside the try: a signal while the workers start (the forkserver's imports) kills
            # them in the finally (a worker started after this process had gone printed a traceback)
            _started(pool)
            early = list(getattr(pool, "_linearity_first", []))
            if len(early) != len(items) - k:   # the start thread failed to submit: submit them here
                early = [pool.submit(_worker_call, fn, item) for item in items[k:]]
            futures = {f: k + j for j, f in enumerate(early)}
            futures.update({pool.submit(_worker_call, fn, item): i for i, item in enumerate(items[:k])})
            pending = set(futures)
            while pending:
                interrupts.check()
                done, pending = wait(pending, timeout=_POLL_S, return_when=FIRST_COMPLETED)
                for f in sorted(done, key=lambda g: futures[g]):
                    if not f.cancelled():
                        col.add(futures[f], f.exception(), f.result)
                if failed:
                    first = min(failed)
                    for f in pending:            # later tasks: the serial loop never reaches them
                        if futures[f] > first:
                            f.cancel()
                    pending = {f for f in pending if futures[f] < first and not f.cancelled()}
                    if not pending:
                        raise _unpickled_error(failed[min(failed)])
        clean = True
        return results
    finally:
        if pool is None:
            pass
        elif clean:
            pool.shutdown(wait=True)
        else:
            _kill_pool(pool)


def _unpickled_error(err: BaseException) -> BaseException:
    from concurrent.futures.process import BrokenProcessPool
    if isinstance(err, BrokenProcessPool):
        return UserError(f"a worker process died ({err}); rerun without --jobs to see why")
    if isinstance(err, (pickle.PicklingError, AttributeError, TypeError)) and "pickle" in str(err).lower():
        return UserError(f"cannot send a task to worker processes (not picklable: {err})")
    return err


def _kill_pool(pool) -> None:
    """Cancel what is queued, then kill the workers (they may be inside a long solve)."""
    with interrupts.deferred():
        _started(pool)   # every worker it will start has started: none escapes the kill
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            with contextlib.suppress(OSError, AttributeError):
                p.kill()
        for p in procs:
            with contextlib.suppress(OSError, AttributeError, AssertionError):
                p.join(timeout=5)


# ------------------------------------------------------------------------------- Dask
#: Address schemes of a Dask scheduler.
SCHEDULER_SCHEMES = ("tcp", "tls", "ucx", "ws", "wss")


def check_scheduler(address: str) -> str:
    """A scheduler address ``tcp://host:port`` (or tls/ucx/ws/wss) or the path of a scheduler
    file (JSON written by ``dask scheduler --scheduler-file``); :class:`UserError` otherwise,
    before anything connects."""
    from urllib.parse import urlsplit
    text = address.strip()
    if not text:
        raise UserError("--scheduler: empty address; give e.g. tcp://host:8786 or a scheduler file")
    if text.startswith("inproc://"):  # an in-process cluster (LocalCluster(processes=False))
        return text
    if "://" not in text:
        if os.path.isfile(text):
            return text
        raise UserError(f"--scheduler: '{text[:60]}' is neither an address like tcp://host:8786 nor an "
                        "existing scheduler file")
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError:
        port, parts = -1, None
    if parts is None or parts.scheme not in SCHEDULER_SCHEMES or not parts.hostname or port is None \
            or not 0 < port < 65536 or parts.path not in ("", "/") or parts.query or not text.isascii():
        raise UserError(f"--scheduler: '{text[:60]}' is not a scheduler address; give "
                        f"{'|'.join(SCHEDULER_SCHEMES)}://host:port, e.g. tcp://host:8786")
    return text


#: Seconds to wait for a scheduler: its connection, handshake and answer, and its first worker.
SCHEDULER_TIMEOUT = 10.0
#: Addresses that answered as a Dask scheduler with workers in this process (probed once).
_PROBED: set[str] = set()


def _require_distributed():
    try:
        import distributed
    except ImportError:
        raise UserError("--scheduler needs Dask's distributed scheduler: pip install "
                        "'linearity[dask]' (the dask[distributed] extra)") from None
    return distributed


def scheduler_address(scheduler: str) -> str:
    """The address of ``--scheduler``: the text itself, or the ``address`` of a scheduler file
    (JSON written by ``dask scheduler --scheduler-file``), read and checked here (at most 1 MB;
    a file that is not such JSON is a :class:`UserError`)."""
    text = check_scheduler(scheduler)
    if "://" in text:
        return text
    what = (f"--scheduler {text[:60]}: not a Dask scheduler file (JSON with an \"address\" such as "
            "tcp://host:8786, written by dask scheduler --scheduler-file FILE)")
    try:
        with open(text, "rb") as f:
            raw = f.read((1 << 20) + 1)
        data = json.loads(raw.decode("utf-8")) if len(raw) <= 1 << 20 else None
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as e:
        raise UserError(f"{what}: {type(e).__name__}") from None
    address = data.get("address") if isinstance(data, dict) else None
    if not isinstance(address, str) or "://" not in address:
        raise UserError(f"{what}: its \"address\" is {'missing' if address is None else repr(address)[:40]}")
    return check_scheduler(address)


async def _identity(address: str, timeout: float):
    """The scheduler's ``identity`` reply (a dict) over one connection, handshake included."""
    from distributed.comm import connect
    comm = await connect(address, timeout=timeout)
    try:
        await comm.write({"op": "identity", "n_workers": 0, "reply": True})
        return await comm.read()
    finally:
        with contextlib.suppress(Exception):
            comm.abort()


def _ask_identity(address: str, timeout: float):
    """:func:`_identity` on its own event loop in a daemon thread, bounded by ``timeout`` s
    whatever the other end does (accept and stay silent, send garbage): ``(reply, error)``."""
    import asyncio
    import threading
    box: dict = {}

    def run() -> None:
        try:
            box["reply"] = asyncio.run(asyncio.wait_for(_identity(address, timeout), timeout))
        except BaseException as e:   # reported by the caller, one line
            box["error"] = e
    t = threading.Thread(target=run, name="linearity-dask-probe", daemon=True)
    t.start()
    t.join(timeout + 1.0)
    if t.is_alive():
        return None, TimeoutError(f"no answer in {timeout:g} s")
    return box.get("reply"), box.get("error")


def probe_scheduler(scheduler: str, timeout: float = SCHEDULER_TIMEOUT) -> str:
    """Check that a Dask scheduler with at least one worker answers at ``scheduler`` (an address
    or a scheduler file), within ``timeout`` s for the answer and ``timeout`` s more for a
    first worker; its address, or a one-line :class:`UserError` naming what is wrong."""
    _require_distributed()
    address = scheduler_address(scheduler)
    if address in _PROBED or address.startswith("inproc://"):
        return address
    deadline = time.monotonic() + timeout
    while True:
        reply, err = _ask_identity(address, timeout)
        if err is not None:
            timed_out = isinstance(err, (TimeoutError, OSError)) and not isinstance(err, ConnectionResetError)
            if timed_out or "Timed out" in str(err):
                raise UserError(f"--scheduler: cannot reach a Dask scheduler at {address} (no answer within "
                                f"{timeout:g} s: {_short(err)}); is it running, and is the address right?")
            raise UserError(f"--scheduler: {address} answered, but not in Dask's protocol ({type(err).__name__}); "
                            "give the address that `dask scheduler` prints (tcp://host:8786)")
        if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
            kind = reply.get("type") if isinstance(reply, dict) else type(reply).__name__
            raise UserError(f"--scheduler: {address} is not a Dask scheduler (it answered as {str(kind)[:40]}); "
                            "give the address that `dask scheduler` prints")
        if reply.get("n_workers", 0):
            _PROBED.add(address)
            return address
        if time.monotonic() >= deadline:
            raise UserError(f"--scheduler: the Dask scheduler at {address} has no workers (waited {timeout:g} s); "
                            f"start some with: dask worker {address}")
        interrupts.check()
        time.sleep(0.25)


def _short(err: BaseException) -> str:
    text = " ".join(str(err).split()) or type(err).__name__
    return f"{type(err).__name__}: {text[:120]}" if type(err).__name__ not in text else text[:120]


def dask_client(scheduler: Any, timeout: float = SCHEDULER_TIMEOUT):
    """``(client, owned)`` for a scheduler address or file, or an existing
    ``dask.distributed.Client``; the scheduler is probed first (:func:`probe_scheduler`), and
    every connection of the client times out after ``timeout`` s."""
    _require_distributed()
    import dask
    from dask.distributed import Client
    if isinstance(scheduler, Client):
        return scheduler, False
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise UserError(f"--scheduler: expected an address like tcp://host:8786, got {scheduler!r}")
    address = probe_scheduler(scheduler, timeout)
    try:
        with dask.config.set({"distributed.comm.timeouts.connect": f"{timeout}s"}):
            return Client(address, timeout=f"{timeout}s", set_as_default=False), True
    except Exception as e:   # the probe answered: a failure now is the cluster's, said in one line
        raise UserError(f"--scheduler: cannot use the Dask scheduler at {address} ({_short(e)})") from None


def _dask_call(fn: Callable, shared: Any, item: Any) -> Any:
    return fn(shared, item)


def _dask_call1(fn: Callable, item: Any) -> Any:
    return fn(item)


def _dask_threads(client) -> int:
    """The cluster's worker threads now (at least 1)."""
    try:
        return max(1, sum(client.nthreads().values()))
    except Exception:   # noqa: BLE001  (a vanished scheduler shows on the first task)
        return 1


def _dask_scatter(client, shared):
    if shared is _NO_SHARED:
        return _NO_SHARED
    _dumps(shared, "the shared task data")
    return client.scatter(shared, broadcast=True, hash=False)


def _dask_submit(client, fn, s, items: list, tag: str, first: int = 0) -> list:
    """Futures of ``fn`` on ``items`` (tasks ``first…`` of the map ``tag``), one message for
    all of them (``client.map``), not one per task."""
    keys = [f"linearity-{tag}-{first + i}" for i in range(len(items))]
    n = len(items)
    if s is _NO_SHARED:
        return client.map(_dask_call1, [fn] * n, items, key=keys, pure=False)
    return client.map(_dask_call, [fn] * n, [s] * n, items, key=keys, pure=False)


def _dask_early(client, fn, shared, items: list) -> tuple:
    """The shared data scattered and ``items`` submitted now, as the last tasks of a map:
    ``(scattered, tag, futures)`` for :func:`_dask_map`'s ``early``."""
    with interrupts.polling():
        s = _dask_scatter(client, shared)
        tag = uuid.uuid4().hex[:12]
        return s, tag, _dask_submit(client, fn, s, items, tag, first=1_000_000)


def _dask_cancel(client, futures: list) -> None:
    with interrupts.deferred(), contextlib.suppress(Exception):   # best effort while stopping
        client.cancel(futures, force=True)


def _dask_map(fn, items, shared, scheduler, progress, on_result, early: tuple | None = None) -> list:
    """The tasks on the cluster at ``scheduler`` (an address, or a ``Client``: not closed here);
    ``early``: :func:`_dask_early`'s answer for the last tasks, already submitted."""
    from dask.distributed import as_completed

    client, owned = dask_client(scheduler)
    _dumps(fn, "the task function")
    futures: list = [] if early is None else list(early[2])
    clean = False
    try:
        with interrupts.polling():
            pre = [] if early is None else early[2]
            s, tag = (_dask_scatter(client, shared), uuid.uuid4().hex[:12]) if early is None else early[:2]
            futures = _dask_submit(client, fn, s, items[:len(items) - len(pre)], tag) + list(pre)
            index = {f.key: i for i, f in enumerate(futures)}
            col = _Collector(len(items), on_result, progress)
            results, failed = col.results, col.failed
            pending = set(futures)
            ac = as_completed(futures, loop=client.loop)
            while pending:
                interrupts.check()
                done = [f for f in ac.next_batch(block=False) if f in pending]
                if not done:
                    time.sleep(_POLL_S / 4)
                    continue
                pending -= set(done)
                for f in sorted(done, key=lambda g: index[g.key]):
                    if f.status != "cancelled":
                        col.add(index[f.key], f.exception() if f.status == "error" else None, f.result)
                if failed:   # the serial loop stops at the first failure: drop the tasks after it
                    first = min(failed)
                    later = [f for f in pending if index[f.key] > first]
                    if later:
                        client.cancel(later)
                    pending = {f for f in pending if index[f.key] < first}
                    if not pending:
                        raise failed[first]
        clean = True
        return results
    finally:
        with interrupts.deferred():
            if not clean and futures:
                with contextlib.suppress(Exception):   # best effort while stopping
                    client.cancel(futures, force=True)
            if owned:
                with contextlib.suppress(Exception):   # a vanished scheduler: nothing left to close
                    client.close(timeout=SCHEDULER_TIMEOUT)


def single_threaded_blas() -> contextlib.AbstractContextManager:
    """A context in which BLAS/LAPACK run on one thread.

    For loops over many small factorisations (an SVD of a 350 × 50 matrix per objective call):
    on a busy machine OpenBLAS's threads cost more than they save — 0.13 s per SVD instead of
    1.5 ms on 2 shared cores.  Without ``threadpoolctl`` this is a no-op."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:   # pragma: no cover - a declared dependency
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")
