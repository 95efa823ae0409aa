"""Shared body of the catalogue part of the balancing studies (ur5_balancing.py --catalogue,
panda_balancing.py --catalogue): designs with catalogue springs behind pulleys (issue 29) through
the library pipeline, then, at every payload level, from MuJoCo (the exported MJCF, each realised
spring a spatial tendon from its anchor over a cylinder at its pulley to its hook, the parts'
bodies as masses on their links):

* LE of the original arm and of the design (the design's report.json), and its reduction;
* the RMS static torque left on each joint over the region
  (:func:`linearity.present.export.mjcf_torque.mujoco_torque_rms`: gravity − springs, q̇ = 0,
  scrambled Sobol samples, the same for the original arm and the design), with the springs as
  built (tendons over pulleys) and, for reference, as the index sees them (ideal pulls
  k·|P − A|, the same MJCF without pulleys); the reduction per joint against the target;
* PD PI (rad²·s) of the original arm and of the design as built in MuJoCo
  (:func:`_payload.mujoco_pd_pi`)."""
from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _design_util as U  # noqa: E402
import _payload as Pay  # noqa: E402

#: configurations for the RMS torque (2¹¹ scrambled Sobol points) and their seed
SAMPLES = 2048
SEED = 0
#: the target on the chosen joints' RMS torque reduction (%)
TORQUE_TARGET = 90.0


def built_level_robot(res, level: int, mass: float):
    """The designed robot at payload level ``level`` carrying ``mass`` kg, with its springs as
    built: the chosen catalogue parts behind their pulleys (:func:`linearity.design.parts.realise_springs`),
    unused springs left out (as in the design's springs files)."""
    from linearity.design.parts import realise_springs
    from linearity.model.payload import Payload, with_payload
    pl = res.problem.payload
    r = res.robot_after
    r.springs = list(res.problem.robot.springs) + [s for s, d in zip(realise_springs(res, level), res.springs(level))
                                                    if d["used"]]
    return with_payload(r, Payload(mass, pl["link"], tuple(pl["point"])))


def _original(res, mass: float):
    from linearity.model.payload import Payload, with_payload
    pl = res.problem.payload
    return with_payload(res.problem.robot, Payload(mass, pl["link"], tuple(pl["point"])))


def measure(run, gains: dict, step, t_final: float, samples: int = SAMPLES, seed: int = SEED,
            target_joints: tuple[int, ...] = (2, 3), simulate_runs: bool = True) -> dict:
    """Per payload level of a catalogue design (``run``: :func:`linearity.design.optimize`'s
    result): LE, MuJoCo RMS torque per joint (original, ideal pulls, as built) and PD PI."""
    from linearity.present.export.mjcf_torque import mujoco_torque_rms, reduction_pct
    res, rep = run.result, run.report
    levels = rep["payload"]["levels"]
    region = np.asarray(rep["region"], float)
    orig = [_original(res, lv["mass"]) for lv in levels]
    ideal = [Pay.level_robot(res, i, lv["mass"]) for i, lv in enumerate(levels)]
    built = [built_level_robot(res, i, lv["mass"]) for i, lv in enumerate(levels)]
    tq = mujoco_torque_rms(orig + ideal + built, region, samples, seed)
    caps = reach_caps(run)
    n = len(levels)
    rows = []
    for i, lv in enumerate(levels):
        before, id_, after = tq["rms"][i], tq["rms"][n + i], tq["rms"][2 * n + i]
        red = reduction_pct(before, after)
        item = {"mass": lv["mass"], "LE_before": lv["LE_before"], "LE_after": lv["LE_after"],
                "LE_reduction_pct": lv["reduction_pct"], "rms_before": before, "rms_ideal": id_,
                "rms_after": after, "rms_reduction_pct": red,
                "rms_ideal_reduction_pct": reduction_pct(before, id_),
                "target_joints": list(target_joints), "rms_cap_pct": caps[i],
                "target_met": all(red[j - 1] >= TORQUE_TARGET for j in target_joints)}
        if simulate_runs:
            pb = Pay.mujoco_pd_pi(orig[i], gains, step, t_final)
            pa = Pay.mujoco_pd_pi(built[i], gains, step, t_final)
            item.update(PI_before=pb, PI_after=pa,
                        PI_reduction_pct=None if pb is None or pa is None else 100 * (1 - pa / pb))
        rows.append(item)
    return {"levels": rows, "torque_method": tq["method"], "samples": tq["samples"], "seed": tq["seed"]}


