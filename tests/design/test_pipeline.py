"""The design pipeline's report bookkeeping."""
from __future__ import annotations

from types import SimpleNamespace

from linearity.design.pipeline import _count_every_start

NOTE = ("free body positions, spring attachment points or lengths make the problem non-convex: "
        "best of 1 starts (see the spread)")


def test_one_start_count_after_exchange_rounds():
    """Two exchange rounds after a 2-start solve: the spread counts 2 + 1 + 1 starts, and so
    does the optimality note (it said 'best of 1 starts' beside 'multistart: 4/4')."""
    res = SimpleNamespace(starts=[object()] * 4, certificate={"convex": False, "note": NOTE})
    _count_every_start(res, rounds=2)
    assert "best of 4 starts over 3 solves (see the spread)" in res.certificate["note"]
    once = SimpleNamespace(starts=[object()] * 2, certificate={"convex": False, "note": NOTE})
    _count_every_start(once, rounds=0)
    assert once.certificate["note"] == NOTE
