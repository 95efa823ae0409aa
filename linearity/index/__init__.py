"""The index layer: the Linearity Index and its torque-unit twin as quadratic forms in π.

* :mod:`.le` — :class:`LinearityIndex` (``LE = πᵀQπ + 2bᵀπ + c``), :class:`Weights`,
  :func:`region_means`, regions;
* :mod:`.torque` — :class:`TorqueIndex` (LE_τ in N²·m²);
* :mod:`.quadratic` — the quadratic-form core both indices build on;
* :mod:`.gram` — exact joint-by-joint integration (the joint basis and its 1-D integrals are
  :mod:`linearity.dynamics.basis` and :mod:`linearity.dynamics.integrate`; memory and time
  estimates before a build, :mod:`linearity.dynamics.guard`);
* :mod:`.conditions`, :mod:`.fully_linear`, :mod:`.balancing` — what the index implies.

``from linearity.index import X`` (the module of the old layout) keeps working: names are
looked up in :mod:`.le` on first use, so importing a sibling such as :mod:`.gram` stays cheap;
``linearity.index.basis``, ``.integrate`` and ``.guard`` (now in :mod:`linearity.dynamics`) and
``monte_carlo`` (now :mod:`linearity.testing.oracles`) keep working with a DeprecationWarning.
"""
from __future__ import annotations

import importlib
from typing import Any

_SUBMODULES = {"le", "torque", "gram", "integrate", "basis", "guard", "conditions", "fully_linear", "balancing"}
__all__ = ["LinearityIndex", "Weights", "region_means", "check_region", "parse_region", "TorqueIndex"]


def __getattr__(name: str) -> Any:
    if name.startswith("__"):
        raise AttributeError(name)
    if name in _SUBMODULES:          # ``from linearity.index import gram``: the submodule, not .le
        return importlib.import_module(f".{name}", __name__)
    module = importlib.import_module(".torque" if name == "TorqueIndex" else ".le", __name__)
    try:
        return getattr(module, name)
    except AttributeError:
        raise AttributeError(f"module 'linearity.index' has no attribute '{name}'") from None
