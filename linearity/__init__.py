"""linearity: closed-form robot dynamics and the Linearity Index (MODİSA-4, METU 1994).

The front door.  Every name below is imported on first use, so ``import linearity`` stays
cheap (no Pinocchio, CasADi, sympy or matplotlib until a name needs them).  The catalogue
follows the method (``docs/method.md``, sections in brackets), in the order data flows:

1. **Model** (§1–§2): :func:`load_robot` → :class:`Robot` (10 inertial parameters per link,
   :data:`PARAM_NAMES`); :class:`Spring`, :func:`load_springs`.
2. **Dynamics** (§3–§4): :func:`build_dynamics` → :class:`Dynamics` (``H``, ``C``, ``G``);
   :func:`robot_equations` (the Lipkin-Duffy listing); :func:`base_parameters` (§2).
3. **Index** (§5.1–§5.3): :class:`LinearityIndex` (``LE = πᵀQπ + 2bᵀπ + c``), :class:`Weights`,
   :func:`region_means`; :class:`TorqueIndex` (LE_τ, the same question in N²·m²,
   ``docs/torque_index.md``).
4. **Conditions** (§5.4): :func:`linear_conditions`, :func:`constant_equations`;
   :func:`fully_linear_design` (the report's eq. 2.50 design, §5.7).
5. **Design** (§5.5, §8): :func:`load_design`, :func:`loads_design`, :func:`optimize`.
6. **Simulation** (§6): :func:`simulate` with :class:`PD`, :class:`PID`,
   :class:`ComputedTorque`, :class:`LinearModelControl`; references :class:`JointStep`,
   :class:`QuinticJoint`, :class:`JointTrajectory`; :func:`sweep_parameter`.
7. **Identification** (§7): :func:`identify`, :func:`simulated_identification`.
8. **Errors**: :class:`UserError` (bad input; the message names the fix), :class:`ModelError`.

The report's printed values (for comparisons) are in :mod:`linearity.reference`; tables,
JSON and figures in :mod:`linearity.present`.

A design, end to end (a convex problem: the global minimum, here LE = 0)::

    >>> import linearity as L
    >>> result = L.optimize("studies/designs/planar_3r_free.toml")
    >>> result.status, result.le_after < 1e-9 * result.le_before
    ('Solve_Succeeded', True)

A PD step response and its performance index ``PI = Σ ∫ e² dt`` (rad²·s)::

    >>> robot = L.load_robot("planar_3r")
    >>> run = L.simulate(robot, L.PD([10, 10, 10], [1, 1, 1]), [0.5, 0.7, 1.0], t_final=5.0)
    >>> run.stopped is None and run.PI > 0
    True

``linearity.simulate`` and ``linearity.identify`` are these functions; their subpackages are
imported as ``from linearity.simulate import …`` and ``from linearity.identify import …``.
"""
from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: name → (module, attribute), grouped like the method
_CATALOGUE: dict[str, tuple[str, str]] = {
    # 1. model
    "load_robot": (".models", "load_robot"),
    "Robot": (".models", "Robot"),
    "ModelError": (".models", "ModelError"),
    "PARAM_NAMES": (".params", "PARAM_NAMES"),
    "PhysicalConsistencyWarning": (".params", "PhysicalConsistencyWarning"),
    "InconsistentInertiaError": (".params", "InconsistentInertiaError"),
    "Spring": (".springs", "Spring"),
    "load_springs": (".springs", "load_springs"),
    # 2. dynamics
    "build_dynamics": (".dynamics", "build_dynamics"),
    "Dynamics": (".dynamics", "Dynamics"),
    "robot_equations": (".ld.api", "robot_equations"),
    "base_parameters": (".baseparams", "base_parameters"),
    # 3. index
    "LinearityIndex": (".index", "LinearityIndex"),
    "Weights": (".index", "Weights"),
    "region_means": (".index", "region_means"),
    "TorqueIndex": (".torque_index", "TorqueIndex"),
    # 4. conditions
    "linear_conditions": (".conditions", "linear_conditions"),
    "constant_equations": (".conditions", "constant_equations"),
    "fully_linear_design": (".fully_linear", "fully_linear_design"),
    # 5. design
    "load_design": (".design", "load_design"),
    "loads_design": (".design", "loads_design"),
    "optimize": (".design", "optimize"),
    # 6. simulation
    "simulate": (".simulate.run", "simulate"),
    "PD": (".simulate.controllers", "PD"),
    "PID": (".simulate.controllers", "PID"),
    "ComputedTorque": (".simulate.controllers", "ComputedTorque"),
    "LinearModelControl": (".simulate.controllers", "LinearModelControl"),
    "Controller": (".simulate.controllers", "Controller"),
    "JointStep": (".simulate.references", "JointStep"),
    "QuinticJoint": (".simulate.references", "QuinticJoint"),
    "JointTrajectory": (".simulate.references", "JointTrajectory"),
    "sweep_parameter": (".simulate.sweep", "sweep_parameter"),
    # 7. identification
    "identify": (".identify.pipeline", "identify"),
    "simulated_identification": (".identify.pipeline", "simulated_identification"),
    # 8. errors
    "UserError": (".errors", "UserError"),
}

