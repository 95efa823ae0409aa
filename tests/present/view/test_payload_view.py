"""The per-payload table (levels: mass, LE before and after, change, adjusted settings, springs
file) in the design text, report.html and the ``view`` page, read back from the HTML and
compared with report.json; bodies below 1e-6 kg are not drawn; the payload report fits 1,280 px."""
from __future__ import annotations

import html as H
import json
import re
import warnings

import numpy as np
import pytest

from linearity.cli.main import main

from _support.designs import ADJUSTABLE


@pytest.fixture(scope="module")
def payload_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("payload") / "o"
    spec = out.parent / "lv.toml"
    spec.write_text(ADJUSTABLE)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["optimize", str(spec), "--out", str(out), "--html", "--no-plots", "--json"]) == 0
    return out


def _table(page: str, ident: str) -> list[list[str]]:
    """The cells (text) of the table inside the element with id ``ident``, header row first."""
    m = re.search(rf'id="{ident}"[^>]*>(.*?)</table>', page, re.S)
    assert m, f"no table {ident}"
    rows = re.findall(r"<tr>(.*?)</tr>", m.group(1), re.S)
    return [[H.unescape(re.sub(r"<[^>]+>", "", c)) for c in re.findall(r"<t[hd][^>]*>(.*?)</t[hd]>", r, re.S)]
            for r in rows]


def _check_levels(rows: list[list[str]], rep: dict) -> None:
    head, body = rows[0], rows[1:]
    assert head == ["level", "mass (kg)", "LE before", "LE after", "change %", "adjusted", "springs file"]
    levels = rep["payload"]["levels"]
    assert len(body) == len(levels) == 3
    for i, (r, lv) in enumerate(zip(body, levels)):
        assert int(r[0]) == i + 1
        assert float(r[1]) == pytest.approx(lv["mass"], abs=1e-12)
        assert float(r[2]) == pytest.approx(lv["LE_before"], rel=1e-5)
        assert float(r[3]) == pytest.approx(lv["LE_after"], rel=1e-5)
        assert float(r[4]) == pytest.approx(100 * (lv["LE_after"] / lv["LE_before"] - 1), rel=1e-5)
        k = next(v["value"] for v in lv["adjusted_values"] if v["spring"] == "s01")
        got = float(re.search(r"s01\.k ([-0-9.e+]+) N/m", r[5]).group(1))
        assert got == pytest.approx(k, rel=1e-5)
        p = next(v["value"] for v in lv["adjusted_values"] if v["spring"] == "s13")
        xyz = re.search(r"s13\.from \(([^)]*)\) m in B_1", r[5]).group(1)
        np.testing.assert_allclose([float(c) for c in xyz.split(",")], p, rtol=1e-3, atol=1e-6)
        assert r[6] == f"springs_{i + 1}.toml"


def test_report_html_has_the_payload_table(payload_dir):
    rep = json.loads((payload_dir / "report.json").read_text())
    page = (payload_dir / "report.html").read_text()
    assert "Payload levels" in page
    _check_levels(_table(page, "payload-levels"), rep)
    # the spec sheet per level and its envelope
    env = _table(page, "spec-envelope")
    s01 = next(r for r in env[1:] if r[0] == "s01")
    rates = [lv["spring_spec_sheets"][0]["rate"] for lv in rep["payload"]["levels"]]
    assert float(s01[2]) == pytest.approx(min(rates), rel=1e-5)
    assert float(s01[3]) == pytest.approx(max(rates), rel=1e-5)
    per = _table(page, "spec-levels")
    forces = {int(r[0]): float(r[4]) for r in per[1:] if r[2] == "s01"}
    for i, lv in enumerate(rep["payload"]["levels"]):
        assert forces[i + 1] == pytest.approx(lv["spring_spec_sheets"][0]["force_max"], rel=1e-5)


def test_view_page_has_the_payload_table(payload_dir, tmp_path, capsys):
    rep = json.loads((payload_dir / "report.json").read_text())
    out = tmp_path / "view.html"
    assert main(["view", str(payload_dir), "--output", str(out), "--json"]) == 0
    capsys.readouterr()
    page = out.read_text()
    assert page.count("new LinearityViewer(") == 1
    _check_levels(_table(page, "payload-levels"), rep)


