"""Output folders appear at once: built in a hidden sibling ``.DIR.tmp-*`` and renamed into
place (a new folder) or swapped with the old one (``renameat2(RENAME_EXCHANGE)``, or two
renames where that is missing); the user's own files are carried over, anything that is not a
folder written by linearity is refused, and a failure leaves DIR as it was."""
from __future__ import annotations

import contextlib
import errno
import os
import threading

import pytest

from linearity._util import atomic, reading
from linearity._util import folder_swap as FS
from linearity._util import outputs as O
from linearity._util import run as R
from linearity._util.errors import UserError

SET = ("report.json", "robot.urdf", "plot.png")


@contextlib.contextmanager
def umask(m: int):
    old = os.umask(m)
    try:
        yield
    finally:
        os.umask(old)


def write_run(out, tag: str, names=SET) -> None:
    with O.output_folder(out, "optimize") as run:
        for name in names:
            atomic.atomic_write(run.path(name), tag)


def siblings(parent) -> list[str]:
    """Hidden entries beside the output folder (staging, set-aside folders, locks)."""
    return sorted(n for n in os.listdir(parent) if n.startswith("."))


@pytest.fixture(params=["exchange", "two renames"])
def swap(request, monkeypatch, tmp_path):
    """Every swap test runs with renameat2 and with the fallback of two renames."""
    if request.param == "exchange":
        a, b = tmp_path / ".probe-a", tmp_path / ".probe-b"
        a.mkdir()
        b.mkdir()
        ok = FS.exchange(a, b)
        a.rmdir()
        b.rmdir()
        if not ok:
            pytest.skip("renameat2(RENAME_EXCHANGE) is not available here")
    else:
        monkeypatch.setattr(FS, "exchange", lambda a, b: False)
    return request.param


def test_a_new_folder_appears_in_one_rename(tmp_path, monkeypatch):
    out = tmp_path / "out"
    seen = []
    real = os.rename

    def rename(src, dst):
        seen.append((os.path.basename(src), os.path.basename(dst), sorted(os.listdir(src))))
        return real(src, dst)

    monkeypatch.setattr(os, "rename", rename)
    with O.output_folder(out, "optimize") as run:
        for name in SET:
            atomic.atomic_write(run.path(name), "1")
            assert not out.exists()   # nothing at DIR until the end
        staging = run.path("report.json").parent
        assert staging.parent == tmp_path and staging.name.startswith(".out.tmp-")
    assert len(seen) == 1 and seen[0][1] == "out"
    assert seen[0][2] == sorted([*SET, ".linearity-optimize.json"])   # complete before the rename
    assert sorted(os.listdir(out)) == sorted([*SET, ".linearity-optimize.json"])
    assert siblings(tmp_path) == []


def test_a_reader_never_sees_a_mixed_folder(tmp_path, swap):
    """A thread lists and reads DIR while it is rewritten 40 times: every view it gets holds the
    whole set of one run, never a new report.json beside old files."""
    out = tmp_path / "out"
    write_run(out, "0")
    stop = threading.Event()
    views: list[set[str]] = []
    bad: list[str] = []

    def current(fd) -> bool:
        """Whether fd is still the folder at DIR (not an old one swapped out and being removed)."""
        try:
            return os.path.samestat(os.fstat(fd), os.stat(out))
        except FileNotFoundError:
            return False

    def reader():
        while not stop.is_set():
            try:
                fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
            except FileNotFoundError:
                bad.append("DIR missing")   # the fallback's window (two renames) would show here
                continue
            try:
                names = set(os.listdir(fd))
                tags = set()
                for n in sorted(names & set(SET)):
                    with os.fdopen(os.open(n, os.O_RDONLY, dir_fd=fd)) as f:
                        tags.add(f.read())
                lost = None
            except FileNotFoundError as e:
                lost = e.filename
            live = current(fd)   # a folder swapped out is being removed: its views do not count
            os.close(fd)
            if not live:
                continue
            if lost is not None or names != {*SET, ".linearity-optimize.json"}:
                bad.append(f"listing {sorted(names)}, missing {lost}")
            else:
                views.append(tags)

    t = threading.Thread(target=reader)
    t.start()
    try:
        for i in range(1, 41):
            write_run(out, str(i))
    finally:
        stop.set()
        t.join()
    if swap == "two renames":   # DIR is missing between the two renames: say so, nothing else
        bad = [b for b in bad if b != "DIR missing"]
    assert not bad, bad[:5]
    assert views and all(len(v) == 1 for v in views)   # one run's files in every view
    assert (out / "report.json").read_text() == "40" and siblings(tmp_path) == []


