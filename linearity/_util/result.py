"""The base of the library's result objects: ``to_dict()`` and ``str()``.

A result (a robot, an index, a set of conditions, a design, a simulation, a sweep, an
identification) computes in its own layer and knows nothing of presentation.  ``to_dict()``
gives its JSON-ready content (numbers in SI units, lists instead of arrays); ``str()`` gives
readable text through the renderer that :mod:`linearity.present.text` registers for its class
(``register_text``), so presentation stays at the end of the data flow and no layer imports
one above it (``docs/architecture.md``).  Importing :mod:`linearity` hands this module a
loader that registers the renderers at the first look-up (:func:`set_loader`).
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any

#: "module.QualName" of a class → the function giving the text of its instances
_RENDERERS: dict[str, Callable[[Any], str]] = {}


def class_key(cls: type) -> str:
    """The registry key of a class: ``"linearity.index.le.LinearityIndex"``."""
    return f"{cls.__module__}.{cls.__qualname__}"


def register_text(key: str, render: Callable[[Any], str]) -> None:
    """Make ``render(obj)`` the text of the instances of the class named ``key``
    (``"module.QualName"``, :func:`class_key`) and of its subclasses without their own."""
    _RENDERERS[key] = render


#: called once, before the first look-up, to register the renderers and writers; the front
#: door (:mod:`linearity`) sets it to import :mod:`linearity.present.text`, so that importing
#: the package stays free of numpy and no layer below ``present`` imports it
_loader: Callable[[], Any] | None = None


def set_loader(load: Callable[[], Any]) -> None:
    """Make ``load()`` run before the first renderer or writer look-up."""
    global _loader
    _loader = load


def _load_renderers() -> None:
    global _loader
    load, _loader = _loader, None
    if load is not None:
        load()


def text_of(obj: Any) -> str:
    """The registered text of ``obj`` (its class's, else the nearest base class's renderer);
    ``repr(obj)`` when none is registered."""
    _load_renderers()
    for cls in type(obj).__mro__:
        render = _RENDERERS.get(class_key(cls))
        if render is not None:
            return render(obj)
    return repr(obj)


class Result:
    """A computed result: ``to_dict()`` JSON-ready, ``str()`` readable text (rendered by
    :mod:`linearity.present`)."""

    def to_dict(self) -> dict:
        """JSON-ready content (SI units)."""
        raise NotImplementedError(f"{type(self).__name__}.to_dict")

    def __str__(self) -> str:
        return text_of(self)


#: name → a function of :mod:`linearity.present` that a pipeline below it calls to write its
#: figures or pages (``"design.figures"``, ``"design.html"``), registered like the renderers
_WRITERS: dict[str, Callable[..., Any]] = {}


def register_writer(name: str, write: Callable[..., Any]) -> None:
    """Make ``write`` the writer called :func:`writer` ``(name)`` (registered by ``present``)."""
    _WRITERS[name] = write


def writer(name: str) -> Callable[..., Any]:
    """The writer registered under ``name``; importing :mod:`linearity` registers them all."""
    _load_renderers()
    try:
        return _WRITERS[name]
    except KeyError:
        raise RuntimeError(f"no writer '{name}' is registered: import linearity first") from None
