"""The base of the library's result objects: ``to_dict()`` and ``str()``.

A result (a robot, an index, a set of conditions, a design, a simulation, a sweep, an
identification) computes in its own layer and knows nothing of presentation.  ``to_dict()``
gives its JSON-ready content (numbers in SI units, lists instead of arrays); ``str()`` gives
readable text through the function its class names in :attr:`Result.text_renderer`
(``"linearity.present.text:robot_text"``), imported at the first ``str()`` of one.  No layer
imports one above it (``docs/architecture.md``), ``import linearity`` stays free of numpy, and a
``str()`` imports the renderer's module only (not the other result classes, not CasADi).  The
name travels with the class: renaming a class keeps its text; a renderer that is renamed fails
at its first use and in ``tests/test_docs.py``, which resolves every class's.
"""
from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any, ClassVar

#: "module:function" → the function (imported once)
_RESOLVED: dict[str, Callable[[Any], str]] = {}


def renderer(name: str) -> Callable[[Any], str]:
    """The function called ``name`` (``"module:function"``), imported at the first call."""
    render = _RESOLVED.get(name)
    if render is None:
        module, sep, attr = name.partition(":")
        if not sep or not module or not attr:
            raise ValueError(f"text renderer {name!r}: give 'module:function'")
        render = _RESOLVED[name] = getattr(importlib.import_module(module), attr)
    return render


def text_of(obj: Any) -> str:
    """The text of ``obj`` (its class's :attr:`Result.text_renderer`, inherited by subclasses
    that name none); ``repr(obj)`` when there is none."""
    name = getattr(type(obj), "text_renderer", None)
    return repr(obj) if name is None else renderer(name)(obj)


class Result:
    """A computed result: ``to_dict()`` JSON-ready, ``str()`` readable text (rendered by
    :mod:`linearity.present`)."""

    #: the function (``"module:function"`` in :mod:`linearity.present`) giving the text of an
    #: instance; imported at the first ``str()``, so that the result's layer imports no
    #: presentation.  Subclasses inherit it.
    text_renderer: ClassVar[str | None] = None

    def to_dict(self) -> dict:
        """JSON-ready content (SI units)."""
        raise NotImplementedError(f"{type(self).__name__}.to_dict")

    def __str__(self) -> str:
        return text_of(self)


#: called once, before the first writer look-up, to register the writers; the front door
#: (:mod:`linearity`) sets it to import :mod:`linearity.present.text`, so that importing the
#: package stays free of numpy and no layer below ``present`` imports it
_loader: Callable[[], Any] | None = None


def set_loader(load: Callable[[], Any]) -> None:
    """Make ``load()`` run before the first writer look-up."""
    global _loader
    _loader = load


def _load_writers() -> None:
    global _loader
    load, _loader = _loader, None
    if load is not None:
        load()


#: name → a function of :mod:`linearity.present` that a pipeline below it calls to write its
#: figures or pages (``"design.figures"``, ``"design.html"``), registered when
#: :mod:`linearity.present.text` is imported
_WRITERS: dict[str, Callable[..., Any]] = {}


def register_writer(name: str, write: Callable[..., Any]) -> None:
    """Make ``write`` the writer called :func:`writer` ``(name)`` (registered by ``present``)."""
    _WRITERS[name] = write


def writer(name: str) -> Callable[..., Any]:
    """The writer registered under ``name``; importing :mod:`linearity` registers them all."""
    _load_writers()
    try:
        return _WRITERS[name]
    except KeyError:
        raise RuntimeError(f"no writer '{name}' is registered: import linearity first") from None
