"""Shared body of the gravity-balancing studies (ur5_balancing.py, panda_balancing.py):
run each design through the library pipeline and print, per design, LE before/after with its
H, C, G parts, the added mass, the springs, the ideal-spring upper bound, the G part and RMS
gravity torque left, and PI under the robot's PD gains and under computed torque with a 20 %
model error."""
from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _design_util as U  # noqa: E402


def parts(index, pi=None, sigma=None) -> dict:
    c = index.contributions(pi) if sigma is None else index.contributions(pi, sigma)
    return {k: float(np.sum(v)) for k, v in c.items()}


def pi_runs(robot, gains: dict, step_deg, t_final: float) -> dict:
    """PI under PD and under computed torque with a 20 % model error (heavier links)."""
    from linearity.simulation.controllers import PD, ComputedTorque
    from linearity.simulation.run import simulate
    step = np.radians(step_deg)
    pd = simulate(robot, PD(gains["kp"], gains["kv"], robot.n), step, t_final=t_final)
    ct = simulate(robot, ComputedTorque(robot, gains["ct_kp"], gains["ct_kv"], model_error=0.2), step,
                  t_final=t_final)
    return {"PD": pd.PI, "CT20": ct.PI, "pd_result": pd, "ct_result": ct}


def run_study(name: str, robot_label: str, designs: list[tuple[str, str]], gains: dict, step_deg,
              t_final: float, args, target: dict | None = None, simulate_runs: bool = True) -> dict:
    from linearity.design import load_design, optimize
    from linearity.index.balancing import gravity_rms, single_joint_share
    from linearity.index.le import LinearityIndex
    out = Path(args.out)
    rows, summary = [], {"robot": robot_label, "gains": gains, "step_deg": list(step_deg), "designs": {}}
    base = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for label, file in designs:
            spec = load_design(U.DESIGNS / file)
            run = optimize(spec, out=out / spec.name, plots=False)
            res = run.result
            ix = res.problem.index
            if base is None:   # the original robot: figures and simulations once
                robot0 = res.problem.robot
                ix0 = LinearityIndex(robot0, **{k: v for k, v in spec.index_options(robot0).items()
                                                 if k != "spring_groups"})
                moving = float(robot0.pi.reshape(-1, 10)[:, 9].sum())
                base = {"LE": ix0.value(), "parts": parts(ix0), "rms": gravity_rms(ix0).tolist(),
                        "share": single_joint_share(ix0).tolist(), "moving_mass": moving,
                        "G_var": ix0.contributions()["G"].tolist()}
                if simulate_runs:
                    sim = pi_runs(robot0, gains, step_deg, t_final)
                    base.update(PD=sim["PD"], CT20=sim["CT20"])
                    base["_sims"] = sim
                summary["original"] = {k: v for k, v in base.items() if not k.startswith("_")}
            after = run.robot_after
            ixa = LinearityIndex(after, **{k: v for k, v in spec.index_options(robot0).items()
                                            if k != "spring_groups"})
            d = {"file": file, "LE_before": res.le_before, "LE_after": res.le_after,
                 "LE_after_reloaded": ixa.value(), "reduction_pct": res.reduction_pct,
                 "parts_after": parts(ixa), "added_mass": run.report["added_mass"],
                 "added_mass_pct_of_moving": 100 * run.report["added_mass"] / base["moving_mass"],
                 "springs": run.report["springs"], "bodies": run.report["bodies"],
                 "rms_after": gravity_rms(ixa).tolist(), "global_optimum": run.report["global_optimum"],
                 "ipopt_time_s": res.time_s, "starts": len(res.starts), "files": run.files}
            if simulate_runs:
                sim = pi_runs(after, gains, step_deg, t_final)
                d.update(PD=sim["PD"], CT20=sim["CT20"], PD_reduction_pct=100 * (1 - sim["PD"] / base["PD"]),
                         _sims=sim)
            summary["designs"][label] = {k: v for k, v in d.items() if not k.startswith("_")}
            rows.append((label, d))
    # ---------------------------------------------------------------- text
    b = base
    lines = [f"{robot_label}: gravity balancing by design (region = joint limits)",
             f"original: LE = {b['LE']:.6g} (H {b['parts']['H']:.4g}, C {b['parts']['C']:.4g}, "
             f"G {b['parts']['G']:.4g}); moving mass {b['moving_mass']:.4g} kg, budget 20 % = "
             f"{0.2 * b['moving_mass']:.3g} kg",
             "RMS gravity torque per joint (N·m): " + ", ".join(f"{v:.3g}" for v in b["rms"]),
             "ideal-spring upper bound: share of Var(G_i) that depends on q_i alone (what springs across "
             "joint i could remove): " + ", ".join(f"G{i + 1} {100 * s:.1f} %" for i, s in enumerate(b["share"])
                                                      if b["G_var"][i] > 1e-9),
             f"  → at most {100 * sum(s * v for s, v in zip(b['share'], b['G_var'])) / b['LE']:.1f} % of LE "
             "removable by adjacent springs alone"]
    if simulate_runs:
        lines.append(f"PI original: PD {b['PD']:.4g}, computed torque (20 % model error) {b['CT20']:.4g}; "
                     f"PD gains Kp = {gains['kp']} N·m/rad, Kv = {gains['kv']} N·m·s/rad; CT gains Kp = "
                     f"{gains['ct_kp']} 1/s², Kv = {gains['ct_kv']} 1/s; step {list(step_deg)}° from home, "
                     f"{t_final:g} s")
    head = ["design", "LE after", "reduction %", "H", "C", "G", "added kg", "RMS G left (N·m)", "global"]
    if simulate_runs:
        head += ["PI PD", "PD −%", "PI CT20"]
    tab = []
    for label, d in rows:
        pa = d["parts_after"]
        r = [label, d["LE_after"], d["reduction_pct"], pa["H"], pa["C"], pa["G"], d["added_mass"],
             " ".join(f"{v:.3g}" for v in d["rms_after"]), "yes" if d["global_optimum"] else "multistart"]
        if simulate_runs:
            r += [d["PD"], d["PD_reduction_pct"], d["CT20"]]
        tab.append(r)
    lines += ["", U.table(head, tab)]
    for label, d in rows:
        if d["springs"]:
            lines += ["", f"springs of '{label}' (points in the frames of their links, m):",
                      U.table(["spring", "from", "to", "k (N/m)", "point on from", "point on to", "l max (m)",
                               "force max (N)", "active"],
                              [[s["name"], s["from"], s["to"], s["stiffness"],
                                " ".join(f"{v:.4g}" for v in s["point_from"]),
                                " ".join(f"{v:.4g}" for v in s["point_to"]), s["max_length"], s["max_force"],
                                "; ".join(s["active"]) or "-"] for s in d["springs"]])]
        used = [bd for bd in d["bodies"] if bd["mass_total"] > 1e-6]
        if used:
            lines += [f"counterweights of '{label}': " + "; ".join(
                f"{bd['name']} on link {bd['link']}: {bd['mass_total']:.3g} kg at "
                f"({', '.join(f'{v:.3g}' for v in bd['position'])}) m" for bd in used)]
    if target:
        lines += ["", target["text"](summary)]
    summary["text"] = "\n".join(lines)
    figs = []
    if simulate_runs:
        figs.append(_step_plot(b, rows, out / f"{name}_pd_steps.png", robot_label))
    figs.append(_contrib_plot(b, rows, out / f"{name}_le_parts.png", robot_label))
    summary["figures"] = figs
    return summary


