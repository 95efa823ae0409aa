"""The catalogue runs of the balancing studies (``studies/ur5_balancing.py --catalogue``): the printed
per-level table agrees with the designs' own report.json and springs files, and its torque
columns with Pinocchio (original arm) and with MuJoCo on the written files (the design)."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import warnings

import numpy as np
import pytest
from _support import ROOT, STUDIES

SAMPLES = 256


def _tables(text: str) -> dict[str, list[list[str]]]:
    """Each design's per-level table: label → rows of cells (split on two or more spaces)."""
    out: dict[str, list[list[str]]] = {}
    label = None
    rows: list[list[str]] = []
    for line in text.splitlines():
        m = re.match(r"^'([^']+)' \(", line)
        if m:
            label, rows = m.group(1), []
            out[label] = rows
        elif label and re.match(r"^\s*\d+(\.\d+)?\s{2,}", line):
            rows.append(re.split(r"\s{2,}", line.strip()))
    return out


def _cell(c: str) -> tuple[float, float, float]:
    """``'36.9 → 14.7 (60.2)'`` → (36.9, 14.7, 60.2)."""
    m = re.match(r"^([-\d.e+]+) → ([-\d.e+]+) \(([-\d.e+]+)\)$", c)
    assert m, c
    return float(m.group(1)), float(m.group(2)), float(m.group(3))


