"""Per payload level, what an adjustable design re-sets and its springs' spec sheets.

A design with ``adjust = "from" | "to" | "stiffness"`` (docs/payload.md) has its own attachment
point or stiffness at each payload level, so each level has its own spec sheet: rate (N/m),
largest force (N), shortest and longest length and travel (m) over the region and, for springs
with geometry limits, the bracket lengths and the smallest distance to each link (m).  A
level whose spring has the same points as at level 1 reuses level 1's geometry search (only the
rate and force change with an adjusted stiffness).  The envelope over the levels is, per
spring, the extreme of each quantity.  Numerical searches, as the level-1 sheet
(:func:`linearity.design.geometry.spec_sheets`).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from .geometry import geometry_checks

#: relative difference below which a quantity is the same at two levels (the solver's tolerance)
SAME = 1e-6
#: quantities of a spec sheet and how the envelope over the levels takes them
ENVELOPE = {"rate": "range", "force_max": "max", "length_min": "min", "length_max": "max", "travel": "max",
            "offset_from": "max", "offset_to": "max", "own_link_to": "min",
            "own_link_from": "min"}


def adjusted_values(res, level: int) -> list[dict]:
    """What the adjusted springs are set to at payload level ``level`` (0-based): per adjusted
    spring its name, the quantity (``from``/``to``: the point in the frame of that link, m;
    ``stiffness``: k, N/m) and the value."""
    out: list[dict] = []
    for rec, s in zip(res.problem.springs, res.springs(level)):
        adj = rec["spec"].adjust
        if not adj:
            continue
        if adj == "stiffness":
            out.append({"spring": s["name"], "adjust": adj, "value": s["stiffness"], "unit": "N/m"})
        else:
            link = s["from"] if adj == "from" else s["to"]
            out.append({"spring": s["name"], "adjust": adj, "value": list(s[f"point_{adj}"]), "unit": "m",
                        "frame": f"B_{link}"})
    return out


def _key(s: dict) -> tuple:
    return (s["from"], s["to"], *np.round(s["point_from"], 12), *np.round(s["point_to"], 12))


def level_spec_sheets(res, first: list[dict]) -> list[list[dict]]:
    """The spec sheets of every payload level (0-based list; ``first``: level 1's sheets,
    :func:`~linearity.design.geometry.spec_sheets`), for a design with an adjusted spring;
    cached on the result (the geometry searches take seconds each)."""
    cached = res.__dict__.get("_level_spec_sheets")
    if cached is not None:
        return [[dict(sh) for sh in lv] for lv in cached]
    from ..model.springs import length_min
    pr = res.problem
    region = np.asarray(pr.index.region, float)
    known = {_key(sh): sh for sh in first}        # geometry searches done, by spring and points
    out = [first]
    for lev in range(1, len(pr.payload["levels"])):
        sheets = []
        for s_idx, (rec, s, s0) in enumerate(zip(pr.springs, res.springs(lev), first)):
            sp = rec["spec"]
            done = known.get(_key(s))
            if done is None:
                lmin, qmin = length_min(pr.robot, s["from"], s["to"], s["point_from"], s["point_to"], region)
                done = {**{k: v for k, v in s0.items() if k in ("name", "from", "to", "radius", "limits",
                                                                 "method")},
                        "length_min": lmin, "q_at_length_min": qmin.tolist(), "point_from": s["point_from"],
                        "point_to": s["point_to"]}
                if sp.geometric:
                    chk = geometry_checks(res, lev)[s_idx]   # the verdict's own final check
                    done |= _geometry_fields(chk)
                known[_key(s)] = done
            sheet = {**done, "rate": s["stiffness"], "force_max": s["max_force"], "length_max": s["max_length"]}
            sheet["travel"] = sheet["length_max"] - sheet["length_min"]
            sheets.append(sheet)
        out.append(sheets)
    res.__dict__["_level_spec_sheets"] = out
    return [[dict(sh) for sh in lv] for lv in out]


def _geometry_fields(chk: dict) -> dict[str, Any]:
    """The geometry part of a spec sheet from :func:`~linearity.design.geometry.spring_check`."""
    return {"offset_from": chk["offset_from"], "offset_to": chk["offset_to"],
            "distances": [{"link": g, "name": v["name"], "distance": v["distance"], "q": v["q"]}
                          for g, v in sorted(chk["links"].items()) if g >= 0],
            "own_link_to": chk["links"][-1]["distance"],
            "own_link_from": chk["links"][-2]["distance"]}


def spec_envelope(levels: list[list[dict]]) -> list[dict]:
    """Per spring, the envelope of its spec sheets over the levels: the range of the rate, the
    largest force, length, travel and bracket, the shortest length and the smallest distance to
    each link (m), each with the level (1-based) where it occurs; ``varies``: the quantities
    that are not the same at every level (beyond :data:`SAME` relative: IPOPT's own accuracy)."""
    out = []
    for s_idx, s0 in enumerate(levels[0]):
        env: dict[str, Any] = {"name": s0["name"], "from": s0["from"], "to": s0["to"], "varies": []}
        for q, how in ENVELOPE.items():
            vals = [lv[s_idx].get(q) for lv in levels]
            if any(v is None for v in vals):
                continue
            v = np.asarray(vals, float)
            if how == "range":
                env[q] = [float(v.min()), float(v.max())]
            else:
                i = int(np.argmax(v) if how == "max" else np.argmin(v))
                env[q], env[f"{q}_level"] = float(v[i]), i + 1
            if np.ptp(v) > SAME * max(1.0, float(np.abs(v).max())):
                env["varies"].append(q)
        if "distances" in s0:
            env["distances"] = []
            for d_idx, d0 in enumerate(s0["distances"]):
                v = np.array([lv[s_idx]["distances"][d_idx]["distance"] for lv in levels])
                i = int(np.argmin(v))
                env["distances"].append({"link": d0["link"], "name": d0["name"], "distance": float(v[i]),
                                         "level": i + 1})
                if np.ptp(v) > SAME and "distances" not in env["varies"]:
                    env["varies"].append("distances")
        out.append(env)
    return out
