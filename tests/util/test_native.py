"""CasADi's OpenBLAS runs IPOPT on one thread, unless the user chose; malloc's thresholds while a
solver runs (linearity._util.native)."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest
from _support import ROOT

_PROBE = """
import casadi as ca
from linearity._util.native import solver_threads
from linearity._util.ipopt import nlp_solver
x = ca.SX.sym("x", 2)
s = nlp_solver("probe", x, ca.sumsqr(x - 1))
s(x0=[0, 0])
print(solver_threads())
"""


def _threads(env: dict) -> str:
    full = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", _PROBE], env={**full, **env, "PYTHONPATH": str(ROOT)},
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip().splitlines()[-1]


def test_ipopt_runs_its_blas_on_one_thread():
    got = _threads({})
    if got == "None":
        pytest.skip("this CasADi has no bundled OpenBLAS")
    assert got == "1"


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: OpenBLAS starts one thread anyway")
def test_a_users_thread_count_is_kept():
    got = _threads({"OPENBLAS_NUM_THREADS": "2"})
    if got == "None":
        pytest.skip("this CasADi has no bundled OpenBLAS")
    assert got == "2"


def test_solver_malloc_raises_a_fixed_threshold_and_sets_it_back(monkeypatch):
    from linearity._util import native
    calls: list[tuple[int, int]] = []
    monkeypatch.setattr(native, "_mallopt", lambda: (lambda p, v: calls.append((p, v)) or 1))
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")     # as Dask's nanny sets it
    monkeypatch.delenv("MALLOC_MMAP_THRESHOLD_", raising=False)
    with native.solver_malloc():
        assert calls == [(-3, native.SOLVER_MMAP_THRESHOLD), (-1, native.SOLVER_TRIM_THRESHOLD)]
    assert calls[2:] == [(-3, 128 * 1024), (-1, 65536)]       # glibc's fixed mmap default, Dask's trim


def test_solver_malloc_leaves_glibcs_own_thresholds_alone(monkeypatch):
    from linearity._util import native
    calls: list = []
    monkeypatch.setattr(native, "_mallopt", lambda: (lambda p, v: calls.append((p, v)) or 1))
    for v in native._ENV:
        monkeypatch.delenv(v, raising=False)
    with native.solver_malloc():
        pass
    assert calls == []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc")
def test_solver_malloc_calls_glibc(monkeypatch):
    """The real mallopt accepts the values (returns 1), inside an IPOPT solve too."""
    from linearity._util import native
    got: list[int] = []
    real = native._mallopt()
    if real is None:
        pytest.skip("no glibc mallopt")
    monkeypatch.setattr(native, "_mallopt", lambda: (lambda p, v: got.append(real(p, v)) or 1))
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")
    import casadi as ca

    from linearity._util.ipopt import nlp_solver, run
    x = ca.SX.sym("x", 2)
    sol, info = run(nlp_solver("probe", x, ca.sumsqr(x - 1)), x0=[0, 0])
    assert info.success and abs(float(sol["x"][0]) - 1) < 1e-8
    assert got == [1, 1, 1, 1]


def test_numpy_blas_threads_sets_and_restores():
    import numpy as np

    from linearity._util import native
    np.ones((2, 2)) @ np.ones((2, 2))
    fns = native._numpy_blas()
    if fns is None:
        pytest.skip("NumPy without its bundled OpenBLAS")
    set_n, get_n = fns
    before = int(get_n())
    with native.numpy_blas_threads(1):
        assert int(get_n()) == 1
    assert int(get_n()) == before
    set_n(2)
    try:
        if int(get_n()) != 2:       # capped (one core)
            return
        with native.numpy_blas_threads(1):
            assert int(get_n()) == 1
        assert int(get_n()) == 2
    finally:
        set_n(before)


def test_a_parallel_task_runs_with_the_thresholds_raised(monkeypatch):
    """A batch of sweep points or design starts on a worker (parallel._batch_plain/_shared)."""
    from linearity._util import native, parallel
    calls: list = []
    monkeypatch.setattr(native, "_mallopt", lambda: (lambda p, v: calls.append((p, v)) or 1))
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")
    seen: list = []

    def square(x):
        seen.append(len(calls))
        return x * x
    out, _ = parallel._batch_plain(square, [2, 3])
    assert out == [4, 9] and seen == [2, 2] and len(calls) == 4
    out, _ = parallel._batch_shared(lambda k, x: k * x, 10, [1, 2])
    assert out == [10, 20] and len(calls) == 8
