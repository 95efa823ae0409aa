"""Gautier-Khalil grouping of the inertial parameters, symbolically (report eq. 2.18–2.19).

Processing runs from the last link to the first (docs/method.md §2):

* revolute joint j: the part of link j that is symmetric about ``S_j`` —
  ``YY_j·diag(1, 1, 0)`` plus ``MZ_j`` along ``S_j`` plus ``m_j`` at ``O_j`` — moves exactly as
  if it were fixed to link j−1, so it is moved there (expressed in ``B_{j−1}``: rotation
  ``[α_{j−1,j}]``, origin ``O_j`` at ``(a, −s S_jj, c S_jj)``); link j keeps ``XXR_j = XX_j − YY_j``
  and loses ``YY_j, MZ_j, M_j``.  This reproduces eq. 2.18 term by term
  (``XXR_{j−1} = XX_{j−1} + YY_j + 2 S_jj MZ_j + S_jj² m_j`` …);
* prismatic joint j: link j never rotates relative to j−1, so its inertia tensor moves to
  j−1 as ``R J_j Rᵀ`` with ``R = [α_{j−1,j}][θ_j]`` (eq. 2.19);
* what moves into the ground (j = 1) disappears.

The grouped parameters keep the report's names with an ``R``: ``XXR1``, ``MR2`` …  A
parameter that still never appears in the equations (e.g. ``XXR1`` when joint 1 is
revolute) is reported by :func:`grouped_set` with ``appears = False``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import symengine as se

from ...model.params import PARAM_NAMES
from .chain import SymChain, make_chain
from .dh import DHTable

if TYPE_CHECKING:
    from ...model.robot import Robot

_Z = se.Integer(0)


@dataclass
class GroupedParam:
    """One grouped parameter: its name (``XXR1``), link (1-based), and its combination of the
    original parameters (symengine; ``str()`` gives ``XX1 + YY2 + 2*S22*MZ2 + S22**2*M2``)."""

    name: str
    link: int
    expr: se.Basic
    appears: bool = True

    def text(self) -> str:
        import sympy as sp
        if str(self.expr) == self.name:
            return f"{self.name} (unchanged)"
        from .printing import tidy
        return f"{self.name} = {tidy(sp.sympify(str(self.expr)))}"


def _skew(v):
    return [[_Z, -v[2], v[1]], [v[2], _Z, -v[0]], [-v[1], v[0], _Z]]


def _mm(A, B):
    return [[sum((A[r][k] * B[k][c] for k in range(3)), _Z) for c in range(3)] for r in range(3)]


def _T(A):
    return [[A[c][r] for c in range(3)] for r in range(3)]


def transform_symbolic(p: list, R: list, t: list) -> list:
    """Symbolic version of :func:`linearity.dynamics.ld.dh.transform_report_params` (x_B = R x_J + t)."""
    xx, xy, xz, yy, yz, zz, mx, my, mz, m = p
    I = [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]
    h = [mx, my, mz]
    Rh = [sum((R[r][k] * h[k] for k in range(3)), _Z) for r in range(3)]
    Tx = _skew(t)
    RIRt = _mm(_mm(R, I), _T(R))
    A1 = _mm(_skew(Rh), Tx)
    A2 = _mm(Tx, _skew(Rh))
    A3 = _mm(Tx, Tx)
    Ib = [[se.expand(RIRt[r][c] - A1[r][c] - A2[r][c] - m * A3[r][c]) for c in range(3)] for r in range(3)]
    hb = [se.expand(Rh[r] + m * t[r]) for r in range(3)]
    return [Ib[0][0], Ib[0][1], Ib[0][2], Ib[1][1], Ib[1][2], Ib[2][2], *hb, m]


def reduce_cs(e, pairs_cs):
    """Rewrite ``c**2`` as ``1 − s**2`` for symbolic twist cos/sin pairs (so that the
    combinations read as in eq. 2.18)."""
    import sympy as sp
    if e == 0 or not any(c in e.free_symbols for c, _ in pairs_cs):
        return e
    x = sp.sympify(str(e))
    for c, s in pairs_cs:
        x = sp.expand(x.subs(sp.Symbol(str(c)) ** 2, 1 - sp.Symbol(str(s)) ** 2))
    return se.sympify(str(x))


def group(chain: SymChain) -> tuple[list, list[GroupedParam]]:
    """Grouped parameter vector for ``chain`` (whose ``pi`` are the original symbols).

    Returns ``(pi_grouped, params)``: ``pi_grouped`` is a 10N list of symengine expressions
    in the grouped symbols (0 where a parameter was absorbed) that gives the same
    equations as the original π; ``params`` lists every grouped symbol with its definition."""
    n = chain.n
    cur = [list(chain.pi[10 * j:10 * j + 10]) for j in range(n)]
    for j in range(n, 0, -1):
        c = cur[j - 1]
        ca, sa = chain.ca[j], chain.sa[j]
        if chain.kinds[j - 1] == "revolute":
            sigma = [c[3], _Z, _Z, c[3], _Z, _Z, _Z, _Z, c[8], c[9]]
            R = [[1, 0, 0], [0, ca, -sa], [0, sa, ca]]
            t = [chain.a[j], -sa * chain.S[j], ca * chain.S[j]]
        else:
            sigma = list(c[:6]) + [_Z] * 4
            ct, st = chain.ct[j], chain.st[j]
            Ra = [[1, 0, 0], [0, ca, -sa], [0, sa, ca]]
            Rt = [[ct, -st, 0], [st, ct, 0], [0, 0, 1]]
            R = _mm(Ra, Rt)
            t = [_Z, _Z, _Z]
        cur[j - 1] = [se.expand(x - y) for x, y in zip(c, sigma)]
        if j >= 2:
            moved = transform_symbolic(sigma, R, t)
            cur[j - 2] = [se.expand(x + y) for x, y in zip(cur[j - 2], moved)]
    pairs_cs = [(chain.ca[j], chain.sa[j]) for j in range(1, n + 1)
                if isinstance(chain.ca[j], se.Symbol)]
    if pairs_cs:
        cur = [[reduce_cs(e, pairs_cs) for e in row] for row in cur]
    pi_g, params = [], []
    for j in range(n):
        for k, p in enumerate(PARAM_NAMES):
            e = cur[j][k]
            orig = chain.pi[10 * j + k]
            if e == 0:
                pi_g.append(_Z)
            elif e == orig:
                pi_g.append(orig)
                params.append(GroupedParam(str(orig), j + 1, orig))
            else:
                s = se.Symbol(f"{p}R{j + 1}")
                pi_g.append(s)
                params.append(GroupedParam(str(s), j + 1, e))
    return pi_g, params


def grouped_chain(table: DHTable, symbolic_kinematics: bool = False):
    """``(chain with grouped π, params)`` for a DH table (inertia symbolic)."""
    base = make_chain(table, symbolic_kinematics=symbolic_kinematics, symbolic_inertia=True)
    pi_g, params = group(base)
    ch = make_chain(table, symbolic_kinematics=symbolic_kinematics, pi_symbols=pi_g)
    return ch, params


def grouped_set(table: DHTable, symbolic_kinematics: bool = False, equations=None) -> list[GroupedParam]:
    """The grouped parameters of a chain, each marked with whether it appears in H, C or G.

    ``equations``: grouped :class:`~linearity.dynamics.ld.lagrange.Equations` if already derived."""
    from .lagrange import derive
    ch, params = grouped_chain(table, symbolic_kinematics)
    if equations is None:
        equations = derive(ch, "semi")
    used = set()
    for _, e in equations.entries():
        used |= {str(s) for s in e.free_symbols}
    for p in params:
        p.appears = p.name in used
    return params


def robot_grouped_set(robot: Robot) -> list[GroupedParam]:
    """Grouped parameters of a :class:`linearity.model.robot.Robot` in its DH frames (numeric
    kinematics), for ``linearity baseparams``."""
    from .dh import table_from_robot
    return grouped_set(table_from_robot(robot))


def grouping_lines(robot: Robot) -> list[str]:
    """Printable symbolic grouped set of a robot (for ``linearity baseparams``): one
    ``NAME = combination`` line per grouped parameter that appears, then the ones that do
    not.  Parameters are those of the DH frames ``B_j`` (= the joint frames for the shipped
    models built in modified DH)."""
    params = robot_grouped_set(robot)
    shown = [p for p in params if p.appears]
    absent = [p.name for p in params if not p.appears]
    lines = [f"symbolic Gautier-Khalil grouping (eq. 2.18-2.19, DH frames): {len(shown)} grouped "
             f"parameters appear"]
    lines += ["  " + p.text() for p in shown]
    if absent:
        lines.append("  grouped but never appearing: " + ", ".join(absent))
    return lines
