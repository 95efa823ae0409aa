"""``linearity optimize`` and the design studies, end to end."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from _support import DESIGNS, ROOT

from linearity.cli.main import main


def test_optimize_command_writes_report_urdf_and_plots(tmp_path, capsys):
    rc = main(["optimize", str(DESIGNS / "odtu_aselsan_attachment.toml"), "--out", str(tmp_path),
               "--json", "--multistart", "3"])
    assert rc == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["LE_after"] < rep["LE_before"]
    assert rep["ipopt"]["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert len(rep["ipopt"]["starts"]) == 3
    assert abs(rep["urdf"]["difference"]) <= 1e-9
    assert (tmp_path / "report.json").is_file()
    assert Path(rep["urdf"]["path"]).is_file()
    assert {Path(f).name for f in rep["figures"]} == {"contributions.png", "parameters.png"}
    on_disk = json.loads((tmp_path / "report.json").read_text())
    assert on_disk["LE_after"] == rep["LE_after"]


def test_optimize_infeasible_design_is_one_line_error(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('model = "planar_3r"\n[[bodies]]\nlink = 2\nmass = [3, 4]\nat = [0.1, 0, 0]\n'
                   '[constraints]\ntotal_added_mass = [0, 1]\n')
    rc = main(["optimize", str(bad), "--out", str(tmp_path / "o")])
    assert rc == 2
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if not ln.startswith("linearity optimize:")]
    assert len(err) == 1 and err[0].startswith("linearity: error:") and "total_added_mass" in err[0]
    assert not (tmp_path / "o" / "report.json").exists()


@pytest.mark.parametrize("study", ["planar_3r", "puma560"])
def test_study_runs_and_prints_json(study, tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "studies" / f"{study}.py"), "--out", str(tmp_path), "--json"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    d = data["design"]
    assert d["LE_after"] < d["LE_before"]
    for f in data["figures"]:
        assert Path(f).is_file()
    if study == "planar_3r":
        assert data["eq_2_41"]["max_rel_error"] < 1e-12
        assert data["LE_at_report_conditions"] < 1e-12
        assert d["LE_after"] < 1e-9 * d["LE_before"] and d["global_optimum"]
