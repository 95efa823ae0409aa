"""Text of a design run (:func:`linearity.design.report.report_dict`): LE before and after, IPOPT,
bodies, springs and their spec sheets, lengths, payload levels and tolerances, parameters."""
from __future__ import annotations

import re

from .spec_sheet import level_spec_sheet_text, spec_sheet_text
from .tables import DISPLAY_ZERO, table

#: columns of the per-payload table (text, report.html and the view)
PAYLOAD_HEADERS = ["level", "mass (kg)", "LE before", "LE after", "change %", "adjusted", "springs file"]


def adjusted_text(values: list[dict]) -> str:
    """One level's adjusted settings: ``sh.from (x, y, z) m in B_1; el.k 1234 N/m`` (``-``: none)."""
    parts = []
    for v in values:
        if v["adjust"] == "stiffness":
            parts.append(f"{v['spring']}.k {v['value']:.6g} N/m")
        else:
            parts.append(f"{v['spring']}.{v['adjust']} ({', '.join(f'{c:.4g}' for c in v['value'])}) m"
                         + (f" in {v['frame']}" if v.get("frame") else ""))
    return "; ".join(parts) or "-"


def payload_rows(pl: dict) -> list[list]:
    """Rows of the per-payload table (:data:`PAYLOAD_HEADERS`) from ``report["payload"]``:
    level (1-based), mass (kg), LE of the original arm and of the design at that mass, the
    change (%, negative: lower), the adjusted settings and the level's springs file."""
    return [[i + 1, float(lv["mass"]), float(lv["LE_before"]), float(lv["LE_after"]), -float(lv["reduction_pct"]),
             adjusted_text(lv.get("adjusted_values") or []), lv.get("springs") or "-"]
            for i, lv in enumerate(pl["levels"])]


def payload_summary(pl: dict) -> str:
    """One line: the payload range, where it sits and the expected LE before and after."""
    lo, hi = pl["mass"]
    return (f"payload {lo:g}–{hi:g} kg on link {pl['link']} ({pl['link_name']}) at "
            f"({', '.join(f'{v:.4g}' for v in pl['point'])}) m: expected LE before "
            f"{pl['LE_expected_before']:.10g}, after {pl['LE_expected_after']:.10g} "
            f"({pl['reduction_pct']:.4g} % lower)")


def robust_text(rep: dict) -> list[str]:
    """The payload table, the per-level spec sheets and the tolerance lines of :func:`report_text`."""
    lines: list[str] = []
    pl = rep.get("payload")
    if pl:
        lines += ["", payload_summary(pl), table(PAYLOAD_HEADERS, payload_rows(pl))]
        if pl.get("spec_envelope"):
            lines += ["", level_spec_sheet_text(pl)]
    tol = rep.get("tolerance")
    if tol:
        lines += ["", f"tolerances ±{100 * tol['stiffness']:g} % stiffness, ±{1000 * tol['point']:g} mm points "
                      f"({'minimised' if tol['robust'] else 'not minimised'}): expected LE "
                      f"{tol['LE_expected']:.10g} (nominal {tol['LE_nominal']:.10g})"
                  + (f"; over the payload {tol['LE_expected_payload']:.10g}" if "LE_expected_payload" in tol
                     else "")]
    return lines


#: columns of the bill-of-materials table (text and report.html)
BOM_HEADERS = ["spring", "part", "count", "ratio", "k (N/m)", "L0 (m)", "F0 (N)", "load (N)", "extension (m)",
               "body (m)", "mass (kg)", "cost", "body link", "hook (m)", "pulley (m)", "anchor link", "anchor (m)",
               "cable (m)", "set length (m)", "pulley Ø (m)"]


def _xyz(v) -> str:
    return "(" + ", ".join(f"{c:.4g}" for c in v) + ")"