def test_text_has_the_payload_table_and_level_sheets(payload_dir):
    from linearity.present.design_text import report_text
    rep = json.loads((payload_dir / "report.json").read_text())
    text = report_text(rep)
    assert "change %" in text and "springs_3.toml" in text
    assert "spring spec sheet per payload level" in text and "envelope over the levels" in text
    assert "spring spec sheet at payload level 1" in text


def test_bodies_below_a_microgram_are_not_drawn():
    from linearity.model.robot import load_robot
    from linearity.present.view.scene import MIN_DRAWN_MASS, build_scene
    robot = load_robot("planar_3r")
    bodies = [{"name": "real", "link": 2, "shape": "point", "count": 1, "mass_each": 0.5,
               "position": [0.1, 0.0, 0.0], "mirror": None},
              {"name": "noise", "link": 3, "shape": "point", "count": 1, "mass_each": 8e-11,
               "position": [0.2, 0.0, 0.0], "mirror": None, "rail": [[0.0, 0, 0], [0.3, 0, 0]]}]
    sc = build_scene(robot, meshes=False, report={"bodies": bodies})
    drawn = [m for m in sc.meshes if m.group == "body"]
    assert len(drawn) == 1 and drawn[0].frame == 2 and drawn[0].label.startswith("real")
    assert not [ln for ln in sc.lines if ln.group == "rail"]          # nor its rail
    assert any("noise" in n and "not drawn" in n for n in sc.notes)
    bodies[1]["mass_each"] = 2 * MIN_DRAWN_MASS
    sc = build_scene(robot, meshes=False, report={"bodies": bodies})
    assert len([m for m in sc.meshes if m.group == "body"]) == 2


def test_payload_report_fits_1280_px(payload_dir, tmp_path):
    """The page with the payload table and the per-level spec sheets does not scroll sideways
    at 1,280 px, and every payload table cell is inside the window."""
    from _support.browser import _run, require_browser
    browser = require_browser()
    measure = """<script>window.addEventListener('load', () => {
      const out = [];
      for (const c of document.querySelectorAll('#payload-levels td, #payload-levels th')) {
        const b = c.getBoundingClientRect(); out.push([b.left, b.right]); }
      const pre = document.createElement('pre'); pre.id = 'boxes';
      pre.textContent = JSON.stringify({scroll: document.documentElement.scrollWidth, cells: out});
      document.body.appendChild(pre); });</script>"""
    page = tmp_path / "report.html"
    page.write_text((payload_dir / "report.html").read_text().replace("</body>", measure + "</body>"))
    cp = _run(browser, ["--dump-dom", "--window-size=1280,900"], page.as_uri())
    m = re.search(r'<pre id="boxes">(.*?)</pre>', cp.stdout, re.S)
    assert m, cp.stderr[-500:]
    got = json.loads(H.unescape(m.group(1)))
    assert got["scroll"] <= 1280
    assert len(got["cells"]) == 7 * 4
    assert all(left >= 0 and right <= 1280 for left, right in got["cells"])


def _levels_scene():
    """UR5 with two designed springs, the first re-set per payload level (a synthetic report)."""
    from linearity.model.robot import load_robot
    from linearity.model.springs import Spring
    from linearity.present.view.scene import build_scene
    r = load_robot("ur5")
    r.springs = [Spring(3, [0.0, 0.03, 0.1], [0.07, 0.0, 0.1], 900.0, from_link=1),
                 Spring(2, [0.0, 0.1, 0.0], [0.0, 0.0, 0.2], 50.0, from_link=1)]

    def sheet(name, s, a):
        return {"name": name, "from": s.from_link, "to": s.link, "point_from": a, "point_to": list(s.point),
                "radius": 0.01, "rate": s.stiffness}
    moved = [[0.0, 0.03, 0.1], [0.0, 0.05, 0.12], [0.0, 0.07, 0.14]]
    levels = [{"mass": m, "LE_before": 10.0 + m, "LE_after": 1.0, "reduction_pct": 50.0, "springs": f"springs_{i}.toml",
               "adjusted_values": [], "spring_spec_sheets": [sheet("fa", r.springs[0], a),
                                                             sheet("sh", r.springs[1], list(r.springs[1].point_prev))]}
              for i, (m, a) in enumerate(zip((0.0, 2.5, 5.0), moved), start=1)]
    pl = {"mass": [0.0, 5.0], "link": 6, "link_name": "wrist_3_link", "point": [0, 0, 0], "LE_expected_before": 12.5,
          "LE_expected_after": 1.0, "reduction_pct": 92.0, "levels": levels, "spec_envelope": [{"name": "fa"}]}
    rep = {"bodies": [], "spring_spec_sheets": levels[0]["spring_spec_sheets"], "payload": pl,
           "springs": [{"used": True}, {"used": True}]}
    return build_scene(r, meshes=False, report=rep, collision=False), moved


