"""The design report as one self-contained HTML page (``linearity optimize … --html`` writes
``DIR/report.html``): summary, bodies, links, parameters, the LE contributions before/after
(linear or log scale), the mounting drawings of a design with catalogue parts, the interactive
3D view, IPOPT and optimality notes.  Presentation only:
it reads the report dictionary of :func:`linearity.design.report.report_dict` (the content of
``report.json``) and the robots before and after; no network access is needed to open it.
"""
from __future__ import annotations

import html
import math
from pathlib import Path

import numpy as np

from ..design_plots import contribution_entries  # noqa: F401  (re-exported)
from .html import CSS as VIEW_CSS
from .html import viewer_block, viewer_library

CSS = """
body{font:14px/1.45 system-ui,sans-serif;margin:20px auto;max-width:1150px;color:#1d1f24;padding:0 12px}
h1{font-size:21px;margin-bottom:2px} h2{font-size:17px;margin-top:28px;border-bottom:1px solid #dde;padding-bottom:3px}
table{border-collapse:collapse;margin:6px 0;font-size:13px} td,th{padding:3px 9px;border-bottom:1px solid #eef}
th{background:#f3f4f8;text-align:left} td.n{text-align:right;font-variant-numeric:tabular-nums}
.kpi{display:flex;gap:18px;flex-wrap:wrap;margin:10px 0} .kpi div{background:#f3f5fa;border-radius:6px;padding:8px 14px}
.kpi b{display:block;font-size:19px} .muted{color:#667} .warn{color:#a33}
svg text{font:10px system-ui,sans-serif} .wide{max-width:100%;overflow-x:auto}
"""


def _e(x) -> str:
    return html.escape(str(x))


def _num(v, fmt: str = "{:.6g}") -> str:
    if v is None:
        return "–"
    if isinstance(v, (int, float, np.floating)):
        return fmt.format(float(v))
    return _e(v)


def _table(headers: list[str], rows: list[list], numeric: set[int] | None = None) -> str:
    numeric = numeric or set()
    out = ["<table><tr>" + "".join(f"<th>{_e(h)}</th>" for h in headers) + "</tr>"]
    for r in rows:
        out.append("<tr>" + "".join(
            f"<td class=\"n\">{_num(v)}</td>" if (i in numeric and not isinstance(v, str)) else f"<td>{_e(v)}</td>"
            for i, v in enumerate(r)) + "</tr>")
    out.append("</table>")
    return "".join(out)


#: Width of the contributions chart's drawing (SVG units; scaled to the page).
SVG_WIDTH = 1100


