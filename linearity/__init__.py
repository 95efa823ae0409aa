"""linearity: closed-form robot dynamics and the Linearity Index (MODİSA-4, METU 1994).

The front door.  Every name below is imported on first use, so ``import linearity`` stays
cheap (no Pinocchio, CasADi, sympy or matplotlib until a name needs them).  The catalogue
follows the method (``docs/method.md``, sections in brackets), in the order data flows:

1. **Model** (§1–§2): :func:`load_robot` → :class:`Robot` (10 inertial parameters per link,
   :data:`PARAM_NAMES`); :class:`Spring`, :func:`load_springs`; :func:`with_payload` (a point
   mass carried by a link, docs/payload.md).
2. **Dynamics** (§3–§4): :func:`build_dynamics` → :class:`Dynamics` (``H``, ``C``, ``G``);
   :func:`robot_equations` (the Lipkin-Duffy listing); :func:`base_parameters` (§2).
3. **Index** (§5.1–§5.3): :class:`LinearityIndex` (``LE = πᵀQπ + 2bᵀπ + c``), :class:`Weights`,
   :func:`region_means`; :class:`TorqueIndex` (LE_τ, the same question in N²·m²,
   ``docs/torque_index.md``).
4. **Conditions** (§5.4): :func:`linear_conditions`, :func:`constant_equations` (the report's
   eq. 2.50 design of §5.7 is a study helper, ``studies/_fully_linear.py``).
5. **Design** (§5.5, §8): :func:`load_design`, :func:`loads_design`, :func:`optimize`.
6. **Simulation** (§6): :func:`simulate` with :class:`PD`, :class:`PID`,
   :class:`ComputedTorque`, :class:`LinearModelControl`; references :class:`JointStep`,
   :class:`QuinticJoint`, :class:`JointTrajectory`; :func:`sweep_parameter`.
7. **Identification** (§7): :func:`identify`, :func:`simulated_identification`.
8. **Results and errors**: :class:`Result` (``to_dict()``, ``str()``) and its kinds
   (:class:`Conditions`, :class:`DesignResult` in a :class:`DesignRun`, :class:`SimResult`,
   :class:`SweepResult`, :class:`Identification`); :class:`UserError` (bad input; the message names
   the fix), :class:`RegionError`, :class:`InfeasibleDesignError`, :class:`ModelError`.

The report's printed values (for comparisons) are in :mod:`linearity.testing.reference`; tables,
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

The packages read as the pipeline (``docs/architecture.md``): ``model`` → ``dynamics`` →
``index`` → ``design`` → ``simulation``, ``identification`` → ``present`` → ``cli``.
"""
from __future__ import annotations

import importlib as _importlib
from typing import TYPE_CHECKING as _TYPE_CHECKING
from typing import Any as _Any

from ._util import result as _result

# the design's writers, registered on first use by present/text.py (so that ``import linearity``
# loads no numpy); the str() of a result imports its renderer itself (Result.text_renderer)
_result.set_loader(lambda: _importlib.import_module(".present.text", __name__))

__version__ = "0.1.0"

