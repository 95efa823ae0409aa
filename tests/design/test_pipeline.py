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


def test_a_design_folder_is_replaced_whole_or_not_at_all(tmp_path, monkeypatch):
    """``optimize(out=DIR)``: a failure after the URDF is written (here: in the last step)
    leaves the previous run's DIR as it was, with nothing hidden beside it; a rerun that
    succeeds gives a new folder in one step."""
    import os
    from pathlib import Path

    import pytest

    from linearity._util.errors import UserError
    from linearity.design import pipeline
    from linearity.design.pipeline import optimize

    design = Path(__file__).parents[2] / "studies" / "designs" / "planar_3r_free.toml"
    out = tmp_path / "o"
    optimize(design, out=out, plots=False)
    before = {n: (out / n).read_bytes() for n in os.listdir(out)}
    ino = os.stat(out).st_ino
    real = pipeline.write_design_files

    def broken(res, rep, folder):
        files = real(res, rep, folder)
        assert Path(files["urdf"]).parent == out   # reported as it will be …
        assert {n: (out / n).read_bytes() for n in os.listdir(out)} == before   # … but staged beside
        raise UserError("disk trouble")

    monkeypatch.setattr(pipeline, "write_design_files", broken)
    with pytest.raises(UserError, match="disk trouble"):
        optimize(design, out=out, plots=False)
    assert os.stat(out).st_ino == ino and {n: (out / n).read_bytes() for n in os.listdir(out)} == before
    assert os.listdir(tmp_path) == ["o"]
    monkeypatch.setattr(pipeline, "write_design_files", real)
    optimize(design, out=out, plots=False)
    assert os.stat(out).st_ino != ino and sorted(os.listdir(out)) == sorted(before)
    assert os.listdir(tmp_path) == ["o"]
