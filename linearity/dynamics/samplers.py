"""Samplers: the per-link regressors of H and G at given configurations.

Each sampler returns, for link ``n`` (0-based) and configurations ``Q`` (npts × N, rad or m):

* ``h_link(n, Q)`` → ``(npts, N, N, 10)``: ``∂H/∂π_n`` (report parameter order);
* ``g_link(n, Q)`` → ``(npts, 3, N, 10)``: ``∂G/∂π_n`` for a unit gravity vector along
  base x, y, z (so G = Σ_a g_a · that · π_n);
* ``spring(Q)`` → ``(npts, N)``: the π-independent spring part of G.

:class:`PinocchioSampler` uses Pinocchio's numeric joint Jacobians: link n adds
``J_nᵀ M_n J_n`` to H, with ``J_n`` its 6×N Jacobian in its own frame (linear; angular) and
``M_n = [[m·1, −[h]×], [[h]×, I_O]]`` the spatial inertia about ``O_n``, linear in π_n; and
``−J_nᵀ [m g_n; h × g_n]`` to G, with ``g_n`` gravity in the link frame.
:class:`CasadiSampler` evaluates ``∂H/∂π`` and ``∂G/∂π`` of CasADi functions (any engine).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._util.pin import pin

if TYPE_CHECKING:
    from ..model.robot import Robot


def _inertia_regressor(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Coefficients of ``aᵀ I_O b`` in (XX, XY, XZ, YY, YZ, ZZ); a, b: (..., 3)."""
    return np.stack([a[..., 0] * b[..., 0],
                     a[..., 0] * b[..., 1] + a[..., 1] * b[..., 0],
                     a[..., 0] * b[..., 2] + a[..., 2] * b[..., 0],
                     a[..., 1] * b[..., 1],
                     a[..., 1] * b[..., 2] + a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 2]], axis=-1)


def h_regressor_from_jacobian(J: np.ndarray) -> np.ndarray:
    """``∂(Jᵀ M J)/∂π`` for local Jacobians ``J`` (npts, 6, N) → (npts, N, N, 10)."""
    jv = np.swapaxes(J[:, :3, :], 1, 2)  # npts, N, 3
    jw = np.swapaxes(J[:, 3:, :], 1, 2)
    a = jw[:, :, None, :]
    b = jw[:, None, :, :]
    out = np.empty(J.shape[:1] + (J.shape[2], J.shape[2], 10))
    out[..., :6] = _inertia_regressor(np.broadcast_to(a, out.shape[:3] + (3,)),
                                      np.broadcast_to(b, out.shape[:3] + (3,)))
    # h-coefficient: Jv_i × Jw_j + Jv_j × Jw_i
    out[..., 6:9] = np.cross(jv[:, :, None, :], jw[:, None, :, :]) + np.cross(jv[:, None, :, :], jw[:, :, None, :])
    out[..., 9] = np.einsum("pik,pjk->pij", jv, jv)
    return out


def g_regressor_from_jacobian(J: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``∂G/∂π`` per unit gravity axis for local Jacobians (npts, 6, N) and link rotations
    R (npts, 3, 3) (link → base) → (npts, 3, N, 10)."""
    npts, _, n = J.shape
    jv = np.swapaxes(J[:, :3, :], 1, 2)  # npts, N, 3
    jw = np.swapaxes(J[:, 3:, :], 1, 2)
    out = np.zeros((npts, 3, n, 10))
    for a in range(3):
        gl = R[:, a, :]                   # unit base axis a in the link frame: Rᵀ e_a
        out[:, a, :, 9] = -np.einsum("pik,pk->pi", jv, gl)
        out[:, a, :, 6:9] = -np.cross(gl[:, None, :], jw)
    return out


class PinocchioSampler:
    """Per-link regressors from Pinocchio's numeric Jacobians (no CasADi needed)."""

    def __init__(self, robot: Robot):
        self.robot = robot
        self.model = robot.model
        self.data = self.model.createData()

    def _jac(self, n: int, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m, d = self.model, self.data
        J = np.empty((len(Q), 6, m.nv))
        R = np.empty((len(Q), 3, 3))
        for k, q in enumerate(Q):
            pin.forwardKinematics(m, d, q)
            J[k] = np.asarray(pin.computeJointJacobian(m, d, q, n + 1)).reshape(6, m.nv)
            R[k] = d.oMi[n + 1].rotation
        return J, R

    def h_link(self, n: int, Q: np.ndarray) -> np.ndarray:
        J, _ = self._jac(n, Q)
        return h_regressor_from_jacobian(J)

    def g_link(self, n: int, Q: np.ndarray) -> np.ndarray:
        J, R = self._jac(n, Q)
        return g_regressor_from_jacobian(J, R)

    def spring(self, Q: np.ndarray) -> np.ndarray:
        from ..model.springs import spring_force
        return np.array([spring_force(self.robot, self.robot.springs, q) for q in Q])


class CasadiSampler:
    """Per-link regressors from CasADi functions ``H_fun(q, π)`` and ``G_fun(q, π, g)``.

    Works for any engine whose functions are linear in π (the CasADi and LD engines)."""

    def __init__(self, H_fun, G_fun, n: int, spring_fun=None):
        import casadi as ca
        self.n = n
        q = ca.SX.sym("q", n)
        pi = ca.SX.sym("pi", 10 * n)
        g = ca.SX.sym("g", 3)
        H = H_fun(q, pi)
        G = G_fun(q, pi, g)
        self._h, self._g = [], []
        # the functions are linear in π, so their π-derivatives are the same at any π; take a
        # physically valid one (unit masses and inertias) so that no engine divides by m = 0
        zero = ca.DM(np.tile([1.0, 0, 0, 1.0, 0, 1.0, 0, 0, 0, 1.0], n))
        for link in range(n):
            sl = pi[10 * link:10 * link + 10]
            dH = ca.jacobian(ca.vec(H), sl)                       # N*N x 10
            fh = ca.Function("dH", [q, pi], [dH])
            fg = ca.Function("dG", [q, pi, g], [ca.jacobian(ca.vec(ca.jacobian(G, sl)), g)])
            self._h.append(lambda Q, f=fh: f.map(Q.shape[0])(Q.T, ca.repmat(zero, 1, Q.shape[0])))
            self._g.append(lambda Q, f=fg: f.map(Q.shape[0])(Q.T, ca.repmat(zero, 1, Q.shape[0]),
                                                             ca.DM.zeros(3, Q.shape[0])))
        self.spring_fun = spring_fun

    def h_link(self, n: int, Q: np.ndarray) -> np.ndarray:
        out = np.asarray(self._h[n](Q))                 # (N*N) x (10*npts): col = c + 10 p
        N = self.n
        out = out.reshape(N, N, 10, Q.shape[0], order="F")  # rows: vec(H), i + N j
        return np.transpose(out, (3, 0, 1, 2))

    def g_link(self, n: int, Q: np.ndarray) -> np.ndarray:
        out = np.asarray(self._g[n](Q))                 # (N*10) x (3*npts)
        N = self.n
        out = out.reshape(N * 10, 3, Q.shape[0], order="F")
        out = out.reshape(N, 10, 3, Q.shape[0], order="F")   # jacobian(G, sl) is N x 10, vec col-major
        return np.transpose(out, (3, 2, 0, 1))

    def spring(self, Q: np.ndarray) -> np.ndarray:
        if self.spring_fun is None:
            raise RuntimeError("no spring function")
        return np.array([np.asarray(self.spring_fun(q)).reshape(-1) for q in Q])
