"""CasADi's OpenBLAS runs IPOPT on one thread (linearity._util.blas), unless the user chose."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest
from _support import ROOT

_PROBE = """
import casadi as ca
from linearity._util.blas import solver_threads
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