@pytest.mark.slow
def test_ur5_catalogue_study_table_matches_its_reports(tmp_path):
    pytest.importorskip("mujoco")
    from linearity._util.pin import pin
    from linearity.model.payload import Payload, with_payload
    from linearity.model.robot import load_robot
    from linearity.model.springs import load_springs
    from linearity.present.export.mjcf_torque import mujoco_static_torques, sobol_configurations

    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, str(STUDIES / "ur5_balancing.py"), "--catalogue", "--which", "fixed",
                        "--no-sim", "--samples", str(SAMPLES), "--out", str(tmp_path)], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=1800)
    assert p.returncode == 0, p.stderr[-2000:]
    tables = _tables(p.stdout)
    # the fixed design only (the adjustable one solves for minutes; its table is the same code)
    assert set(tables) == {"catalogue fixed"}, p.stdout[:2000]
    for label, stem in (("catalogue fixed", "payload_catalogue_fixed"),):
        folder = tmp_path / stem
        rep = json.loads((folder / "report.json").read_text())
        levels = rep["payload"]["levels"]
        rows = tables[label]
        assert len(rows) == len(levels) == 6
        region = np.asarray(rep["region"])
        q = sobol_configurations(region, SAMPLES, 0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            urdf = load_robot(str(folder / f"ur5_{stem}.urdf"))
            ur5 = load_robot("ur5")
        pl = rep["payload"]
        for row, lv in zip(rows, levels):
            mass, le0, le1, red = (float(x) for x in row[:4])
            assert mass == pytest.approx(lv["mass"])
            assert le0 == pytest.approx(lv["LE_before"], rel=1e-5)
            assert le1 == pytest.approx(lv["LE_after"], rel=1e-5)
            assert red == pytest.approx(lv["reduction_pct"], abs=0.006)
            j2, j3 = _cell(row[4]), _cell(row[5])          # joints 2 and 3 (joint 1's axis is vertical)
            # before: the original arm with the level's payload, Pinocchio's gravity at the same samples
            orig = with_payload(ur5, Payload(lv["mass"], pl["link"], tuple(pl["point"])))
            data = orig.model.createData()
            g = np.array([pin.computeGeneralizedGravity(orig.model, data, qi) for qi in q])
            rms0 = np.sqrt(np.mean(g ** 2, axis=0))
            assert j2[0] == pytest.approx(rms0[1], rel=1e-3) and j3[0] == pytest.approx(rms0[2], rel=1e-3)
            # after: MuJoCo on the written URDF + the level's springs file (the parts behind pulleys)
            built = with_payload(urdf, Payload(lv["mass"], pl["link"], tuple(pl["point"])))
            built.springs = load_springs(folder / lv["springs"])
            assert any(getattr(s, "mount", None) == "pulley" for s in built.springs)
            rms1 = np.sqrt(np.mean(mujoco_static_torques(built, q) ** 2, axis=0))
            assert j2[1] == pytest.approx(rms1[1], rel=1e-3) and j3[1] == pytest.approx(rms1[2], rel=1e-3)
            assert j2[2] == pytest.approx(100 * (1 - rms1[1] / rms0[1]), abs=0.06)
            verdict = row[-1]
            assert verdict == ("met" if min(j2[2], j3[2]) >= 90 else "NOT met")


@pytest.mark.slow
def test_panda_catalogue_study_json_matches_its_report(tmp_path):
    """``panda_balancing.py --catalogue --which layout --json`` (the buildable layout): per level the LE of report.json, the original arm's
    RMS torque from Pinocchio and the design's from MuJoCo on the written files."""
    pytest.importorskip("mujoco")
    from linearity._util.pin import pin
    from linearity.model.payload import Payload, with_payload
    from linearity.model.robot import load_robot
    from linearity.model.springs import load_springs
    from linearity.present.export.mjcf_torque import mujoco_static_torques, sobol_configurations

    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, str(STUDIES / "panda_balancing.py"), "--catalogue", "--which", "layout",
                        "--no-sim", "--json", "--samples", str(SAMPLES), "--out", str(tmp_path)], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-2000:]
    cat = json.loads(p.stdout)["catalogue"]
    assert cat["samples"] == SAMPLES and cat["target_joints"] == [2, 4]
    assert list(cat["designs"]) == ["catalogue layout"]
    d = cat["designs"]["catalogue layout"]
    folder = tmp_path / "payload_catalogue_layout"
    rep = json.loads((folder / "report.json").read_text())
    pl = rep["payload"]
    assert d["reduction_pct"] == pytest.approx(pl["reduction_pct"], rel=1e-12)
    q = sobol_configurations(np.asarray(rep["region"]), SAMPLES, 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        urdf = load_robot(str(folder / "panda_payload_catalogue_layout.urdf"), lock=rep["locked"])
        panda = load_robot("panda")
    assert len(d["levels"]) == len(pl["levels"]) == 7
    for row, lv in zip(d["levels"], pl["levels"]):
        for j in (1, 3):     # no springs across joints 2 and 4 only beat their exact floor (ideal pulls, sampled)
            assert row["rms_ideal_reduction_pct"][j] <= row["rms_cap_pct"][j] + 3.0
        assert 60 < row["rms_cap_pct"][1] < 75 and 40 < row["rms_cap_pct"][3] < 50      # 65.9-69.1, 44.4-44.8 %
        assert row["LE_after"] == pytest.approx(lv["LE_after"], rel=1e-12)
        assert row["LE_reduction_pct"] == pytest.approx(lv["reduction_pct"], rel=1e-12)
        orig = with_payload(panda, Payload(lv["mass"], pl["link"], tuple(pl["point"])))
        data = orig.model.createData()
        g = np.array([pin.computeGeneralizedGravity(orig.model, data, qi) for qi in q])
        np.testing.assert_allclose(row["rms_before"], np.sqrt(np.mean(g ** 2, axis=0)), rtol=1e-6, atol=1e-9)
        built = with_payload(urdf, Payload(lv["mass"], pl["link"], tuple(pl["point"])))
        built.springs = load_springs(folder / lv["springs"])
        rms1 = np.sqrt(np.mean(mujoco_static_torques(built, q) ** 2, axis=0))
        np.testing.assert_allclose(row["rms_after"], rms1, rtol=1e-6, atol=1e-9)
        red = {j: 100 * (1 - row["rms_after"][j] / row["rms_before"][j]) for j in (1, 3)}   # joints 2 and 4
        assert [row["rms_reduction_pct"][j] for j in (1, 3)] == pytest.approx([red[1], red[3]])
        assert row["target_met"] == (min(red.values()) >= 90)
