"""A scene as one self-contained interactive HTML page: orbit (drag), zoom (wheel), a slider per
joint, toggles for bodies, springs, CoMs and axes.  Everything is inline (the renderer is
``viewer.js``: plain JavaScript on a 2D canvas), so the page opens offline.

``viewer_block`` gives the pieces for embedding the view in another page (the design report).
"""
from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np

from .scene import Scene

_JS = Path(__file__).with_name("viewer.js")

CSS = """
.lv-wrap{display:flex;flex-wrap:wrap;gap:12px;align-items:flex-start;font:13px system-ui,sans-serif}
.lv-wrap canvas{border:1px solid #ccd;border-radius:4px;background:#fbfbfd;cursor:grab;max-width:100%}
.lv-panel{min-width:260px}
.lv-row{display:flex;align-items:center;gap:6px;margin:2px 0}
.lv-name{width:120px;overflow:hidden;text-overflow:ellipsis;white-space:nowrap}
.lv-val{width:70px;text-align:right;font-variant-numeric:tabular-nums}
.lv-legend span{display:inline-block;margin-right:10px}
.lv-state{display:none}
.lv-table{max-width:100%;overflow-x:auto;font:13px system-ui,sans-serif}
.lv-table table{border-collapse:collapse} .lv-table td,.lv-table th{padding:3px 9px;border-bottom:1px solid #eef}
.lv-table th{background:#f3f4f8;text-align:left} .lv-table td.n{text-align:right;font-variant-numeric:tabular-nums}
"""


def _r(a, digits: int = 5) -> list:
    return np.round(np.asarray(a, dtype=float), digits).reshape(-1).tolist()


def scene_data(scene: Scene) -> dict:
    """The scene as JSON-ready data for ``viewer.js`` (coordinates rounded to 10 µm)."""
    lo = np.where(np.isfinite(scene.lower), scene.lower, -np.pi)
    hi = np.where(np.isfinite(scene.upper), scene.upper, np.pi)
    return {
        "name": scene.name, "joints": scene.joint_names, "parents": scene.parents,
        "placements": [_r(P, 9) for P in scene.placements], "axes": [_r(a, 9) for a in scene.axes],
        "kinds": scene.kinds, "lower": _r(lo, 9), "upper": _r(hi, 9), "q": _r(scene.q, 9),
        "meshes": [{"frame": m.frame, "V": _r(m.V), "F": np.asarray(m.F, dtype=int).reshape(-1).tolist(),
                    "rgba": _r(m.rgba, 3), "group": m.group, "label": m.label} for m in scene.meshes],
        "lines": [{"fa": ln.fa, "a": _r(ln.a), "fb": ln.fb, "b": _r(ln.b), "rgba": _r(ln.rgba, 3),
                   "width": ln.width, "group": ln.group, "label": ln.label, "radius": ln.radius,
                   "level": ln.level} for ln in scene.lines],
        "levels": scene.levels,
        "markers": [{"frame": m.frame, "p": _r(m.p), "rgba": _r(m.rgba, 3), "size": m.size,
                     "group": m.group, "label": m.label} for m in scene.markers],
    }


