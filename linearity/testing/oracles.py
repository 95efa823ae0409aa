"""Independent oracles for the tests: Monte-Carlo estimates straight from Pinocchio.

They use Pinocchio's CRBA, RNEA and generalized gravity (and
:func:`linearity.model.springs.spring_force`), never this package's coefficients or Gram
sweeps, so they check the exact indices independently.  They converge as 1/√n and are never
used for a result.
"""
from __future__ import annotations

import math

import numpy as np

from .._util.pin import pin, symmetric
from ..dynamics import pairs
from ..dynamics.rnea import rnea_c
from ..index.le import Weights, check_region
from ..index.torque import envelope
from ..model.robot import Robot
from ..model.springs import spring_force


def _start(robot: Robot, region, pi, seed: int, n_samples: int) -> tuple:
    """The robot at ``pi``, its Pinocchio model and data, N, the C columns, the generator and
    ``n_samples`` configurations uniform on the region."""
    reg = check_region(robot, region)
    rob = robot if pi is None else robot.with_pi(pi)
    n = robot.n
    rng = np.random.default_rng(seed)
    Q = rng.uniform(reg[:, 0], reg[:, 1], size=(n_samples, n))
    return rob, rob.model, rob.model.createData(), n, pairs(n), rng, Q


def le_monte_carlo(robot: Robot, n_samples: int, region=None, weights=None, h_target: str = "constant",
                   c_target: str = "zero", g_target: str = "constant", pi=None, seed: int = 0):
    """Monte-Carlo estimate of LE (and its standard error) straight from Pinocchio's CRBA,
    RNEA and generalized gravity, with no use of this package's coefficients.

    For checking only: it converges as 1/√n and is never used for a result."""
    w = Weights.from_any(weights, robot.n)
    rob, m, d, n, pr, rng, Q = _start(robot, region, pi, seed, n_samples)
    Hs = np.empty((n_samples, n, n))
    Cs = np.empty((n_samples, n, len(pr)))
    Gs = np.empty((n_samples, n))
    for s, q in enumerate(Q):
        Hs[s] = symmetric(pin.crba(m, d, q))
        g = pin.computeGeneralizedGravity(m, d, q)
        Gs[s] = g
        Cs[s] = rnea_c(m, d, q, g)
    # per-sample integrand f(q) = Σ w (entry − target)²; targets that are means use sample means
    def dev(x, centred):
        return x - x.mean(axis=0) if centred else x
    hc = np.where(np.eye(n, dtype=bool) | (h_target == "constant"), 1, 0).astype(bool)
    Hd = np.where(hc[None], dev(Hs, True), Hs)
    f = (w.H[None] * Hd ** 2).sum(axis=(1, 2))
    f += (w.C[None] * dev(Cs, c_target == "constant") ** 2).sum(axis=(1, 2))
    f += (w.G[None] * dev(Gs, g_target == "constant") ** 2).sum(axis=1)
    return float(f.mean()), float(f.std(ddof=1) / math.sqrt(n_samples))


def torque_monte_carlo(robot: Robot, n_samples: int, vmax=None, amax=None, region=None,
                       h_target: str = "constant", c_target: str = "zero", g_target: str = "constant", pi=None,
                       seed: int = 0) -> tuple[float, float, np.ndarray]:
    """Monte-Carlo estimate of LE_τ straight from Pinocchio (RNEA for τ, CRBA, generalized
    gravity and unit-velocity RNEA for the targets' sample means; springs through
    :func:`linearity.model.springs.spring_force`), with no use of this package's coefficients.

    Returns ``(estimate, standard error, per-joint E[e_r²] estimates)``.  For checking only:
    it converges as 1/√n and is never used for a result."""
    v, a = envelope(robot, vmax, amax)
    rob, m, d, n, pr, rng, Q = _start(robot, region, pi, seed, n_samples)
    V = rng.uniform(-v, v, size=(n_samples, n))
    A = rng.uniform(-a, a, size=(n_samples, n))
    W = np.stack([V[:, i] * V[:, j] for i, j in pr], axis=1)
    springs = getattr(rob, "springs", None)
    tau = np.empty((n_samples, n))
    Hs = np.empty((n_samples, n, n))
    Gs = np.empty((n_samples, n))
    Cs = np.empty((n_samples, n, len(pr))) if c_target == "constant" else None
    for s in range(n_samples):
        q = Q[s]
        sp = spring_force(rob, springs, q) if springs else 0.0
        tau[s] = pin.rnea(m, d, q, V[s], A[s]) + sp
        Hs[s] = symmetric(pin.crba(m, d, q))
        g = pin.computeGeneralizedGravity(m, d, q)
        Gs[s] = g + sp
        if Cs is not None:
            Cs[s] = rnea_c(m, d, q, g)
    Hbar = Hs.mean(axis=0)
    if h_target == "diagonal":
        Hbar = np.diag(np.diag(Hbar))
    lin = A @ Hbar.T
    if Cs is not None:
        lin += W @ Cs.mean(axis=0).T
    if g_target == "constant":
        lin += Gs.mean(axis=0)
    e2 = (tau - lin) ** 2
    f = e2.sum(axis=1)
    return float(f.mean()), float(f.std(ddof=1) / math.sqrt(n_samples)), e2.mean(axis=0)
