"""Static torque of a design over its region: what the motors must hold, beside LE.

``τ_s(q) = G_gravity(q) + G_springs(q)`` (N·m; N for a prismatic joint), the torque that holds
the arm still at ``q``, before (the original arm, its own springs) and after (the design: π
after, its own and the designed springs), at every payload level (the payload's mass at its
point on the payload link, :mod:`linearity.design.robust`).  Per joint the RMS over the region
and the peak ``max |τ_s,i|`` with a configuration where it occurs.

Numerical: :data:`TORQUE_POINTS` seeded uniform random configurations over the region plus its
corners (the same set for before and after, every level).  ``G`` is linear in the parameters:
``G_gravity = Y(q) π`` (Pinocchio's joint-torque regressor at q̇ = q̈ = 0, report order) and
``G_spring = S(q) σ`` per designed spring (:func:`linearity.model.springs.spring_features`), so
the sample is evaluated once and every level is a matrix product.  Tested against RNEA and
the springs' own forces at 20,000 random configurations (Monte Carlo).
"""
from __future__ import annotations

import numpy as np

from .realised import realise_springs

#: random configurations of the static-torque figures (plus the region's corners)
TORQUE_POINTS = 4096
#: the reach floor (:func:`linearity.index.balancing.reach_floor`) is reported for springs over
#: at most this many joints (or all of them): it costs 5^joints conditional means per level
FLOOR_MAX_JOINTS = 5


def torque_configurations(region: np.ndarray, count: int = TORQUE_POINTS) -> np.ndarray:
    """``count`` seeded uniform random configurations in the box ``region`` ((N, 2)) and its
    ``2^N`` corners (N ≤ 10); NumPy only (no SciPy import on this path)."""
    region = np.asarray(region, float)
    n = len(region)
    Q = np.random.default_rng(20261224).uniform(region[:, 0], region[:, 1], (count, n))
    if n <= 10:
        Q = np.vstack([Q, [[region[k, (c >> k) & 1] for k in range(n)] for c in range(2 ** n)]])
    return Q


def _regressor(robot, Q: np.ndarray) -> np.ndarray:
    """``Y`` (S, N, 10N) with ``G_gravity(q_s) = Y[s] π`` (report order, N·m)."""
    import pinocchio as pin

    from ..model import params as P
    model, n = robot.model, robot.n
    data = model.createData()
    perm = P.permutation_pinocchio_from_report(n)
    zero = np.zeros(model.nv)
    Y = np.empty((len(Q), n, P.N_PARAMS * n))
    for s, q in enumerate(Q):
        Y[s][:, perm] = pin.computeJointTorqueRegressor(model, data, q, zero, zero)
    return Y


def _own_springs(robot, Q: np.ndarray) -> np.ndarray:
    """The robot's own springs' generalized force at each row of ``Q`` ((S, N), N·m)."""
    from ..model.springs import spring_force
    if not robot.springs:
        return np.zeros((len(Q), robot.n))
    return np.array([spring_force(robot, robot.springs, q) for q in Q])


def _stats(tau: np.ndarray, Q: np.ndarray) -> dict:
    """RMS and peak ``|τ|`` per joint over the rows (N·m) and where each peak occurs."""
    k = np.argmax(np.abs(tau), axis=0)
    return {"rms": np.sqrt(np.mean(tau ** 2, axis=0)).tolist(),
            "peak": np.abs(tau[k, np.arange(tau.shape[1])]).tolist(),
            "q_peak": [Q[i].tolist() for i in k]}


def _pulley_gap(res, level: int, Q: np.ndarray, region: np.ndarray) -> np.ndarray:
    """At each row of ``Q`` ((S, N), N·m): the generalized force of the parts behind pulleys
    with their pulley's tangent law (:func:`linearity.model.pulley.pulley_force`, the wrap
    allowance centring its length error over ``Q``) less their ideal ``k_eff |P − A|`` force."""
    from ..model.pulley import pulley_force_gaps, wrap_allowance
    robot = res.robot_after
    springs = realise_springs(res, level)
    out = np.zeros((len(Q), robot.n))
    for ch in res.parts:
        s = springs[ch.index]
        out += pulley_force_gaps(robot, s, Q, wrap_allowance(robot, s, region, Q=Q))
    return out