def test_a_rerun_swaps_the_folder(tmp_path, swap):
    out = tmp_path / "out"
    write_run(out, "first", (*SET, "old_only.png"))
    before = os.stat(out).st_ino
    (out / "mine.txt").write_text("user file")
    (out / "notes").mkdir()
    (out / "notes" / "n.md").write_text("notes")
    (out / "link").symlink_to("mine.txt")
    mine = os.stat(out / "mine.txt").st_ino
    write_run(out, "second")
    assert os.stat(out).st_ino != before   # a new folder, not files moved into the old one
    assert sorted(os.listdir(out)) == sorted([*SET, ".linearity-optimize.json", "mine.txt", "notes", "link"])
    assert (out / "report.json").read_text() == "second"
    assert os.stat(out / "mine.txt").st_ino == mine and (out / "notes" / "n.md").read_text() == "notes"
    assert os.readlink(out / "link") == "mine.txt"
    assert siblings(tmp_path) == []   # the old folder is gone, no lock left


@pytest.mark.parametrize("exc", [UserError("bad"), KeyboardInterrupt()])
def test_a_failure_mid_run_leaves_the_old_folder(tmp_path, exc):
    out = tmp_path / "out"
    write_run(out, "first")
    ino = os.stat(out).st_ino
    with pytest.raises(type(exc)), O.output_folder(out, "optimize") as run:
        atomic.atomic_write(run.path("report.json"), "second")
        raise exc
    assert os.stat(out).st_ino == ino and (out / "report.json").read_text() == "first"
    assert siblings(tmp_path) == []
    fresh = tmp_path / "a" / "b"
    with pytest.raises(type(exc)), O.output_folder(fresh, "optimize") as run:
        atomic.atomic_write(run.path("report.json"), "x")
        raise exc
    assert sorted(os.listdir(tmp_path)) == ["out"]   # the folders it created are gone too


@pytest.mark.parametrize("where", ["fsync", "swap", "second rename"])
def test_a_failure_while_swapping_changes_nothing(tmp_path, monkeypatch, where):
    out = tmp_path / "out"
    write_run(out, "first")
    full = OSError(errno.ENOSPC, "No space left on device")

    def fail(*a, **kw):
        raise full

    if where == "fsync":
        monkeypatch.setattr(FS, "fsync_tree", fail)
    elif where == "swap":
        monkeypatch.setattr(FS, "exchange", fail)
    else:   # the fallback: old folder set aside, then the new one fails to move in
        monkeypatch.setattr(FS, "exchange", lambda a, b: False)
        real = os.rename

        def rename(src, dst):
            if os.path.basename(src).startswith(".out.tmp-"):
                raise full
            return real(src, dst)
        monkeypatch.setattr(os, "rename", rename)
    with pytest.raises(UserError, match="No space left on device; nothing was changed"):
        write_run(out, "second")
    assert (out / "report.json").read_text() == "first"
    assert sorted(os.listdir(out)) == sorted([*SET, ".linearity-optimize.json"])
    assert siblings(tmp_path) == []


def test_folder_modes_follow_the_umask_and_are_kept(tmp_path):
    for mask, expected in ((0o022, 0o755), (0o077, 0o700), (0o002, 0o775)):
        out = tmp_path / f"new{mask:o}"
        with umask(mask):
            write_run(out, "x")
        assert os.stat(out).st_mode & 0o7777 == expected
        assert os.stat(out / "report.json").st_mode & 0o777 == expected & 0o666
    out = tmp_path / "new22"
    os.chmod(out, 0o750)
    with umask(0o022):
        write_run(out, "y")
    assert os.stat(out).st_mode & 0o7777 == 0o750   # a replaced folder keeps its mode


def test_what_is_not_a_design_folder_is_refused(tmp_path):
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to("real")
    (tmp_path / "file").write_text("")
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.tex").write_text("keep")
    for name, why in (("link", "it is a symbolic link"), ("file", "it is a file, not a folder"),
                      ("fifo", "it is a FIFO"), ("mine", "not empty and not a folder written by linearity")):
        with pytest.raises(UserError, match=why):
            write_run(tmp_path / name, "x")
    assert sorted(os.listdir(tmp_path)) == ["fifo", "file", "link", "mine", "real"]
    assert os.listdir(tmp_path / "real") == [] and os.listdir(tmp_path / "mine") == ["thesis.tex"]
    write_run(tmp_path / "real", "x")   # an empty folder is fine
    assert (tmp_path / "real" / "report.json").read_text() == "x"


