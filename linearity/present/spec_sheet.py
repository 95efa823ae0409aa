"""Text of the springs' spec sheets (:func:`linearity.design.geometry.spec_sheets`)."""
from __future__ import annotations

from .tables import table


def spec_sheet_text(sheets: list[dict]) -> str:
    """One table of the springs (rate, force, lengths, travel, brackets) and, for springs with
    geometry limits, one line per spring with its smallest distance to each link (m)."""
    if not sheets:
        return ""

    def opt(v):
        return "-" if v is None else v

    rows = [[s["name"], f"{s['from']}→{s['to']}", s["rate"], s["force_max"], s["length_min"], s["length_max"],
             s["travel"], opt(s.get("offset_from")), opt(s.get("offset_to"))] for s in sheets]
    lines = ["spring spec sheet (over the region; numerical search; m, N/m, N):",
             table(["spring", "links", "k (N/m)", "force max (N)", "l min (m)", "l max (m)", "travel (m)",
                    "bracket from (m)", "bracket to (m)"], rows)]
    for s in sheets:
        if "distances" not in s:
            continue
        parts = [f"link {d['link']} ({d['name']}) {d['distance']:.4g}" for d in s["distances"]]
        parts += [f"from point to link {s['to']} {s['point_from_to_link_to']:.4g}",
                  f"to point to link {s['from']} {s['point_to_to_link_from']:.4g}"]
        lines.append(f"  {s['name']}: smallest distance (capsule r = {s['radius']:g} m): " + "; ".join(parts))
    return "\n".join(lines)