def bom_rows(bom: list[dict]) -> list[list]:
    """Rows of :data:`BOM_HEADERS` from ``report["bom"]``: load and extension at the longest
    line, stretched body length, the body length to set with the turnbuckle at the region's centre."""
    rows = []
    for e in bom:
        d = e["details"]
        rows.append([e["spring"], e["part"], e["count"], f"{e['ratio']:g}", e["rate"], e["free_length"],
                     e["initial_tension"], d["load_range_per_part"][1], d["extension_range"][1],
                     d["body_length_range"][1], e["mass"], "-" if d["cost"] is None else f"{d['cost']:.2f}",
                     e["body_link"], _xyz(e["hook"]), _xyz(e["pulley"]), e["anchor_link"], _xyz(e["anchor"]),
                     e["cable_length"], d["preset"]["body_length_at_centre"], 2 * e["pulley_radius"]])
    return rows


#: columns of the mounting-hardware table (text and report.html)
HARDWARE_HEADERS = ["spring", "item", "link", "at (m)", "length (m)", "load (N)", "tube side (mm)", "mass (kg)"]


def hardware_rows(items: list[dict]) -> list[list]:
    """Rows of :data:`HARDWARE_HEADERS` from ``report["hardware"]``."""
    return [[h["spring"], h["item"], h["link"] if h["on_arm"] else "0 (ground: not added)", _xyz(h["point"]),
             "-" if h["length"] is None else h["length"], "-" if h["load"] is None else h["load"],
             "-" if h["side"] is None else f"{1e3 * h['side']:.3g}", h["mass"]] for h in items]


def hardware_text(rep: dict) -> list[str]:
    """The pulley blocks and brackets, with the arm's added mass split into parts and hardware."""
    items = rep.get("hardware") or []
    if not items:
        return []
    return ["", f"mounting hardware, carried by the design as fixed masses ({rep.get('hardware_model', '')}):",
            table(HARDWARE_HEADERS, hardware_rows(items)), mass_split(rep)]


def mass_split(rep: dict) -> str:
    """One line: the parts' and the hardware's mass on the arm, and what sits on the ground."""
    ground = rep["added_mass_parts"] - rep["added_mass_parts_on_arm"] + sum(
        h["mass"] for h in rep.get("hardware") or [] if not h["on_arm"])
    return (f"added mass on the arm: spring parts {rep['added_mass_parts_on_arm']:.4g} kg + hardware "
            f"{rep['added_mass_hardware']:.4g} kg = {rep['added_mass_parts_on_arm'] + rep['added_mass_hardware']:.4g}"
            f" kg" + (f" (on the ground, not carried: {ground:.4g} kg)" if ground > 0 else ""))


ENERGY_HEADERS = ["spring", "energy min (J)", "energy max (J)", "capacity used (%)", "J/kg", "best J/kg",
                  "best part", "mass (kg)", "mass floor (kg)"]


def energy_rows(en: dict) -> list[list]:
    """Rows of :data:`ENERGY_HEADERS` from ``report["energy"]``."""
    def g3(v: float) -> float:        # three figures: the inputs (catalogue loads, masses) carry no more
        return float(f"{v:.3g}")
    return [[r["spring"], g3(r["energy_min"]), g3(r["energy_max"]), g3(100 * r["capacity_used"]), g3(r["density"]),
             g3(r["best_density"]), r["best_part"] or "-", g3(r["mass"]), g3(r["mass_floor"])] for r in en["springs"]]


def energy_summary(en: dict) -> str:
    """One sentence: what the springs store, the parts' mass floor and the gravity potential's swing."""
    grav = ", ".join(f"{g['swing']:.3g} J at {g['mass']:g} kg" for g in en["gravity_swing"])
    floor = min(g["mass_floor"] for g in en["gravity_swing"])
    return (f"the springs store up to {en['energy_max']:.4g} J (swing {en['swing']:.4g} J; wire energy F²/2k): these "
            f"lines need ≥ {en['parts_mass_floor']:.3g} kg of parts from the catalogue (chosen: {en['parts_mass']:.3g}"
            f" kg); the gravity potential (the design's masses) swings by {grav} over the region, so springs that "
            f"balance it exactly weigh ≥ {floor:.3g} kg at the catalogue's best "
            f"{en['catalogue_best_density']:.3g} J/kg")


