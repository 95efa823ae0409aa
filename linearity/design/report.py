"""The design report: a JSON-ready dictionary and a text rendering (parameter tables before
and after, bodies, active constraints, IPOPT status, iterations and time)."""
from __future__ import annotations

from typing import TYPE_CHECKING, cast

import numpy as np

from ..model import params as P
from .solve import DesignResult

if TYPE_CHECKING:
    from ..index.torque import TorqueIndex


def _contrib(index, pi, sigma=None) -> dict:
    """Per-entry contributions (``index``: the exact index of the robot concerned)."""
    c = index.contributions(pi) if sigma is None or not len(sigma) else index.contributions(pi, sigma)
    return {k: np.asarray(v).tolist() for k, v in c.items()} | {
        "totals": {k: float(np.sum(v)) for k, v in c.items()}}


def _spec_sheets(res: DesignResult) -> list[dict]:
    if not res.problem.springs:
        return []
    from .geometry import spec_sheets
    return spec_sheets(res)


def report_dict(res: DesignResult) -> dict:
    """Everything about a solved design, JSON-ready (numpy → lists)."""
    pr = res.problem
    robot = pr.robot
    n = robot.n
    names = robot.param_names
    before = res.pi_before.reshape(n, 10)
    after = res.pi_after.reshape(n, 10)
    links = []
    for j in range(n):
        lb, la = P.LinkInertia.from_report(before[j]), P.LinkInertia.from_report(after[j])
        links.append({"link": j + 1, "name": robot.link_names[j],
                      "mass_before": lb.mass, "mass_after": la.mass,
                      "com_before": lb.com.tolist(), "com_after": la.com.tolist(),
                      **{k: v for k, v in res.validity[j].items() if k not in ("link", "name")}})
    rep = {
        "design": pr.spec.name,
        "spec": pr.spec.source,
        "model": robot.name,
        "model_source": robot.source,
        "locked": list(robot.locked),
        "region": np.asarray(getattr(pr.index, "region", robot.limits())).tolist(),
        "options": {"h_target": pr.spec.h_target, "c_target": pr.spec.c_target, "g_target": pr.spec.g_target},
        "index": type(pr.index).__module__ + "." + type(pr.index).__name__,
        "LE_before": res.le_before,
        "LE_after": res.le_after,
        "reduction_pct": res.reduction_pct,
        "convex": res.convex,
        "global_optimum": bool(res.certificate.get("global")),
        "optimality_note": res.certificate.get("note", ""),
        "certificate": res.certificate,
        "physical_validity": ("pseudo-inertia J = [[tr(I_O)/2·1 − I_O, h],[hᵀ, m]] ⪰ m t²·diag(1,1,1,0) "
                              f"(t = {pr.thickness:g} m) for every link with free parameters, as "
                              "J − m t² D = L Lᵀ with a log-Cholesky factor L; bolt-on bodies of "
                              "positive mass are consistent by construction"),
        "ipopt": {"status": res.status, "iterations": res.iterations, "time_s": res.time_s,
                  "max_violation": res.max_violation, "n_variables": pr.n_vars,
                  "n_constraints": len(pr.constraints),
                  "starts": [{"LE": s.le, "status": s.status, "iterations": s.iterations,
                              "time_s": s.time_s, "ok": s.ok} for s in res.starts],
                  "spread": res.spread},
        "variables": res.variables,
        "bodies": res.bodies(),
        "springs": res.springs(),
        "spring_spec_sheets": _spec_sheets(res),
        "added_mass": float(sum(b["mass_total"] for b in res.bodies()) + sum(sp.mass for sp in pr.spec.springs)),
        "active_constraints": res.active,
        "parameters": [{"name": nm, "before": float(b), "after": float(a)}
                       for nm, b, a in zip(names, res.pi_before, res.pi_after)],
        "links": links,
        "contributions_before": _contrib(getattr(pr.index, "base", pr.index), res.pi_before),
        "contributions_after": _contrib(res.index_after, res.pi_after, res.sigma_after),
        "warnings": res.warnings,
    }
    if pr.lengths:
        rep["lengths"] = res.lengths()
        rep["total_length"] = res.total_length()
        rep["LE_after_exact"] = res.index_after.value(res.pi_after, res.sigma_after if len(res.sigma_after)
                                                      else None)
    _robust_sections(res, rep)
    if getattr(pr.index, "measure", "le") == "torque":    # LE_τ was minimised: give LE_τ and LE
        from ..index.torque import before_after
        rep.update(before_after(cast("TorqueIndex", pr.index), res.pi_before, res.pi_after))
    return rep


