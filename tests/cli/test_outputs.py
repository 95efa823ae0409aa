"""Outputs of the commands through linearity._util.outputs: umask modes, kept modes, a locked folder,
no escape from the output folder."""
from __future__ import annotations

import os

from linearity._util import atomic
from linearity._util import outputs as O
from linearity.cli.main import main


def test_equations_output_mode_follows_umask_and_is_kept(tmp_path, capsys):
    out = tmp_path / "eq.txt"
    old = os.umask(0o022)
    try:
        assert main(["equations", "planar_3r", "--expand", "semi", "-o", str(out)]) == 0
        assert os.stat(out).st_mode & 0o777 == 0o644
        os.chmod(out, 0o600)
        assert main(["equations", "planar_3r", "--expand", "semi", "-o", str(out)]) == 0
        assert os.stat(out).st_mode & 0o777 == 0o600
    finally:
        os.umask(old)
    assert sorted(os.listdir(tmp_path)) == ["eq.txt"]  # no temporary or lock file left


def test_a_run_into_a_locked_folder_is_refused(tmp_path, capsys):
    busy = tmp_path / "busy"
    with O.output_folder(busy, "optimize") as run:
        atomic.atomic_write(run.path("report.json"), "{}")
        rc = main(["simulate", "planar_3r", "--kp", "1,1,1", "--kv", "1,1,1", "--duration", "0.1",
                   "--csv", str(busy / "run.csv")])
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and "another linearity run is writing into" in err[-1]
    assert sorted(os.listdir(busy)) == [".linearity-optimize.json", "report.json"]


def test_design_name_cannot_escape(tmp_path, monkeypatch, capsys):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    (work / "d.toml").write_text('model = "planar_3r"\nname = "x/../../../ESCAPED"\n'
                                 '[[links]]\nlink = 2\nfree = ["mass"]\nmass = [0.1, 5]\n')
    assert main(["optimize", "d.toml"]) == 2
    assert "not a usable name" in capsys.readouterr().err.splitlines()[-1]
    assert not any(p.name.startswith("ESCAPED") for p in tmp_path.rglob("*"))
    assert sorted(os.listdir(work)) == ["d.toml"]


def test_optimize_out_swaps_its_folder_and_refuses_what_it_would_destroy(tmp_path, capsys):
    """``optimize --out DIR``: a rerun gives a new folder in one step (the old one's inode is
    gone, nothing hidden is left beside it); a symbolic link, a file, a FIFO or a folder of the
    user's as DIR is one line, exit 2, and left as it was."""
    from pathlib import Path
    design = str(Path(__file__).parents[2] / "studies" / "designs" / "planar_3r_free.toml")
    out = tmp_path / "o"
    assert main(["optimize", design, "--out", str(out), "--no-plots", "--json"]) == 0
    first = os.stat(out).st_ino
    (out / "notes.txt").write_text("mine")
    assert main(["optimize", design, "--out", str(out), "--no-plots", "--json"]) == 0
    assert os.stat(out).st_ino != first
    assert sorted(os.listdir(out)) == [".linearity-optimize.json", "notes.txt", "planar_3r_free_links.urdf",
                                       "report.json"]
    assert sorted(n for n in os.listdir(tmp_path) if n.startswith(".")) == []
    capsys.readouterr()
    (tmp_path / "link").symlink_to("o")
    (tmp_path / "file").write_text("")
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.tex").write_text("")
    for name, why in (("link", "it is a symbolic link"), ("file", "it is a file, not a folder"),
                      ("fifo", "it is a FIFO"), ("mine", "not empty and not a folder written by linearity")):
        rc = main(["optimize", design, "--out", str(tmp_path / name), "--no-plots"])
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and why in err[-1] and "Traceback" not in "\n".join(err), err
    assert sorted(os.listdir(tmp_path)) == ["fifo", "file", "link", "mine", "o"]
    assert os.listdir(tmp_path / "mine") == ["thesis.tex"]
