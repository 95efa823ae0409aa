"""TEST ORACLE ONLY: the former dense Linearity-Index integration (5^N coefficient tensors).

Exponential in the number of joints (9 joints take 15 GB): never call it above 7 joints.
It samples Pinocchio on the full harmonic grid, interpolates dense tensors and sums squares
of orthonormal-basis coefficients.  The package's own index (:mod:`linearity.index.gram`) must
agree with it to rounding."""
from __future__ import annotations

import numpy as np

from linearity.dynamics.coefficients import CONST, build_coefficients
from linearity.dynamics.samplers import PinocchioSampler
from linearity.dynamics import basis as Bas
from linearity.dynamics.integrate import orthonormal_transform
from linearity.index.le import Weights, check_region

MAX_JOINTS = 7


def _restrict(t, dims, keep):
    idx: list = [slice(None)]
    for d in dims:
        idx.append(slice(None) if d in keep else 0)
    return t[tuple(idx)]


def dense_Qt(robot, region=None, weights=None, h_target="constant", c_target="zero",
             g_target="constant", gravity=None) -> np.ndarray:
    """(10N+1)² matrix Q̃ with LE = π̃ᵀQ̃π̃, by the dense method."""
    n = robot.n
    assert n <= MAX_JOINTS, "the dense oracle is exponential: at most 7 joints"
    reg = check_region(robot, region)
    wt = Weights.from_any(weights, n)
    g = robot.gravity if gravity is None else np.asarray(gravity, float)
    co = build_coefficients(robot, PinocchioSampler(robot))
    R = [orthonormal_transform(k, float(lo), float(hi)) for k, (lo, hi) in zip(co.kinds, reg)]
    P = 10 * n
    Qt = np.zeros((P + 1, P + 1))

    def transform(blk):
        t = blk.coef
        for a, d in enumerate(blk.dims):
            t = Bas.apply_along(t, 1 + a, R[d])
        return t

    for kind, idx, entry in co.entries(g):
        if kind == "H":
            w = wt.H[idx]
            centred = h_target == "constant" or idx[0] == idx[1]
        elif kind == "C":
            w = wt.C[idx]
            centred = c_target == "constant"
        else:
            w = wt.G[idx]
            centred = g_target == "constant"
        items = [(k, b.dims, transform(b)) for k, b in entry.items()]
        out = np.zeros((P + 1, P + 1))
        for a, (ka, da, ta) in enumerate(items):
            sa = slice(P, P + 1) if ka == CONST else slice(10 * ka, 10 * ka + 10)
            for kb, db, tb in items[a:]:
                sb = slice(P, P + 1) if kb == CONST else slice(10 * kb, 10 * kb + 10)
                common = tuple(d for d in da if d in db)
                A = _restrict(ta, da, common).reshape(ta.shape[0], -1)
                Bm = _restrict(tb, db, common).reshape(tb.shape[0], -1)
                m = A @ Bm.T
                if centred:
                    m -= np.outer(A[:, 0], Bm[:, 0])
                out[sa, sb] += m
                if ka != kb:
                    out[sb, sa] += m.T
        Qt += w * out
    return 0.5 * (Qt + Qt.T)
