"""Panda: gravity balancing by design — counterweights only, springs only (adjacent links),
springs and counterweights, and springs only between non-adjacent links (perfect static
balance, Deepak & Ananthasuresh 2012).  Budget 20 % of the moving mass (3.36 kg, spring
masses included); springs k ≤ 5 kN/m, force ≤ 1 kN over the joint limits, attachment points
within 0.15 m of a joint axis (studies/designs/panda_balance_*.toml, panda_springs_nonadjacent.toml).

Then the rated payload, 0–3 kg at the last link (docs/payload.md), fixed and adjustable designs
(studies/designs/panda_payload_*.toml), as in ur5_balancing.py; several minutes (non-convex, boxes).

With ``--buildable`` also buildable designs over the same payload, fixed and adjustable: brackets,
minimum lengths and clearances from the links (studies/designs/panda_payload_buildable_*.toml).
Re-designed for the corrected geometry (issue 28): fixed points beside the links (convex, seconds),
the elbow at q4 ≥ −2.4 rad; both hold every limit (studies/designs/README.md).

With ``--catalogue`` only the catalogue design (issue 29: built-in catalogue parts behind pulleys on the
buildable fixed layout; studies/designs/panda_payload_catalogue_fixed.toml): per payload level, LE, the
RMS gravity torque left on each joint and PD PI from MuJoCo, as in ur5_balancing.py (the torque target
on joints 2 and 4, the joints the springs act across).

Run: ``python studies/panda_balancing.py [--out DIR] [--json] [--no-sim] [--no-payload] [--buildable]
[--catalogue [--which fixed|layout] [--samples N]]``.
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
PAYLOAD_DESIGNS = [("fixed", "panda_payload_fixed.toml"), ("adjustable", "panda_payload_adjustable.toml")]
#: the same over the rated payload, buildable: brackets ≤ 0.05 m, springs ≥ 0.05 m long, 5 mm from
#: the links (docs/springs.md); fixed points (convex), seconds each; only with --buildable.  The
#: geometry verdict is printed (both hold every limit: studies/designs/README.md)
BUILDABLE_DESIGNS = [("buildable fixed", "panda_payload_buildable_fixed.toml"),
                     ("buildable adjustable", "panda_payload_buildable_adjustable.toml")]
#: catalogue design over the rated payload (issue 29): built-in catalogue parts behind pulleys on the
#: buildable fixed layout; only with --catalogue, which runs it alone (studies/_catalogue.py)
CATALOGUE_DESIGNS = [("catalogue fixed", "panda_payload_catalogue_fixed.toml"),
                     ("catalogue layout", "panda_payload_catalogue_layout.toml")]
#: the joints the springs act across (sh across joint 2, el across joint 4): the torque target's joints
CATALOGUE_TARGET_JOINTS = (2, 4)
DESIGNS = [("counterweights", "panda_balance_counterweights.toml"),
           ("springs", "panda_balance_springs.toml"),
           ("springs + counterweights", "panda_balance_both.toml"),
           ("springs, non-adjacent", "panda_springs_nonadjacent.toml")]
#: gains chosen once for Panda (PD: N·m/rad, N·m·s/rad; computed torque: 1/s², 1/s)
GAINS = {"kp": [200.0, 200.0, 100.0, 100.0, 20.0, 20.0, 5.0], "kv": [40.0, 40.0, 20.0, 20.0, 4.0, 4.0, 1.0],
         "ct_kp": [100.0] * 7, "ct_kv": [20.0] * 7}
#: from home (q = 0; joints 4 and 6 start inside their limits: q4 = −0.07 is the upper limit, so the
#: step on joint 4 is negative and joint 6 positive)
STEP_DEG = [30.0, 30.0, 30.0, -60.0, 30.0, 60.0, 30.0]


def _target(summary: dict) -> str:
    d = summary["designs"]
    lines = ["Panda: LE and PD PI reductions (the issue's 90 % / 30 % targets are set for UR5)"]
    for lab, x in d.items():
        lines.append(f"  {lab}: LE −{x['reduction_pct']:.2f} %, PD PI "
                     + (f"−{x['PD_reduction_pct']:.1f} %" if "PD_reduction_pct" in x else "(not simulated)"))
    return "\n".join(lines)


def main() -> int:
    p = argparse.ArgumentParser(prog="studies/panda_balancing.py", description=__doc__.strip().splitlines()[0])
    p.add_argument("--out", default="out/studies/panda_balancing")
    p.add_argument("--json", action="store_true")
    p.add_argument("--no-sim", action="store_true", help="skip the PI simulations (fast)")
    p.add_argument("--no-payload", action="store_true", help="skip the designs over the rated payload")
    p.add_argument("--buildable", action="store_true",
                   help="also the designs with geometry limits over the rated payload (seconds each; "
                        "both hold every limit: studies/designs/README.md)")
    p.add_argument("--catalogue", action="store_true",
                   help="only the catalogue designs (parts behind pulleys, issue 29): per payload level LE, the RMS "
                        "torque left per joint and PD PI from MuJoCo (minutes)")
    p.add_argument("--which", choices=["fixed", "layout"], default=None,
                   help="with --catalogue: only this catalogue design (layout: the buildable layout for fixed pulleys)")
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
    s = Bal.run_study("panda_balancing", "Panda (example-robot-data, fingers locked)", DESIGNS, GAINS, STEP_DEG, 3.0,
                      args, target={"text": _target}, simulate_runs=not args.no_sim)
    text = s["text"] + f"\nfigures: {', '.join(s['figures'])}"
    if not args.no_payload:
        pay = Pay.run_payload(PAYLOAD_DESIGNS, GAINS, STEP_DEG, 3.0, Path(args.out), simulate_runs=not args.no_sim)
        text += "\n" + pay["text"]
        s["payload"] = {k: v for k, v in pay.items() if k != "text"}
    if args.buildable:
        bld = Pay.run_payload(BUILDABLE_DESIGNS, GAINS, STEP_DEG, 3.0, Path(args.out), simulate_runs=not args.no_sim)
        bld["targets"] = ("(the issue's targets are set for UR5; Panda's buildable designs measured against them)\n"
                          + Pay.payload_targets(bld, "buildable fixed", "buildable adjustable"))
        text += "\n" + bld["text"] + "\n" + bld["targets"]
        s["buildable"] = {k: v for k, v in bld.items() if k != "text"}
    U.emit(args, {k: v for k, v in s.items() if k != "text"}, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
