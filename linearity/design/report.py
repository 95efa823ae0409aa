"""The design report: a JSON-ready dictionary and a text rendering (parameter tables before
and after, bodies, active constraints, IPOPT status, iterations and time)."""
from __future__ import annotations

from typing import TYPE_CHECKING, cast

import numpy as np

from ..model import params as P
from .geometry import limits_verdict, spec_sheets
from .levels import adjusted_values, level_spec_sheets, spec_envelope
from .parts import joint_load_check, level_boms, parts_report
from .robust import payload_report, tolerance_report
from .torques import static_torques

if TYPE_CHECKING:
    from ..index.torque import TorqueIndex
    from .solve import DesignResult


def _contrib(index, pi, sigma=None) -> dict:
    """Per-entry contributions (``index``: the exact index of the robot concerned)."""
    c = index.contributions(pi) if sigma is None or not len(sigma) else index.contributions(pi, sigma)
    return {k: np.asarray(v).tolist() for k, v in c.items()} | {
        "totals": {k: float(np.sum(v)) for k, v in c.items()}}


def _spec_sheets(res: DesignResult) -> list[dict]:
    if not res.problem.springs:
        return []
    return spec_sheets(res)


def _static_torque(res: DesignResult) -> dict:
    return static_torques(res)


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
        "static_torque": _static_torque(res),
    }
    if pr.lengths:
        rep["lengths"] = res.lengths()
        rep["total_length"] = res.total_length()
        rep["LE_after_exact"] = res.index_after.value(res.pi_after, res.sigma_after if len(res.sigma_after)
                                                      else None)
    _robust_sections(res, rep)
    _limits_section(res, rep)
    _parts_section(res, rep)
    _joint_load_section(res, rep)
    if getattr(pr.index, "measure", "le") == "torque":    # LE_τ was minimised: give LE_τ and LE
        from ..index.torque import before_after
        rep.update(before_after(cast("TorqueIndex", pr.index), res.pi_before, res.pi_after))
    return rep


def _parts_section(res: DesignResult, rep: dict) -> None:
    """``parts``, ``bom``, ``joint_loads`` (:mod:`linearity.design.parts`) and every payload level's bom."""
    pt = parts_report(res)
    if pt is None:
        if res.problem.springs:
            rep["joint_loads"], warn = joint_load_check(res)
            rep["warnings"] = list(rep["warnings"]) + warn
        return
    warn = pt.pop("part_warnings")
    rep.update(pt)
    warn += joint_load_check(res, pt["joint_loads"])[1]
    rep["continuous"] = getattr(res, "continuous", None)
    rep["added_mass"] = float(rep["added_mass"])
    rep["warnings"] = list(rep["warnings"]) + warn
    pl = rep.get("payload")
    if pl is not None:
        for lv, bom in zip(pl["levels"], level_boms(res, len(pl["levels"]))):
            lv["bom"] = bom


def _joint_load_section(res: DesignResult, rep: dict) -> None:
    """``joint_load_limit`` (:func:`linearity.design.pipeline.joint_load_cost`): the limit, the
    largest load per joint by the final check, and the LE it costs (the continuous stage's too,
    for catalogue parts)."""
    jl = getattr(res, "joint_load", None)
    if jl is None:
        return
    rep["joint_load_limit"] = dict(jl)
    cont = getattr(res, "joint_load_continuous", None)
    if cont is not None:
        rep["joint_load_limit"]["continuous"] = cont


def _robust_sections(res: DesignResult, rep: dict) -> None:
    """``payload`` and ``tolerance`` (:mod:`linearity.design.robust`) and the minimised value."""
    pl, tol = payload_report(res), tolerance_report(res)
    if pl is not None:
        rep["payload"] = pl
        _level_sections(res, pl, rep.get("spring_spec_sheets") or [])
    if tol is not None:
        if pl is not None:
            terms = [lv["tolerance_term"] for lv in tol["levels"]]
            extra = float(np.mean(terms)) if res.problem.adjusted else terms[0]
            tol["LE_expected_payload"] = pl["LE_expected_after"] + extra
        rep["tolerance"] = tol
    if pl is not None or tol is not None:
        rep["objective"] = res.objective


def _limits_section(res: DesignResult, rep: dict) -> None:
    """``limits_check`` (:func:`linearity.design.geometry.limits_verdict`): whether every spring
    limit holds; a design that is not buildable leads its warnings with the verdict."""
    if not res.problem.springs:
        return
    v = limits_verdict(res)
    rep["limits_check"] = v
    if v is not None and not v["all_hold"]:
        rep["warnings"] = [v["verdict"]] + [w for w in rep["warnings"] if w != v["verdict"]]


def _level_sections(res: DesignResult, pl: dict, first: list[dict]) -> None:
    """Per payload level the adjusted springs' settings and, for an adjusted design, every
    level's spec sheets and their envelope (:mod:`linearity.design.levels`)."""
    for lev, lv in enumerate(pl["levels"]):
        lv["adjusted_values"] = adjusted_values(res, lev) if res.problem.adjusted else []
    if res.problem.adjusted and first:
        sheets = level_spec_sheets(res, first)
        for lv, sh in zip(pl["levels"], sheets):
            lv["spring_spec_sheets"] = sh
        pl["spec_envelope"] = spec_envelope(sheets)


def changed_parameters(params: list[dict], rtol: float = 1e-9) -> list[dict]:
    """The entries of ``report["parameters"]`` that changed: ``|after − before|`` above ``rtol``
    of the larger of the two values and above 1e-12 of the largest parameter (so that solver
    rounding, 1e-16 on a zero product of inertia or 1e-12 on a mass, is not a change)."""
    big = max((max(abs(p["before"]), abs(p["after"])) for p in params), default=0.0)
    return [p for p in params
            if abs(p["after"] - p["before"]) > max(rtol * max(abs(p["before"]), abs(p["after"])), 1e-12 * big)]