def energy_text(en: dict | None) -> list[str]:
    """What the parts store and the spring mass that takes (:mod:`linearity.design.energy`)."""
    if not en:
        return []
    return ["", "energy: " + energy_summary(en), table(ENERGY_HEADERS, energy_rows(en))]


def parts_text(rep: dict) -> list[str]:
    """Catalogue parts: the bill of materials, each spring's alternatives, joint loads, tolerances."""
    if not rep.get("bom"):
        return []
    lines = ["", "bill of materials (catalogue parts behind pulleys; points in their link's URDF frame, "
                 "load and extension per part at the longest line; set length: hook to hook at the "
                 "region's centre, with the turnbuckle):", table(BOM_HEADERS, bom_rows(rep["bom"]))]
    cont = rep.get("continuous") or {}
    if cont:
        lines.append(f"continuous optimum LE {cont['LE_after']:.10g} ({cont['reduction_pct']:.4g} % lower); with the "
                     f"parts {rep['LE_after']:.10g} ({rep['reduction_pct']:.4g} % lower); parts' mass "
                     f"{rep['added_mass_parts']:.4g} kg")
    lines += hardware_text(rep)
    lines += energy_text(rep.get("energy"))
    for p in rep["parts"]:
        alts = "; ".join(f"{a['part']} × {a['count']} (ratio {a['ratio']:g}): LE {a['LE']:.6g}, {a['mass']:.3g} kg"
                         + ("" if a["cost"] is None else f", {a['cost']:.2f}") for a in p["alternatives"]) or "none"
        lines.append(f"  {p['spring']}: continuous {p['rate_continuous']:.5g} N/m → {p['chosen']['part']} × "
                     f"{p['chosen']['count']} = {p['chosen']['effective_rate']:.5g} N/m; alternatives: {alts}")
    for p in rep["parts"]:
        h = p.get("hook")
        if h:
            state = "every hook limit holds" if not h["breaks"] else f"{h['breaks']}; {h['advice']}"
            angle = "swivel deflection" if h.get("swivel") else "wrap arc"
            lines.append(f"  {p['spring']}: hook [{', '.join(f'{v:.4g}' for v in h['hook'])}], {angle} "
                         f"{h['arc_range'][0]:.3g}…{h['arc_range'][1]:.3g} rad, fleet {h['fleet_angle']:.3g} rad: "
                         f"{state}")
    for e in rep["bom"]:
        pe = e["details"]["pulley"]
        gen = ", ".join(f"{v:.3g}" for v in pe["generalized_force_error"])
        lines.append(f"  {e['spring']}: pulley force-law error ≤ {pe['force_error']:.3g} N at the anchor "
                     f"({100 * pe['force_error_share']:.3g} % of the largest pull; per joint ≤ {gen} N·m; cable off "
                     f"the pulley in {pe['cable_off_pulley']} of {pe['samples']} configurations)")
    pl = rep.get("pulley_law")
    if pl:
        lines.append(f"LE with the pulleys' tangent law (expected over the levels): {pl['LE_expected']:.6g} ± "
                     f"{pl['error_estimate']:.2g} ({pl['method']})")
    lines += ["", "loads the springs add to the joints (largest over the region):",
              table(["joint", "name", "force (N)", "tilting moment (N·m)"],
                    [[j["joint"], j["name"], j["max_force"], j["max_tilting_moment"]] for j in rep["joint_loads"]])]
    tol = rep.get("part_tolerance") or {}
    if tol.get("rate"):
        lines.append(f"expected LE under the parts' rate tolerances: {tol['rate']['LE_expected']:.10g} "
                     f"({tol['rate']['model']})")
    for t in tol.get("initial_tension") or []:
        lines.append(f"LE with {t['initial_tension']} (cable preset from the nominal F0): {t['LE']:.6g} ± "
                     f"{t['error_estimate']:.2g}")
    return lines