def _step_plot(base, rows, path, label):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    sims = [("original", base["_sims"]["pd_result"])] + [(lab, d["_sims"]["pd_result"]) for lab, d in rows]
    fig, ax = plt.subplots(figsize=(7, 3.8))
    for lab, s in sims:
        ax.plot(s.t, np.degrees(np.linalg.norm(s.e, axis=1)), label=f"{lab} (PI {s.PI:.3g})")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("|e| (deg)")
    ax.set_title(f"{label}: PD step response, same gains")
    ax.legend(fontsize=8)
    return U.savefig(fig, path)


def _contrib_plot(base, rows, path, label):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = ["original"] + [lab for lab, _ in rows]
    vals = [base["parts"]] + [d["parts_after"] for _, d in rows]
    fig, ax = plt.subplots(figsize=(7, 3.8))
    x = np.arange(len(names))
    bottom = np.zeros(len(names))
    for k in ("H", "C", "G"):
        v = np.array([p[k] for p in vals])
        ax.bar(x, v, bottom=bottom, label=k)
        bottom += v
    ax.set_xticks(x, names, rotation=15, fontsize=8)
    ax.set_ylabel("LE contribution")
    ax.set_title(f"{label}: LE by matrix, before and after")
    ax.legend()
    return U.savefig(fig, path)
