"""Design for linear dynamics: choose link parameters and bolt-on bodies that minimise the
Linearity Index with IPOPT (docs/method.md §5.5, eq. 2.40, and the attachment of §8).

Pipeline: :func:`~linearity.design.spec.load_design` (TOML) →
:func:`~linearity.design.variables.build_problem` (variables → π, constraints, physical
validity) → :func:`~linearity.design.solve.solve_design` (CasADi/IPOPT, exact derivatives)
→ :mod:`~linearity.design.report` (JSON, tables), :mod:`~linearity.design.urdf_out` (URDF),
:mod:`~linearity.design.plots`.  :func:`optimize` (:mod:`~linearity.design.pipeline`) runs the
whole chain, writes the files and checks them; ``[[springs]]`` tables make zero-free-length
springs design variables (docs/springs.md).
"""
from __future__ import annotations

from .pipeline import DesignRun, optimize, solve  # noqa: E402,F401
from .spec import DesignSpec, load_design, loads_design  # noqa: F401