def joint_load_text(rep: dict) -> list[str]:
    """``[constraints] max_joint_load`` (a constraint of the design): the largest load per joint
    by the final check and the LE the limit costs."""
    jl = rep.get("joint_load_limit")
    if not jl:
        return []
    worst = max(jl["largest"], key=lambda j: j["max_force"], default=None)
    at = (f"; largest {worst['max_force']:.5g} N on joint {worst['joint']} ({worst['name']})" if worst else "")
    what = "LE" if jl.get("of", "LE") == "LE" else "expected LE"
    cost = (f"{what} {jl['LE_with_limit']:.10g} with it, {jl['LE_without_limit']:.10g} without "
            f"({jl['cost_pct']:+.4g} %)" if jl["active"] else "not active (the design is the same without it)")
    lines = [f"max_joint_load {jl['limit']:g} N (a constraint, {jl['rows']} rows){at}: {cost}"]
    cont = jl.get("continuous")
    if cont and cont["active"]:
        lines.append(f"  continuous stage (before the parts): {what} {cont['LE_with_limit']:.10g} with it, "
                     f"{cont['LE_without_limit']:.10g} without ({cont['cost_pct']:+.4g} %)")
    return lines


def limits_text(rep: dict) -> list[str]:
    """The verdict of ``limits_check``: one line when every spring limit holds; otherwise a
    banner and one line per violated limit (spring, level, link, value, required, by how much)."""
    lim = rep.get("limits_check")
    if not lim:
        return []
    if lim["all_hold"]:
        m = lim.get("smallest_margin")
        return [lim["verdict"] + (f"; smallest clearance margin {m['margin']:.4g} m (spring {m['spring']} to "
                                  f"{m['against']}, level {m['level']}, at q = "
                                  f"[{', '.join(f'{v:.3g}' for v in m['q'])}])" if m else "")]
    lines = ["!" * 78, "!!! " + lim["verdict"]]
    for v in lim["violations"]:
        lvl = f" level {v['level']} ({v['mass']:g} kg)" if v["mass"] is not None else ""
        link = f" vs link {v['link']} ({v['link_name']})" if v["link"] is not None else ""
        lines.append(f"!!!   spring {v['spring']}{lvl} {v['what']} {v['limit']}{link}: {v['value']:.4g} "
                     f"against {v['required']:.4g}, by {v['by']:.4g}")
    return lines + ["!" * 78]


def _kind(name: str) -> str:
    """The quantity of a parameter name: ``inertia`` (``XX2`` … ``ZZ2``, kg·m²), ``moment``
    (``MX2``, kg·m), ``mass`` (``M2``), else its letters."""
    if re.fullmatch(r"[XYZ]{2}\d+", name):
        return "inertia"
    if re.fullmatch(r"M[XYZ]\d+", name):
        return "moment"
    m = re.match(r"\D*", name)
    return m.group(0) if m else name


def changed_parameters(params: list[dict], rel: float = DISPLAY_ZERO) -> list[dict]:
    """The parameters that changed by more than the noise floor (docs/cli.md): ``rel`` of the
    larger of before and after, and ``rel`` of the largest value of the same quantity (inertias,
    first moments, masses, over the links), so that solver rounding is not a change."""
    big: dict[str, float] = {}
    for p in params:
        k = _kind(p["name"])
        big[k] = max(big.get(k, 0.0), abs(p["before"]), abs(p["after"]))
    return [p for p in params if abs(p["after"] - p["before"]) > rel * max(abs(p["before"]), abs(p["after"]))
            and abs(p["after"] - p["before"]) > rel * big[_kind(p["name"])]]


