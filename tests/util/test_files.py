"""Output files: atomic, umask modes, kept modes, runs as a unit (staging, manifest, leftovers
removed, rollback), locks against concurrent runs, duplicate paths, names, full disk."""
from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import subprocess

import pytest

from linearity._util import atomic, locks, paths
from linearity._util import outputs as O
from linearity._util.errors import UserError


@contextlib.contextmanager
def umask(m: int):
    old = os.umask(m)
    try:
        yield
    finally:
        os.umask(old)


def mode(p) -> int:
    return os.stat(p).st_mode & 0o777


def listing(d) -> list[str]:
    return sorted(str(p.relative_to(d)) for p in d.rglob("*"))


# ---------------------------------------------------------------------- modes
@pytest.mark.parametrize("mask, expected", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_new_files_get_the_umask_mode(tmp_path, mask, expected):
    with umask(mask):
        assert atomic.new_file_mode() == expected
        atomic.atomic_write(tmp_path / "a.txt", "x")
        with O.outputs("test") as run:
            atomic.atomic_write(run.file(tmp_path / "b.txt"), "y")
        with O.output_folder(tmp_path / "out", "test") as run:
            atomic.atomic_write(run.path("c.txt"), "z")
    assert mode(tmp_path / "a.txt") == expected
    assert mode(tmp_path / "b.txt") == expected
    assert mode(tmp_path / "out" / "c.txt") == expected


def test_figures_get_the_umask_mode(tmp_path):
    from linearity.present.figures import pyplot, save_figure
    plt = pyplot()
    with umask(0o022):
        save_figure(plt.figure(), tmp_path / "f.png")
    assert mode(tmp_path / "f.png") == 0o644


def test_a_replaced_file_keeps_its_mode(tmp_path):
    for i, write in enumerate((lambda p: atomic.atomic_write(p, "new"),
                               lambda p: _run_write(p))):
        p = tmp_path / f"keep{i}.txt"
        p.write_text("old")
        os.chmod(p, 0o640)
        with umask(0o022):
            write(p)
        assert p.read_text() == "new" and mode(p) == 0o640


def _run_write(p):
    with O.outputs("test") as run:
        atomic.atomic_write(run.file(p), "new")


# ---------------------------------------------------------------------- runs as units
def test_output_folder_unit_manifest_and_leftovers(tmp_path):
    out = tmp_path / "out"
    with O.output_folder(out, "optimize") as run:
        for name in ("report.json", "a.urdf", "plot.png"):
            atomic.atomic_write(run.path(name), name)
        assert not (out / "report.json").exists()  # nothing in place before the end
        assert run.final(run.path("a.urdf")) == out / "a.urdf"
    assert listing(out) == [".linearity-optimize.json", "a.urdf", "plot.png", "report.json"]
    assert json.loads((out / ".linearity-optimize.json").read_text())["files"] == ["report.json", "a.urdf", "plot.png"]
    (out / "mine.txt").write_text("user file")
    with O.output_folder(out, "optimize") as run:  # a rerun without the plot
        atomic.atomic_write(run.path("report.json"), "second")
        atomic.atomic_write(run.path("a.urdf"), "second")
    assert listing(out) == [".linearity-optimize.json", "a.urdf", "mine.txt", "report.json"]
    assert (out / "report.json").read_text() == "second"


def test_a_failed_run_changes_nothing(tmp_path):
    out = tmp_path / "out"
    with O.output_folder(out, "optimize") as run:
        atomic.atomic_write(run.path("report.json"), "first")
        atomic.atomic_write(run.path("plot.png"), "first")
    before = listing(out)
    for exc in (UserError("bad"), KeyboardInterrupt()):
        with pytest.raises(type(exc)), O.output_folder(out, "optimize") as run:
            atomic.atomic_write(run.path("report.json"), "second")
            raise exc
        assert listing(out) == before and (out / "report.json").read_text() == "first"
    fresh = tmp_path / "new" / "deeper"
    with pytest.raises(UserError), O.outputs("simulate") as run:
        atomic.atomic_write(run.file(fresh / "x.csv"), "data")
        raise UserError("bad")
    assert not (tmp_path / "new").exists()  # folders the run created are gone again


def test_commit_failure_rolls_back(tmp_path, monkeypatch):
    """A failure while loose files are moved into place: the old ones return."""
    for name in ("a.txt", "b.txt", "c.txt"):
        (tmp_path / name).write_text("old " + name)
    real = os.replace
    calls = {"n": 0}

    def flaky(src, dst):
        calls["n"] += 1
        if calls["n"] == 4:  # in the middle of moving the new files into place
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(src, dst)

    with pytest.raises(UserError, match="No space left on device; nothing was changed"):
        with O.outputs("simulate") as run:
            for name in ("a.txt", "b.txt", "c.txt"):
                atomic.atomic_write(run.file(tmp_path / name), "new " + name)
            monkeypatch.setattr(os, "replace", flaky)
    monkeypatch.setattr(os, "replace", real)
    assert listing(tmp_path) == ["a.txt", "b.txt", "c.txt"]
    assert all((tmp_path / n).read_text() == "old " + n for n in ("a.txt", "b.txt", "c.txt"))


def test_two_runs_into_one_folder_do_not_mix(tmp_path):
    out = tmp_path / "out"
    with O.output_folder(out, "optimize") as first:
        atomic.atomic_write(first.path("report.json"), "first")
        with pytest.raises(UserError, match="another linearity run is writing into"):
            with O.output_folder(out, "optimize"):
                pass
        with pytest.raises(UserError, match="another linearity run"), O.outputs("simulate") as other:
            other.file(out / "x.csv")
    with O.output_folder(out, "optimize") as third:  # free again
        atomic.atomic_write(third.path("report.json"), "third")
    assert (out / "report.json").read_text() == "third" and not (out / locks.LOCK_NAME).exists()


def test_loose_files_lock_per_file(tmp_path):
    with O.outputs("simulate") as a:
        atomic.atomic_write(a.file(tmp_path / "a.csv"), "a")
        with O.outputs("index") as b:  # another file in the same folder: fine
            atomic.atomic_write(b.file(tmp_path / "b.png"), "b")
        with pytest.raises(UserError, match="another linearity run is writing .*a.csv"):
            with O.outputs("simulate") as c:
                c.file(tmp_path / "a.csv")
        with pytest.raises(UserError, match="another linearity run is writing into"):
            with O.output_folder(tmp_path, "optimize"):  # a folder owner waits for the loose runs
                pass
    assert sorted(os.listdir(tmp_path)) == ["a.csv", "b.png"]


def test_a_second_process_is_refused(tmp_path):
    import sys
    out = tmp_path / "out"
    code = ("import sys, time; from linearity._util import outputs as O\n"
            "with O.output_folder(sys.argv[1], 'optimize') as r:\n"
            "    print('locked', flush=True); sys.stdin.readline()\n")
    env = {**os.environ, "PYTHONPATH": os.getcwd()}
    p = subprocess.Popen([sys.executable, "-c", code, str(out)], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert p.stdout.readline().strip() == "locked"
        with pytest.raises(UserError, match="another linearity run"), O.output_folder(out, "optimize"):
            pass
    finally:
        p.communicate("\n", timeout=30)
    with O.output_folder(out, "optimize") as r:
        atomic.atomic_write(r.path("x"), "ok")


def test_same_path_twice_and_folders_as_files(tmp_path):
    with pytest.raises(UserError, match="--plot and --csv both name"), O.outputs("simulate") as run:
        run.file(tmp_path / "x.png", "--csv")
        run.file(tmp_path / "sub" / ".." / "x.png", "--plot")
    assert listing(tmp_path) == []
    (tmp_path / "d").mkdir()
    with pytest.raises(UserError, match="it is a folder"):
        atomic.atomic_write(tmp_path / "d", "x")
    with pytest.raises(UserError, match="--output: cannot write .* it is a folder"), O.outputs("equations") as run:
        run.file(tmp_path / "d", "--output")
    (tmp_path / "f").write_text("")
    with pytest.raises(UserError, match="is a file, not a folder"), O.output_folder(tmp_path / "f", "optimize"):
        pass


@pytest.mark.parametrize("name", ["x/../../../ESCAPED", "..", ".", ".hidden", "a b", "", "a\\b", "é", "a/b"])
def test_unsafe_names(name):
    with pytest.raises(UserError, match="not a usable name"):
        paths.safe_name(name, "name")


def test_safe_names():
    for name in ("design", "ur5_counterweights", "v1.2-final"):
        assert paths.safe_name(name) == name


def test_read_only_folder(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root ignores folder permissions")
    d = tmp_path / "ro"
    d.mkdir()
    os.chmod(d, 0o500)
    try:
        with pytest.raises(UserError, match="Permission denied"):
            atomic.atomic_write(d / "x.txt", "x")
    finally:
        os.chmod(d, 0o700)


@pytest.fixture
def tiny_disk(tmp_path):
    """A 64 kB tmpfs (needs root and mount); skipped where it cannot be made."""
    d = tmp_path / "tiny"
    d.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("a small tmpfs needs root and mount(8)")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(d)], capture_output=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.decode().strip()}")
    try:
        yield d
    finally:
        subprocess.run(["umount", str(d)], capture_output=True)


def test_full_disk_is_an_error_and_leaves_the_old_run(tiny_disk):
    out = tiny_disk / "out"
    with O.output_folder(out, "optimize") as run:
        atomic.atomic_write(run.path("report.json"), "small")
    with pytest.raises(UserError, match="No space left on device"), O.output_folder(out, "optimize") as run:
        atomic.atomic_write(run.path("report.json"), "x" * 10)
        atomic.atomic_write(run.path("big.bin"), b"\0" * 200_000)
    assert listing(out) == [".linearity-optimize.json", "report.json"]
    assert (out / "report.json").read_text() == "small"
    with pytest.raises(UserError, match="No space left on device"):
        atomic.atomic_write(tiny_disk / "big.bin", b"\0" * 200_000)
    assert sorted(os.listdir(tiny_disk)) == ["out"]
