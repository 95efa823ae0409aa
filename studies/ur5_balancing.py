"""UR5: gravity balancing by design — counterweights only, springs only (adjacent links),
springs and counterweights, and springs only between non-adjacent links (perfect static
balance, Deepak & Ananthasuresh 2012).  Budget 20 % of the moving mass (3.40 kg, spring
masses included); springs k ≤ 5 kN/m, force ≤ 1 kN over the joint limits, attachment points
within 0.15 m of a joint axis (studies/designs/ur5_balance_*.toml, ur5_springs_nonadjacent.toml).

Then the rated payload, 0–5 kg at the last link (docs/payload.md): a fixed design (one for every
payload, its expected LE minimised) and an adjustable one (the shoulder springs' points re-set per
level), LE per level and its expectation next to the original arm's, and PD PI at 0, 2.5 and 5 kg
in the toolkit's simulator and in MuJoCo from the exported MJCF (studies/designs/ur5_payload_*.toml).

With ``--catalogue`` only the catalogue designs (issue 29: built-in catalogue parts behind pulleys on
the buildable layout, fixed and adjustable; studies/designs/ur5_payload_catalogue_*.toml): per payload
level, LE, the RMS gravity torque left on each joint and PD PI, from MuJoCo with the springs as
tendons over their pulleys (target: joints 2 and 3 ≥ 90 % below the original arm's).

Run: ``python studies/ur5_balancing.py [--out DIR] [--json] [--no-sim] [--no-payload] [--buildable]
[--catalogue [--which fixed|adjustable|layout] [--samples N]]``.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _balancing as Bal  # noqa: E402
import _catalogue as Cat  # noqa: E402
import _design_util as U  # noqa: E402
import _payload as Pay  # noqa: E402

#: designs over the rated payload (docs/payload.md): one for every payload, and re-set per payload
PAYLOAD_DESIGNS = [("fixed", "ur5_payload_fixed.toml"), ("adjustable", "ur5_payload_adjustable.toml")]
#: the same over the rated payload, buildable: brackets ≤ 0.05 m (fa's 0.091 m, el's 0.057 m),
#: springs ≥ 0.05 m long, 5 mm from every link (their own links beyond the brackets included) and
#: from each other (docs/springs.md), |q3| ≤ 2 rad, and the adjustable one with a 1.2 kN force
#: limit; only with --buildable (the layout and its numbers: studies/designs/README.md)
BUILDABLE_DESIGNS = [("buildable fixed", "ur5_payload_buildable_fixed.toml"),
                     ("buildable adjustable", "ur5_payload_buildable_adjustable.toml"),
                     ("adjustable 1.2 kN", "ur5_payload_buildable_adjustable_force.toml")]
#: catalogue designs over the rated payload (issue 29): built-in catalogue parts behind pulleys on the
#: buildable layout, fixed and adjustable (one screw per spring: its anchor re-set per level on a rail);
#: only with --catalogue, which runs them alone (the per-level table from MuJoCo: studies/_catalogue.py)
CATALOGUE_DESIGNS = [("catalogue fixed", "ur5_payload_catalogue_fixed.toml"),
                     ("catalogue adjustable", "ur5_payload_catalogue_adjustable.toml"),
                     ("catalogue layout", "ur5_payload_catalogue_layout.toml")]
#: the joints whose RMS torque the target (≥ 90 % below the original's, issue 29) is on
CATALOGUE_TARGET_JOINTS = (2, 3)
DESIGNS = [("counterweights", "ur5_balance_counterweights.toml"),
           ("springs", "ur5_balance_springs.toml"),
           ("springs + counterweights", "ur5_balance_both.toml"),
           ("springs, non-adjacent", "ur5_springs_nonadjacent.toml")]
#: gains chosen once for UR5 (PD: N·m/rad, N·m·s/rad; computed torque: 1/s², 1/s)
GAINS = {"kp": [200.0, 200.0, 100.0, 20.0, 20.0, 5.0], "kv": [40.0, 40.0, 20.0, 4.0, 4.0, 1.0],
         "ct_kp": [100.0] * 6, "ct_kv": [20.0] * 6}
STEP_DEG = [30.0, -45.0, 60.0, 30.0, 30.0, 30.0]


def elbow_counterweight_needed(arm: float = 0.15) -> float:
    """Mass (kg) that, at ``arm`` m from the elbow axis, would put the centre of mass of
    everything beyond the elbow (links 3–6) on that axis: their first moment about the axis
    (m·c summed in B_3 at q = 0, the component along the axis dropped) divided by ``arm``."""
    import numpy as np

    from linearity._util.pin import pin
    robot = U.quiet_load("ur5")
    m, d = robot.model, robot.model.createData()
    pin.forwardKinematics(m, d, np.zeros(m.nq))
    M3 = d.oMi[3]
    mass, moment = 0.0, np.zeros(3)
    for k in range(3, m.njoints):                    # links 3–6, each CoM into B_3
        Y = m.inertias[k]
        c = M3.rotation.T @ (d.oMi[k].act(Y.lever) - M3.translation)
        mass += Y.mass
        moment += Y.mass * c
    moment[1] = 0.0                                  # the elbow axis is y of B_3
    return float(np.linalg.norm(moment) / arm)


def _target(summary: dict) -> str:
    d = summary["designs"]
    both, nd = d["springs + counterweights"], d["springs, non-adjacent"]
    lines = ["target: UR5 springs + counterweights with LE ≥ 90 % lower and PD PI ≥ 30 % lower"]
    for lab, x in (("springs + counterweights (adjacent springs)", both), ("springs, non-adjacent", nd)):
        ok = x["reduction_pct"] >= 90 and x.get("PD_reduction_pct", 100) >= 30
        lines.append(f"  {lab}: LE −{x['reduction_pct']:.2f} %, PD PI "
                     + (f"−{x['PD_reduction_pct']:.1f} %" if "PD_reduction_pct" in x else "(not simulated)")
                     + (" — met" if ok else " — not met"))
    cw = [b for b in both["bodies"] if b["mass_total"] > 1e-6]
    lines.append("  what limits the adjacent-spring design: a spring across joint 3 gives a torque in q3 alone, "
                 "but the forearm and wrist load G2, G3 through q2 + q3 (share of G3 in q3 alone: "
                 f"{100 * summary['original']['share'][2]:.1f} %); only counterweights can move that load, and "
                 f"the budget leaves {sum(b['mass_total'] for b in cw):.3g} kg of them "
                 f"({', '.join(b['name'] + ' ' + format(b['mass_total'], '.3g') + ' kg' for b in cw)}) at the "
                 f"0.15 m limit — {elbow_counterweight_needed():.3g} kg would be needed at 0.15 m behind the "
                 "elbow to put the forearm-and-wrist centre of mass on the elbow axis. Springs from link 1 "
                 "to link 3 reach the q2 + q3 terms without mass.")
    return "\n".join(lines)


def main() -> int:
    p = argparse.ArgumentParser(prog="studies/ur5_balancing.py", description=__doc__.strip().splitlines()[0])
    p.add_argument("--out", default="out/studies/ur5_balancing")
    p.add_argument("--json", action="store_true")
    p.add_argument("--no-sim", action="store_true", help="skip the PI simulations (fast)")
    p.add_argument("--no-payload", action="store_true", help="skip the designs over the rated payload")
    p.add_argument("--buildable", action="store_true",
                   help="also the buildable designs over the rated payload (geometry limits, own links "
                        "and spring pairs included: studies/designs/README.md)")
    p.add_argument("--catalogue", action="store_true",
                   help="only the catalogue designs (parts behind pulleys, issue 29): per payload level LE, the RMS "
                        "torque left per joint and PD PI from MuJoCo (minutes)")
    p.add_argument("--which", choices=["fixed", "adjustable", "layout"], default=None,
                   help="with --catalogue: only this catalogue design (the adjustable one takes minutes; layout: the buildable layout for fixed pulleys)")
    p.add_argument("--samples", type=int, default=Cat.SAMPLES,
                   help=f"configurations for the RMS torque of --catalogue (default {Cat.SAMPLES})")
    args = p.parse_args()
    if args.samples < 2:
        p.error(f"--samples {args.samples}: give at least 2 configurations")
    if args.catalogue:
        designs = [d for d in CATALOGUE_DESIGNS if args.which is None or d[0] == f"catalogue {args.which}"]
        cat = Cat.run_catalogue(designs, GAINS, STEP_DEG, 3.0, Path(args.out),
                                target_joints=CATALOGUE_TARGET_JOINTS, simulate_runs=not args.no_sim,
                                samples=args.samples)
        U.emit(args, {"catalogue": {k: v for k, v in cat.items() if k != "text"}}, cat["text"].lstrip("\n"))
        return 0
    s = Bal.run_study("ur5_balancing", "UR5 (example-robot-data)", DESIGNS, GAINS, STEP_DEG, 3.0, args,
                      target={"text": _target}, simulate_runs=not args.no_sim)
    text = s["text"] + f"\nfigures: {', '.join(s['figures'])}"
    if not args.no_payload:
        pay = Pay.run_payload(PAYLOAD_DESIGNS, GAINS, STEP_DEG, 3.0, Path(args.out), simulate_runs=not args.no_sim)
        text += "\n" + pay["text"]
        pay["targets"] = Pay.payload_targets(pay, "fixed", "adjustable")
        text += "\n" + pay["targets"]
        s["payload"] = {k: v for k, v in pay.items() if k != "text"}
    if args.buildable:
        bld = Pay.run_payload(BUILDABLE_DESIGNS, GAINS, STEP_DEG, 3.0, Path(args.out), simulate_runs=not args.no_sim)
        bld["targets"] = Pay.payload_targets(bld, "buildable fixed", "buildable adjustable", "adjustable 1.2 kN")
        text += "\n" + bld["text"] + "\n" + bld["targets"]
        s["buildable"] = {k: v for k, v in bld.items() if k != "text"}
    U.emit(args, {k: v for k, v in s.items() if k != "text"}, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