def reach_caps(run) -> list[list[float]]:
    """Per level and joint, the most (%) that any springs across the joints the design's springs
    span could take off the original arm's RMS torque: 1 − floor / RMS, the floor with the
    design's masses (``report.json → static_torque.levels[i].rms_floor``, exact) and the RMS of
    the original arm with the level's payload (exact, :func:`linearity.index.balancing.gravity_rms`)."""
    from linearity.index.balancing import gravity_rms
    res, rep = run.result, run.report
    pr = res.problem
    pl = pr.payload
    out = []
    for lv, st in zip(rep["payload"]["levels"], rep["static_torque"]["levels"]):
        extra = lv["mass"] * np.asarray(pl["direction"], float)
        before = gravity_rms(pr.index, np.asarray(res.pi_before, float) + extra)
        floor = np.asarray(st.get("rms_floor") or np.zeros_like(before), float)
        out.append([float(100 * (1 - f / b)) if b > 1e-9 else 0.0 for f, b in zip(floor, before)])
    return out


def _loaded(rows: list[dict]) -> list[int]:
    """Joints (0-based) with gravity torque to remove: RMS before above 1e-6 of the largest."""
    top = max(max(r["rms_before"]) for r in rows)
    return [j for j in range(len(rows[0]["rms_before"])) if max(r["rms_before"][j] for r in rows) > 1e-6 * top]


def level_table(rows: list[dict], simulate_runs: bool = True) -> str:
    """The per-level table: LE before/after/%, each loaded joint's RMS torque before → after
    (N·m) and %, the target joints' verdict, PD PI before/after/%."""
    js = _loaded(rows)
    tj = rows[0]["target_joints"]
    head = ["level (kg)", "LE original", "LE design", "LE −%"] + [f"j{j + 1} RMS N·m (−%)" for j in js] \
        + [f"j{'/j'.join(map(str, tj))} ≥ {TORQUE_TARGET:g} %"]
    if simulate_runs:
        head += ["PD PI original", "PD PI design", "PI −%"]
    tab = []
    for r in rows:
        row = [f"{r['mass']:g}", f"{r['LE_before']:.6g}", f"{r['LE_after']:.6g}", f"{r['LE_reduction_pct']:.2f}"]
        row += [f"{r['rms_before'][j]:.4g} → {r['rms_after'][j]:.4g} ({r['rms_reduction_pct'][j]:.1f})" for j in js]
        row.append("met" if r["target_met"] else "NOT met")
        if simulate_runs:
            row += ["-" if r.get("PI_before") is None else f"{r['PI_before']:.4g}",
                    "-" if r.get("PI_after") is None else f"{r['PI_after']:.4g}",
                    "-" if r.get("PI_reduction_pct") is None else f"{r['PI_reduction_pct']:.1f}"]
        tab.append(row)
    return U.table(head, tab)