def _body_mass(body: dict, rep: dict):
    """A body's mass each (kg), or ``0 (unused)`` below the mass floor: ``DISPLAY_ZERO`` of the
    largest mass of the report (links after the design, bodies), e.g. 8e-11 kg at a 0 kg bound."""
    masses = [abs(b["mass_each"]) for b in rep["bodies"]] + [abs(lk["mass_after"]) for lk in rep.get("links", [])]
    return "0 (unused)" if abs(body["mass_each"]) < DISPLAY_ZERO * max(masses, default=0.0) else body["mass_each"]


def headline_text(rep: dict) -> list[str]:
    """The LE line(s): for a payload design the expected LE over the payload that was minimised,
    with the range of the per-level reductions beside it, then the first level's LE."""
    pl = rep.get("payload")
    line = (f"LE before {rep['LE_before']:.10g}   after {rep['LE_after']:.10g}   "
            f"reduction {rep['reduction_pct']:.4g} %")
    if not pl:
        return [line]
    red = [float(lv["reduction_pct"]) for lv in pl["levels"]]
    return [f"expected LE over the payload (minimised) before {pl['LE_expected_before']:.10g}   after "
            f"{pl['LE_expected_after']:.10g}   reduction {pl['reduction_pct']:.4g} %   (per level "
            f"{min(red):.4g} … {max(red):.4g} % lower)",
            f"at level 1 ({float(pl['levels'][0]['mass']):g} kg): " + line]


def _joints(v: list, scale: float = 0.0) -> str:
    """Per-joint values; those below :data:`~linearity.present.tables.DISPLAY_ZERO` × ``scale``
    (the largest of their table) print as 0: rounding noise, not a value (docs/cli.md)."""
    from .tables import DISPLAY_ZERO
    return " ".join(f"{0.0 if abs(x) < DISPLAY_ZERO * scale else x:.3g}" for x in v)


def torque_text(rep: dict) -> list[str]:
    """The static torque (gravity + springs) per joint before → after (N·m), per payload level."""
    st = rep.get("static_torque")
    if not st:
        return []
    lines = ["static torque (gravity + springs, N·m per joint 1…N; "
             f"{st['configurations']} configurations over the region): RMS and peak before -> after"]
    keys = ("rms_before", "rms_after", "peak_before", "peak_after", "rms_after_pulley_law")
    scale = max((abs(float(x)) for lv in st["levels"] for k in keys for x in (lv.get(k) or [])), default=0.0)
    for lv in st["levels"]:
        tag = f"  {float(lv['mass']):g} kg: " if lv["mass"] is not None else "  "

        def j(k: str, lv: dict = lv) -> str:
            return _joints(lv[k], scale)
        lines.append(f"{tag}RMS {j('rms_before')} -> {j('rms_after')} "
                     f"({lv['rms_change_pct']:+.3g} % overall); peak {j('peak_before')} -> {j('peak_after')}"
                     + (f"; RMS with the pulleys' tangent law {j('rms_after_pulley_law')}"
                        if lv.get("rms_after_pulley_law") else "")
                     + (f"; floor {j('rms_floor')}" if lv.get("rms_floor") else ""))
    if st.get("floor_joints"):
        lines.append(f"  floor: the smallest RMS that any springs across joints "
                     f"{', '.join(str(k) for k in st['floor_joints'])} only could leave (exact; the torque that "
                     "varies with the other joints)")
    return lines


