"""SIGINT/SIGTERM become exceptions that run every cleanup; a swallowed one is still seen."""
from __future__ import annotations

import os
import signal

import pytest

from linearity._util import interrupts
from linearity._util.atomic import atomic_write


def test_sigint_and_sigterm_raise_inside_catching_and_handlers_are_restored():
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    with pytest.raises(KeyboardInterrupt) as e, interrupts.catching():
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10 ** 7):
            pass
    assert not isinstance(e.value, interrupts.Terminated)
    assert interrupts.received() == signal.SIGINT
    with pytest.raises(interrupts.Terminated), interrupts.catching():
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(10 ** 7):
            pass
    assert interrupts.received() == signal.SIGTERM
    assert {s: signal.getsignal(s) for s in before} == before


def test_swallowed_interrupt_is_raised_again_by_check():
    with interrupts.catching():
        try:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(10 ** 7):
                pass
        except KeyboardInterrupt:
            pass                               # what CasADi does inside IPOPT
        with pytest.raises(KeyboardInterrupt):
            interrupts.check()


def test_polling_records_without_raising_then_check_raises():
    with interrupts.catching():
        with pytest.raises(KeyboardInterrupt), interrupts.polling():
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(10 ** 6):
                pass                       # not interrupted here
            reached = True
        assert reached


def test_sigterm_during_an_atomic_write_leaves_no_temp_file(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old")

    class Stream:
        def encode(self, _):
            os.kill(os.getpid(), signal.SIGTERM)   # arrives while the temp file exists
            for _ in range(10 ** 7):
                pass
            return b"new"
    with pytest.raises(interrupts.Terminated), interrupts.catching():
        from linearity._util import atomic
        atomic._atomic(target, lambda tmp: (open(tmp, "wb").write(b"partial"), Stream().encode(0)))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]
    assert target.read_text() == "old"
    atomic_write(target, "fine")
    assert target.read_text() == "fine"


def test_check_outside_catching_never_fires_a_stale_signal():
    with pytest.raises(KeyboardInterrupt), interrupts.catching():
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10 ** 7):
            pass
    assert interrupts.received() == signal.SIGINT      # still readable after the block
    interrupts.check()                                   # but no longer raised
    with interrupts.catching():
        assert interrupts.received() is None            # a new block starts clean
        interrupts.check()
