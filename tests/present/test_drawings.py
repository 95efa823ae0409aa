"""Mounting drawings (:mod:`linearity.present.drawings`): one PNG per link that carries a
mounting point, its labels are the bill of materials' points in mm, the views are orthographic
projections onto the link frame's planes, the brackets are the design's, the cable touches the
pulley tangentially; a catalogue design's folder lists them in report.json and report.html."""
from __future__ import annotations

import json
import math
import re
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest
from _support import DESIGNS

from linearity.present.drawings import (
    _cable_path,
    choose_views,
    draw_link,
    labels,
    link_drawings,
    project,
    view_name,
)

#: a handcrafted bill of materials on the UR5 (report.json's keys; the UR5 catalogue design's points)
BOM = [
    {"spring": "el", "part": "5108N918", "count": 4, "rate": 700.0, "free_length": 0.1, "initial_tension": 20.0,
     "outer_diameter": 0.0445, "mount": "pulley", "ratio": 3.0, "body_link": 2, "hook": [0.0, -0.085, -0.25],
     "pulley": [0.0, -0.085, 0.205], "anchor_link": 3, "anchor": [0.0, -0.087, 0.3], "cable_length": 0.5,
     "pulley_radius": 0.015, "details": {"pulley": {"axis": [1.0, 0.0, 0.0]}, "body_length_range": [0.2, 0.264]}},
    {"spring": "sh", "part": "8594N16", "count": 1, "rate": 300.0, "free_length": 0.18, "initial_tension": 9.0,
     "outer_diameter": 0.03175, "mount": "pulley", "ratio": 1.0, "body_link": 1, "hook": [0.0, 0.05, -0.3],
     "pulley": [0.0, 0.05, 0.115], "anchor_link": 2, "anchor": [0.0, -0.085, 0.17], "cable_length": 0.3,
     "pulley_radius": 0.015, "details": {"pulley": {"axis": [1.0, 0.0, 0.0]}, "body_length_range": [0.25, 0.3]}},
]


@pytest.fixture(scope="module")
def ur5():
    from linearity.model.robot import load_robot
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_robot("ur5")


@pytest.fixture(scope="module")
def drawings(ur5):
    return link_drawings(ur5, BOM, title="ur5")


def _png_size(path: Path) -> tuple[int, int]:
    """Width and height (px) from a PNG's IHDR chunk; fails unless it is a PNG."""
    raw = path.read_bytes()
    assert raw[:8] == b"\x89PNG\r\n\x1a\n" and raw[12:16] == b"IHDR"
    return struct.unpack(">II", raw[16:24])


def test_one_drawing_per_link_with_a_mounting_point(drawings):
    assert [d.link for d in drawings] == [1, 2, 3]
    assert [d.name for d in drawings] == ["shoulder_link", "upper_arm_link", "forearm_link"]
    assert [d.file for d in drawings] == ["drawing_shoulder_link.png", "drawing_upper_arm_link.png",
                                          "drawing_forearm_link.png"]
    tags = {d.link: sorted(p.tag for p in d.points) for d in drawings}
    assert tags == {1: ["H2", "P2"], 2: ["A2", "H1", "P1"], 3: ["A1"]}
    by = {d.link: d for d in drawings}
    assert len(by[2].pulleys) == len(by[2].bodies) == 1 and len(by[1].pulleys) == 1
    assert len(by[3].ghosts) == 1 and not by[3].pulleys          # A1's pulley is on link 2
    for d in drawings:   # both views contain the long axis (the UR5's arm links: their z)
        (h1, v1), (h2, v2) = d.views
        assert ({h1, v1} & {h2, v2}) and {h1, v1} != {h2, v2} and h1 < v1 and h2 < v2
    assert 2 in set(by[2].views[0]) & set(by[2].views[1])


