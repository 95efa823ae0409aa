"""``--jobs`` and ``--scheduler`` on ``sweep`` and ``optimize``: the same JSON as the serial run."""
from __future__ import annotations

import importlib.util
import json
import warnings

import pytest
from _support import DESIGNS

from linearity.cli.main import main

SWEEP = ["sweep", "odtu_aselsan", "--param", "M3", "--values", "0.5:2:0.5", "--step", "30,45,60",
         "--kp", "10,10,10", "--kv", "1,1,1", "--duration", "0.2", "--json"]


def _run(capsys, argv) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rc = main(argv)
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    return json.loads(cap.out)


def _starts(rep: dict) -> list:
    return [(s["LE"], s["status"], s["iterations"]) for s in rep["ipopt"]["starts"]]


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as c:
        yield c.scheduler_address


def test_sweep_jobs_and_scheduler_equal_serial(capsys, request):
    serial = _run(capsys, SWEEP)
    assert len(serial["rows"]) == 4
    assert _run(capsys, SWEEP + ["--jobs", "2"])["rows"] == serial["rows"]
    if importlib.util.find_spec("distributed") is None:
        pytest.skip("dask[distributed] not installed: --jobs checked, --scheduler skipped")
    address = request.getfixturevalue("cluster")
    assert _run(capsys, SWEEP + ["--scheduler", address])["rows"] == serial["rows"]


def test_optimize_jobs_and_scheduler_equal_serial(capsys, tmp_path, request):
    base = ["optimize", str(DESIGNS / "odtu_aselsan_attachment.toml"), "--json", "--no-plots",
            "--multistart", "5"]
    serial = _run(capsys, base + ["--out", str(tmp_path / "a")])
    par = _run(capsys, base + ["--out", str(tmp_path / "b"), "--jobs", "2"])
    assert len(_starts(serial)) == 5
    assert _starts(par) == _starts(serial)
    assert par["LE_after"] == serial["LE_after"] and par["variables"] == serial["variables"]
    if importlib.util.find_spec("distributed") is None:
        pytest.skip("dask[distributed] not installed: --jobs checked, --scheduler skipped")
    dask = _run(capsys, base + ["--out", str(tmp_path / "c"), "--scheduler", request.getfixturevalue("cluster")])
    assert _starts(dask) == _starts(serial) and dask["LE_after"] == serial["LE_after"]


@pytest.mark.parametrize("extra, words", [
    (["--jobs", "0"], "positive integer"),
    (["--jobs", "2", "--scheduler", "tcp://127.0.0.1:9"], "not allowed with"),
])
def test_bad_parallel_options(capsys, extra, words):
    with pytest.raises(SystemExit) as e:
        main(SWEEP + extra)
    assert e.value.code == 2 and words in capsys.readouterr().err


def test_a_sweep_too_short_to_pay_runs_serially_and_says_so(capsys, monkeypatch):
    monkeypatch.delenv("LINEARITY_MIN_PARALLEL_S")   # the default threshold, 1 s of work
    serial = _run(capsys, SWEEP)
    data = _run(capsys, SWEEP + ["--jobs", "2"])
    assert data["rows"] == serial["rows"]
    par = data["parallel"]
    assert par["mode"] == "serial" and par["asked"] == "processes" and par["serial_items"] == 4
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main([a for a in SWEEP if a != "--json"] + ["--jobs", "2"]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("parallel:")]
    assert len(lines) == 1 and lines[0].startswith("parallel: not used for 4 items") and "serially" in lines[0]
