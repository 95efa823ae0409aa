"""One IPOPT set-up for every solver of the library (CasADi ``nlpsol``).

The design (:mod:`linearity.design.solve`), the inertia repair (:mod:`linearity.model.repair`),
the consistent identification (:mod:`linearity.identification.solve`) and the symbolic-length
design (:mod:`linearity.dynamics.ld.index_symbolic`) build their problem their own way and solve
it here: :func:`nlp_solver` makes the solver with IPOPT silent (each site adds its tolerances),
:func:`run` calls it, stops on a Ctrl-C that CasADi would have turned into a status, and
returns the solution with a :class:`SolveInfo`.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from . import interrupts
from .native import limit_solver_threads, solver_malloc

#: IPOPT prints nothing (no banner, no iterations, no timing table)
QUIET: dict[str, Any] = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"}

#: IPOPT's return status → a short reading of it
_MESSAGES = {
    "Solve_Succeeded": "optimal to the tolerances",
    "Solved_To_Acceptable_Level": "optimal to the acceptable tolerances only",
    "Infeasible_Problem_Detected": "the constraints admit no point (locally infeasible)",
    "Maximum_Iterations_Exceeded": "stopped at the iteration limit",
    "Maximum_CpuTime_Exceeded": "stopped at the time limit",
    "Restoration_Failed": "the feasibility restoration failed",
    "Search_Direction_Becomes_Too_Small": "no progress (search direction too small)",
    "Invalid_Number_Detected": "a non-finite value in the problem's functions",
    "Diverging_Iterates": "the iterates diverge (unbounded problem?)",
}


@dataclass(frozen=True)
class SolveInfo:
    """What one IPOPT solve did: ``success`` (IPOPT's own verdict), its ``status`` (the
    ``return_status`` string), a readable ``message``, the ``iterations`` and the wall time
    (``seconds``)."""

    success: bool
    status: str
    message: str
    iterations: int
    seconds: float

    @classmethod
    def from_stats(cls, stats: dict, seconds: float) -> SolveInfo:
        """From CasADi's ``solver.stats()``."""
        status = str(stats.get("return_status", "?"))
        return cls(success=bool(stats.get("success", False)), status=status,
                   message=_MESSAGES.get(status, status.replace("_", " ").lower()),
                   iterations=int(stats.get("iter_count", -1)), seconds=float(seconds))


def nlp_solver(name: str, x: Any, f: Any, g: Any = None, options: dict | None = None) -> Any:
    """The CasADi IPOPT solver of ``min f(x)`` s.t. ``lbg ≤ g(x) ≤ ubg``, bounds on ``x``:
    :data:`QUIET` updated by ``options`` (``"ipopt.tol"`` and the like)."""
    import casadi as ca
    nlp = {"x": x, "f": f} if g is None else {"x": x, "f": f, "g": g}
    solver = ca.nlpsol(name, "ipopt", nlp, {**QUIET, **(options or {})})
    limit_solver_threads()   # IPOPT is loaded now: its BLAS on one thread (see _util.native)
    return solver


def run(solver: Any, **args: Any) -> tuple[dict, SolveInfo]:
    """``solver(**args)`` (``x0``, ``lbx``, ``ubx``, ``lbg``, ``ubg``) → (the solution dict,
    its :class:`SolveInfo`).  A Ctrl-C during the solve raises here (CasADi reports it as a
    status)."""
    t0 = time.perf_counter()
    with solver_malloc():
        sol = solver(**args)
    seconds = time.perf_counter() - t0
    interrupts.check()
    return sol, SolveInfo.from_stats(solver.stats(), seconds)
