"""One command run's state: the inputs it read, ``--force``, ``--trust-xacro`` and whether an
output is standard output.  The CLI wraps every command in :func:`run_scope`; the state is a
context variable (:func:`current_run`), read by the input readers and the output checks."""
from __future__ import annotations

import contextlib
import contextvars
import os
from collections.abc import Iterator


class _Run:
    def __init__(self, force: bool, trust_xacro: bool = False) -> None:
        self.force = force
        self.trust_xacro = trust_xacro
        self.inputs: dict[str, str] = {}  # resolved path → what it was read as
        self.stdout_taken = False


#: the current run: a context variable, not a module global, so that a run is explicit state of
#: the caller's context (a thread started inside a run starts without one, as a Dask worker does)
_RUN: contextvars.ContextVar[_Run | None] = contextvars.ContextVar("linearity_run", default=None)


@contextlib.contextmanager
def run_scope(force: bool = False, trust_xacro: bool = False) -> Iterator[None]:
    """One command run (the CLI wraps every command in it): inputs read in it are remembered
    and no output of the run may replace one; ``force`` lifts the input size caps;
    ``trust_xacro`` expands ``.xacro`` files with xacro's own Python (``--trust-xacro``)."""
    token = _RUN.set(_Run(force, trust_xacro))
    try:
        yield
    finally:
        _RUN.reset(token)


def note_input(path: str | os.PathLike, what: str = "input") -> None:
    """Remember ``path`` as an input of the current run (outside :func:`run_scope`: nothing)."""
    run = _RUN.get()
    if run is not None:
        run.inputs.setdefault(os.path.realpath(path), what)


def forced() -> bool:
    """Whether the current run was given ``--force``."""
    run = _RUN.get()
    return bool(run and run.force)


def trusted_xacro() -> bool:
    """Whether the current run was given ``--trust-xacro``."""
    run = _RUN.get()
    return bool(run and run.trust_xacro)


def stdout_taken() -> bool:
    """Whether an output of the current run is standard output (``-``): summaries then go to
    stderr."""
    run = _RUN.get()
    return bool(run and run.stdout_taken)


def current_run() -> _Run | None:
    """The state of the current run (``None`` outside :func:`run_scope`)."""
    return _RUN.get()
