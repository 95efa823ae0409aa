"""studies/pi_vs_le.py: LE, LE_τ and PI per design, Spearman per controller, extra designs."""
from __future__ import annotations

import importlib.util
import json
import warnings

import numpy as np
import pytest
from _support import DESIGNS, ROOT

from linearity.cli.main import main
from linearity.index.le import LinearityIndex
from linearity.index.torque import TorqueIndex
from linearity.model.robot import load_robot
from linearity.model.springs import Spring


def _study():
    spec = importlib.util.spec_from_file_location("pi_vs_le", ROOT / "studies" / "pi_vs_le.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_study_runs_with_extra_designs(tmp_path, capsys):
    # a planar 3R design from `linearity optimize` (report.json + URDF), and one with a spring
    assert main(["optimize", str(DESIGNS / "planar_3r_free.toml"), "--out", str(tmp_path / "p3"),
                 "--json", "--no-plots"]) == 0
    capsys.readouterr()
    rep = json.loads((tmp_path / "p3" / "report.json").read_text())
    rep["springs"] = [Spring(2, [0.1, 0.0, 0.0], [0.05, 0.02, 0.0], 40.0).to_dict()]
    (tmp_path / "p3s").mkdir()
    (tmp_path / "p3s" / "report.json").write_text(json.dumps(rep))
    rc = _study().main(["--out", str(tmp_path / "o"), "--json", "--values", "1:5:2", "--attachment", "none",
                        "--designs", str(tmp_path / "p3"), str(tmp_path / "p3s"), "--kp", "50", "--kv", "5"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d["groups"]) == {"odtu_aselsan designs", "m3 sweep", "planar_3r designs"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        odtu = load_robot("odtu_aselsan")
    odtu_rows = {r["design"]: r for r in d["groups"]["odtu_aselsan designs"]}
    orig = odtu_rows["original (Table 3.1)"]
    assert orig["LE"] == pytest.approx(LinearityIndex(odtu).value(), rel=1e-12)
    assert orig["LE_tau"] == pytest.approx(TorqueIndex(odtu, amax=5.0).value(), rel=1e-12)
    lin = odtu_rows["fully linear (eq. 2.50)"]
    assert lin["LE"] < 1e-12 * orig["LE"] and lin["LE_tau"] < 1e-12 * orig["LE_tau"]
    # the linear-model controller is exact on the eq. 2.50 design; PI is finite everywhere here
    assert all(r["PI_PD"] is not None and r["PI_linear_model"] is not None
               for rows in d["groups"].values() for r in rows)
    sweep = d["groups"]["m3 sweep"]
    assert [r["design"] for r in sweep] == ["m3=1", "m3=3", "m3=5"]
    assert np.all(np.diff([r["LE_tau"] for r in sweep]) > 0)
    p3 = d["groups"]["planar_3r designs"]
    assert [r["design"] for r in p3][0] == "original" and len(p3) == 4      # original, URDF, report, springs
    springy = [r for r in p3 if r["springs"]]
    assert len(springy) == 1
    plain = [r for r in p3 if r["design"] == "p3" and not r["springs"]][0]
    assert springy[0]["LE_tau"] != pytest.approx(plain["LE_tau"], rel=1e-6)   # springs enter through G
    for group in d["spearman"].values():
        for ctrl in ("PD", "linear model"):
            assert set(group[ctrl]) == {"LE", "LE_tau"}
    assert d["spearman"]["m3 sweep"]["PD"]["LE_tau"]["n"] == 3
    assert (tmp_path / "o" / "pi_vs_le.png").stat().st_size > 1000


def test_bad_designs_path_is_an_error(tmp_path, capsys):
    rc = _study().main(["--out", str(tmp_path), "--values", "1:2:1", "--attachment", "none",
                        "--designs", str(tmp_path / "missing")])
    assert rc == 2 and "neither a file nor a folder" in capsys.readouterr().err
