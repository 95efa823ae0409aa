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
import os
import pickle
import time
import uuid
from collections.abc import Callable, Sequence
from typing import Any

from . import interrupts
from .errors import UserError
from .text import printable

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
        if scheduler is not None:
            return _dask_map(fn, items, shared, scheduler, progress, on_result)
        if jobs == 1 or len(items) <= 1:
            return _serial_map(fn, items, shared, progress, on_result)
        return _process_map(fn, items, shared, min(jobs, len(items)), progress, on_result)


# ------------------------------------------------------------------------------- serial
def _apply(fn: Callable, shared: Any, item: Any) -> Any:
    return fn(item) if shared is _NO_SHARED else fn(shared, item)


def _serial_map(fn, items, shared, progress, on_result) -> list:
    out = []
    for i, item in enumerate(items):
        r = _apply(fn, shared, item)
        interrupts.check()   # a Ctrl-C swallowed inside the task (CasADi) stops here
        out.append(r)
        if on_result:
            on_result(i, r)
        if progress:
            progress(i + 1, len(items))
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


def _context(fn: Callable):
    """*forkserver* where there is one (POSIX): a clean server process that imports the task's
    module once, then forks each worker from it, so workers start in milliseconds instead of
    each importing SciPy, Pinocchio and CasADi again; *spawn* elsewhere.  Never plain *fork*
    of this (possibly multi-threaded) process."""
    import multiprocessing as mp
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        mod = getattr(fn, "__module__", None)
        if mod and mod != "__main__":
            ctx.set_forkserver_preload(["linearity._util.parallel", mod])
        return ctx
    return mp.get_context("spawn")


def _process_map(fn, items, shared, jobs, progress, on_result) -> list:
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    _dumps(fn, "the task function")
    blob = None if shared is _NO_SHARED else _dumps(shared, "the shared task data")
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=_context(fn),
                               initializer=_init_worker, initargs=(blob,))
    col = _Collector(len(items), on_result, progress)
    results, failed = col.results, col.failed
    clean = False
    try:
        with interrupts.polling():   # a signal is checked between waits, never raised inside one
            futures = {pool.submit(_worker_call, fn, item): i for i, item in enumerate(items)}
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
        if clean:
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
        procs = list(getattr(pool, "_processes", {}) .values())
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


def dask_client(scheduler: Any, timeout: float = 10.0):
    """``(client, owned)`` for a scheduler address or an existing ``dask.distributed.Client``
    (``timeout``: seconds to wait for the scheduler)."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise UserError("--scheduler needs Dask's distributed scheduler: pip install "
                        "'linearity[dask]' (the dask[distributed] extra)") from None
    if isinstance(scheduler, Client):
        return scheduler, False
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise UserError(f"--scheduler: expected an address like tcp://host:8786, got {scheduler!r}")
    address = check_scheduler(scheduler)
    if "://" not in address:  # a scheduler file: its address, checked like one given directly
        address = _scheduler_file_address(address)
    _probe_scheduler(address, timeout)
    try:
        return Client(address, timeout=f"{timeout}s", set_as_default=False), True
    except (OSError, TimeoutError, ValueError) as e:
        raise UserError(f"--scheduler: cannot reach a Dask scheduler at {printable(scheduler)} "
                        f"({printable(str(e))})") from None


def _scheduler_file_address(path: str) -> str:
    """The ``address`` of a Dask scheduler file (JSON written by ``dask scheduler
    --scheduler-file``); anything else is a one-line error naming the file."""
    import json

    from .files import read_input_text
    text = read_input_text(path, "scheduler file")
    try:
        data = json.loads(text)
    except ValueError as e:
        raise UserError(f"--scheduler: {printable(path)} is not a Dask scheduler file (not JSON: {e}); "
                        "give the file that dask scheduler --scheduler-file wrote, or tcp://host:port") from None
    address = data.get("address") if isinstance(data, dict) else None
    if not isinstance(address, str) or "://" not in address:
        raise UserError(f"--scheduler: {printable(path)} is not a Dask scheduler file (no \"address\" "
                        "string like tcp://host:8786); give the file that dask scheduler --scheduler-file "
                        "wrote, or tcp://host:port")
    return check_scheduler(address)


def _probe_scheduler(address: str, timeout: float) -> None:
    """Connect to ``address`` and ask its identity, all within ``timeout`` seconds: a host that
    accepts and never answers, an HTTP server or one that sends garbage is a one-line error
    here, never a hang or a traceback from inside ``Client``.  Skipped inside a running event
    loop (the caller's own asynchronous Dask)."""
    import asyncio
    try:
        asyncio.get_running_loop()
        return
    except RuntimeError:
        pass
    from distributed.comm import connect

    async def identity() -> Any:
        # connect() bounds its own handshake (OSError after ``timeout``); the outer waits are
        # the backstop, so that nothing here can outlast about twice the timeout
        comm = await asyncio.wait_for(connect(address, timeout=timeout), timeout + 1.0)
        try:
            await asyncio.wait_for(comm.write({"op": "identity", "reply": True}), timeout)
            return await asyncio.wait_for(comm.read(), timeout)
        finally:
            comm.abort()

    try:
        reply = asyncio.run(identity())
    except TimeoutError:
        raise UserError(f"--scheduler: {printable(address)} did not answer as a Dask scheduler within "
                        f"{timeout:g} s (is it a Dask scheduler, and reachable?)") from None
    except OSError as e:
        raise UserError(f"--scheduler: cannot reach a Dask scheduler at {printable(address)} "
                        f"({printable(str(e))})") from None
    except Exception as e:  # noqa: BLE001 - whatever a non-Dask peer makes Dask's comm raise
        raise UserError(f"--scheduler: {printable(address)} is not a Dask scheduler ({type(e).__name__}: "
                        f"{printable(str(e)[:200])})") from None
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        raise UserError(f"--scheduler: {printable(address)} answered, but not as a Dask scheduler "
                        f"(identity: {printable(repr(reply)[:120])})")
    if not reply.get("workers"):
        raise UserError(f"--scheduler: the Dask scheduler at {printable(address)} has no workers; start "
                        f"some (dask worker {printable(address)}) and run again")


def _dask_call(fn: Callable, shared: Any, item: Any) -> Any:
    return fn(shared, item)


def _dask_call1(fn: Callable, item: Any) -> Any:
    return fn(item)


def _dask_map(fn, items, shared, scheduler, progress, on_result) -> list:
    from dask.distributed import as_completed

    client, owned = dask_client(scheduler)
    _dumps(fn, "the task function")
    futures: list = []
    clean = False
    try:
        with interrupts.polling():
            s = _NO_SHARED
            if shared is not _NO_SHARED:
                _dumps(shared, "the shared task data")
                s = client.scatter(shared, broadcast=True, hash=False)
            tag = uuid.uuid4().hex[:12]
            args = (lambda item: (_dask_call1, fn, item)) if s is _NO_SHARED else (
                lambda item: (_dask_call, fn, s, item))   # the sentinel would not survive pickling
            futures = [client.submit(*args(item), pure=False, key=f"linearity-{tag}-{i}")
                       for i, item in enumerate(items)]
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
                client.close()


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
