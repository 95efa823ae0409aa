"""The design figures drawn by a child process (:mod:`linearity.present.plot_worker`): the same
pixels as the in-process writer (fork and spawn), an error in the child is one line and leaves
no output, and closing the worker leaves no process behind."""
from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest
from _support import DESIGNS

from linearity._util.errors import UserError
from linearity._util.result import writer
from linearity.present import design_plots
from linearity.present.plot_worker import FIGURE_NAMES, FigureWorker

FORK = hasattr(os, "fork") and os.name == "posix"


@pytest.fixture(scope="module")
def report():
    """The UR5 spring design's report (contributions and changed parameters: both figures)."""
    import linearity as L
    return L.optimize(str(DESIGNS / "ur5_springs_nonadjacent.toml")).report


def _pixels(path: Path) -> np.ndarray:
    import matplotlib.image as mpimg
    return mpimg.imread(str(path))


def _in_process(rep: dict, folder: Path) -> list[Path]:
    folder.mkdir()
    return writer("design.figures")(rep, lambda name: folder / name)


@pytest.mark.parametrize("method", ["fork", "spawn"] if FORK else ["spawn"])
def test_worker_draws_the_in_process_pixels(report, tmp_path, method):
    ref = _in_process(report, tmp_path / "in")
    (tmp_path / "child").mkdir()
    with FigureWorker(method) as w:
        assert w.started == method
        got = w.submit(report, lambda name: tmp_path / "child" / name)()
    assert [p.name for p in got] == [p.name for p in ref] == list(FIGURE_NAMES)
    for a, b in zip(ref, got):
        pa, pb = _pixels(a), _pixels(b)
        assert pa.shape == pb.shape and pa.shape[0] > 100
        assert np.array_equal(pa, pb), a.name


def test_without_fork_the_worker_spawns(report, tmp_path, monkeypatch):
    monkeypatch.delattr(os, "fork", raising=False)
    (tmp_path / "o").mkdir()
    with FigureWorker() as w:
        assert w.started == "spawn"
        got = w.submit(report, lambda name: tmp_path / "o" / name)()
    assert {p.name for p in got} == set(FIGURE_NAMES)


@pytest.mark.parametrize("method", ["fork", "spawn"] if FORK else ["spawn"])
def test_an_error_in_the_child_is_one_line(report, tmp_path, method):
    bad = dict(report, contributions_before={"G": "not numbers", "H": [], "C": []})
    with FigureWorker(method) as w, pytest.raises(UserError) as e:
        w.submit(bad, lambda name: tmp_path / name)()
    msg = str(e.value)
    assert msg.startswith("cannot draw the figures: ") and "\n" not in msg and "Traceback" not in msg


def test_a_dead_child_is_one_line(report, tmp_path):
    w = FigureWorker("spawn").start()
    try:
        w._proc.kill()     # the child dies before it replies
        with pytest.raises(UserError, match="process drawing the figures stopped"):
            w.submit(report, lambda name: tmp_path / name)()
    finally:
        w.close()


def _slow_plot(rep, path):
    pidfile = Path(os.environ["PIDFILE"])
    tmp = pidfile.with_suffix(".tmp")
    tmp.write_text(str(os.getpid()))
    tmp.replace(pidfile)   # whole or absent: the test polls for it
    time.sleep(30)


def _gone(pid: int, within: float = 5.0) -> bool:
    t = time.monotonic() + within
    while time.monotonic() < t:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        try:   # a zombie of ours counts as gone once reaped
            if os.waitpid(pid, os.WNOHANG)[0] == pid:
                return True
        except ChildProcessError:
            pass
        time.sleep(0.05)
    return False


@pytest.mark.skipif(not FORK, reason="fork only")
def test_closing_the_worker_stops_every_drawing_process(report, tmp_path, monkeypatch):
    """Leaving the ``with`` block (an error, Ctrl-C in the caller) kills the child and the
    process it forked for the second figure: nothing keeps drawing into the folder."""
    pidfile = tmp_path / "pid"
    monkeypatch.setenv("PIDFILE", str(pidfile))
    monkeypatch.setattr(design_plots, "FIGURES", (design_plots.FIGURES[0], (_slow_plot, "parameters.png")))
    w = FigureWorker("fork").start()
    child = w._pid
    w.submit(report, lambda name: tmp_path / name)
    t = time.monotonic() + 60
    while not pidfile.exists() and time.monotonic() < t:
        time.sleep(0.05)
    drawer = int(pidfile.read_text())
    assert drawer != child
    w.close()
    assert _gone(child) and _gone(drawer)


@pytest.mark.slow
@pytest.mark.skipif(not FORK, reason="the patched figure reaches a forked child only")
def test_optimize_with_a_failing_figure_writes_nothing(tmp_path, monkeypatch, capsys):
    """``linearity optimize``: a figure that cannot be drawn is exit 2, one line, and no folder."""
    from linearity.cli.main import main

    def broken(rep, path):
        raise ValueError("no figure today")
    monkeypatch.setattr(design_plots, "FIGURES", ((broken, "contributions.png"),))
    monkeypatch.setattr("linearity.present.plot_worker._fork_safe", lambda: True)   # the child sees the patch
    out = tmp_path / "o"
    rc = main(["optimize", str(DESIGNS / "ur5_springs_nonadjacent.toml"), "--out", str(out), "--json"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert err[-1] == "linearity: error: cannot draw the figures: ValueError: no figure today"
    assert not out.exists()


@pytest.mark.skipif(not FORK, reason="the patch reaches a forked child only")
def test_a_child_without_matplotlib_is_one_line(report, tmp_path, monkeypatch):
    def no_matplotlib():
        raise ModuleNotFoundError("No module named 'matplotlib'")
    monkeypatch.setattr("linearity.present.plot_worker._warm_up", no_matplotlib)
    with FigureWorker("fork") as w, pytest.raises(UserError) as e:
        w.submit(report, lambda name: tmp_path / name)()
    assert str(e.value) == "cannot draw the figures: ModuleNotFoundError: No module named 'matplotlib'"


def test_a_worker_serves_one_job_per_child_and_can_be_reused(report, tmp_path):
    with FigureWorker() as w:
        for k in range(2):
            (tmp_path / str(k)).mkdir()
            got = w.submit(report, lambda name, k=k: tmp_path / str(k) / name)()
            assert {p.name for p in got} == set(FIGURE_NAMES) and w.started is None
