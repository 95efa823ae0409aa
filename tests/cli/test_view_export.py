"""``linearity view`` and ``linearity export``: outputs, and bad input as one-line errors with
exit status 2 and no file written."""
from __future__ import annotations

import json
import shutil

import pytest

from linearity.cli.main import main


def _err_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert err and err[-1].startswith("linearity: error:")
    assert len([ln for ln in err if ln.startswith("linearity: error:")]) == 1
    return err[-1]


def test_view_png_and_html(tmp_path, capsys):
    assert main(["view", "ur5", "--q", "0,-pi/4,pi/3,0,0.5,0", "--output", str(tmp_path / "u.png"), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["links"] == "URDF visuals" and rep["triangles"] > 500
    assert (tmp_path / "u.png").stat().st_size > 10_000
    assert main(["view", "odtu_aselsan", "--output", str(tmp_path / "o.html")]) == 0
    assert "wrote" in capsys.readouterr().out
    assert (tmp_path / "o.html").read_text().startswith("<!DOCTYPE html>")


def test_view_design_folder(design_dir, tmp_path, capsys):
    assert main(["view", str(design_dir), "--output", str(tmp_path / "d.png"), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    # the two mirrored sliders, less slider3, which ends at 1e-10 kg (noise: not drawn, a note says so)
    assert rep["bodies"] == 2
    assert any("slider3" in n and "not drawn" in n for n in rep["notes"])


@pytest.mark.parametrize("argv, needle", [
    (["view", "panda", "--q", "1,2", "--output", "X.png"], "--q has 2 values"),
    (["view", "panda", "--output", "X.jpg"], "unknown output type '.jpg'"),
    (["view", "panda", "--output", "X"], "unknown output type"),
    (["export", "ur5", "--output", "X.txt"], "must end in .xml or .mjcf"),
])
def test_bad_input(argv, needle, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    assert needle in _err_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_folder_without_report_or_urdf(design_dir, tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["view", str(empty), "--output", str(tmp_path / "e.png")]) == 2
    assert "no report.json" in _err_line(capsys)
    no_urdf = tmp_path / "nourdf"
    no_urdf.mkdir()
    shutil.copy(design_dir / "report.json", no_urdf / "report.json")
    assert main(["view", str(no_urdf), "--output", str(tmp_path / "e.png")]) == 2
    assert "has no optimised URDF" in _err_line(capsys)
    assert not (tmp_path / "e.png").exists()


def test_export_model(tmp_path, capsys):
    pytest.importorskip("mujoco", reason="mujoco not installed (pip install -e '.[mujoco]')")
    assert main(["export", "panda", "--output", str(tmp_path / "p.xml"), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["check"]["H"] < 1e-10 and rep["check"]["G"] < 1e-10
    assert main(["export", "odtu_aselsan", "--output", str(tmp_path / "o.xml")]) == 2
    assert "--repair-inertia" in _err_line(capsys)
    assert main(["export", "odtu_aselsan", "--output", str(tmp_path / "o.xml"), "--repair-inertia"]) == 0
    out = capsys.readouterr().out
    assert "repaired link 1 (link1)" in out and "ZZ1" not in out