__all__ = ["load_robot", "Robot", "ModelError", "PARAM_NAMES", "PhysicalConsistencyWarning",
           "InconsistentInertiaError", "Spring", "load_springs", "build_dynamics", "Dynamics",
           "robot_equations", "base_parameters", "LinearityIndex", "Weights", "region_means",
           "TorqueIndex",
           "linear_conditions", "constant_equations", "fully_linear_design", "load_design",
           "loads_design", "optimize", "simulate", "PD", "PID", "ComputedTorque",
           "LinearModelControl", "Controller", "JointStep", "QuinticJoint", "JointTrajectory",
           "sweep_parameter", "identify", "simulated_identification", "UserError"]


def _load(name: str) -> Any:
    module, attr = _CATALOGUE[name]
    value = getattr(importlib.import_module(module, __name__), attr)
    if name not in _SUBPACKAGE_NAMES:
        globals()[name] = value          # later look-ups skip __getattr__
    return value


def __getattr__(name: str) -> Any:
    if name in _CATALOGUE:
        return _load(name)
    raise AttributeError(f"module 'linearity' has no attribute '{name}'")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


#: catalogue names that are also subpackages: importing ``linearity.simulate.run`` would set
#: the package attribute ``simulate`` to the subpackage and hide the function
_SUBPACKAGE_NAMES = ("simulate", "identify")


def _function_over_subpackage(name: str) -> property:
    def get(self: types.ModuleType) -> Any:
        return _load(name)

    def keep(self: types.ModuleType, value: Any) -> None:
        """The import system sets the subpackage here; the catalogue's function stays."""

    return property(get, keep)


class _FrontDoor(types.ModuleType):
    simulate = _function_over_subpackage("simulate")
    identify = _function_over_subpackage("identify")


sys.modules[__name__].__class__ = _FrontDoor

if TYPE_CHECKING:  # for type checkers and editors: the same names, imported eagerly
    from .baseparams import base_parameters
    from .conditions import constant_equations, linear_conditions
    from .design import load_design, loads_design, optimize
    from .dynamics import Dynamics, build_dynamics
    from .errors import UserError
    from .fully_linear import fully_linear_design
    from .identify.pipeline import identify, simulated_identification
    from .index import LinearityIndex, Weights, region_means
    from .ld.api import robot_equations
    from .models import ModelError, Robot, load_robot
    from .params import PARAM_NAMES, InconsistentInertiaError, PhysicalConsistencyWarning
    from .simulate.controllers import PD, PID, ComputedTorque, Controller, LinearModelControl
    from .simulate.references import JointStep, JointTrajectory, QuinticJoint
    from .simulate.run import simulate
    from .simulate.sweep import sweep_parameter
    from .springs import Spring, load_springs
    from .torque_index import TorqueIndex