def report_text(rep: dict) -> str:
    """Human-readable rendering of :func:`report_dict`."""

    ip = rep["ipopt"]
    lines = [f"design '{rep['design']}' of {rep['model']} ({rep['spec']})"]
    if rep.get("measure") == "torque":
        lines += [(f"LE_τ before {rep['LE_tau_before']:.10g}   after {rep['LE_tau_after']:.10g} N²·m²   "
                   f"reduction {rep['reduction_pct']:.4g} % (minimised)"),
                  ("RMS torque missed per joint (N·m; N for prismatic): before "
                   + ", ".join(f"{x:.4g}" for x in rep["rms_tau_before"]) + "; after "
                   + ", ".join(f"{x:.4g}" for x in rep["rms_tau_after"])),
                  f"LE before {rep['LE_before']:.10g}   after {rep['LE_after']:.10g}"]
    else:
        lines += headline_text(rep)
    lines += limits_text(rep)
    lines += torque_text(rep)
    lines += [
             f"IPOPT: {ip['status']}, {ip['iterations']} iterations, {ip['time_s']:.3g} s total, "
             f"{ip['n_variables']} variables, {ip['n_constraints']} constraints, "
             f"max violation {ip['max_violation']:.2g}",
             f"optimality: {rep['optimality_note']}"]
    sp = ip.get("spread") or {}
    if len(ip["starts"]) > 1 and sp:
        lines.append(f"multistart: {sp['converged']}/{sp['starts']} converged; LE best {sp['best']:.10g}, "
                     f"median {sp['median']:.10g}, worst {sp['worst']:.10g}; {sp['at_best']} at the best")
    if rep["bodies"]:
        lines += ["", "bolt-on bodies (mass of each body; position in the link frame, m):",
                  table(["body", "link", "shape", "count", "mass each (kg)", "x", "y", "z", "mirror"],
                        [[b["name"], b["link"], b["shape"], b["count"], _body_mass(b, rep), *b["position"],
                          b["mirror"] or "-"] for b in rep["bodies"]])]
    if rep.get("springs"):
        lines += ["", "springs (zero free length; points in the frames of their links, m; largest length "
                      "and force over the region):",
                  table(["spring", "from", "to", "k (N/m)", "point on from", "point on to", "l max (m)",
                         "force max (N)", "active"],
                        [[s["name"], s["from"], s["to"], s["stiffness"],
                          " ".join(f"{v:.4g}" for v in s["point_from"]),
                          " ".join(f"{v:.4g}" for v in s["point_to"]), s["max_length"], s["max_force"],
                          "; ".join(s["active"]) or "-"] for s in rep["springs"]])]
    if rep.get("spring_spec_sheets"):
        adjusted = bool((rep.get("payload") or {}).get("spec_envelope"))
        lines += ["", spec_sheet_text(rep["spring_spec_sheets"], " at payload level 1" if adjusted else "")]
    if rep.get("lengths"):
        tl = rep["total_length"]
        lines += ["", "lengths (joint origins in the parent link's frame, m; mass change of the parent link, kg):",
                  table(["length", "joint", "offset (m)", "origin before", "origin after", "|origin| after",
                         "mass change (kg)"],
                        [[r["name"], r["joint"], r["offset"], " ".join(f"{v:.5g}" for v in r["origin_before"]),
                          " ".join(f"{v:.5g}" for v in r["origin_after"]), r["length_after"], r["mass_change"]]
                         for r in rep["lengths"]]),
                  f"total length {tl['before']:.6g} m -> {tl['after']:.6g} m"
                  + (f" (bounds [{tl['bounds'][0]:g}, {tl['bounds'][1]:g}] m)" if tl["bounds"] else "")]
    lines += robust_text(rep)
    lines += parts_text(rep)
    lines += joint_load_text(rep)
    lines += ["", "links:", table(["link", "mass before", "mass after", "com before (m)", "com after (m)",
                                    "min eig J"],
                                   [[f"{l['link']} {l['name']}", l["mass_before"], l["mass_after"],
                                     " ".join(f"{v:.5g}" for v in l["com_before"]),
                                     " ".join(f"{v:.5g}" for v in l["com_after"]),
                                     l["pseudo_inertia_min_eig"]] for l in rep["links"]])]
    changed = changed_parameters(rep["parameters"])
    lines += ["", "parameters (SI, report order; changed only):",
              table(["parameter", "before", "after"], [[p["name"], p["before"], p["after"]] for p in changed])
              if changed else "  (none changed)"]
    lines += ["", "active constraints:"] + [f"  {a}" for a in rep["active_constraints"] or ["(none)"]]
    for w in rep["warnings"]:
        lines.append(f"warning: {w}")
    return "\n".join(lines)
