"""Shared body of the payload part of the balancing studies (ur5_balancing.py, panda_balancing.py):
designs over the rated payload, fixed and adjustable, through the library pipeline; LE per payload
level and its expectation next to the original arm's; PD PI at 0, half and full payload in the
toolkit's simulator and in MuJoCo from the exported MJCF (springs as tendons), which must agree."""
from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _design_util as U  # noqa: E402

#: MuJoCo's RK4 step (s) for the PI runs
MJ_DT = 2e-4


def mujoco_pd_pi(robot, gains: dict, step, t_final: float) -> float | None:
    """PI = Σ∫e² dt of the PD step response in MuJoCo from the robot's exported MJCF (springs as
    tendons, one motor per joint): the PD torque goes to ``data.ctrl`` from a control callback,
    which MuJoCo calls at every RK4 stage (a continuous PD law, as in the toolkit's ODE); RK4 with
    step :data:`MJ_DT`, the integral by the trapezoid rule.  Contacts, control clamping and
    joint-limit forces are off (the toolkit's run has none).  None without the mujoco package."""
    try:
        import mujoco
    except ImportError:
        return None
    from linearity.present.export.mjcf import joint_order, load_mjcf, mjcf_text
    m, d = load_mjcf(mjcf_text(robot))
    off = mujoco.mjtDisableBit
    m.opt.disableflags |= off.mjDSBL_CONTACT | off.mjDSBL_CLAMPCTRL | off.mjDSBL_LIMIT
    m.opt.timestep = MJ_DT
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    perm = joint_order(robot, m)
    kp, kv = np.asarray(gains["kp"], float)[perm], np.asarray(gains["kv"], float)[perm]
    target = np.asarray(step, float)[perm]
    gear = m.actuator_gear[:, 0].copy()

    def ctrl(m_, d_):
        d_.ctrl[:] = (kp * (target - d_.qpos) - kv * d_.qvel) / gear
    pi = 0.0
    e_prev = float(np.sum(target ** 2))
    mujoco.set_mjcb_control(ctrl)
    try:
        for _ in range(int(round(t_final / MJ_DT))):
            mujoco.mj_step(m, d)
            e_now = float(np.sum((target - d.qpos) ** 2))
            pi += 0.5 * (e_prev + e_now) * MJ_DT
            e_prev = e_now
    finally:
        mujoco.set_mjcb_control(None)
    return pi


def toolkit_pd_pi(robot, gains: dict, step, t_final: float) -> float:
    from linearity.simulation.controllers import PD
    from linearity.simulation.run import simulate
    return simulate(robot, PD(gains["kp"], gains["kv"], robot.n), step, t_final=t_final, rtol=1e-9,
                    atol=1e-11).PI


def level_robot(res, level: int, mass: float):
    """The designed robot with the springs of payload level ``level`` carrying ``mass`` kg."""
    from linearity.model.payload import Payload, with_payload
    pl = res.problem.payload
    r = res.robot_after
    r.springs = list(res.problem.robot.springs) + res.spring_objects(level)
    return with_payload(r, Payload(mass, pl["link"], tuple(pl["point"])))


def _pi_rows(res0, runs: dict, gains: dict, step, t_final: float) -> list[list]:
    """PD PI at 0, half and full payload: original, then each design (its nearest level)."""
    from linearity.model.payload import Payload, with_payload
    pl = res0.problem.payload
    masses = pl["levels"]
    rows = []
    for frac in (0.0, 0.5, 1.0):
        m = masses[0] + frac * (masses[-1] - masses[0])
        lev = int(np.argmin([abs(x - m) for x in masses]))
        robots = [("original", with_payload(res0.problem.robot, Payload(m, pl["link"], tuple(pl["point"]))))]
        robots += [(lab, level_robot(run.result, lev, m)) for lab, run in runs.items()]
        for lab, r in robots:
            tk = toolkit_pd_pi(r, gains, step, t_final)
            mj = mujoco_pd_pi(r, gains, step, t_final)
            rows.append([f"{m:g}", lab, tk, "-" if mj is None else mj,
                         "-" if mj is None else abs(mj - tk) / tk])
    return rows