def _robust_sections(res: DesignResult, rep: dict) -> None:
    """``payload`` and ``tolerance`` (:mod:`linearity.design.robust`) and the minimised value."""
    from .robust import payload_report, tolerance_report
    pl, tol = payload_report(res), tolerance_report(res)
    if pl is not None:
        rep["payload"] = pl
    if tol is not None:
        if pl is not None:
            terms = [lv["tolerance_term"] for lv in tol["levels"]]
            extra = float(np.mean(terms)) if res.problem.adjusted else terms[0]
            tol["LE_expected_payload"] = pl["LE_expected_after"] + extra
        rep["tolerance"] = tol
    if pl is not None or tol is not None:
        rep["objective"] = res.objective


def robust_text(rep: dict) -> list[str]:
    """The payload table and the tolerance lines of :func:`report_text`."""
    from ..present import table
    lines: list[str] = []
    pl = rep.get("payload")
    if pl:
        lo, hi = pl["mass"]
        lines += ["", f"payload {lo:g}–{hi:g} kg on link {pl['link']} ({pl['link_name']}) at "
                      f"({', '.join(f'{v:.4g}' for v in pl['point'])}) m: expected LE before "
                      f"{pl['LE_expected_before']:.10g}, after {pl['LE_expected_after']:.10g} "
                      f"({pl['reduction_pct']:.4g} % lower)",
                  table(["level", "mass (kg)", "LE before", "LE after", "reduction %", "springs"],
                        [[i + 1, lv["mass"], lv["LE_before"], lv["LE_after"], lv["reduction_pct"],
                          lv["springs"] or "-"] for i, lv in enumerate(pl["levels"])])]
    tol = rep.get("tolerance")
    if tol:
        lines += ["", f"tolerances ±{100 * tol['stiffness']:g} % stiffness, ±{1000 * tol['point']:g} mm points "
                      f"({'minimised' if tol['robust'] else 'not minimised'}): expected LE "
                      f"{tol['LE_expected']:.10g} (nominal {tol['LE_nominal']:.10g})"
                  + (f"; over the payload {tol['LE_expected_payload']:.10g}" if "LE_expected_payload" in tol
                     else "")]
    return lines


def changed_parameters(params: list[dict], rtol: float = 1e-9) -> list[dict]:
    """The entries of ``report["parameters"]`` that changed: ``|after − before|`` above ``rtol``
    of the larger of the two values and above 1e-12 of the largest parameter (so that solver
    rounding, 1e-16 on a zero product of inertia or 1e-12 on a mass, is not a change)."""
    big = max((max(abs(p["before"]), abs(p["after"])) for p in params), default=0.0)
    return [p for p in params
            if abs(p["after"] - p["before"]) > max(rtol * max(abs(p["before"]), abs(p["after"])), 1e-12 * big)]


def report_text(rep: dict) -> str:
    """Human-readable rendering of :func:`report_dict`."""
    from ..present import table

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
        lines.append(f"LE before {rep['LE_before']:.10g}   after {rep['LE_after']:.10g}   "
                     f"reduction {rep['reduction_pct']:.4g} %")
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
                        [[b["name"], b["link"], b["shape"], b["count"], b["mass_each"], *b["position"],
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
        from ..present.spec_sheet import spec_sheet_text
        lines += ["", spec_sheet_text(rep["spring_spec_sheets"])]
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
    lines += ["", "links:", table(["link", "mass before", "mass after", "com before (m)", "com after (m)",
                                    "min eig J"],
                                   [[f"{l['link']} {l['name']}", l["mass_before"], l["mass_after"],
                                     " ".join(f"{v:.5g}" for v in l["com_before"]),
                                     " ".join(f"{v:.5g}" for v in l["com_after"]),
                                     l["pseudo_inertia_min_eig"]] for l in rep["links"]])]
    changed = [p for p in rep["parameters"] if abs(p["after"] - p["before"]) > 1e-12 * max(1, abs(p["before"]))]
    lines += ["", "parameters (SI, report order; changed only):",
              table(["parameter", "before", "after"], [[p["name"], p["before"], p["after"]] for p in changed])
              if changed else "  (none changed)"]
    lines += ["", "active constraints:"] + [f"  {a}" for a in rep["active_constraints"] or ["(none)"]]
    for w in rep["warnings"]:
        lines.append(f"warning: {w}")
    return "\n".join(lines)
