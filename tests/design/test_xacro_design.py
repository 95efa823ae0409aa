"""A design on a .xacro model: the model is found beside the design file, like a .urdf, and
the optimised URDF is written from the expanded model (it reloads to the report's LE).
The allow-list evaluator expands it: no xacro package and no --trust-xacro needed."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from linearity.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
DESIGN = """model = "two_link_description/urdf/two_link.urdf.xacro"
name = "cw"

[[bodies]]
name = "cw1"
link = 1
mass = [0, 4]
at = [0.0, 0.0, -0.25]

[solve]
multistart = 1
seed = 1
"""


def test_a_design_on_a_xacro_beside_it(tmp_path, monkeypatch):
    from linearity.model.robot import load_robot
    d = tmp_path / "designs"
    shutil.copytree(ROOT / "models" / "xacro" / "two_link_description", d / "two_link_description")
    (d / "d.toml").write_text(DESIGN)
    monkeypatch.chdir(tmp_path)                     # not the design's folder
    out = tmp_path / "out"
    assert main(["optimize", str(d / "d.toml"), "--out", str(out), "--no-plots", "--json"]) == 0
    rep = json.loads((out / "report.json").read_text())
    urdf = out / Path(rep["urdf"]["path"]).name
    text = urdf.read_text()
    assert "${" not in text and "xacro:" not in text and 'name="link2"' in text
    back = load_robot(str(urdf))
    assert back.n == 2 and rep["urdf"]["LE_reloaded"] == pytest.approx(rep["LE_after"], rel=1e-9, abs=1e-12)
    assert rep["LE_after"] < 0.5 * rep["LE_before"]     # the counterweight balances: 76 -> 5.9
