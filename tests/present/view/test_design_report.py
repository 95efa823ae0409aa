"""The HTML design report (linearity.present.view.design_report): the sections of the issue, both
scales of the contributions chart, torque-measure designs, atomic writing."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

from linearity.design.folder import load_design_folder
from linearity.present.view.design_report import (
    contribution_entries,
    contributions_svg,
    report_html,
    write_html_report,
)


def test_report_sections_and_values(design_dir):
    f = load_design_folder(design_dir)
    page = report_html(f.report, f.robot_before, f.robot_after, f.spec)
    for needle in ("LE before", "LE after", "Bolt-on bodies", "Links", "Parameters", "Contributions to LE",
                   "log scale", "3D view", "Solver and optimality", "Active constraints", "optimality:",
                   "reloads to LE"):
        assert needle in page
    assert f"{f.report['LE_after']:.6g}" in page
    # every changed parameter is in the table with its after value
    for p in f.report["parameters"]:
        if abs(p["after"] - p["before"]) > 1e-6:
            assert f"{p['after']:.6g}" in page
    assert page.count("new LinearityViewer(") == 1


def test_contribution_bars_match_report(design_dir):
    rep = json.loads((design_dir / "report.json").read_text())
    labels, vb, va = contribution_entries(rep)
    n = len(rep["contributions_before"]["G"])
    assert len(labels) == n * n + n * n * (n + 1) // 2 + n
    np.testing.assert_allclose(vb.sum(), sum(rep["contributions_before"]["totals"].values()), rtol=1e-12)
    for log in (True, False):
        svg = contributions_svg(labels, vb, va, log)
        titles = re.findall(r"<title>([^<]*)</title>", svg)
        g1 = [t for t in titles if t.startswith("G2 before")]   # G1 = 0 (vertical axis 1)
        assert g1 and float(g1[0].split(": ")[1]) == pytest.approx(rep["contributions_before"]["G"][1], rel=1e-5)
    assert "1e0" in contributions_svg(labels, vb, va, True)


def test_torque_measure_report_shows_le_tau(tmp_path, capsys):
    from _support import DESIGNS

    from linearity.cli.main import main

    text = (DESIGNS / "planar_3r_free.toml").read_text().replace(
        'name = "free_links"', 'name = "free_links_torque"\n\n[index]\nmeasure = "torque"\nvmax = 1.5\n'
        'amax = [1, 2, 3]\nc_target = "constant"', 1)
    spec = tmp_path / "t.toml"
    spec.write_text(text)
    assert main(["optimize", str(spec), "--out", str(tmp_path / "o"), "--html", "--no-plots", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    page = (tmp_path / "o" / "report.html").read_text()
    assert "LE_τ after (minimised)" in page and f"{rep['LE_tau_after']:.6g}" in page
    assert "RMS torque missed per joint" in page


def test_write_is_atomic(design_dir, tmp_path, monkeypatch):
    import os

    from linearity._util.errors import UserError

    f = load_design_folder(design_dir)
    monkeypatch.setattr(os, "replace", lambda a, b: (_ for _ in ()).throw(OSError(5, "I/O error")))
    with pytest.raises(UserError):
        write_html_report(f.report, f.robot_before, f.robot_after, tmp_path / "report.html")
    assert list(tmp_path.iterdir()) == []