def contributions_svg(labels: list[str], vb: np.ndarray, va: np.ndarray, log: bool) -> str:
    """Grouped bar chart (before grey-blue, after orange) as inline SVG; ``log``: log10 axis
    (entries that are 0 sit on the floor)."""
    keep = np.nonzero((vb > 1e-9 * max(vb.max(initial=0), 1e-300)) | (va > 1e-9 * max(vb.max(initial=0), 1e-300)))[0]
    if keep.size == 0:
        return "<p class=\"muted\">every contribution is zero</p>"
    # a fixed 1100-unit-wide drawing scaled to the page (width 100 %): fits 1,280 px whatever
    # the number of bars; labels shrink with the bars, and only every m-th is written when
    # they would overlap (each bar keeps its label as a tooltip)
    W, H, left, bottom, top = SVG_WIDTH, 300, 62, 64, 14
    ph = H - bottom - top
    vals = np.concatenate([vb[keep], va[keep]])
    if log:
        pos = vals[vals > 0]
        lo = math.floor(math.log10(pos.min())) if pos.size else -6
        hi = math.ceil(math.log10(max(pos.max(), 10 ** (lo + 1)))) if pos.size else 0
        lo = max(lo, hi - 14)

        def y(v):
            if v <= 0:
                return H - bottom
            t = (math.log10(max(v, 10 ** lo)) - lo) / (hi - lo)
            return H - bottom - t * ph
        ticks = [(10.0 ** k, f"1e{k}") for k in range(lo, hi + 1)]
    else:
        vmax = float(vals.max()) or 1.0

        def y(v):
            return H - bottom - (max(v, 0.0) / vmax) * ph
        ticks = [(vmax * k / 4, f"{vmax * k / 4:.3g}") for k in range(5)]
    out = [f'<svg width="100%" viewBox="0 0 {W} {H}" preserveAspectRatio="xMinYMin meet" '
           f'style="max-width:{W}px" xmlns="http://www.w3.org/2000/svg">']
    for v, t in ticks:
        yy = y(v)
        out.append(f'<line x1="{left}" x2="{W - 10}" y1="{yy:.1f}" y2="{yy:.1f}" stroke="#e4e6ee"/>'
                   f'<text x="{left - 4}" y="{yy + 3:.1f}" text-anchor="end">{_e(t)}</text>')
    bw = (W - left - 20) / keep.size
    font = min(11.0, max(6.0, 1.1 * bw))
    every = max(1, math.ceil(8.0 / bw))   # a label needs about 8 units across at 60°
    for i, k in enumerate(keep):
        x0 = left + i * bw
        for off, v, col, tag in ((0.12, vb[k], "#6a87b5", "before"), (0.5, va[k], "#f08c1a", "after")):
            yy = y(v)
            out.append(f'<rect x="{x0 + off * bw:.1f}" y="{yy:.1f}" width="{0.38 * bw:.1f}" '
                       f'height="{max(H - bottom - yy, 0):.1f}" fill="{col}"><title>{_e(labels[k])} {tag}: '
                       f'{v:.6g}</title></rect>')
        cx = x0 + 0.5 * bw
        if i % every == 0:
            out.append(f'<text x="{cx:.1f}" y="{H - bottom + 8}" font-size="{font:.1f}" '
                       f'transform="rotate(60 {cx:.1f} {H - bottom + 8})">{_e(labels[k])}</text>')
    out.append(f'<rect x="{W - 170}" y="4" width="10" height="10" fill="#6a87b5"/>'
               f'<text x="{W - 156}" y="13">before</text>'
               f'<rect x="{W - 100}" y="4" width="10" height="10" fill="#f08c1a"/>'
               f'<text x="{W - 86}" y="13">after</text>')
    out.append(f'<text x="12" y="{top + ph / 2:.0f}" transform="rotate(-90 12 {top + ph / 2:.0f})" '
               f'text-anchor="middle">contribution to LE{" (log scale)" if log else ""}</text></svg>')
    return "".join(out)


