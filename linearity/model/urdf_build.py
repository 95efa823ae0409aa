"""Pinocchio's model built from prepared URDF text: urdfdom's C++ messages captured (they name
the cause of a failure better than Pinocchio's), and a large description parsed in a child
process so that Ctrl-C and SIGTERM stop it at once."""
from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from pathlib import Path

from .._util.pin import pin
from .errors import ModelError


@contextlib.contextmanager
def _captured_stderr():
    """Redirect file descriptor 2 (urdfdom's C++ messages) into a buffer; yields a list that
    holds the captured text once the block ends."""
    out: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no usable fd 2: nothing to capture
        yield out
        return
    try:
        buf = _capture_file()
    except OSError:  # no memory file and no writable temporary folder: nothing is captured
        os.close(saved)
        yield out
        return
    with buf:
        os.dup2(buf.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            buf.seek(0)
            out.append(buf.read().decode("utf-8", "replace"))


def _capture_file():
    """A file for urdfdom's messages: an anonymous memory file (Linux, no temporary folder
    needed), else a temporary file."""
    if hasattr(os, "memfd_create"):
        with contextlib.suppress(OSError):
            return os.fdopen(os.memfd_create("linearity-urdfdom", getattr(os, "MFD_CLOEXEC", 0)), "w+b")
    return tempfile.TemporaryFile()


#: Above this many bytes of URDF, Pinocchio parses in a child process, so that Ctrl-C and
#: SIGTERM stop it at once (its C++ parser does not return to Python until it is done).
WORKER_BYTES = 2 * 1024 ** 2


def _build_model_any(text: str):
    """``(model, failure, captured stderr)``: Pinocchio's model of the URDF text (in a child
    process above :data:`WORKER_BYTES`)."""
    if len(text) > WORKER_BYTES and hasattr(os, "fork"):
        return _build_in_child(text)
    return _build_model_here(text)


def _build_in_child(text: str):
    """:func:`_build_model` in a forked child; the parent waits interruptibly and kills the
    child on a signal."""
    import multiprocessing as mp
    import pickle
    ctx = mp.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child_build, args=(text, send), daemon=True)
    proc.start()
    send.close()
    try:
        while not recv.poll(0.05):
            if not proc.is_alive() and not recv.poll(0):
                break
        try:
            payload, failure, cpp = recv.recv()
        except EOFError:  # the child died: urdfdom recurses once per link and overflows its stack
            proc.join(5)
            raise ModelError(f"Pinocchio's URDF parser crashed (exit status {proc.exitcode}) on this "
                             f"{len(text) / 1e6:.3g} MB description: the kinematic tree is too large or too "
                             "deep for it; merge fixed links") from None
        return (pickle.loads(payload) if payload is not None else None), failure, cpp
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join(1)
        recv.close()


def _child_build(text: str, send) -> None:  # pragma: no cover - runs in the child process
    import pickle
    import signal
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    model, failure, cpp = _build_model_here(text)
    try:
        payload = pickle.dumps(model) if model is not None else None
    except Exception as e:  # a model Pinocchio cannot serialise
        payload, failure = None, f"the model cannot be passed back from the parser ({e})"
    send.send((payload, failure, cpp))
    send.close()


def _build_model_here(text: str):
    with _captured_stderr() as cpp:
        try:
            return pin.buildModelFromXML(text), None, cpp
        except Exception as e:  # Pinocchio's parser raises RuntimeError/ValueError with its own text
            return None, (str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__), cpp


def _build_model(text: str, path: Path) -> pin.Model:
    """Pinocchio's model of the prepared URDF text; urdfdom's own message on failure."""
    model, failure, cpp = _build_model_any(text)
    if failure is not None:
        # urdfdom's own messages (if any) name the cause better than "not a valid URDF model"
        cause = [ln.strip() for ln in "".join(cpp).splitlines() if ln.strip()]
        raise ModelError(f"Pinocchio could not build {path}: "
                         + (f"{cause[0]} ({failure})" if cause else failure))
    return model
