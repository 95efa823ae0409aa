"""The Linearity Index with symbolic kinematics: LE(κ, π) and its minimisation (report eq. 2.40, docs/method.md §5).

With some kinematic dimensions κ (link lengths, offsets, twists) left symbolic, the LD
derivation gives H, C, G as expressions in (q, κ, π).  The index (docs/method.md §5)

    LE = [Σ_ij wH E(H_ij, H_ij,av) + Σ_ik wC E(C_ik, 0 | av) + Σ_i wG E(G_i, G_i,av | 0)] / V,
    E(f, c) = ∫_R (f − c)² dV

is then a polynomial in κ and π.  Every integrand is a trigonometric polynomial of degree
≤ 4 in each angle (a polynomial of degree ≤ 4 in each displacement), so the box integrals are
taken exactly by the tensor product of :func:`linearity.dynamics.integrate.exact_rule` (weights from the
closed-form moments on each joint interval): no approximation, only rounding.  The result is
a CasADi expression, minimised with IPOPT over κ and π within bounds.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np
import symengine as se

from ..._util import ipopt
from ..._util.errors import UserError
from ...model.params import param_names
from ..integrate import exact_rule
from .chain import make_chain, twist_name
from .dh import DHTable
from .lagrange import derive
from .to_casadi import Translator, casadi_mats

_FIELDS = {"alpha": "AL", "a": "A", "S": "S"}


def kinematic_name(table: DHTable, joint: int, field: str) -> str:
    """Report name of a kinematic dimension: ``A12`` (a before joint 2), ``AL23``, ``S33``."""
    if field == "S":
        return f"S{joint}{joint}"
    return _FIELDS[field] + twist_name(table.n, joint)


@dataclass
class KinematicLE:
    """LE as a CasADi function of free kinematic dimensions κ and the 10N inertial parameters.

    ``free``: list of ``(joint, field)`` with field ``"a"``, ``"alpha"`` or ``"S"`` (joint is
    1-based; ``a``/``alpha`` are the link length/twist *before* that joint).  ``region``:
    (N, 2) joint box; ``gravity_B0``: gravity in ``B_0`` (m/s²)."""

    table: DHTable
    free: Sequence[tuple[int, str]]
    region: np.ndarray
    gravity_B0: Sequence[float] = (0.0, 0.0, -9.81)
    h_target: str = "constant"
    c_target: str = "zero"
    g_target: str = "constant"

    def __post_init__(self):
        tab = self.table
        n = tab.n
        self.region = np.asarray(self.region, dtype=float).reshape(n, 2)
        if (self.region[:, 1] <= self.region[:, 0]).any():
            raise UserError(f"region must have lower < upper for every joint, got {self.region.tolist()}")
        joints = [replace(j) for j in tab.joints]
        self.names = []
        for jt, field in self.free:
            if not (1 <= jt <= n) or field not in _FIELDS:
                raise UserError(f"free kinematic dimension ({jt}, {field!r}): joint must be 1…{n} and "
                                "field one of a, alpha, S")
            if field == "S" and joints[jt - 1].kind == "prismatic":
                raise UserError(f"S{jt}{jt} is the variable of prismatic joint {jt}, not a dimension")
            setattr(joints[jt - 1], field, "sym")
            self.names.append(kinematic_name(tab, jt, field))
        sym_tab = DHTable(joints, name=tab.name, base_R=tab.base_R, base_p=tab.base_p,
                          link_from_joint=tab.link_from_joint)
        chain = make_chain(sym_tab, symbolic_inertia=True, symbolic_gravity=False,
                           gravity_B0=list(self.gravity_B0))
        self.equations = derive(chain, "semi")
        kappa = ca.SX.sym("kappa", len(self.names))
        pi = ca.SX.sym("pi", 10 * n)
        q = ca.SX.sym("q", n)
        env: dict = {}
        for k, nm in enumerate(self.names):
            if nm.startswith("AL"):
                env[se.Symbol("C_" + nm)] = ca.cos(kappa[k])
                env[se.Symbol("S_" + nm)] = ca.sin(kappa[k])
            else:
                env[se.Symbol(nm)] = kappa[k]
        for i in range(1, n + 1):
            joint = sym_tab.joints[i - 1]
            if joint.kind == "revolute":
                env[chain.ct[i]] = ca.cos(q[i - 1] + float(joint.theta))
                env[chain.st[i]] = ca.sin(q[i - 1] + float(joint.theta))
            else:
                env[chain.S[i]] = q[i - 1] + float(joint.S)
        for k, s in enumerate(chain.pi):
            env[s] = pi[k]
        env.update(casadi_mats(self.equations.alg, env))
        tr = Translator(env)
        H = ca.vertcat(*[tr(self.equations.H[i][j]) for i in range(n) for j in range(n)])
        C = ca.vertcat(*[tr(e) for row in self.equations.C for e in row])
        G = ca.vertcat(*[tr(e) for e in self.equations.G])
        self.HCG = ca.Function("HCG", [q, kappa, pi], [H, C, G])
        # the box integrals, exactly
        revolute = [j.kind == "revolute" for j in sym_tab.joints]
        # exact for the products of entries (closed-form moments; see integrate.exact_rule)
        axes = [exact_rule("revolute" if rv else "prismatic", float(lo), float(hi))
                for (lo, hi), rv in zip(self.region, revolute)]
        grids = np.meshgrid(*[a[0] for a in axes], indexing="ij")
        W = np.ones_like(grids[0])
        for k, (_, w) in enumerate(axes):
            shape = [1] * n
            shape[k] = -1
            W = W * w.reshape(shape)
        Q = np.stack([g.ravel() for g in grids], axis=1)
        wts = W.ravel()
        V = float(np.prod(self.region[:, 1] - self.region[:, 0]))
        F = self.HCG.map(Q.shape[0])
        Hs, Cs, Gs = F(Q.T, ca.repmat(kappa, 1, Q.shape[0]), ca.repmat(pi, 1, Q.shape[0]))
        wdm = ca.DM(wts).T

        def E(M, mask):
            """Σ_rows ∫(f − c)² with c = the row's mean where mask is 1, else 0."""
            mean = ca.mtimes(M, wdm.T) / V
            c = mean * ca.DM(np.asarray(mask, float))
            D = M - ca.repmat(c, 1, M.shape[1])
            return ca.sum1(ca.mtimes(D * D, wdm.T))
        hmask = np.ones(n * n) if self.h_target == "constant" else np.eye(n).ravel()
        npairs = n * (n + 1) // 2
        cmask = np.full(n * npairs, 1.0 if self.c_target == "constant" else 0.0)
        gmask = np.full(n, 1.0 if self.g_target == "constant" else 0.0)
        le = E(Hs, hmask) + E(Cs, cmask) + E(Gs, gmask)
        self.volume = V
        self.LE = ca.Function("LE", [kappa, pi], [le / V], ["kappa", "pi"], ["LE"])
        self._kappa, self._pi = kappa, pi

    def value(self, kappa, pi) -> float:
        return float(self.LE(np.asarray(kappa, float), np.asarray(pi, float)))

    def minimize(self, kappa0, pi0, kappa_bounds, free_pi: dict | None = None,
                 ipopt_options: dict | None = None) -> dict:
        """Minimise LE over κ (within ``kappa_bounds`` [(lo, hi)…]) and, optionally, the
        inertial parameters named in ``free_pi`` (``{"M2": (lo, hi), …}``, report names);
        the other parameters stay at ``pi0``.  IPOPT with exact derivatives."""
        n = self.table.n
        names = param_names(n)
        free_pi = dict(free_pi or {})
        for k in free_pi:
            if k not in names:
                raise UserError(f"unknown inertial parameter {k!r}; names are {', '.join(names[:10])} …")
        idx = [names.index(k) for k in free_pi]
        nk = len(self.names)
        x = ca.SX.sym("x", nk + len(idx))
        pi = ca.SX(ca.DM(np.asarray(pi0, float)))
        for j, i in enumerate(idx):
            pi[i] = x[nk + j]
        f = self.LE(x[:nk], pi)
        lbx = [b[0] for b in kappa_bounds] + [free_pi[k][0] for k in free_pi]
        ubx = [b[1] for b in kappa_bounds] + [free_pi[k][1] for k in free_pi]
        x0 = list(np.asarray(kappa0, float)) + [float(pi0[i]) for i in idx]
        solver = ipopt.nlp_solver("kin_design", x, f, options={"ipopt.tol": 1e-12, **(ipopt_options or {})})
        sol, info = ipopt.run(solver, x0=x0, lbx=lbx, ubx=ubx)
        xs = np.array(sol["x"]).ravel()
        pi_opt = np.array(ca.DM(ca.Function("p", [x], [pi])(xs))).ravel()
        return {"status": info.status, "success": info.success,
                "LE": float(sol["f"]), "LE0": float(ca.Function("f", [x], [f])(x0)),
                "kappa": dict(zip(self.names, xs[:nk].tolist())),
                "pi_free": dict(zip(free_pi, xs[nk:].tolist())), "pi": pi_opt}
