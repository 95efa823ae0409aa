"""The output and input openers (:mod:`linearity._util.outputs`, :mod:`linearity._util.reading`):
special files are never replaced, inputs of a run are never overwritten, setuid/setgid bits
are dropped, '-' is stdout, stale staging folders go, FIFOs never block, size caps."""
from __future__ import annotations

import os
import stat
import threading

import pytest

from linearity._util import atomic, reading
from linearity._util import outputs as O
from linearity._util import run as R
from linearity._util.errors import UserError


def test_replaced_file_keeps_mode_without_setuid(tmp_path):
    p = tmp_path / "x.csv"
    p.write_text("old")
    os.chmod(p, 0o6755)
    atomic.atomic_write(p, "new")
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o755
    with O.outputs("t") as run:
        staged = run.file(p, "--csv")
        staged.write_text("newer")
    os.chmod(p, 0o4750)
    with O.outputs("t") as run:
        run.file(p, "--csv").write_text("newest")
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o750 and p.read_text() == "newest"


@pytest.mark.parametrize("kind", ["fifo", "device", "folder"])
def test_special_files_are_never_replaced(tmp_path, kind):
    p = tmp_path / "out"
    if kind == "fifo":
        os.mkfifo(p)
    elif kind == "device":
        if os.geteuid() != 0:
            pytest.skip("mknod needs root")
        os.mknod(p, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # a copy of /dev/null
    else:
        p.mkdir()
    before = os.lstat(p)
    for write in (lambda: atomic.atomic_write(p, "x"), lambda: O.outputs("t").__enter__().file(p, "--csv")):
        with pytest.raises(UserError, match="out: it is a"):
            write()
    after = os.lstat(p)
    assert stat.S_IFMT(after.st_mode) == stat.S_IFMT(before.st_mode) and after.st_ino == before.st_ino


def test_inputs_of_the_run_are_never_outputs(tmp_path):
    src = tmp_path / "r.urdf"
    src.write_text("<robot/>")
    link = tmp_path / "alias.csv"
    link.symlink_to(src)
    with R.run_scope():
        assert reading.read_input_text(src, "URDF") == "<robot/>"
        for target in (src, link, tmp_path / "." / "r.urdf"):
            with pytest.raises(UserError, match="it is an input of this run"):
                atomic.atomic_write(target, "x")
    # registered before the input was read: refused when the run commits, nothing written
    with R.run_scope(), pytest.raises(UserError, match="input of this run"), O.outputs("t") as run:
        run.file(src, "--csv").write_text("overwritten")
        reading.read_input(src, "URDF")
    assert src.read_text() == "<robot/>"
    atomic.atomic_write(tmp_path / "other.csv", "x")  # outside a run scope nothing is remembered


def test_input_opener_messages_and_caps(tmp_path):
    fifo = tmp_path / "p"
    os.mkfifo(fifo)
    done = threading.Event()

    def read():
        with pytest.raises(UserError, match="is a FIFO"):
            reading.read_input(fifo, "springs file")
        done.set()
    t = threading.Thread(target=read)
    t.start()
    t.join(5)
    assert done.is_set(), "reading a FIFO blocked"
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    with pytest.raises(UserError, match="symbolic link loop"):
        reading.read_input(tmp_path / "a", "x")
    with pytest.raises(UserError, match="not found"):
        reading.read_input(tmp_path / "none", "x")
    with pytest.raises(UserError, match="is a device"):
        reading.read_input("/dev/zero", "x")
    with pytest.raises(UserError, match="is a folder"):
        reading.read_input(tmp_path, "x")
    big = tmp_path / "big.toml"
    with open(big, "wb") as f:
        f.truncate(reading.MAX_TABLE_BYTES + 1)
    with pytest.raises(UserError, match="over the cap of 50 MB.*--force"):
        reading.read_input(big, "design file")
    with R.run_scope(force=True):
        assert len(reading.read_input(big, "design file")) == reading.MAX_TABLE_BYTES + 1
    small = tmp_path / "s.csv"
    small.write_text("1")
    seen: list[int] = []
    assert reading.read_input(small, "data", data=True, estimate=seen.append) == b"1"
    assert seen == [1]  # the estimate sees the size before the bytes are read


def test_stdout_and_long_names(tmp_path, capsysbinary):
    with R.run_scope():
        with O.outputs("t") as run:
            staged = run.file("-", "--csv", stdout=True)
            staged.write_text("a,b\n1,2\n")
            assert R.stdout_taken()
            with pytest.raises(UserError, match="both name standard output"):
                run.file("-", "--other", stdout=True)
        with pytest.raises(UserError, match="not possible"), O.outputs("t") as run:
            run.file("-", "--plot")
    assert capsysbinary.readouterr().out == b"a,b\n1,2\n"
    with pytest.raises(UserError, match="too long"):
        atomic.atomic_write(tmp_path / ("a" * 300), "x")
    name = "b" * 250  # legal, and its hidden staging and lock names stay legal too
    with O.outputs("t") as run:
        run.file(tmp_path / name, "--csv").write_text("ok")
    assert (tmp_path / name).read_text() == "ok"
    assert sorted(os.listdir(tmp_path)) == [name]


def test_stale_staging_folders_are_removed(tmp_path):
    out = tmp_path / "o"
    stale = out / ".staging-optimize-deadbeef"
    stale.mkdir(parents=True)
    (stale / "robot.urdf").write_text("half")
    other = out / ".staging-sweep-cafe"  # another command's: left alone
    other.mkdir()
    with O.output_folder(out, "optimize") as run:
        run.path("report.json").write_text("{}")
    assert not stale.exists() and other.exists()
    assert (out / "report.json").read_text() == "{}"


def test_a_full_disk_names_the_real_file(tmp_path, monkeypatch):
    real_replace = os.replace

    def full(src, dst, *a, **kw):
        if ".part" in str(dst):
            raise OSError(28, "No space left on device")
        return real_replace(src, dst, *a, **kw)
    monkeypatch.setattr(os, "replace", full)
    with pytest.raises(UserError) as e, O.outputs("t") as run:
        atomic.atomic_write(run.file(tmp_path / "x.csv", "--csv"), "data")
    assert "x.csv" in str(e.value) and ".part" not in str(e.value)
    assert os.listdir(tmp_path) == []