def test_view_shows_the_springs_of_one_payload_level_at_a_time(tmp_path):
    from _support.browser import dump_dom, require_browser

    from linearity.present.view.html import write_html
    sc, moved = _levels_scene()
    springs = [ln for ln in sc.lines if ln.group == "spring"]
    fa = [ln for ln in springs if ln.fb == 3]
    assert [ln.level for ln in fa] == [1, 2, 3]                   # the moved spring, once per level
    for ln, a in zip(fa, moved):
        np.testing.assert_allclose(ln.a, a, atol=1e-12)
    assert [ln.level for ln in springs if ln.fb == 2] == [0]      # the other: at every level
    assert sc.levels == ["level 1: 0 kg", "level 2: 2.5 kg", "level 3: 5 kg"]
    page = write_html(sc, tmp_path / "v.html")
    assert page.read_text().count('<option value="') == 3
    browser = require_browser()
    for level in (1, 3):
        dom, console = dump_dom(browser, page.as_uri() + f"#level={level}")
        assert console == []
        state = json.loads(H.unescape(re.search(r'<pre class="lv-state">(.*?)</pre>', dom, re.S).group(1)))
        assert state["level"] == level and state["springs"] == 2     # one of the moved, plus the other


def test_view_of_a_design_folder_finds_the_models_meshes(tmp_path, capsys):
    """A design folder's URDF names the model's package:// meshes, which are not beside it: the
    view takes the model's own visual and collision meshes (the same links)."""
    spec = tmp_path / "s.toml"
    spec.write_text('model = "ur5"\nname = "one_spring"\n[[springs]]\nname = "s"\nfrom = 1\nto = 2\n'
                    'stiffness = [0, 5000]\nat_from = [0.0, 0.0, 0.15]\nat_to = [0.0, 0.0, 0.15]\n')
    out = tmp_path / "o"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["optimize", str(spec), "--out", str(out), "--no-plots", "--json"]) == 0
    assert "package://" in next(out.glob("*.urdf")).read_text()
    capsys.readouterr()
    assert main(["view", str(out), "--collision", "--output", str(tmp_path / "v.html"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["links"] == "URDF visuals" and data["collision_hulls"] == 7


def test_payload_headline_is_the_expected_le_with_the_level_range(payload_dir):
    """The text's and report.html's headline is the expected LE that was minimised, with the
    per-level range beside it; the static torque table gives RMS and peak per joint and level,
    as report.json has them."""
    from linearity.present.design_text import report_text
    rep = json.loads((payload_dir / "report.json").read_text())
    pl = rep["payload"]
    red = [lv["reduction_pct"] for lv in pl["levels"]]
    line = report_text(rep).splitlines()[1]
    assert line.startswith("expected LE over the payload (minimised)")
    assert f"{pl['LE_expected_after']:.10g}" in line and f"{min(red):.4g} … {max(red):.4g} %" in line
    page = (payload_dir / "report.html").read_text()
    assert "expected LE after (minimised)" in page and f"{min(red):.4g} … {max(red):.4g} %" in page
    rows = _table(page, "static-torque")
    st = rep["static_torque"]["levels"]
    assert len(rows) - 1 == len(st) * len(st[0]["rms_before"])
    cells = [(level, j) for level in st for j in range(len(level["rms_before"]))]
    for r, (lv, j) in zip(rows[1:], cells):
        for cell, key in zip(r[2:], ("rms_before", "rms_after", "peak_before", "peak_after")):
            assert float(cell) == pytest.approx(lv[key][j], rel=1e-5, abs=1e-9)
