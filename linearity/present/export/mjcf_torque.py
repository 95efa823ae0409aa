"""The static torque a robot leaves on its joints, from MuJoCo: the exported MJCF
(:mod:`linearity.present.export.mjcf`, springs as spatial tendons, pulley mounts wrapping a
cylinder) at sampled configurations of a region, with zero velocity.

At ``q̇ = 0`` MuJoCo's ``qfrc_bias`` is the gravity torque and ``qfrc_passive`` the tendons'
spring force (joint damping is zero at rest), so the torque the joints must hold is
``qfrc_bias − qfrc_passive``: the toolkit's ``G(q)`` = Pinocchio's generalized gravity +
:func:`linearity.model.springs.spring_force` (``∂U_sp/∂q``; the springs' own generalized force
is its negative), except where MuJoCo models a part differently (a pulley mount's cable leaves
the pulley tangentially, a stretched part's pull is ``count·k (l − λ)``, a slack cable pulls
nothing).  The RMS over the samples, per joint, is the "gravity torque left" of the balancing
studies (issue 29: ≥ 90 % below the original arm's on UR5's joints 2 and 3).

Samples are scrambled Sobol points over the region (``scipy.stats.qmc``, seeded), the same for
every robot given the same region, count and seed, so that a design and its original arm are
compared configuration for configuration.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..._util.errors import UserError

#: default sample count: 2¹¹ scrambled Sobol points (a power of 2 keeps their balance)
SAMPLES = 2048


def sobol_configurations(region, samples: int = SAMPLES, seed: int = 0) -> np.ndarray:
    """``(samples, N)`` scrambled Sobol points over ``region`` (an (N, 2) array of ``[lo, hi]``)."""
    from scipy.stats import qmc

    reg = np.asarray(region, dtype=float)
    if reg.ndim != 2 or reg.shape[1] != 2 or not np.all(reg[:, 1] >= reg[:, 0]):
        raise UserError(f"region: expected N intervals [lo, hi] with lo ≤ hi, got {reg.tolist()!r}")
    if int(samples) < 2:
        raise UserError(f"samples: at least 2 configurations, got {samples}")
    sob = qmc.Sobol(d=reg.shape[0], scramble=True, seed=seed)
    m = int(np.ceil(np.log2(int(samples))))
    u = sob.random_base2(m)[: int(samples)]
    return reg[:, 0] + u * (reg[:, 1] - reg[:, 0])


def mujoco_static_torques(robot, q, text: str | None = None) -> np.ndarray:
    """``(len(q), N)``: ``qfrc_bias − qfrc_passive`` at each configuration with ``q̇ = 0``, in
    the toolkit's joint order, from ``robot``'s MJCF (``text``; exported without meshes when not
    given)."""
    from .mjcf import joint_order, load_mjcf, mjcf_text, require_mujoco

    mujoco = require_mujoco()
    m, d = load_mjcf(text if text is not None else mjcf_text(robot))
    if m.nv != robot.n:
        raise UserError(f"the MJCF has {m.nv} degrees of freedom, {robot.name} has {robot.n}")
    perm = joint_order(robot, m)
    Q = np.atleast_2d(np.asarray(q, dtype=float))
    out = np.empty((Q.shape[0], robot.n))
    for i, qi in enumerate(Q):
        d.qpos[:] = qi[perm]
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        out[i, perm] = np.asarray(d.qfrc_bias) - np.asarray(d.qfrc_passive)
    return out


def _rms(tau: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(tau ** 2, axis=0))


def mujoco_torque_rms(robots: Sequence, region, samples: int = SAMPLES, seed: int = 0) -> dict:
    """Per robot (e.g. one per payload level), per joint, the RMS static torque from MuJoCo over
    the same scrambled Sobol configurations of ``region``.

    Returns ``{"rms": (len(robots), N) list (N·m or N), "peak": the same for max |τ|,
    "samples", "seed", "method"}``."""
    q = sobol_configurations(region, samples, seed)
    rms, peak = [], []
    for r in robots:
        tau = mujoco_static_torques(r, q)
        rms.append(_rms(tau).tolist())
        peak.append(np.abs(tau).max(axis=0).tolist())
    return {"rms": rms, "peak": peak, "samples": int(q.shape[0]), "seed": int(seed),
            "method": "MuJoCo qfrc_bias − qfrc_passive at zero velocity (gravity and the tendons' spring "
                      f"forces) over {q.shape[0]} scrambled Sobol configurations of the region (seed {seed})"}


def reduction_pct(before, after) -> list[float]:
    """Per joint ``100 (1 − after / before)`` (0 where ``before`` is 0: nothing to remove)."""
    b, a = np.asarray(before, float), np.asarray(after, float)
    safe = np.where(b > 1e-12 * max(1.0, float(b.max(initial=0.0))), b, np.inf)
    return [float(x) for x in np.where(np.isfinite(safe), 100.0 * (1.0 - a / safe), 0.0)]
