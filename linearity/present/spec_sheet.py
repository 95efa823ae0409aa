"""Text of the springs' spec sheets (:func:`linearity.design.geometry.spec_sheets`) and, for an
adjustable design, per payload level and their envelope (:mod:`linearity.design.levels`).

The ``*_rows`` functions give the headers and rows once, for the text tables here and the HTML
tables of the design report (:mod:`linearity.present.view.design_report`)."""
from __future__ import annotations

from .tables import DISPLAY_ZERO, table

SHEET_HEADERS = ["spring", "links", "k (N/m)", "force max (N)", "l min (m)", "l max (m)", "travel (m)",
                 "bracket from (m)", "bracket to (m)"]
LEVEL_HEADERS = ["level", "mass (kg)", "spring", "k (N/m)", "force max (N)", "l min (m)", "l max (m)",
                 "travel (m)", "bracket from (m)", "bracket to (m)", "closest link (m)"]
ENVELOPE_HEADERS = ["spring", "links", "k min (N/m)", "k max (N/m)", "force max (N)", "l min (m)", "l max (m)",
                    "travel (m)", "closest link (m)", "varies"]


def _opt(v):
    return "-" if v is None else v


def _closest(s: dict, with_level: bool = False) -> str:
    """The smallest capsule distance to another link: ``0.0123 to 5 (panda_link5)`` (``-``)."""
    ds = s.get("distances") or []
    if not ds:
        return "-"
    d = min(ds, key=lambda x: x["distance"])
    return (f"{d['distance']:.4g} to {d['link']} ({d['name']})"
            + (f" at level {d['level']}" if with_level and "level" in d else ""))


def _len(v: float, scale: float) -> float:
    """A length for display: rounding noise (below 1e-12 of ``scale``) shows as 0."""
    return 0.0 if abs(v) < DISPLAY_ZERO * max(abs(scale), 1e-300) else v


def sheet_rows(sheets: list[dict]) -> list[list]:
    """Rows of the spec sheet (:data:`SHEET_HEADERS`)."""
    return [[s["name"], f"{s['from']}→{s['to']}", s["rate"], s["force_max"], _len(s["length_min"], s["length_max"]),
             s["length_max"], s["travel"], _opt(s.get("offset_from")), _opt(s.get("offset_to"))] for s in sheets]


def level_sheet_rows(pl: dict) -> list[list]:
    """Rows (:data:`LEVEL_HEADERS`) of every level's sheet of the springs whose sheet is not the
    same at every level (``report["payload"]`` of an adjustable design)."""
    varying = {e["name"] for e in pl.get("spec_envelope") or [] if e["varies"]}
    rows = []
    for i, lv in enumerate(pl["levels"]):
        for s in lv.get("spring_spec_sheets") or []:
            if s["name"] in varying:
                rows.append([i + 1, float(lv["mass"]), s["name"], s["rate"], s["force_max"],
                             _len(s["length_min"], s["length_max"]),
                             s["length_max"], s["travel"], _opt(s.get("offset_from")), _opt(s.get("offset_to")),
                             _closest(s)])
    return rows


def envelope_rows(pl: dict) -> list[list]:
    """Rows (:data:`ENVELOPE_HEADERS`): per spring, the envelope over the levels."""
    return [[e["name"], f"{e['from']}→{e['to']}", e["rate"][0], e["rate"][1], e["force_max"],
             _len(e["length_min"], e["length_max"]),
             e["length_max"], e["travel"], _closest(e, with_level=True), ", ".join(e["varies"]) or "-"]
            for e in pl.get("spec_envelope") or []]


def spec_sheet_text(sheets: list[dict], level_note: str = "") -> str:
    """One table of the springs (rate, force, lengths, travel, brackets) and, for springs with
    geometry limits, one line per spring with its smallest distance to each link (m)."""
    if not sheets:
        return ""
    lines = [f"spring spec sheet{level_note} (over the region; numerical search; m, N/m, N):",
             table(SHEET_HEADERS, sheet_rows(sheets))]
    for s in sheets:
        if "distances" not in s:
            continue
        parts = [f"link {d['link']} ({d['name']}) {d['distance']:.4g}" for d in s["distances"]]
        parts += [f"own link {s['from']} beyond the bracket {s['own_link_from']:.4g}",
                  f"own link {s['to']} beyond the bracket {s['own_link_to']:.4g}"]
        lines.append(f"  {s['name']}: smallest distance (capsule r = {s['radius']:g} m): " + "; ".join(parts))
    return "\n".join(lines)


def level_spec_sheet_text(pl: dict) -> str:
    """An adjustable design's spec sheets per payload level (the springs whose sheet changes)
    and the envelope over the levels (``report["payload"]``)."""
    env = pl.get("spec_envelope") or []
    if not env:
        return ""
    same = [e["name"] for e in env if not e["varies"]]
    lines = ["spring spec sheet per payload level (each level at its own adjusted springs; numerical search):"]
    rows = level_sheet_rows(pl)
    if rows:
        lines.append(table(LEVEL_HEADERS, rows))
    if same:
        lines.append("the same at every level: " + ", ".join(same))
    lines += ["envelope over the levels (the worst level of each quantity):",
              table(ENVELOPE_HEADERS, envelope_rows(pl))]
    return "\n".join(lines)