def run_payload(designs: list[tuple[str, str]], gains: dict, step_deg, t_final: float, out: Path,
                simulate_runs: bool = True) -> dict:
    """Optimise each payload design (label, file); the per-level table, expectations and PI runs."""
    from linearity.design import load_design, optimize
    runs = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for label, file in designs:
            spec = load_design(U.DESIGNS / file)
            runs[label] = optimize(spec, out=out / spec.name, plots=False)
    first = next(iter(runs.values()))
    pls = {lab: run.report["payload"] for lab, run in runs.items()}
    p0 = pls[next(iter(pls))]
    head = ["payload (kg)", "LE original"] + [f"LE {lab}" for lab in runs] + [f"{lab} −%" for lab in runs]
    rows = []
    for i, lv in enumerate(p0["levels"]):
        rows.append([lv["mass"], lv["LE_before"]] + [pls[lab]["levels"][i]["LE_after"] for lab in runs]
                    + [pls[lab]["levels"][i]["reduction_pct"] for lab in runs])
    rows.append(["expected", p0["LE_expected_before"]] + [pls[lab]["LE_expected_after"] for lab in runs]
                + [pls[lab]["reduction_pct"] for lab in runs])
    lo, hi = p0["mass"]
    lines = ["", f"payload {lo:g}–{hi:g} kg at the origin of link {p0['link']} ({p0['link_name']}): LE per level "
                 "and its exact expectation over a uniform mass (adjustable: the mean over the levels, each at "
                 "its own setting)", U.table(head, rows)]
    summary: dict = {"designs": {lab: {"file": f, "payload": pls[lab], "springs": runs[lab].report["springs"],
                                       "time_s": runs[lab].result.time_s, "files": runs[lab].files,
                                       "spec_sheets": runs[lab].report.get("spring_spec_sheets"),
                                       "warnings": runs[lab].report.get("warnings", []),
                                       "limits_check": runs[lab].report.get("limits_check")}
                                 for lab, f in designs}}
    for lab, run in runs.items():
        lines.append(f"springs of '{lab}' at level 1 (points in the frames of their links, m): " + "; ".join(
            f"{s['name']} {s['from']}→{s['to']} k {s['stiffness']:.5g} N/m, from "
            f"({', '.join(f'{v:.4g}' for v in s['point_from'])}), force ≤ {s['max_force']:.4g} N"
            for s in run.report["springs"]))
    for lab, run in runs.items():
        t = run.report.get("tolerance")
        if t:
            lines.append(f"'{lab}' under tolerances ±{100 * t['stiffness']:g} % stiffness, ±{1000 * t['point']:g} mm "
                         f"points (exact expectation): LE at 0 kg {t['LE_nominal']:.6g} → {t['LE_expected']:.6g}; "
                         f"over the payload {pls[lab]['LE_expected_after']:.6g} → {t['LE_expected_payload']:.6g} "
                         f"({100 * (1 - t['LE_expected_payload'] / pls[lab]['LE_expected_before']):.2f} % below "
                         "the original arm's)")
    for lab, run in runs.items():
        if run.report.get("spring_spec_sheets"):
            from linearity.present.spec_sheet import level_spec_sheet_text, spec_sheet_text
            adjusted = bool(run.report["payload"].get("spec_envelope"))
            lines += ["", f"spec sheet of '{lab}':", spec_sheet_text(run.report["spring_spec_sheets"],
                                                                     " at payload level 1" if adjusted else "")]
            if adjusted:
                lines.append(level_spec_sheet_text(run.report["payload"]))
        active = [a for a in run.report.get("active_constraints", []) if "at its" in a or "max_force" in a]
        if active:
            lines.append(f"'{lab}': bounds reached: " + "; ".join(active))
        for w in run.report.get("warnings", []):
            if "geometry" in w:
                lines.append(f"'{lab}': {w}")
    if simulate_runs:
        step = np.radians(step_deg)
        pr = _pi_rows(first.result, runs, gains, step, t_final)
        summary["PI"] = [{"mass": float(r[0]), "design": r[1], "toolkit": r[2], "mujoco": r[3]} for r in pr]
        lines += ["", "PD PI (rad²·s) at 0, half and full payload: the toolkit's simulator (LSODA, rtol 1e-9) "
                      f"and MuJoCo from the exported MJCF (RK4, {MJ_DT:g} s, PD through the motors), relative "
                      "difference",
                  U.table(["payload (kg)", "design", "PI toolkit", "PI MuJoCo", "rel. diff"], pr)]
    summary["text"] = "\n".join(lines)
    return summary


def _worst_level(payload: dict) -> float:
    return min(lv["reduction_pct"] for lv in payload["levels"])


def force_bound_levels(payload: dict, rtol: float = 1e-3) -> list[str]:
    """The levels below 97 % at which a spring's largest force sits at its ``max_force`` (from the
    per-level spec sheets): 'level (kg): spring force/limit N, …'."""
    out = []
    for i, lv in enumerate(payload["levels"]):
        at = [f"{s['name']} {s['force_max']:.4g}/{s['limits']['max_force']:.4g} N"
              for s in lv.get("spring_spec_sheets") or []
              if s["limits"].get("max_force") and s["force_max"] >= (1 - rtol) * s["limits"]["max_force"]]
        if at and lv["reduction_pct"] < 97:
            out.append(f"level {i + 1} ({lv['mass']:g} kg, {lv['reduction_pct']:.2f} %): " + ", ".join(at))
    return out


