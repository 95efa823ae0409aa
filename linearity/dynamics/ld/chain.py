"""A DH chain with every kinematic, inertial and gravity quantity as a symengine number or symbol.

The derivation (:mod:`linearity.dynamics.ld.lagrange`) never sees angles, only cosines and sines:

* joint i (revolute): ``C_T{i}``, ``S_T{i}`` = cos θ_i, sin θ_i (θ_i is the DH joint angle,
  ``q_i + θ_offset_i``);
* joint i (prismatic): its offset ``S{i}{i}`` is the joint variable (``q_i + S_offset_i``);
* twist α_hi before joint i: ``C_AL{h}{i}``, ``S_AL{h}{i}`` when symbolic, else exact
  numbers (multiples of π/2 give 0, ±1); the ground is link N+1 as in the report, so the
  twist before joint 1 is ``AL{N+1}1``;
* lengths ``A{h}{i}`` and offsets ``S{i}{i}`` (m), inertial parameters ``XX1 … M{N}`` (report
  order, about ``O_j`` in ``B_j``), gravity ``G0X G0Y G0Z`` in ``B_0`` (m/s²).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import symengine as se

from ...model.params import PARAM_NAMES
from .dh import DHTable, _is_number


def num(x) -> se.Basic:
    """A float as an exact symengine integer when it is one, else a double."""
    if isinstance(x, se.Basic):
        return x
    try:
        import sympy as sp
        if isinstance(x, sp.Basic):
            return se.sympify(x)
    except ImportError:  # pragma: no cover
        pass
    x = float(x)
    if x == int(x) and abs(x) < 2 ** 31:
        return se.Integer(int(x))
    return se.RealDouble(x)


def cos_sin(angle) -> tuple[se.Basic, se.Basic]:
    """Exact cos/sin of multiples of π/2, doubles otherwise (and symbolic for symbols)."""
    if isinstance(angle, se.Basic) and not angle.is_Number:
        return se.cos(angle), se.sin(angle)
    a = float(angle)
    k = round(a / (math.pi / 2))
    if abs(a - k * math.pi / 2) < 1e-10:
        return num([1, 0, -1, 0][k % 4]), num([0, 1, 0, -1][k % 4])
    return num(math.cos(a)), num(math.sin(a))


_is_num = _is_number


def twist_name(n: int, i: int) -> str:
    h = n + 1 if i == 1 else i - 1
    return f"{h}{i}" if max(h, i) < 10 else f"{h}_{i}"


@dataclass
class SymChain:
    """Symbols and numbers of a chain, ready for the LD derivation."""

    n: int
    kinds: list[str]
    ca: list  # index 1..n (index 0 unused)
    sa: list
    a: list
    S: list
    ct: list
    st: list
    pi: list  # 10n entries, report order
    g: list   # gravity in B_0
    table: DHTable | None = None
    symbols: dict = field(default_factory=dict)  # name → symbol of every free parameter

    @property
    def joint_cos(self) -> dict:
        return {self.ct[i]: i for i in range(1, self.n + 1) if self.kinds[i - 1] == "revolute"}

    @property
    def joint_sin(self) -> dict:
        return {self.st[i]: i for i in range(1, self.n + 1) if self.kinds[i - 1] == "revolute"}

    @property
    def joint_var(self) -> dict:
        """Prismatic joint variable symbol → joint index."""
        return {self.S[i]: i for i in range(1, self.n + 1) if self.kinds[i - 1] == "prismatic"}


def general_chain(kinds: list[str] | str, symbolic_inertia: bool = True) -> SymChain:
    """A chain with ALL kinematic dimensions symbolic (e.g. ``general_chain("RRR")``)."""
    kinds = [{"R": "revolute", "P": "prismatic"}.get(k, k) for k in kinds]
    from .dh import DHJoint
    tab = DHTable([DHJoint(k) for k in kinds], name="general")
    return make_chain(tab, symbolic_kinematics=True, symbolic_inertia=symbolic_inertia)


def make_chain(table: DHTable, symbolic_kinematics: bool = False, symbolic_inertia: bool = True,
               pi_values=None, symbolic_gravity: bool = True, gravity_B0=None,
               pi_symbols: list | None = None) -> SymChain:
    """Build a :class:`SymChain` from a DH table.

    ``pi_values``: numeric report-order π in the DH frames (used when not
    ``symbolic_inertia``); ``pi_symbols``: explicit list of 10n expressions (e.g. grouped)."""
    n = table.n
    syms: dict[str, se.Symbol] = {}

    def sym(name):
        if name not in syms:
            syms[name] = se.Symbol(name)
        return syms[name]

    ca, sa, a, S, ct, st = [None], [None], [None], [None], [None], [None]

    def symbolic(v) -> bool:
        return symbolic_kinematics or not _is_num(v)

    def angle(v, c_name: str, s_name: str, cs: list, ss: list) -> None:
        """cos and sin of an angle: symbols, or exact numbers of a numeric angle."""
        c, s_ = (sym(c_name), sym(s_name)) if symbolic(v) else cos_sin(float(v))
        cs.append(c)
        ss.append(s_)
    for i, j in enumerate(table.joints, start=1):
        tn = twist_name(n, i)
        sn = f"S{i}{i}" if i < 10 else f"S{i}_{i}"
        angle(j.alpha, f"C_AL{tn}", f"S_AL{tn}", ca, sa)
        a.append(sym(f"A{tn}") if symbolic(j.a) else num(float(j.a)))
        if j.kind == "prismatic":
            S.append(sym(sn))
            angle(j.theta, f"C_T{i}", f"S_T{i}", ct, st)
        else:
            S.append(sym(sn) if symbolic(j.S) else num(float(j.S)))
            ct.append(sym(f"C_T{i}"))
            st.append(sym(f"S_T{i}"))
    if pi_symbols is not None:
        pi = [num(v) if not isinstance(v, se.Basic) else v for v in pi_symbols]
    elif symbolic_inertia:
        pi = [sym(f"{p}{j}") for j in range(1, n + 1) for p in PARAM_NAMES]
    else:
        pi = [num(v) for v in pi_values]
    for v in pi:
        for s in getattr(v, "free_symbols", ()):
            syms.setdefault(str(s), s)
    g = [sym("G0X"), sym("G0Y"), sym("G0Z")] if symbolic_gravity else [num(v) for v in gravity_B0]
    return SymChain(n, list(table.kinds), ca, sa, a, S, ct, st, pi, g, table, syms)