def test_labels_are_the_bom_points_in_mm(drawings):
    where = {f"H{i}": (e["body_link"], e["hook"]) for i, e in enumerate(BOM, 1)}
    where |= {f"P{i}": (e["body_link"], e["pulley"]) for i, e in enumerate(BOM, 1)}
    where |= {f"A{i}": (e["anchor_link"], e["anchor"]) for i, e in enumerate(BOM, 1)}
    seen = set()
    for d in drawings:
        for lab in labels(d):
            link, point = where[lab["tag"]]
            assert d.link == link
            assert lab["mm"] == pytest.approx([1000.0 * c for c in point], rel=1e-15, abs=1e-12)
            m = re.fullmatch(r"([HPA]\d) \((\S+), (\S+), (\S+)\) mm", lab["text"])
            assert m and m[1] == lab["tag"]
            assert [float(m[k]) for k in (2, 3, 4)] == [round(1000.0 * c, 1) for c in point]
            seen.add(lab["tag"])
    assert seen == set(where)
    assert labels(drawings[2])[0]["text"] == "A1 (0.0, -87.0, 300.0) mm"


def test_the_views_are_orthographic_projections():
    p = np.array([0.1, -0.2, 0.3])
    assert project(p, (0, 2)).tolist() == [0.1, 0.3]
    assert project(p, (1, 2)).tolist() == [-0.2, 0.3]
    assert project(p, (0, 1)).tolist() == [0.1, -0.2]
    pts = np.random.default_rng(1).normal(size=(7, 3))
    assert np.array_equal(project(pts, (0, 2)), pts[:, [0, 2]])
    assert view_name((0, 2)) == "x-z view, seen from −y"
    assert view_name((0, 1)) == "x-y view, seen from +z"
    assert view_name((1, 2)) == "y-z view, seen from +x"
    long_x = np.array([[-0.4, 0, 0], [0.5, 0.02, 0.05]])
    assert choose_views(long_x) == ((0, 2), (0, 1))      # the wider plane first
    assert choose_views(long_x[:, [2, 1, 0]]) == ((0, 2), (1, 2))


def test_brackets_are_the_designs_bracket_lengths(ur5, drawings):
    from linearity.design.geometry import bracket_length
    from linearity.model.collision import load_collision
    cm = load_collision(ur5)
    for d in drawings:
        for p in d.points:
            length = bracket_length(cm.hulls[d.link], p.point)
            assert p.bracket == pytest.approx(length, rel=1e-12, abs=1e-12)
            if p.foot is not None:
                assert float(np.linalg.norm(p.foot - p.point)) == pytest.approx(length, rel=1e-9)
    assert all(p.bracket > 0.01 for d in drawings for p in d.points)   # these points stand off the links


def test_the_cable_leaves_the_pulley_tangentially():
    c, n, rho = np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.015
    start, anchor = np.array([-0.3, 0.0, 0.0]), np.array([0.1, 0.25, 0.0])
    path = _cable_path(c, n, rho, start, anchor)
    assert np.array_equal(path[0], start) and np.array_equal(path[-1], anchor)
    wrap = path[1:-1]
    assert np.linalg.norm(wrap - c, axis=1) == pytest.approx(rho, rel=1e-12)
    for t, x in ((wrap[0], start), (wrap[-1], anchor)):   # radius ⟂ the straight run at each tangent point
        assert float((t - c) @ (x - t)) == pytest.approx(0.0, abs=1e-12)
    # the length agrees with the force law's cable path (model.pulley.path_length)
    from linearity.model.pulley import path_length
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    ref = float(path_length(start - c, (anchor - c)[None], rho, n)[0][0])
    assert length == pytest.approx(ref, rel=1e-4)       # the arc as a polyline: below the arc by < 1e-4


def test_direct_springs_get_their_two_points(ur5):
    from linearity.model.springs import Spring
    s = Spring(3, np.array([0.0, 0.1, 0.2]), np.array([0.0, 0.0, 0.1]), 100.0)
    ds = link_drawings(ur5, [], [("d", s)])
    assert [(d.link, [p.tag for p in d.points]) for d in ds] == [(2, ["D1"]), (3, ["D1"])]
    assert labels(ds[0])[0]["mm"] == pytest.approx([0.0, 100.0, 200.0])
    assert all(len(d.lines) == 1 for d in ds)


def test_a_drawing_is_a_png_of_sensible_size(drawings, tmp_path):
    for d in drawings:
        path = draw_link(d, tmp_path / d.file)
        w, h = _png_size(path)
        assert 900 <= w <= 2500 and 500 <= h <= 2500
        assert path.stat().st_size > 20_000          # views drawn, not a blank page