def _summary_html(rep: dict, ip: dict, title: str) -> list[str]:
    """Title, key figures (LE before/after, reduction, IPOPT status, optimum) and RMS missed."""
    parts: list[str] = []
    parts.append(f"<h1>{_e(title)}</h1><p class=\"muted\">specification {_e(rep.get('spec', ''))}; model "
                 f"{_e(rep.get('model_source', ''))}"
                 + (f"; locked joints {_e(', '.join(rep['locked']))}" if rep.get("locked") else "") + "</p>")
    torque = rep.get("measure") == "torque"
    tau_kpi = (f'<div>LE_τ before<b>{_num(rep.get("LE_tau_before"), "{:.6g}")}</b></div>'
               f'<div>LE_τ after (minimised)<b>{_num(rep.get("LE_tau_after"), "{:.6g}")}</b></div>') if torque else ""
    optimum = ("global (certified)" if rep.get("global_optimum")
               else "convex" if rep.get("convex") else "local, multistart")
    pl = rep.get("payload")
    if pl:   # the expected LE that was minimised, the per-level range beside it
        red = [float(lv["reduction_pct"]) for lv in pl["levels"]]
        le_kpi = (f'<div>expected LE before<b>{_num(pl.get("LE_expected_before"), "{:.6g}")}</b></div>'
                  f'<div>expected LE after (minimised)<b>{_num(pl.get("LE_expected_after"), "{:.6g}")}</b></div>'
                  f'<div>reduction<b>{_num(pl.get("reduction_pct"), "{:.4g}")} %</b></div>'
                  f'<div>per level<b>{min(red):.4g} … {max(red):.4g} %</b></div>')
    else:
        le_kpi = (f'<div>LE before<b>{_num(rep.get("LE_before"), "{:.6g}")}</b></div>'
                  f'<div>LE after<b>{_num(rep.get("LE_after"), "{:.6g}")}</b></div>'
                  f'<div>reduction<b>{_num(rep.get("reduction_pct"), "{:.4g}")} %</b></div>')
    parts.append('<div class="kpi">' + tau_kpi + le_kpi +
                 f'<div>IPOPT<b>{_e(ip.get("status", "?"))}</b></div>'
                 f'<div>optimum<b>{optimum}</b></div></div>')
    st = rep.get("static_torque")
    if st:
        rows = [[f"{float(lv['mass']):g} kg" if lv["mass"] is not None else "-", j + 1, lv["rms_before"][j],
                 lv["rms_after"][j], lv["peak_before"][j], lv["peak_after"][j]]
                for lv in st["levels"] for j in range(len(lv["rms_before"]))]
        parts.append("<h2>Static torque (gravity + springs)</h2><p class=\"muted\">" + _e(st["method"]) + "</p>"
                     + _wide(_table(["payload", "joint", "RMS before (N·m)", "RMS after (N·m)", "peak before (N·m)",
                                     "peak after (N·m)"], rows, {2, 3, 4, 5}), "static-torque"))
    if torque and rep.get("rms_tau_before") is not None:
        parts.append("<p>RMS torque missed per joint (N·m; N for prismatic joints): before "
                     + _e(", ".join(f"{x:.4g}" for x in rep["rms_tau_before"])) + "; after "
                     + _e(", ".join(f"{x:.4g}" for x in rep.get("rms_tau_after") or [])) + "</p>")
    return parts


def _wide(table_html: str, ident: str = "") -> str:
    """A table in a box that scrolls sideways by itself, so the page never does."""
    idattr = f' id="{ident}"' if ident else ""
    return f'<div class="wide"{idattr}>{table_html}</div>'


def payload_html(pl: dict) -> str:
    """The per-payload table (``report["payload"]``): level, mass (kg), LE before and after,
    change (%), the adjusted settings and the level's springs file (``id="payload-levels"``)."""
    from ..design_text import PAYLOAD_HEADERS, payload_rows, payload_summary
    return (f"<p>{_e(payload_summary(pl))}</p>"
            + _wide(_table(PAYLOAD_HEADERS, payload_rows(pl), {1, 2, 3, 4}), "payload-levels")
            + "<p class=\"muted\">LE before: the original arm carrying the level's payload; change: LE after "
              "against it (negative: lower).</p>"
            + (f"<p class=\"muted\">Expectation: {_e(pl['note'])}</p>" if pl.get("note") else ""))