def payload_targets(summary: dict, fixed: str, adjustable: str, relaxed: str | None = None) -> str:
    """The UR5 targets: fixed ≥ 95 % below in expectation, adjustable ≥ 97 % at every level, PD PI
    lower than the original at every level simulated.  When the adjustable design misses its
    target, the levels where a spring force sits at ``max_force`` are named, and ``relaxed`` (the
    same design with a larger force limit) says what that limit would take."""
    d = summary["designs"]
    fx, ad = d[fixed]["payload"], d[adjustable]["payload"]
    worst = _worst_level(ad)
    lines = [f"target: fixed design expected LE ≥ 95 % below the original's: {fx['reduction_pct']:.2f} % — "
             + ("met" if fx["reduction_pct"] >= 95 else "not met"),
             f"target: adjustable design ≥ 97 % below at every level: worst level {worst:.2f} % — "
             + ("met" if worst >= 97 else "not met")]
    if worst < 97:
        bound = force_bound_levels(ad)
        if bound:
            lines.append("  the binding limit is max_force: " + "; ".join(bound))
        if relaxed in d:
            lines.append(f"  '{relaxed}' ({d[relaxed]['file']}): worst level {_worst_level(d[relaxed]['payload']):.2f} % "
                         + ("— every level ≥ 97 %" if _worst_level(d[relaxed]["payload"]) >= 97 else "— still short"))
    lines += [ln for lab in (fixed, adjustable) + ((relaxed,) if relaxed in d else ()) for ln in geometry_verdict(lab, d[lab])]
    if "PI" in summary:
        orig = {r["mass"]: r["toolkit"] for r in summary["PI"] if r["design"] == "original"}
        ok = all(r["toolkit"] < orig[r["mass"]] for r in summary["PI"] if r["design"] != "original")
        agree = max((abs(r["mujoco"] - r["toolkit"]) / r["toolkit"] for r in summary["PI"]
                     if isinstance(r["mujoco"], float)), default=None)
        lines.append("target: PD PI lower than the original's at 0, half and full payload: "
                     + ("met" if ok else "not met")
                     + ("" if agree is None else f"; MuJoCo and the toolkit agree to {agree:.1e} (relative)"))
    return "\n".join(lines)


def geometry_verdict(label: str, design: dict) -> list[str]:
    """For a design with geometry limits: the design's own verdict (``limits_check`` of its
    report: own links beyond the brackets, the other springs, brackets to the mesh surface, the
    dense final check), with its smallest margin; without one (an older summary), the smallest
    clearance margin of the spec sheets (of an adjustable design, every payload level's) and
    whether the exchange found a feasible design."""
    lim = design.get("limits_check")
    if lim is not None:
        if not lim.get("geometry_checked"):
            return []
        sm = lim.get("smallest_margin")
        where = ""
        if sm:
            lvl = f", level {sm['level']}" if len((design.get("payload") or {}).get("levels", [])) > 1 else ""
            where = f"smallest margin {1000 * sm['margin']:+.1f} mm ({sm['spring']} to {sm['against']}{lvl}) — "
        out = [f"geometry of '{label}': {where}"
               + ("every limit holds (numerical check, docs/springs.md)" if lim["all_hold"] else "NOT buildable")]
        if not lim["all_hold"]:
            out.append(f"  why: {lim['verdict']}")
        return out
    levels = [lv["spring_spec_sheets"] for lv in (design.get("payload") or {}).get("levels", [])
              if lv.get("spring_spec_sheets")] or [design.get("spec_sheets") or []]
    if not any((s.get("limits") or {}).get("clearance") is not None for s in levels[0]):
        return []
    margins = [(dd["distance"] - s["limits"]["clearance"], s["name"], dd["name"], i + 1)
               for i, sheets in enumerate(levels) for s in sheets
               if (s.get("limits") or {}).get("clearance") is not None for dd in s["distances"]]
    worst = min(margins)
    stopped = [w for w in design.get("warnings", []) if "geometry exchange stopped" in w]
    ok = worst[0] >= -1e-6 and not stopped
    where = f", level {worst[3]}" if len(levels) > 1 else ""
    line = (f"geometry of '{label}': smallest clearance margin {1000 * worst[0]:+.1f} mm ({worst[1]} to "
            f"{worst[2]}{where}) — "
            + ("every limit holds (numerical check, docs/springs.md)" if ok else "NOT buildable"))
    out = [line]
    if stopped:
        out.append(f"  why: {stopped[0]}")
    return out
