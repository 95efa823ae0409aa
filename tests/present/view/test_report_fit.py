"""report.html fits a 1,280 px window: the contributions chart is drawn 1100 units wide and
scaled to the page, whatever the number of bars (UR5 has 130 entries: 3,460 px before)."""
from __future__ import annotations

import json
import re

import numpy as np

from _support.browser import _run, require_browser
from linearity.present.view.design_report import SVG_WIDTH, contributions_svg

MEASURE = """<script>
window.addEventListener('load', () => {
  const out = [];
  for (const id of ['contrib-log', 'contrib-lin', 'many']) {
    const el = document.getElementById(id);
    if (!el) continue;
    el.style.display = 'block';
    for (const r of el.querySelectorAll('svg rect, svg text')) {
      const b = r.getBoundingClientRect();
      out.push([id, r.tagName, b.left, b.right, b.width]);
    }
  }
  const pre = document.createElement('pre');
  pre.id = 'boxes';
  pre.textContent = JSON.stringify({width: window.innerWidth, scroll: document.documentElement.scrollWidth, boxes: out});
  document.body.appendChild(pre);
});
</script>"""


def _many_bars(n: int = 130):
    labels = [f"C{k // 20 + 1},{k % 20}" for k in range(n)]
    rng = np.random.default_rng(0)
    return labels, rng.uniform(0.1, 10, n), rng.uniform(0.0, 1, n)


def test_svg_is_scaled_not_wide():
    svg = contributions_svg(*_many_bars(), log=True)
    assert 'width="100%"' in svg and f'viewBox="0 0 {SVG_WIDTH} ' in svg and SVG_WIDTH <= 1150
    xs = [float(x) for x in re.findall(r'<rect x="([-0-9.]+)"', svg)]
    assert max(xs) < SVG_WIDTH and min(xs) >= 0   # every bar and the legend inside the drawing


def _boxes(browser, page, tmp_path) -> dict:
    cp = _run(browser, ["--dump-dom", "--window-size=1280,900"], page.as_uri())
    m = re.search(r'<pre id="boxes">(.*?)</pre>', cp.stdout, re.S)
    assert m, cp.stderr[-500:]
    return json.loads(m.group(1).replace("&quot;", '"'))


def test_report_fits_1280_px_in_a_browser(design_dir, tmp_path):
    """The legend and every bar group are inside a 1,280 px viewport (the design report of the
    ODTÜ attachment, and a 130-bar chart in the same page style), and the page does not scroll
    sideways."""
    browser = require_browser()
    html = (design_dir / "report.html").read_text(encoding="utf-8")
    many = f'<div id="many">{contributions_svg(*_many_bars(), log=True)}</div>'
    page = tmp_path / "report.html"
    page.write_text(html.replace("</body>", many + MEASURE + "</body>"), encoding="utf-8")
    got = _boxes(browser, page, tmp_path)
    assert got["scroll"] <= 1280
    drawn = [b for b in got["boxes"] if b[4] > 0]
    assert len([b for b in drawn if b[0] == "many" and b[1] == "rect"]) >= 2 * 130 + 2
    for ident, tag, left, right, _ in drawn:
        assert 0 <= left and right <= 1280, (ident, tag, left, right)