def _bom_html(rep: dict) -> list[str]:
    """The bill of materials of catalogue parts (``report["bom"]``, ``id="bom"``) and the joint loads."""
    if not rep.get("bom"):
        return []
    from ..design_text import (
        BOM_HEADERS,
        ENERGY_HEADERS,
        HARDWARE_HEADERS,
        bom_rows,
        energy_rows,
        energy_summary,
        hardware_rows,
        mass_split,
    )
    loads = [[j["joint"], j["name"], j["max_force"], j["max_tilting_moment"]] for j in rep.get("joint_loads") or []]
    hw = rep.get("hardware") or []
    hardware = [] if not hw else [
        "<h3>Mounting hardware</h3><p class=\"muted\">" + _e(rep.get("hardware_model", "")) + "; "
        + _e(mass_split(rep)) + "</p>",
        _wide(_table(HARDWARE_HEADERS, hardware_rows(hw), {4, 5, 6, 7}), "hardware")]
    en = rep.get("energy")
    energy = [] if not en else [
        "<h3>Energy and spring mass</h3><p class=\"muted\">" + _e(energy_summary(en)) + "</p>",
        _wide(_table(ENERGY_HEADERS, energy_rows(en), {1, 2, 3, 4, 5, 7, 8}), "energy")]
    return ["<h2>Bill of materials</h2><p class=\"muted\">catalogue parts behind pulleys; points in their link's "
            "URDF frame (m); load and extension per part at the longest line; set length: hook to hook at the "
            "region's centre, with the turnbuckle (docs/springs.md)</p>",
            _wide(_table(BOM_HEADERS, bom_rows(rep["bom"]), set(range(4, 11)) | {17, 18, 19}), "bom"), *hardware,
            *energy,
            "<h3>Loads the springs add to the joints</h3>",
            _wide(_table(["joint", "name", "force (N)", "tilting moment (N·m)"], loads, {2, 3}), "joint-loads")]


def _drawings_html(rep: dict, folder: Path | None = None) -> list[str]:
    """The mounting drawings (``report["drawings"]``, PNGs in the design folder; ``id="drawings"``):
    each embedded (base64) when ``folder`` holds it, so that the page stays one file, else
    linked by its relative path."""
    import base64
    names = rep.get("drawings") or []
    if not names:
        return []
    out = ["<h2>Mounting drawings</h2><p class=\"muted\">per link that carries a hook, pulley or anchor: two "
           "views of its collision geometry in its URDF frame with the brackets, pulleys, spring bodies (at their "
           "longest) and cables; coordinates in mm from the link frame's origin (docs/springs.md)</p>"
           "<div id=\"drawings\">"]
    for name in names:
        src = _e(name)
        f = None if folder is None else Path(folder) / name
        if f is not None and f.is_file():
            src = "data:image/png;base64," + base64.b64encode(f.read_bytes()).decode("ascii")
        out.append(f'<figure><img src="{src}" alt="{_e(name)}" style="max-width:100%">'
                   f"<figcaption class=\"muted\">{_e(name)}</figcaption></figure>")
    out.append("</div>")
    return ["".join(out)]


def _springs_html(rep: dict) -> list[str]:
    """The springs' spec sheet (level 1) and, for an adjustable design, per level and the envelope."""
    from ..spec_sheet import (
        ENVELOPE_HEADERS,
        LEVEL_HEADERS,
        SHEET_HEADERS,
        envelope_rows,
        level_sheet_rows,
        sheet_rows,
    )
    sheets = rep.get("spring_spec_sheets") or []
    if not sheets:
        return []
    pl = rep.get("payload") or {}
    adjusted = bool(pl.get("spec_envelope"))
    parts = ["<h2>Springs: spec sheet</h2><p class=\"muted\">over the region (numerical search, not a "
             "certificate); m, N/m, N" + ("; at payload level 1" if adjusted else "") + "</p>",
             _wide(_table(SHEET_HEADERS, sheet_rows(sheets), {2, 3, 4, 5, 6, 7, 8}), "spec-sheet")]
    dist = [f"{s['name']}: " + "; ".join(f"link {d['link']} ({d['name']}) {d['distance']:.4g} m"
                                         for d in s["distances"]) for s in sheets if s.get("distances")]
    if dist:
        parts.append("<p>smallest distance of each spring (capsule) to each link:</p><ul>"
                     + "".join(f"<li>{_e(d)}</li>" for d in dist) + "</ul>")
    if adjusted:
        rows = level_sheet_rows(pl)
        if rows:
            parts.append("<h3>Per payload level</h3><p class=\"muted\">the springs whose sheet changes "
                         "between levels, each level at its own adjusted setting</p>"
                         + _wide(_table(LEVEL_HEADERS, rows, {1, 3, 4, 5, 6, 7, 8, 9}), "spec-levels"))
        parts.append("<h3>Envelope over the levels</h3>"
                     + _wide(_table(ENVELOPE_HEADERS, envelope_rows(pl), {2, 3, 4, 5, 6, 7}), "spec-envelope"))
    return parts


