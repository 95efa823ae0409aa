"""Design for linear dynamics: choose link parameters and bolt-on bodies that minimise the
Linearity Index with IPOPT (METHOD.md §5, eq. 2.40, and the attachment of §8).

Pipeline: :func:`~linearity.design.spec.load_design` (TOML) →
:func:`~linearity.design.variables.build_problem` (variables → π, constraints, physical
validity) → :func:`~linearity.design.solve.solve_design` (CasADi/IPOPT, exact derivatives)
→ :mod:`~linearity.design.report` (JSON, tables), :mod:`~linearity.design.urdf_out` (URDF),
:mod:`~linearity.design.plots`.  :func:`optimize` runs the whole chain.
"""
from __future__ import annotations

from .spec import DesignSpec, load_design, loads_design  # noqa: F401


def optimize(spec, robot=None, index=None, progress=None):
    """Load the robot and index for ``spec`` (a :class:`DesignSpec` or a path), build and solve.

    Returns the :class:`~linearity.design.solve.DesignResult`."""
    from pathlib import Path

    from ..models import load_robot
    from .solve import solve_design
    from .spec import build_index
    from .variables import build_problem

    if isinstance(spec, (str, Path)):
        spec = load_design(spec)
    if robot is None:
        robot = load_robot(spec.model, lock=spec.lock, gravity=spec.gravity)
    if index is None:
        index = build_index(spec, robot)
    return solve_design(build_problem(spec, robot, index), progress=progress)
