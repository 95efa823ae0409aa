"""UR5 kinematic design: the upper-arm and forearm lengths as design variables, with
counterweights and with springs (``[[lengths]]``, docs/method.md §5.8), against the
fixed-length designs of ``studies/ur5_balancing.py``.

The elbow's origin moves along z of ``B_2`` and the wrist-1 origin along z of ``B_3``, each by
±0.08 m; both links are tubes (``link_model = "rod"``: 2.6 and 1.5 kg/m added when longer,
removed when shorter); the sum of the two origins' norms (0.834 m published) stays within
±0.015 m.  Counterweights and springs have the budgets and limits of the balancing study
(``studies/designs/ur5_lengths_*.toml`` against ``ur5_balance_*.toml``).  For each design:
LE, the RMS gravity torque per joint over the joint limits (:func:`linearity.index.balancing.gravity_rms`,
springs included) and the mass change; the last line says whether changing the lengths pays
for itself (LE and the RMS torque of joints 2 and 3, the ones that carry the arm), also with
the total length held at the published one (lengths redistributed, same reach).

Run: ``python studies/ur5_kinematic_design.py [--json]``.
"""
from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _design_util as U  # noqa: E402

DESIGNS = Path(__file__).resolve().parent / "designs"
PAIRS = [("counterweights", "ur5_balance_counterweights.toml", "ur5_lengths_counterweights.toml"),
         ("springs", "ur5_balance_springs.toml", "ur5_lengths_springs.toml")]


def _evaluate(file: str, same_reach: bool = False) -> dict:
    """Solve one design file; LE, RMS gravity torque (N·m) of the designed robot, lengths.
    ``same_reach``: the total length held at the published one (a redistribution only)."""
    from linearity.index.balancing import gravity_rms
    from linearity.design import load_design, optimize
    from linearity.design.lengths import resolve_lengths
    from linearity.index.le import LinearityIndex
    spec = load_design(DESIGNS / file)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if same_reach:
            published = sum(float(np.linalg.norm(r.origin)) for r in resolve_lengths(spec, U.quiet_load(spec.model)))
            spec.total_length = (published, published)
        run = optimize(spec)
        after = run.robot_after
        ix = LinearityIndex(after, region=spec.region, weights=spec.weights)
    rep = run.report
    return {"file": file, "LE_before": run.le_before, "LE_after": run.le_after, "LE_check": ix.value(),
            "reduction_pct": run.reduction_pct, "rms_after": gravity_rms(ix).tolist(),
            "moving_mass": float(after.pi.reshape(-1, 10)[:, 9].sum()), "added_mass": rep["added_mass"],
            "lengths": rep.get("lengths", []), "total_length": rep.get("total_length"),
            "spread": run.spread, "time_s": run.time_s, "active": rep["active_constraints"]}


def _verdict(name: str, fixed: dict, moved: dict) -> str:
    le_gain = 100 * (1 - moved["LE_after"] / fixed["LE_after"])
    rms_f, rms_m = np.array(fixed["rms_after"][1:3]), np.array(moved["rms_after"][1:3])
    rms_gain = 100 * (1 - np.linalg.norm(rms_m) / np.linalg.norm(rms_f))
    dm = moved["moving_mass"] - fixed["moving_mass"]
    pays = le_gain > 0 and rms_gain > 0
    tl = moved["total_length"]
    return (f"  {name}: lengths change LE by {-le_gain:+.1f} % and the RMS gravity torque of joints 2-3 by "
            f"{-rms_gain:+.1f} % against the fixed-length design, moving mass {dm:+.3f} kg, total length "
            f"{tl['before']:.4f} -> {tl['after']:.4f} m (reach {100 * (tl['after'] / tl['before'] - 1):+.1f} %): "
            + ("pays for itself" if pays else "does not pay for itself" if le_gain <= 0 and rms_gain <= 0
               else "mixed (" + ("LE better" if le_gain > 0 else "LE worse") + ", "
               + ("torque better" if rms_gain > 0 else "torque worse") + ")"))


def main() -> int:
    p = argparse.ArgumentParser(prog="studies/ur5_kinematic_design.py", description=__doc__.strip().splitlines()[0])
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    from linearity.index.balancing import gravity_rms
    from linearity.index.le import LinearityIndex
    robot = U.quiet_load("ur5")
    ix0 = LinearityIndex(robot)
    summary: dict = {"original": {"LE": ix0.value(), "rms": gravity_rms(ix0).tolist(),
                                  "moving_mass": float(robot.pi.reshape(-1, 10)[:, 9].sum())}, "designs": {}}
    rows, verdicts, length_rows = [], [], []
    rows.append(["published UR5", "-", summary["original"]["LE"], "-",
                 " ".join(f"{v:.3g}" for v in summary["original"]["rms"]), summary["original"]["moving_mass"], "-"])
    for name, fixed_file, moved_file in PAIRS:
        fixed, moved = _evaluate(fixed_file), _evaluate(moved_file)
        same = _evaluate(moved_file, same_reach=True)
        summary["designs"][name] = {"fixed_lengths": fixed, "lengths": moved, "lengths_same_reach": same}
        for lab, d in (("fixed lengths", fixed), ("lengths free", moved), ("lengths, same reach", same)):
            rows.append([f"{name}, {lab}", d["file"], d["LE_after"], f"{d['reduction_pct']:.2f}",
                         " ".join(f"{v:.3g}" for v in d["rms_after"]), d["moving_mass"], f"{d['time_s']:.2f}"])
        for r in moved["lengths"]:
            length_rows.append([name, r["name"], r["offset"], " ".join(f"{v:.5g}" for v in r["origin_after"]),
                                r["length_after"], r["mass_change"]])
        length_rows.append([name, "total", "-", "-", moved["total_length"]["after"], "-"])
        verdicts.append(_verdict(name, fixed, moved))
        verdicts.append(_verdict(name + " (same reach)", fixed, same))
    text = "\n".join([
        "UR5: upper arm and forearm lengths ±0.08 m (tube links), total length 0.834 ± 0.015 m",
        U.table(["design", "file", "LE", "reduction %", "RMS gravity torque per joint (N·m)", "moving mass (kg)",
                 "IPOPT (s)"], rows),
        "", "lengths (origins in the parent link's frame, m; mass change of the tube, kg):",
        U.table(["design", "length", "offset (m)", "origin after", "|origin| (m)", "mass change (kg)"], length_rows),
        "", "does the length change pay for itself?", *verdicts])
    summary["verdicts"] = verdicts
    U.emit(args, summary, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