def _tables_html(rep: dict) -> list[str]:
    """Bolt-on bodies, links and parameters tables."""
    parts: list[str] = []
    # bodies
    bodies = rep.get("bodies") or []
    if bodies:
        rows = [[b["name"], b["link"], b["shape"], b["count"], b["mass_each"], *[float(v) for v in b["position"]],
                 b.get("mirror") or "–", b.get("rail_s", "–")] for b in bodies]
        parts.append("<h2>Bolt-on bodies</h2><p class=\"muted\">mass of each body (kg); position of its centre "
                     "in the link frame (m); a mirrored pair counts 2</p>"
                     + _table(["body", "link", "shape", "count", "mass each (kg)", "x", "y", "z", "mirror", "rail s"],
                              rows, {4, 5, 6, 7, 9}))
    # links
    links = rep.get("links") or []
    if links:
        rows = [[f"{l['link']} {l['name']}", l["mass_before"], l["mass_after"],
                 " ".join(f"{v:.5g}" for v in l["com_before"]), " ".join(f"{v:.5g}" for v in l["com_after"]),
                 l.get("pseudo_inertia_min_eig"), "; ".join(l.get("problems") or []) or "–"] for l in links]
        parts.append("<h2>Links</h2>" + _table(["link", "mass before (kg)", "mass after (kg)", "CoM before (m)",
                                                "CoM after (m)", "min eig J", "problems"], rows, {1, 2, 5}))
    # parameters
    params = rep.get("parameters") or []
    if params:
        from ...design.report import changed_parameters
        changed = changed_parameters(params)
        parts.append("<h2>Parameters</h2><p class=\"muted\">report order, about each joint-frame origin, SI "
                     "(kg·m², kg·m, kg); changed entries first</p>"
                     + _table(["parameter", "before", "after", "change"],
                              [[p["name"], p["before"], p["after"], p["after"] - p["before"]] for p in changed],
                              {1, 2, 3})
                     + f"<details><summary>all {len(params)} parameters</summary>"
                     + _table(["parameter", "before", "after"], [[p["name"], p["before"], p["after"]] for p in params],
                              {1, 2}) + "</details>")
    return parts


def _contributions_html(rep: dict) -> list[str]:
    """The contributions to LE before and after (SVG, log and linear) and their totals."""
    parts: list[str] = []
    # contributions
    labels, vb, va = contribution_entries(rep)
    if labels:
        tb = rep.get("contributions_before", {}).get("totals", {})
        ta = rep.get("contributions_after", {}).get("totals", {})
        parts.append("<h2>Contributions to LE, before and after</h2>"
                     "<p><label><input type=\"checkbox\" id=\"logscale\" checked> log scale</label> "
                     "<span class=\"muted\">(G usually dwarfs H and C)</span></p>"
                     f"<div id=\"contrib-log\">{contributions_svg(labels, vb, va, True)}</div>"
                     f"<div id=\"contrib-lin\" style=\"display:none\">{contributions_svg(labels, vb, va, False)}</div>"
                     + _table(["part", "before", "after"], [[k, tb.get(k), ta.get(k)] for k in ("H", "C", "G")],
                              {1, 2}))
    return parts


