"""The index layer: the Linearity Index and its torque-unit twin as quadratic forms in π.

* :mod:`.le` — :class:`LinearityIndex` (``LE = πᵀQπ + 2bᵀπ + c``), :class:`Weights`,
  :func:`region_means`, regions;
* :mod:`.torque` — :class:`TorqueIndex` (LE_τ in N²·m²);
* :mod:`.quadratic` — the quadratic-form core both indices build on;
* :mod:`.gram` — exact joint-by-joint integration (the joint basis and its 1-D integrals are
  :mod:`linearity.dynamics.basis` and :mod:`linearity.dynamics.integrate`; memory and time
  estimates before a build, :mod:`linearity.dynamics.guard`);
* :mod:`.conditions`, :mod:`.balancing` — what the index implies.

``from linearity.index import X``: names are looked up in :mod:`.le` (:class:`TorqueIndex` in
:mod:`.torque`) on first use, so importing a sibling such as :mod:`.gram` stays cheap.
"""
from __future__ import annotations

import importlib
from typing import Any

_SUBMODULES = {"le", "torque", "quadratic", "gram", "region", "lengths", "conditions", "coupled", "balancing",
               "real_springs"}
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
