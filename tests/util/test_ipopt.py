"""The one IPOPT set-up (linearity._util.ipopt): a closed-form optimum, an infeasible problem,
an iteration limit, and no other place in the library that makes an ``nlpsol``."""
from __future__ import annotations

import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from linearity._util import ipopt

ROOT = Path(__file__).resolve().parents[2] / "linearity"
#: none left: every solver is made by ipopt.nlp_solver
KNOWN: set[str] = set()


def test_closed_form_optimum_and_info():
    """min (x−1)² + (y−2)² s.t. x + y = 1: x = 0, y = 1 (the projection), f = 2."""
    x = ca.SX.sym("x", 2)
    solver = ipopt.nlp_solver("t", x, (x[0] - 1) ** 2 + (x[1] - 2) ** 2, x[0] + x[1], {"ipopt.tol": 1e-12})
    sol, info = ipopt.run(solver, x0=[5.0, 5.0], lbg=1.0, ubg=1.0)
    assert np.allclose(np.asarray(sol["x"]).ravel(), [0.0, 1.0], atol=1e-9)
    assert float(sol["f"]) == pytest.approx(2.0, abs=1e-9)
    assert info.success and info.status == "Solve_Succeeded" and info.message == "optimal to the tolerances"
    assert info.iterations >= 1 and info.seconds >= 0.0


def test_infeasible_and_iteration_limit_are_not_success(capfd):
    x = ca.SX.sym("x")
    bad = ipopt.nlp_solver("t", x, x ** 2, ca.vertcat(x, x))
    _, info = ipopt.run(bad, x0=0.0, lbg=[1.0, -np.inf], ubg=[np.inf, -1.0])     # x ≥ 1 and x ≤ −1
    assert not info.success and info.status == "Infeasible_Problem_Detected"
    assert "infeasible" in info.message
    short = ipopt.nlp_solver("t", x, (x - 3) ** 4, options={"ipopt.max_iter": 1})
    _, info = ipopt.run(short, x0=0.0)
    assert not info.success and info.status == "Maximum_Iterations_Exceeded" and info.iterations == 1
    assert capfd.readouterr().out == ""        # QUIET: IPOPT prints nothing


def test_every_solver_uses_the_one_set_up():
    users = sorted(str(p.relative_to(ROOT)) for p in ROOT.rglob("*.py")
                   if re.search(r"\bnlpsol\(\s*[\"']", p.read_text(encoding="utf-8")) and p.name != "ipopt.py")
    assert set(users) <= KNOWN, f"call linearity._util.ipopt.nlp_solver instead of nlpsol in {users}"
