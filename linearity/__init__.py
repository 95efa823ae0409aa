"""linearity: closed-form robot dynamics and the Linearity Index (MODISA-4, METU 1994)."""
from __future__ import annotations

from .models import Robot, load_robot, ModelError
from .params import PARAM_NAMES, PhysicalConsistencyWarning, InconsistentInertiaError

__all__ = ["Robot", "load_robot", "ModelError", "PARAM_NAMES",
           "PhysicalConsistencyWarning", "InconsistentInertiaError"]
__version__ = "0.1.0"
