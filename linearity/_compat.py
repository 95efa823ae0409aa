"""Old import paths (before the pipeline layout) keep working for one release.

``import linearity.models`` still gives the module now at :mod:`linearity.model.robot`, with
a :class:`DeprecationWarning` naming the new path; submodules follow their package
(``linearity.ld.engine`` → ``linearity.dynamics.ld.engine``).  The alias is the module itself,
not a copy, so classes and state are shared.  ``linearity.index`` and ``linearity.cli`` are
packages now and re-export what the old modules had.  ``linearity.simulate`` and
``linearity.identify`` are the catalogue's functions; their old subpackages are
:mod:`linearity.simulation` and :mod:`linearity.identification`.
"""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import types
import warnings

#: old module → new module; a name below an old package maps with it
MOVED: dict[str, str] = {
    "linearity._pin": "linearity._util.pin",
    "linearity.actuators": "linearity.model.actuators",
    "linearity.balancing": "linearity.index.balancing",
    "linearity.baseparams": "linearity.dynamics.baseparams",
    "linearity.basis": "linearity.dynamics.basis",
    "linearity.commands": "linearity.cli",
    "linearity.conditions": "linearity.index.conditions",
    "linearity.design.validity": "linearity.model.validity",
    "linearity.design_folder": "linearity.design.folder",
    "linearity.errors": "linearity._util.errors",
    "linearity.files": "linearity._util.files",
    "linearity.fully_linear": "linearity.index.fully_linear",
    "linearity.gram": "linearity.index.gram",
    "linearity.guard": "linearity.dynamics.guard",
    "linearity.integrate": "linearity.dynamics.integrate",
    "linearity.index.basis": "linearity.dynamics.basis",
    "linearity.index.guard": "linearity.dynamics.guard",
    "linearity.index.integrate": "linearity.dynamics.integrate",
    "linearity.interrupts": "linearity._util.interrupts",
    "linearity.ld": "linearity.dynamics.ld",
    "linearity.mjcf": "linearity.present.export.mjcf",
    "linearity.models": "linearity.model.robot",
    "linearity.numbers": "linearity._util.numbers",
    "linearity.parallel": "linearity._util.parallel",
    "linearity.params": "linearity.model.params",
    "linearity.progress": "linearity._util.progress",
    "linearity.reference": "linearity.testing.reference",
    "linearity.repair": "linearity.model.repair",
    "linearity.springs": "linearity.model.springs",
    "linearity.torque_index": "linearity.index.torque",
    "linearity.urdf_check": "linearity.model.urdf_check",
    "linearity.view": "linearity.present.view",

}

#: (old module, name) → (new module, new name): functions that moved out of a module
MOVED_NAMES: dict[tuple[str, str], tuple[str, str]] = {
    ("linearity.index.le", "monte_carlo"): ("linearity.testing.oracles", "le_monte_carlo"),
    ("linearity.index.torque", "monte_carlo"): ("linearity.testing.oracles", "torque_monte_carlo"),
    ("linearity.simulation.sweep", "load_design"): ("linearity.simulation.sweep", "load_design_robot"),
}


def moved_attribute(module: str, name: str) -> object:
    """``module.name`` for a name that moved (with a DeprecationWarning); AttributeError otherwise.
    A module's ``__getattr__`` calls this: the one import of this module from below."""
    new = MOVED_NAMES.get((module, name))
    if new is None:
        raise AttributeError(f"module '{module}' has no attribute '{name}'")
    warnings.warn(f"{module}.{name} is deprecated: use {new[0]}.{new[1]}", DeprecationWarning, stacklevel=3)
    return getattr(importlib.import_module(new[0]), new[1])


def new_name(old: str) -> str | None:
    """The new dotted name of an old module path, or None if it did not move."""
    parts = old.split(".")
    for k in range(len(parts), 1, -1):
        head = ".".join(parts[:k])
        if head in MOVED:
            return ".".join([MOVED[head], *parts[k:]])
    return None


class _Finder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Resolves an old path to the already-importable new module."""

    def find_spec(self, fullname: str, path: object = None,
                  target: object = None) -> importlib.machinery.ModuleSpec | None:
        new = new_name(fullname)
        if new is None:
            return None
        return importlib.machinery.ModuleSpec(fullname, self, is_package=True)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType:
        new = new_name(spec.name)
        assert new is not None
        warnings.warn(f"{spec.name} is deprecated: import {new}", DeprecationWarning, stacklevel=2)
        module = importlib.import_module(new)
        self._real = (module.__spec__, getattr(module, "__loader__", None))
        return module

    def exec_module(self, module: types.ModuleType) -> None:
        """The module ran under its new name; keep its own spec and loader."""
        module.__spec__, module.__loader__ = self._real


def install() -> None:
    """Put the alias finder first, so an old path never loads a second copy of a module."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.insert(0, _Finder())


install()