def _notes_html(rep: dict, ip: dict) -> list[str]:
    """Solver and optimality notes, active constraints, warnings."""
    parts: list[str] = []
    # solver and optimality notes
    sp = ip.get("spread") or {}
    notes = [(f"IPOPT: {_e(ip.get('status'))}, {_e(ip.get('iterations'))} iterations, "
              f"{_num(ip.get('time_s'), '{:.3g}')} s, {_e(ip.get('n_variables'))} variables, "
              f"{_e(ip.get('n_constraints'))} constraints, max violation {_num(ip.get('max_violation'), '{:.2g}')}"),
             f"optimality: {_e(rep.get('optimality_note', ''))}"]
    if len(ip.get("starts") or []) > 1 and sp:
        notes.append(f"multistart: {sp.get('converged')}/{sp.get('starts')} converged; LE best "
                     f"{_num(sp.get('best'))}, median {_num(sp.get('median'))}, worst {_num(sp.get('worst'))}; "
                     f"{sp.get('at_best')} at the best")
    if rep.get("physical_validity"):
        notes.append(f"physical validity: {_e(rep['physical_validity'])}")
    u = rep.get("urdf") or {}
    if u:
        notes.append(f"optimised URDF {_e(u.get('path'))} reloads to LE {_num(u.get('LE_reloaded'), '{:.10g}')} "
                     f"(difference {_num(u.get('difference'), '{:.2g}')})")
    parts.append("<h2>Solver and optimality</h2><ul>" + "".join(f"<li>{n}</li>" for n in notes) + "</ul>")
    act = rep.get("active_constraints") or []
    parts.append("<h3>Active constraints</h3><ul>" + ("".join(f"<li>{_e(a)}</li>" for a in act) or "<li>none</li>")
                 + "</ul>")
    if rep.get("warnings"):
        parts.append("<h3>Warnings</h3><ul>" + "".join(f"<li class=\"warn\">{_e(w)}</li>" for w in rep["warnings"])
                     + "</ul>")
    return parts


def report_html(rep: dict, robot_before, robot_after, spec=None, q=None, folder: Path | None = None) -> str:
    """The page (module docstring) as a string; ``folder``: the design folder holding the
    mounting drawings (embedded when found there)."""
    from .scene import build_scene

    ip = rep.get("ipopt") or {}
    title = f"Design '{rep.get('design', '?')}' of {rep.get('model', '?')}"
    parts = _summary_html(rep, ip, title)
    if rep.get("payload"):
        parts.append("<h2>Payload levels</h2>" + payload_html(rep["payload"]))
    parts += _springs_html(rep) + _bom_html(rep) + _drawings_html(rep, folder) + _tables_html(rep) \
        + _contributions_html(rep)
    # 3D view
    view_script = ""
    if robot_after is not None:
        scene = build_scene(robot_after, q=q, report=rep, spec=spec, robot_before=robot_before)
        markup, view_script = viewer_block(scene, "view3d", 720, 520)
        parts.append("<h2>3D view</h2>" + markup)
    parts += _notes_html(rep, ip)
    js = ("document.getElementById('logscale')&&document.getElementById('logscale').addEventListener('change',"
          "function(e){document.getElementById('contrib-log').style.display=e.target.checked?'':'none';"
          "document.getElementById('contrib-lin').style.display=e.target.checked?'none':'';});")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_e(title)}</title><style>{CSS}{VIEW_CSS}</style></head><body>" + "".join(parts)
            + f"<script>\n{viewer_library()}\n</script><script>\n{js}\n{view_script}\n</script></body></html>\n")


def write_html_report(report: dict, robot_before, robot_after, path: str | Path, spec=None) -> Path:
    """Write the HTML design report to ``path`` atomically (complete or not at all).

    ``report``: :func:`linearity.design.report.report_dict` output (or ``report.json``);
    ``robot_before``/``robot_after``: the robot as loaded and with the optimised parameters
    (``DesignResult.robot_after``); ``spec``: the :class:`~linearity.design.DesignSpec`, for
    the bodies' shapes, rails and boxes in the 3D view (optional)."""
    from ..._util.atomic import atomic_write

    return atomic_write(path, report_html(report, robot_before, robot_after, spec, folder=Path(path).parent))
