"""Joint friction in the forward dynamics, with an event-based stick phase (Karnopp-style).

Friction acts as a generalised force on the right-hand side, ``H q̈ + C q̇² + G = τ + τ_fr``
(H includes the armature I_a = I_r·G² on its diagonal, Pinocchio's ``model.armature``).
Per joint k (:mod:`linearity.model.actuators`):

* the ``offset`` is a constant load ``−offset_k``, always present;
* viscous ``−Fv_k·q̇_k``;
* Coulomb friction by **mode** ``s_k``: slipping forwards (+1) or backwards (−1) it is
  ``−Fc_k·s_k``, a constant within a mode, so the integrator sees a smooth right-hand side;
  stuck (0, only when ``q̇_k = 0``) it is whatever torque ``λ_k`` keeps ``q̈_k = 0``, as long as
  ``|λ_k| ≤ Fc_k`` (static = kinetic friction).

Modes change only at solver events, after which the integration restarts:

* a slipping joint whose rate reaches 0 (event ``s_k q̇_k = 0``) sticks if the torque needed to
  hold it is at most ``Fc_k``, else it reverses;
* a stuck joint slips when the torque needed to hold it reaches ``Fc_k`` (event
  ``Fc_k − |λ_k| = 0``), in the direction the other forces push it.

So a link under a torque below ``Fc`` stays exactly at rest (no creep, as a ``tanh``
regularisation would give), and there is no chattering: between events the right-hand side is
smooth, and the number of mode changes is bounded (the run stops with a message naming the
joint if it exceeds ``max_mode_changes``).  With several stuck joints the held torques ``λ_S``
solve ``λ_S = H_SF q̈_F + h_S − τ_S + offset_S`` with ``H_FF q̈_F = (τ − h + τ_fr)_F``.
"""
from __future__ import annotations

import numpy as np

from .._util.pin import pin, symmetric

#: A joint counts as at rest below this rate (rad/s or m/s) when a mode is decided.
REST_RATE = 1e-12
#: Relative margin on Fc when deciding to release a joint at a stick-exit event.
RELEASE_RTOL = 1e-9


class FrictionModel:
    """Friction torques and constrained accelerations for one robot (module docstring).

    ``model``/``data``: the Pinocchio model with armature; ``Fv, Fc, offset``: (N,) arrays."""

    def __init__(self, model, data, Fv, Fc, offset):
        self.model, self.data = model, data
        self.Fv = np.asarray(Fv, float)
        self.Fc = np.asarray(Fc, float)
        self.offset = np.asarray(offset, float)
        self.n = self.Fv.size
        self.coulomb = np.flatnonzero(self.Fc > 0)

    @property
    def hybrid(self) -> bool:
        """True when some joint has Coulomb friction (modes and events needed)."""
        return self.coulomb.size > 0

    def slip_torque(self, v: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Friction on the right-hand side for the slipping joints: ``−Fv q̇ − Fc s − offset``."""
        return -(self.Fv * v + self.Fc * s + self.offset)

    def acceleration(self, q, v, tau, s) -> np.ndarray:
        """q̈ with actuator torques ``tau`` in modes ``s`` (stuck joints: q̈ = 0)."""
        stuck = np.flatnonzero((s == 0) & (self.Fc > 0))
        t = tau + self.slip_torque(v, s)
        if stuck.size == 0:
            return pin.aba(self.model, self.data, q, v, t)
        a, _ = self._constrained(q, v, tau, s, stuck)
        return a

    def held_torque(self, q, v, tau, s) -> np.ndarray:
        """``λ`` (N,): the friction torque holding each stuck joint (0 elsewhere)."""
        stuck = np.flatnonzero((s == 0) & (self.Fc > 0))
        lam = np.zeros(self.n)
        if stuck.size:
            _, lam_s = self._constrained(q, v, tau, s, stuck)
            lam[stuck] = lam_s
        return lam

    def _constrained(self, q, v, tau, s, stuck):
        H = symmetric(pin.crba(self.model, self.data, q))
        h = np.array(pin.nonLinearEffects(self.model, self.data, q, v))
        free = np.setdiff1d(np.arange(self.n), stuck)
        rhs = tau - h + self.slip_torque(v, s)
        a = np.zeros(self.n)
        if free.size:
            a[free] = np.linalg.solve(H[np.ix_(free, free)], rhs[free])
        lam = H[np.ix_(stuck, free)] @ a[free] + h[stuck] - tau[stuck] + self.offset[stuck]
        return a, lam

    def decide_modes(self, q, v, tau, s, release: int | None = None) -> np.ndarray:
        """Modes after an event: joints with Coulomb friction at rest try to stick; any whose
        holding torque exceeds Fc slips (the worst first, repeated until consistent); moving
        joints slip in the direction of their rate. ``release``: a stuck joint whose exit
        event fired (released at ``|λ| ≥ Fc (1 − RELEASE_RTOL)``)."""
        s = np.array(s, dtype=float)
        for k in self.coulomb:
            if abs(v[k]) > REST_RATE:
                s[k] = np.sign(v[k])
            else:
                s[k] = 0.0
        while True:
            stuck = np.flatnonzero((s == 0) & (self.Fc > 0))
            if stuck.size == 0:
                return s
            lam = self.held_torque(q, v, tau, s)
            ratio = np.abs(lam[stuck]) / self.Fc[stuck]
            thresh = np.ones(stuck.size)
            if release is not None:
                thresh[stuck == release] = 1.0 - RELEASE_RTOL
            over = ratio >= thresh
            over &= ratio > 0
            if not over.any():
                return s
            i = stuck[int(np.argmax(np.where(over, ratio, -1.0)))]
            s[i] = -np.sign(lam[i])