def static_torques(res) -> dict:
    """``report["static_torque"]``: per payload level (one level, mass None, without a payload)
    the RMS and peak static torque per joint before and after (N·m), and the change of the
    RMS over all joints (%)."""
    from ..index.balancing import reach_floor, spanned_joints
    from ..model.springs import feature_vector, spring_features_many
    pr = res.problem
    robot = pr.robot
    region = np.asarray(pr.index.region, float)
    Q = torque_configurations(region)
    after_robot = res.robot_after
    Yb = _regressor(robot, Q)
    Ya = Yb if not pr.lengths else _regressor(after_robot, Q)
    own = _own_springs(robot, Q)
    S = spring_features_many(after_robot, [(rec["from"], rec["to"]) for rec in pr.springs], Q)
    pl = pr.payload
    masses = list(pl["levels"]) if pl else [None]
    levels = []
    pulley_gap: dict[int, np.ndarray] = {}
    used = [s for s, d in zip(res.spring_objects(0), res.springs()) if d["used"]]
    span = spanned_joints(robot, used) if used and not pr.lengths else None
    if span is not None and len(span) > FLOOR_MAX_JOINTS and len(span) < robot.n:
        span = None                      # 5^|S| conditional means per level: left out beyond 5 joints
    for lev, m in enumerate(masses):
        extra = (m * np.asarray(pl["direction"], float)) if m is not None else 0.0
        tb = Yb @ (res.pi_before + extra) + own
        ta = Ya @ (res.pi_after + extra) + own
        objs = res.spring_objects(lev if pr.adjusted else 0)
        for Sk, s in zip(S, objs):
            ta = ta + Sk @ feature_vector(s)
        b, a = _stats(tb, Q), _stats(ta, Q)
        tot_b, tot_a = float(np.sqrt(np.mean(tb ** 2))), float(np.sqrt(np.mean(ta ** 2)))
        levels.append({"mass": m, "rms_before": b["rms"], "rms_after": a["rms"], "peak_before": b["peak"],
                       "peak_after": a["peak"], "q_peak_before": b["q_peak"], "q_peak_after": a["q_peak"],
                       "rms_all_before": tot_b, "rms_all_after": tot_a,
                       "rms_change_pct": 100.0 * (tot_a / tot_b - 1.0) if tot_b > 0 else 0.0})
        if span is not None:
            levels[-1]["rms_floor"] = reach_floor(pr.index, span, res.pi_after + extra).tolist()
        if getattr(res, "parts", None):
            key = lev if pr.adjusted else 0
            if key not in pulley_gap:
                pulley_gap[key] = _pulley_gap(res, key, Q, region)
            tp = ta + pulley_gap[key]
            levels[-1]["rms_after_pulley_law"] = _stats(tp, Q)["rms"]
            levels[-1]["rms_all_after_pulley_law"] = float(np.sqrt(np.mean(tp ** 2)))
    floor = {} if span is None else {
        "floor_joints": [j + 1 for j in span],
        "floor_note": "rms_floor: the smallest RMS any springs across only the joints the designed springs span "
                      "(floor_joints, 1-based) could leave, with the design's masses; exact "
                      "(linearity.index.balancing.reach_floor)"}
    return {"levels": levels, "configurations": len(Q), **floor,
            "method": (f"gravity + springs at q̇ = q̈ = 0 over {TORQUE_POINTS} seeded random configurations and the "
                       "region's corners: RMS per joint and the largest |τ| (N·m; N for prismatic joints); "
                       "rms_after_pulley_law: the parts behind pulleys with their pulley's tangent law")}