#: name → (module, attribute), grouped like the method
_CATALOGUE: dict[str, tuple[str, str]] = {
    # 1. model
    "load_robot": (".model.robot", "load_robot"),
    "Robot": (".model.robot", "Robot"),
    "ModelError": (".model.errors", "ModelError"),
    "PARAM_NAMES": (".model.params", "PARAM_NAMES"),
    "PhysicalConsistencyWarning": (".model.params", "PhysicalConsistencyWarning"),
    "InconsistentInertiaError": (".model.params", "InconsistentInertiaError"),
    "Spring": (".model.springs", "Spring"),
    "load_springs": (".model.springs", "load_springs"),
    "with_payload": (".model.payload", "with_payload"),
    # 2. dynamics
    "build_dynamics": (".dynamics", "build_dynamics"),
    "Dynamics": (".dynamics", "Dynamics"),
    "robot_equations": (".dynamics.ld.api", "robot_equations"),
    "base_parameters": (".dynamics.baseparams", "base_parameters"),
    # 3. index
    "LinearityIndex": (".index.le", "LinearityIndex"),
    "Weights": (".index.le", "Weights"),
    "region_means": (".index.le", "region_means"),
    "TorqueIndex": (".index.torque", "TorqueIndex"),
    # 4. conditions
    "linear_conditions": (".index.conditions", "linear_conditions"),
    "constant_equations": (".index.conditions", "constant_equations"),
    # 5. design
    "load_design": (".design", "load_design"),
    "loads_design": (".design", "loads_design"),
    "optimize": (".design", "optimize"),
    # 6. simulation
    "simulate": (".simulation.run", "simulate"),
    "PD": (".simulation.controllers", "PD"),
    "PID": (".simulation.controllers", "PID"),
    "ComputedTorque": (".simulation.controllers", "ComputedTorque"),
    "LinearModelControl": (".simulation.controllers", "LinearModelControl"),
    "Controller": (".simulation.controllers", "Controller"),
    "JointStep": (".simulation.references", "JointStep"),
    "QuinticJoint": (".simulation.references", "QuinticJoint"),
    "JointTrajectory": (".simulation.references", "JointTrajectory"),
    "sweep_parameter": (".simulation.sweep", "sweep_parameter"),
    # 7. identification
    "identify": (".identification.pipeline", "identify"),
    "simulated_identification": (".identification.pipeline", "simulated_identification"),
    # 8. results (``to_dict()`` and ``str()``) and errors
    "Result": ("._util.result", "Result"),
    "Conditions": (".index.conditions", "Conditions"),
    "DesignResult": (".design.solve", "DesignResult"),
    "DesignRun": (".design.pipeline", "DesignRun"),
    "SimResult": (".simulation.run", "SimResult"),
    "SweepResult": (".simulation.sweep", "SweepResult"),
    "Identification": (".identification.pipeline", "Identification"),
    "UserError": ("._util.errors", "UserError"),
    "RegionError": ("._util.errors", "RegionError"),
    "InfeasibleDesignError": ("._util.errors", "InfeasibleDesignError"),
}

#: the front door's names: the catalogue's, in its order (ruff reads a literal list; a test holds
#: the two equal)
__all__ = ["load_robot", "Robot", "ModelError", "PARAM_NAMES", "PhysicalConsistencyWarning",
           "InconsistentInertiaError", "Spring", "load_springs", "with_payload",
           "build_dynamics", "Dynamics", "robot_equations", "base_parameters", "LinearityIndex",
           "Weights", "region_means", "TorqueIndex", "linear_conditions", "constant_equations",
           "load_design", "loads_design", "optimize", "simulate", "PD",
           "PID", "ComputedTorque", "LinearModelControl", "Controller", "JointStep",
           "QuinticJoint", "JointTrajectory", "sweep_parameter", "identify",
           "simulated_identification", "Result", "Conditions", "DesignResult", "DesignRun",
           "SimResult", "SweepResult", "Identification", "UserError", "RegionError",
           "InfeasibleDesignError"]


def _load(name: str) -> _Any:
    module, attr = _CATALOGUE[name]
    value = getattr(_importlib.import_module(module, __name__), attr)
    globals()[name] = value          # later look-ups skip __getattr__
    return value


def __getattr__(name: str) -> _Any:
    if name in _CATALOGUE:
        return _load(name)
    raise AttributeError(f"module 'linearity' has no attribute '{name}'")


def __dir__() -> list[str]:
    return sorted(__all__)


if _TYPE_CHECKING:  # for type checkers and editors: the same names, imported eagerly
    from ._util.errors import InfeasibleDesignError, RegionError, UserError
    from ._util.result import Result
    from .design import load_design, loads_design, optimize
    from .design.pipeline import DesignRun
    from .design.solve import DesignResult
    from .dynamics import Dynamics, build_dynamics
    from .dynamics.baseparams import base_parameters
    from .dynamics.ld.api import robot_equations
    from .identification.pipeline import Identification, identify, simulated_identification
    from .index.conditions import Conditions, constant_equations, linear_conditions
    from .index.le import LinearityIndex, Weights, region_means
    from .index.torque import TorqueIndex
    from .model.errors import ModelError
    from .model.params import PARAM_NAMES, InconsistentInertiaError, PhysicalConsistencyWarning
    from .model.payload import with_payload
    from .model.robot import Robot, load_robot
    from .model.springs import Spring, load_springs
    from .simulation.controllers import PD, PID, ComputedTorque, Controller, LinearModelControl
    from .simulation.references import JointStep, JointTrajectory, QuinticJoint
    from .simulation.run import SimResult, simulate
    from .simulation.sweep import SweepResult, sweep_parameter