def _json_for_script(data) -> str:
    """JSON for the inside of a ``<script>`` element: ``<``, ``>`` and ``&`` as ``\\u`` escapes,
    so that no name (``</script>``, ``<!--<script>``) can end the element or change how the
    HTML parser reads it; ``ensure_ascii`` escapes U+2028/2029 and every control character."""
    text = json.dumps(data, separators=(",", ":"), ensure_ascii=True)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def viewer_block(scene: Scene, element_id: str = "lv", width: int = 760, height: int = 560) -> tuple[str, str]:
    """``(html, script)``: the viewer's markup and the script that starts it (needs
    :func:`viewer_library` once on the page)."""
    groups = sorted({m.group for m in scene.meshes} | {ln.group for ln in scene.lines}
                    | {m.group for m in scene.markers})
    names = {"link": "links", "body": "bolt-on bodies", "axis": "joint axes", "rail": "rails", "box": "boxes",
             "spring": "springs", "collision": "collision geometry (convex hulls)",
             "com_before": "CoM before", "com_after": "CoM" + (
                 " after" if "com_before" in groups else "")}
    toggles = "".join(f'<label><input type="checkbox"{"" if g == "collision" else " checked"} data-group="{g}"> '
                      f'{html.escape(names.get(g, g))}</label> ' for g in groups)
    legend = ('<div class="lv-legend"><span style="color:#d91a1a">✕ CoM' + (" after" if "com_before" in groups else "")
              + '</span>' + ('<span style="color:#737373">● CoM before</span>' if "com_before" in groups else "")
              + ('<span style="color:#f08c1a">■ bolt-on bodies (light: mirror twins)</span>'
                 if "body" in groups else "")
              + ('<span style="color:#1aa633">- - springs (designed: capsules of their radius)</span>'
                 if "spring" in groups else "")
              + '<span style="color:#1a59e6">— joint axes</span></div>')
    notes = "".join(f"<p><em>{html.escape(n)}</em></p>" for n in scene.notes)
    if scene.levels:   # an adjustable design: the springs of one payload level at a time
        opts = "".join(f'<option value="{i + 1}">{html.escape(lab)}</option>' for i, lab in enumerate(scene.levels))
        toggles += f'<br><label>springs at payload <select class="lv-level">{opts}</select></label>'
    markup = (f'<div class="lv-wrap" id="{element_id}"><canvas width="{width}" height="{height}"></canvas>'
              f'<div class="lv-panel"><div class="lv-sliders"></div><p>{toggles}</p>{legend}'
              f'<p>links: {html.escape(scene.mesh_source)}; drag to orbit, wheel to zoom. '
              f'<button class="lv-reset" type="button">reset</button></p>{notes}'
              f'<pre class="lv-state"></pre></div></div>')
    script = (f"new LinearityViewer(document.getElementById({_json_for_script(element_id)}), "
              f"{_json_for_script(scene_data(scene))});")
    return markup, script


def viewer_library() -> str:
    """The renderer's JavaScript (inline it once per page)."""
    return _JS.read_text(encoding="utf-8")


def _cell(v, numeric: bool) -> str:
    if numeric and isinstance(v, (int, float, np.floating)) and not isinstance(v, bool):
        return f'<td class="n">{float(v):.6g}</td>'
    return f"<td>{html.escape(str(v))}</td>"


def tables_html(scene: Scene) -> str:
    """The scene's tables (:attr:`Scene.tables`, e.g. a design's payload levels) as HTML."""
    out = []
    for t in scene.tables:
        num = set(t.get("numeric") or [])
        head = "".join(f"<th>{html.escape(h)}</th>" for h in t["headers"])
        body = "".join("<tr>" + "".join(_cell(v, i in num) for i, v in enumerate(r)) + "</tr>" for r in t["rows"])
        note = f'<p>{html.escape(t["note"])}</p>' if t.get("note") else ""
        out.append(f'<h3>{html.escape(t["title"])}</h3>{note}<div class="lv-table" id="{html.escape(t["id"])}">'
                   f"<table><tr>{head}</tr>{body}</table></div>")
    return "".join(out)


def page_html(scene: Scene, title: str | None = None) -> str:
    """The standalone page (the view, then the scene's tables)."""
    title = title or f"{scene.name}: 3D view (linearity)"
    markup, script = viewer_block(scene)
    markup += tables_html(scene)
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>body{{margin:16px}}{CSS}</style></head><body>"
            f"<h2 style=\"font:600 16px system-ui,sans-serif\">{html.escape(title)}</h2>{markup}"
            f"<script>\n{viewer_library()}\n</script><script>\n{script}\n</script></body></html>\n")


def write_html(scene: Scene, path: str | Path, title: str | None = None) -> Path:
    """Write the page atomically (complete or not at all)."""
    from ..._util.atomic import atomic_write

    return atomic_write(path, page_html(scene, title))
