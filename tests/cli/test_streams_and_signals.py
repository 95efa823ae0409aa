"""The command line's streams and signals, end to end: stdout closed or full, '-' as stdout,
an axis at any scale, and signals during the parse of a huge URDF."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from _support import ROOT

from linearity.cli.main import main

P3R = (ROOT / "models" / "planar_3r.urdf").read_text()
CMD = [sys.executable, "-m", "linearity"]


def _run(args, **kw):
    return subprocess.run(CMD + args, capture_output=True, text=True, timeout=120, **kw)


def _big_urdf(path, n: int, star: bool = False) -> None:
    """``n`` fixed links in a chain, or all on the root (``star``: Pinocchio's parser then takes
    long, quadratically in ``n``; a chain deep enough crashes it, which the child process contains)."""
    links = "".join(f'<link name="l{k}"/>' for k in range(n + 1))
    joints = "".join(f'<joint name="j{k}" type="fixed"><parent link="l{0 if star else k}"/><child link="l{k + 1}"/>'
                     f'<origin xyz="0 0 0.001"/></joint>' for k in range(n))
    path.write_text(f'<?xml version="1.0"?><robot name="big">{links}{joints}</robot>')


def _children(pid: int) -> list[int]:
    """The child processes of ``pid`` (Linux ``/proc``)."""
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    stat = f.read()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(d))
    return out


def _wait_for_the_parser(pid: int, timeout: float = 30.0) -> None:
    """Until the command ``pid`` has forked its URDF parser (a child process; a large file is
    parsed in one) and a moment more; without ``/proc``, 4 s (the imports take less)."""
    if not os.path.isdir("/proc"):
        time.sleep(4.0)
        return
    t = time.monotonic() + timeout
    while not _children(pid) and time.monotonic() < t:
        time.sleep(0.05)
    time.sleep(0.3)


@pytest.mark.slow
def test_full_or_closed_stdout_is_exit_1_with_one_line():
    with open("/dev/full", "w") as full:
        r = subprocess.run(CMD + ["info", "planar_3r"], stdout=full, stderr=subprocess.PIPE, text=True, timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(lines) == 1, r.stderr
    assert lines[0].startswith("linearity: error: cannot write to standard output")
    r = subprocess.run(CMD + ["info", "planar_3r"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                       text=True, timeout=120, preexec_fn=lambda: os.close(1))
    assert r.returncode == 1 and r.stderr.strip().splitlines() == [
        "linearity: error: standard output is closed; run with an output (e.g. > FILE)"], r.stderr


def test_dash_is_stdout_for_text_outputs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "planar_3r", "--kp", "1,1,1", "--kv", "1,1,1", "--duration", "0.2", "--csv", "-"]) == 0
    out, err = capsys.readouterr()
    rows = out.strip().splitlines()
    assert rows[0].split(",")[1:4] == ["q1", "q2", "q3"] and len(rows) == 4  # header + 3 samples only
    assert "planar_3r" in err  # the summary went to stderr
    assert os.listdir(tmp_path) == []  # no file named '-'


def test_bare_linearity_prints_usage_and_one_error(capsys):
    assert main([]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("usage: linearity") and err[-1].startswith("linearity: error: no command given")


@pytest.mark.slow
def test_axis_at_any_scale_gives_the_same_index(tmp_path):
    """urdfdom normalises 0 0 1e200 to 0 (overflow): H22 = G2 = 0 and LE 68.37 before."""
    import linearity as L
    ref = L.LinearityIndex(L.load_robot("planar_3r")).value()
    for axis in ("0 0 1e200", "0 0 1e-200", "0 0 7"):
        p = tmp_path / "a.urdf"
        p.write_text(P3R.replace('<axis xyz="0 0 1"/>', f'<axis xyz="{axis}"/>'))
        le = L.LinearityIndex(L.load_robot(str(p))).value()
        assert le == pytest.approx(ref, rel=1e-12), axis
    assert ref == pytest.approx(192.46, abs=0.01)


def test_too_many_links_are_refused_quickly(tmp_path, capsys):
    p = tmp_path / "big.urdf"
    _big_urdf(p, 100_000)
    t0 = time.perf_counter()
    assert main(["info", str(p)]) == 2
    assert time.perf_counter() - t0 < 5
    assert "more than 10,000 links and joints" in capsys.readouterr().err.strip().splitlines()[-1]


@pytest.mark.slow
@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signals_during_the_parse_of_a_huge_urdf(tmp_path, sig, status):
    p = tmp_path / "big.urdf"
    _big_urdf(p, 30_000, star=True)   # Pinocchio parses it for about 10 s
    proc = subprocess.Popen(CMD + ["info", str(p), "--force"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    _wait_for_the_parser(proc.pid)  # the checks done, inside the parser process
    assert proc.poll() is None, proc.communicate()
    t0 = time.perf_counter()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    elapsed = time.perf_counter() - t0
    assert proc.returncode == status, err[-2000:]
    assert elapsed < 1.0, elapsed
    assert err.strip().splitlines()[-1].startswith("linearity: interrupted")


@pytest.mark.slow
def _small_stack() -> None:
    """A 2 MB stack (soft limit) for the command: urdfdom's recursion then overflows at the
    same depth on every machine, whatever its default (8 MB, or unlimited)."""
    import resource
    hard = resource.getrlimit(resource.RLIMIT_STACK)[1]
    soft = 2 << 20 if hard == resource.RLIM_INFINITY else min(2 << 20, hard)
    resource.setrlimit(resource.RLIMIT_STACK, (soft, hard))


def test_a_crash_of_the_urdf_parser_is_one_line(tmp_path):
    """A 25 000-deep chain overflows urdfdom's recursion on a 2 MB stack (a segfault in-process
    before; 100 000 links do it on the usual 8 MB)."""
    p = tmp_path / "deep.urdf"
    _big_urdf(p, 25_000)
    r = _run(["info", str(p), "--force"], preexec_fn=_small_stack)
    assert r.returncode == 2, r.stderr[-2000:]
    assert "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith("linearity: error: Pinocchio's URDF parser crashed")
