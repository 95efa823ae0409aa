"""Ctrl-C and SIGTERM stop a running command: exit 130 (SIGINT) or 143 (SIGTERM), the last
stderr line says so, no temporary file is left, no worker process survives."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from _support import DESIGNS, ROOT

#: end-to-end: each test runs a command in its own process and signals it (slow)
pytestmark = [pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals"), pytest.mark.slow]


def _run_and_signal(args: list[str], sig: int, after: float = 1.5, wait_for_workers: bool = False
                    ) -> tuple[int, list[str], list[int]]:
    """Start ``linearity ARGS``, wait until it is at work (an optimize has loaded IPOPT; any other
    command has printed its first stderr line, the model's load warning), let it run ``after``
    seconds more, send ``sig``; return (exit status, stderr lines, the processes it had started)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen([sys.executable, "-m", "linearity", *args], cwd=ROOT, env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        if args[0] == "optimize":
            # optimize prints its warnings with the report, at the end: wait for the solver instead
            assert _wait_for_library(p, "ipopt"), "the command ended before it solved anything"
            first = ""
        else:
            first = p.stderr.readline()            # blocks until the command has loaded the model
            assert first, "the command ended before printing anything"
        time.sleep(after)
        kids = _descendants(p.pid)
        deadline = time.monotonic() + 30   # on a busy machine the workers may take longer to start
        while wait_for_workers and len(kids) < 3 and time.monotonic() < deadline:   # tracker, server, a worker
            time.sleep(0.1)
            kids = _descendants(p.pid)
        assert p.poll() is None, "the command finished before the signal: make it longer"
        p.send_signal(sig)
        _, rest = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    return p.returncode, (first + rest).strip().splitlines(), kids


def _wait_for_library(p: subprocess.Popen, name: str, timeout: float = 120.0) -> bool:
    """Wait until process ``p`` has mapped a shared library whose path holds ``name``
    (``/proc/PID/maps``; without /proc, five seconds); False if it ended or the time ran out first."""
    if not os.path.exists(f"/proc/{p.pid}/maps"):
        time.sleep(5.0)
        return p.poll() is None
    deadline = time.monotonic() + timeout
    while p.poll() is None and time.monotonic() < deadline:
        try:
            with open(f"/proc/{p.pid}/maps") as f:
                if name in f.read():
                    return True
        except OSError:
            return False
        time.sleep(0.05)
    return False


def _descendants(pid: int) -> list[int]:
    try:
        out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    except FileNotFoundError:   # no pgrep: nothing to check
        return []
    kids = [int(x) for x in out.split()]
    return kids + [g for k in kids for g in _descendants(k)]


def _alive(pids: list[int], wait: float = 5.0) -> list[int]:
    t = time.monotonic() + wait
    while True:
        left = []
        for q in pids:
            try:
                os.kill(q, 0)
                with open(f"/proc/{q}/stat") as f:          # a zombie is dead
                    if f.read().split(")")[-1].split()[0] == "Z":
                        continue
                left.append(q)
            except (ProcessLookupError, FileNotFoundError):
                pass
        if not left or time.monotonic() > t:
            return left
        time.sleep(0.1)


def _files(folder) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")) if folder.exists() else []


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_sigint_stops_optimize_even_inside_ipopt(tmp_path, jobs):
    out = tmp_path / "o"
    rc, err, kids = _run_and_signal(["optimize", str(DESIGNS / "odtu_aselsan_attachment.toml"), "--out",
                               str(out), "--json", "--no-plots", "--multistart", "20000", "--force",
                               "--jobs", jobs], signal.SIGINT, wait_for_workers=jobs == "2")
    assert rc == 130, err[-5:]
    assert err[-1] == "linearity: interrupted"
    assert _files(out) == []                   # nothing written, no hidden temp file
    assert _files(tmp_path) == []              # nor a staging folder beside it (.o.tmp-*)
    if jobs == "2":
        assert kids, "no worker process was running"
    assert _alive(kids) == []


@pytest.mark.parametrize("after", [0.2, 0.4, 0.7, 1.5])
def test_sigterm_stops_a_sweep_and_cleans_up(tmp_path, after):
    """0.2-0.7 s: while the forkserver still imports, before any worker exists (the workers it
    then started, after this process had gone, printed tracebacks below the last line)."""
    rc, err, kids = _run_and_signal(["sweep", "odtu_aselsan", "--param", "M3", "--values", "0.5:10:0.001",
                               "--force", "--kp", "10,10,10", "--kv", "1,1,1", "--duration", "2",
                               "--plot", str(tmp_path / "pi.png"), "--jobs", "2"], signal.SIGTERM, after=after)
    assert rc == 143, err[-5:]
    assert err[-1] == "linearity: interrupted (SIGTERM)", err[-8:]
    assert not any("Traceback" in line for line in err), err
    assert _files(tmp_path) == []
    assert kids and _alive(kids) == []


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_optimize_and_its_figure_process(tmp_path, sig):
    """The figure process (started first, importing matplotlib) dies with the command: the
    signal goes to the command alone, which kills it; nothing is written."""
    out = tmp_path / "o"
    rc, err, kids = _run_and_signal(["optimize", str(DESIGNS / "odtu_aselsan_attachment.toml"), "--out",
                                     str(out), "--json", "--multistart", "20000", "--force", "--jobs", "1"],
                                    sig, after=0.5)
    assert rc == interrupts_status(sig), err[-5:]
    assert err[-1].startswith("linearity: interrupted")
    assert kids, "no figure process was running"
    assert _alive(kids) == []
    assert _files(out) == [] and _files(tmp_path) == []   # no staging folder beside it either


def interrupts_status(sig: int) -> int:
    from linearity._util.interrupts import EXIT_STATUS
    return EXIT_STATUS[sig]


def test_ctrl_c_to_the_process_group_stops_optimize_and_its_figure_processes(tmp_path):
    """Ctrl-C in a terminal signals the whole foreground group: the command and its figure
    processes; it still exits 130 with one line, and nothing survives or is written."""
    out = tmp_path / "o"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen([sys.executable, "-m", "linearity", "optimize", str(DESIGNS / "odtu_aselsan_attachment.toml"),
                          "--out", str(out), "--json", "--multistart", "20000", "--force", "--jobs", "1"],
                         cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    try:
        assert _wait_for_library(p, "ipopt"), "the command ended before it solved anything"
        time.sleep(0.5)
        kids = _descendants(p.pid)
        assert p.poll() is None and kids
        os.killpg(p.pid, signal.SIGINT)
        _, rest = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    err = rest.strip().splitlines()
    assert p.returncode == 130, err[-5:]
    assert err[-1] == "linearity: interrupted"
    assert _alive(kids) == []
    assert _files(out) == [] and _files(tmp_path) == []   # no staging folder beside it either