@pytest.fixture(scope="module")
def catalogue_run(tmp_path_factory):
    """The planar 3R catalogue design with figures (in process) and report.html."""
    from linearity.design.pipeline import optimize
    out = tmp_path_factory.mktemp("draw") / "o"
    return optimize(DESIGNS / "planar_3r_catalogue.toml", out=out, html=True), out


def test_a_catalogue_design_folder_has_its_drawings(catalogue_run):
    r, out = catalogue_run
    rep = json.loads((out / "report.json").read_text())
    links = sorted({e["body_link"] for e in rep["bom"]} | {e["anchor_link"] for e in rep["bom"]})
    assert links == [0, 1, 2]
    assert rep["drawings"] == ["drawing_base.png", "drawing_link1.png", "drawing_link2.png"]
    assert rep["drawings"] == r.report["drawings"]
    for name in rep["drawings"]:
        w, h = _png_size(out / name)
        assert w >= 900 and h >= 500
        assert str(out / name) in rep["figures"]
    page = (out / "report.html").read_text()
    assert "<h2>Mounting drawings</h2>" in page and 'id="drawings"' in page
    assert page.count("data:image/png;base64,") == len(rep["drawings"])   # embedded: the page stays one file


def test_the_html_links_drawings_it_cannot_embed(catalogue_run):
    from linearity.present.view.design_report import report_html
    r, _ = catalogue_run
    page = report_html(r.report, None, None)
    assert '<img src="drawing_link1.png"' in page and "data:image/png" not in page
    assert "Mounting drawings" not in report_html({k: v for k, v in r.report.items() if k != "drawings"}, None, None)


def test_no_plots_no_drawings(tmp_path):
    """``plots=False`` skips the drawings as it skips the figures (no data prepared either)."""
    from linearity.design.pipeline import _start_figures
    rep = {"bom": [BOM[0]]}
    assert _start_figures(False, rep, lambda name: tmp_path / name, object())() == []
    assert "drawings" not in rep and not list(tmp_path.iterdir())


@pytest.mark.slow
def test_optimize_writes_the_drawings_and_lists_them(tmp_path, capsys):
    """The command (figures in a worker process): the drawings in the folder and in
    report.json; run again into the same folder; ``--no-plots`` leaves them out."""
    from linearity.cli.main import main
    out = tmp_path / "o"
    for _ in range(2):
        assert main(["optimize", str(DESIGNS / "planar_3r_catalogue.toml"), "--out", str(out), "--json"]) == 0
        rep = json.loads((out / "report.json").read_text())
        assert rep["drawings"] == ["drawing_base.png", "drawing_link1.png", "drawing_link2.png"]
        for name in rep["drawings"]:
            assert _png_size(out / name)[0] >= 900
    capsys.readouterr()
    assert main(["optimize", str(DESIGNS / "planar_3r_catalogue.toml"), "--out", str(out), "--no-plots",
                 "--json"]) == 0
    rep = json.loads((out / "report.json").read_text())
    assert "drawings" not in rep and not list(out.glob("drawing_*.png"))


def test_pulley_circle_in_the_view_its_axis_is_normal_to(drawings):
    from linearity.present.drawings import _circle
    d = next(d for d in drawings if d.pulleys)
    pl = d.pulleys[0]
    ring = _circle(pl.centre, pl.axis, pl.radius)
    k = int(np.argmax(np.abs(pl.axis)))
    view = tuple(a for a in range(3) if a != k)
    r2 = np.linalg.norm(project(ring, view) - project(pl.centre, view), axis=1)
    assert r2 == pytest.approx(pl.radius, rel=1e-12)               # a circle of the pulley's radius
    assert math.isclose(float(np.ptp(ring[:, k])), 0.0, abs_tol=1e-15)


def test_the_worker_draws_the_in_process_pixels(drawings, tmp_path):
    import matplotlib.image as mpimg

    from linearity.present.plot_worker import FigureWorker
    rep = {"model": "ur5", "design": "x", "parameters": []}   # no design figures: the drawings only
    (tmp_path / "w").mkdir()
    with FigureWorker() as w:
        got = w.submit(rep, lambda name: tmp_path / "w" / name, drawings)()
    assert [p.name for p in got] == [d.file for d in drawings]
    for d in drawings:
        ref = draw_link(d, tmp_path / d.file)
        assert np.array_equal(mpimg.imread(str(ref)), mpimg.imread(str(tmp_path / "w" / d.file)))