def test_inputs_and_the_current_folder_are_protected(tmp_path, monkeypatch):
    out = tmp_path / "out"
    write_run(out, "first")
    (out / "design.toml").write_text("model = 'planar_3r'")
    with R.run_scope():
        reading.read_input(out / "design.toml", "design file")   # a file of the user's: carried over
        write_run(out, "second")
    assert (out / "design.toml").read_text() == "model = 'planar_3r'"
    with R.run_scope():
        reading.read_input(out / "robot.urdf", "model")   # written by the last run: would be lost
        with pytest.raises(UserError, match="holds an input of this run"):
            write_run(out, "third")
    assert (out / "report.json").read_text() == "second"
    monkeypatch.chdir(out)
    with pytest.raises(UserError, match="the current folder"):
        write_run(".", "fourth")
    with pytest.raises(UserError, match="the current folder"):
        write_run(out, "fourth")
    assert (out / "report.json").read_text() == "second"


def test_leftovers_of_a_killed_run_are_removed(tmp_path):
    out = tmp_path / "out"
    write_run(out, "first")
    for stale in (".out.tmp-dead", ".out.old-beef"):
        (tmp_path / stale).mkdir()
        (tmp_path / stale / "report.json").write_text("half")
    (tmp_path / ".other.tmp-keep").mkdir()   # another folder's: left alone
    write_run(out, "second")
    assert siblings(tmp_path) == [".other.tmp-keep"]


def test_a_single_file_into_a_folder_being_built_is_refused(tmp_path):
    out = tmp_path / "out"
    with O.output_folder(out, "optimize") as run:   # out does not exist yet
        atomic.atomic_write(run.path("report.json"), "x")
        with pytest.raises(UserError, match="another linearity run is writing into"), O.outputs("simulate") as o:
            o.file(out / "run.csv")
    assert sorted(os.listdir(out)) == [".linearity-optimize.json", "report.json"]


def test_a_run_killed_between_the_two_renames_is_recovered(tmp_path):
    out = tmp_path / "out"
    write_run(out, "first")
    os.rename(out, tmp_path / ".out.old-dead")   # as the fallback leaves it when killed
    with O.output_folder(out, "optimize") as run:
        assert (out / "report.json").read_text() == "first"   # put back before anything else
        atomic.atomic_write(run.path("report.json"), "second")
    assert (out / "report.json").read_text() == "second" and siblings(tmp_path) == []


def test_a_run_of_loose_files_with_a_folder_of_its_own(tmp_path, monkeypatch):
    """``identify --out DIR --plot FILE``: the folder swaps in at once after the loose files
    are in place; if the swap fails the loose files are rolled back too."""
    out, plot = tmp_path / "ident", tmp_path / "fit.png"

    def run(tag: str) -> None:
        with O.outputs("identify") as r:
            r.own_folder(out)
            atomic.atomic_write(r.file(plot, "--plot"), tag)
            for name in ("report.json", "identified.urdf"):
                atomic.atomic_write(r.file(out / name, "--out"), tag)
            assert not out.exists() or (out / "report.json").read_text() != tag

    run("first")
    assert sorted(os.listdir(out)) == [".linearity-identify.json", "identified.urdf", "report.json"]
    run("second")
    assert plot.read_text() == "second" and (out / "report.json").read_text() == "second"

    def fail(*a, **kw):
        raise OSError(errno.EIO, "Input/output error")
    monkeypatch.setattr(FS, "exchange", fail)
    with pytest.raises(UserError, match="Input/output error; nothing was changed"):
        run("third")
    assert plot.read_text() == "second" and (out / "report.json").read_text() == "second"
    assert sorted(os.listdir(tmp_path)) == ["fit.png", "ident"]


@pytest.mark.parametrize("fallback", [False, True])
def test_a_signal_during_the_swap_comes_after_it(tmp_path, monkeypatch, fallback):
    """Ctrl-C while the folders are swapped is held until the commit is done: DIR is the new
    folder, whole, and nothing is left beside it; then the interrupt is raised."""
    import signal

    class Stop(BaseException):
        pass

    def handler(signum, frame):
        raise Stop

    out = tmp_path / "out"
    write_run(out, "first")
    real = FS.exchange

    def exchange(a, b):
        os.kill(os.getpid(), signal.SIGINT)
        return False if fallback else real(a, b)

    monkeypatch.setattr(FS, "exchange", exchange)
    old = signal.signal(signal.SIGINT, handler)
    try:
        with pytest.raises(Stop):
            write_run(out, "second")
    finally:
        signal.signal(signal.SIGINT, old)
    assert (out / "report.json").read_text() == "second"
    assert sorted(os.listdir(out)) == sorted([*SET, ".linearity-optimize.json"]) and siblings(tmp_path) == []
