"""HTML view and design report in headless Chromium: no console errors, the picture is not
blank, the joint slider moves the robot, the page needs no network (no external URLs)."""
from __future__ import annotations

import html as H
import json
import re

import numpy as np
import pytest
from _support.browser import dump_dom, require_browser, screenshot

from linearity.model.robot import load_robot
from linearity.present.view import build_scene, write_html


def _state(dom: str) -> tuple[dict, dict | None]:
    m = re.search(r'<pre class="lv-state"( data-before="([^"]*)")?>([^<]*)</pre>', dom)
    assert m, "viewer state not found in the DOM"
    before = json.loads(H.unescape(m.group(2))) if m.group(2) else None
    return json.loads(H.unescape(m.group(3))), before


def _no_network(text: str) -> None:
    assert not re.search(r'(src|href)\s*=\s*["\']?(https?:)?//', text), "the page loads something from the network"


def _image(path):
    from matplotlib.image import imread
    return imread(str(path))[..., :3]


@pytest.fixture(scope="module")
def panda_page(tmp_path_factory):
    p = tmp_path_factory.mktemp("html") / "panda.html"
    write_html(build_scene(load_robot("panda")), p)
    return p


def test_page_is_self_contained_and_bounded(panda_page):
    text = panda_page.read_text()
    _no_network(text)
    assert len(text) < 1_500_000


def test_slider_moves_the_robot(panda_page):
    b = require_browser()
    dom, console = dump_dom(b, panda_page.as_uri() + "#slide=1:0.5")
    assert console == []
    after, before = _state(dom)
    assert before is not None
    assert after["q"][1] == pytest.approx(0.5, abs=0.01) and before["q"][1] == 0.0
    o0, o1 = np.array(before["origins"]), np.array(after["origins"])
    np.testing.assert_allclose(o0[:2], o1[:2], atol=1e-9)           # joints before joint 2 stay
    assert np.linalg.norm(o1[3] - o0[3]) > 0.05                      # the forearm moved
    assert after["triangles"] > 1000
    # the origins agree with Pinocchio's forward kinematics at the slider's q
    from linearity._util.pin import pin
    r = load_robot("panda")
    d = r.model.createData()
    pin.forwardKinematics(r.model, d, np.array(after["q"]))
    np.testing.assert_allclose(o1, [d.oMi[j].translation for j in range(1, 8)], atol=2e-6)


def test_screenshots_not_blank_and_differ_with_q(panda_page, tmp_path):
    b = require_browser()
    a, ca = screenshot(b, panda_page.as_uri(), tmp_path / "a.png")
    c, cc = screenshot(b, panda_page.as_uri() + "#q=1,0.8,0,-1,0,1,0", tmp_path / "c.png")
    assert ca == [] and cc == []
    A, C = _image(a), _image(c)
    canvas = A[60:600, 16:780]
    assert canvas.std() > 0.03                                       # something is drawn
    assert np.mean(np.any(np.abs(A - C) > 0.1, axis=-1)) > 0.01      # another pose, another picture


def test_design_report_opens(design_dir, tmp_path):
    b = require_browser()
    page = design_dir / "report.html"
    text = page.read_text()
    _no_network(text)
    for needle in ("LE before", "Bolt-on bodies", "slider2", "log scale", "3D view", "Solver and optimality",
                   "Active constraints"):
        assert needle in text
    dom, console = dump_dom(b, page.as_uri() + "#slide=1:-0.5")
    assert console == []
    after, before = _state(dom)
    o0, o1 = np.array(before["origins"]), np.array(after["origins"])
    np.testing.assert_allclose(o1[:2], o0[:2], atol=1e-9)
    assert np.linalg.norm(o1[2] - o0[2]) > 0.02          # joint 2 carries joint 3 (a23 = 0.3 m)
    shot, console = screenshot(b, page.as_uri(), tmp_path / "r.png", size=(1100, 1400))
    assert console == [] and _image(shot).std() > 0.05