def run_catalogue(designs: list[tuple[str, str]], gains: dict, step_deg, t_final: float, out: Path,
                  target_joints: tuple[int, ...] = (2, 3), simulate_runs: bool = True,
                  samples: int = SAMPLES) -> dict:
    """Optimise each catalogue design (label, file) and measure it at every level (:func:`measure`);
    the text has one table per design, with its parts, mass and geometry verdict."""
    from linearity.design import load_design, optimize
    step = np.radians(step_deg)
    summary: dict = {"designs": {}, "samples": samples, "torque_target_pct": TORQUE_TARGET,
                     "target_joints": list(target_joints)}
    lines = ["", f"catalogue designs (built-in catalogue parts behind pulleys, issue 29), from MuJoCo: RMS static "
                 f"torque left per joint (gravity − springs at rest, {samples} scrambled Sobol configurations of "
                 "the region, the same for the original arm and the design; springs as tendons over their "
                 f"pulleys, part bodies as masses); target ≥ {TORQUE_TARGET:g} % on joints "
                 f"{', '.join(map(str, target_joints))}" + (f"; PD PI in MuJoCo (RK4 {Pay.MJ_DT:g} s, {t_final:g} s "
                                                             f"step {list(step_deg)}°)" if simulate_runs else "")]
    for label, file in designs:
        spec = load_design(U.DESIGNS / file)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            run = optimize(spec, out=out / spec.name, plots=False)
            m = measure(run, gains, step, t_final, samples, SEED, target_joints, simulate_runs)
        rep = run.report
        pl = rep["payload"]
        lim = rep.get("limits_check") or {}
        parts = [f"{b['spring']} {b['part']} × {b['count']} (ratio {b['ratio']:g})" for b in rep.get("bom") or []]
        worst = min(lv["reduction_pct"] for lv in pl["levels"])
        d = {"file": file, "report": str(Path(run.files.get("report", out / spec.name / "report.json"))),
             "LE_expected_before": pl["LE_expected_before"], "LE_expected_after": pl["LE_expected_after"],
             "reduction_pct": pl["reduction_pct"], "worst_level_pct": worst, "parts": parts,
             "added_mass": rep["added_mass"], "limits_hold": lim.get("all_hold"), "time_s": run.result.time_s,
             **m}
        summary["designs"][label] = d
        adjusted = any(lv.get("adjusted") for lv in pl["levels"])
        lines += ["", f"'{label}' ({file}): {'mean' if adjusted else 'expected'} LE {pl['LE_expected_before']:.6g} "
                      f"→ {pl['LE_expected_after']:.6g} (−{pl['reduction_pct']:.2f} %), worst level −{worst:.2f} %; "
                      f"parts {', '.join(parts) or 'none'}; added mass {rep['added_mass']:.3g} kg"]
        lines += Pay.geometry_verdict(label, {"limits_check": lim, "payload": pl})
        lines.append(level_table(m["levels"], simulate_runs))
        js = _loaded(m["levels"])
        lines.append("  ideal pulls k·|P − A| (the index's springs, no pulley), RMS −% per level: " + "; ".join(
            f"{r['mass']:g} kg " + "/".join(f"{r['rms_ideal_reduction_pct'][j]:.1f}" for j in js) for r in m["levels"])
            + f" (joints {', '.join(str(j + 1) for j in js)})")
        lines.append("  the most any springs across the same joints could take off (exact: 1 − floor / RMS, the floor "
                     "with the design's masses), % per level: " + "; ".join(
                         f"{r['mass']:g} kg " + "/".join(f"{r['rms_cap_pct'][j]:.1f}" for j in js) for r in m["levels"])
                     + (f" (joints {', '.join(str(j + 1) for j in js)})"))
        out_of_reach = [r["mass"] for r in m["levels"]
                        if any(r["rms_cap_pct"][j - 1] < TORQUE_TARGET for j in target_joints)]
        if out_of_reach:
            lines.append(f"  the target is out of reach for these springs' joints at {len(out_of_reach)} level(s) ("
                         + ", ".join(f"{x:g}" for x in out_of_reach) + " kg): the torque that varies with the "
                         "joints the springs do not span stays (on the UR5 the wrist's, joint 4's, on joints 2 and 3)")
        met = [r for r in m["levels"] if r["target_met"]]
        lines.append(f"  target: RMS torque on joints {', '.join(map(str, target_joints))} ≥ {TORQUE_TARGET:g} % below "
                     f"the original's at every level: {len(met)} of {len(m['levels'])} levels — "
                     + ("met" if len(met) == len(m["levels"]) else "not met"))
    summary["text"] = "\n".join(lines)
    return summary
