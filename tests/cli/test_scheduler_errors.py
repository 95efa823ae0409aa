"""``--scheduler`` at something that is not a working Dask scheduler, through the real
command: exit 2, one line last on stderr, no traceback, no "Exception ignored" at exit, and
within the documented 10 s (docs/parallel.md)."""
from __future__ import annotations

import subprocess
import sys
import time

import pytest
from _support.fake_servers import fake_server

pytest.importorskip("distributed")

SWEEP = ["sweep", "planar_3r", "--param", "M3", "--values", "1,2", "--kp", "1,1,1", "--kv", "1,1,1",
         "--duration", "0.2", "--scheduler"]


def _run(target: str, cwd) -> tuple[int, list[str], float]:
    t = time.monotonic()
    p = subprocess.run([sys.executable, "-m", "linearity", *SWEEP, target], cwd=cwd, capture_output=True,
                       text=True, timeout=120, stdin=subprocess.DEVNULL)
    return p.returncode, p.stderr.strip().splitlines(), time.monotonic() - t


def _one_line(err: list[str]) -> str:
    text = "\n".join(err)
    assert "Traceback" not in text and "Exception ignored" not in text, text
    assert err and err[-1].startswith("linearity: error: --scheduler"), text
    return err[-1]


@pytest.mark.parametrize("kind", ["http", "garbage"])
def test_a_server_that_is_not_dask(kind, tmp_path):
    with fake_server(kind) as address:
        rc, err, _ = _run(address, tmp_path)
    assert rc == 2 and "not in Dask's protocol" in _one_line(err)


@pytest.mark.parametrize("content", [b"{}", b'{"address": 5}', bytes(range(256)) * 4])
def test_a_bad_scheduler_file(content, tmp_path, monkeypatch, capsys):
    """(In this process: nothing connects, so there is no client to leave behind.)"""
    from linearity.cli.main import main
    (tmp_path / "s.json").write_bytes(content)
    monkeypatch.chdir(tmp_path)
    assert main(SWEEP + ["s.json"]) == 2
    assert "not a Dask scheduler file" in _one_line(capsys.readouterr().err.strip().splitlines())


@pytest.mark.slow
def test_a_silent_server_fails_within_the_timeout(tmp_path):
    """It accepts and never answers: the error within 10 s of the probe (plus start-up)."""
    with fake_server("silent") as address:
        rc, err, took = _run(address, tmp_path)
    assert rc == 2 and "cannot reach a Dask scheduler" in _one_line(err) and "within 10 s" in err[-1]
    assert took < 10 + 15          # the start-up of a fresh interpreter on a busy machine included


@pytest.mark.slow
def test_a_real_scheduler_without_workers(tmp_path):
    sched = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                              "--port", "0", "--no-dashboard", "--scheduler-file", str(tmp_path / "s.json")],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(300):
            if (tmp_path / "s.json").is_file() and (tmp_path / "s.json").stat().st_size:
                break
            time.sleep(0.1)
        rc, err, _ = _run("s.json", tmp_path)
    finally:
        sched.terminate()
        sched.wait(10)
    assert rc == 2 and "has no workers (waited 10 s); start some with: dask worker tcp://" in _one_line(err)
