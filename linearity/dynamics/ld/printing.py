"""Output of LD equations: the report's listing (text), LaTeX, and callable Python / C code.

Names as in the report (appendix 3–4): ``ti, tdi, tddi`` = θ_i, θ̇_i, θ̈_i; ``ALij``, ``Aij``,
``Sii``; ``XXi … Mi``; ``g``; LD terms ``P23``, ``X12`` and duals ``X0456``; entries
``H(i,j)``, ``C(i,j)`` (j = column of the q̇² products, listed in the header),
``GRPSP(i,1)`` (gravity and springs) and ``EQUATION(i,1)`` = τ_i.  A prismatic joint's
variable is its offset ``Sii``, with rates ``Sdi``, ``Sddi``.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import symengine as se
import sympy as sp

from ..coefficients import pairs

if TYPE_CHECKING:
    from .lagrange import Equations

FORMATS = ("text", "latex", "python", "c")


def tidy(e, digits: int = 12):
    """Round the floating-point numbers of a sympy expression to ``digits`` significant digits
    (for reading: text and LaTeX; the code formats keep full precision)."""
    fl = e.atoms(sp.Float)
    if not fl:
        return e
    return e.xreplace({f: sp.Float(float(f"{float(f):.{digits}g}"), digits) for f in fl})


class Printer:
    """Converts one :class:`Equations` to sympy with display names, and renders it."""

    def __init__(self, eq: Equations, name: str = "robot", defaults: dict | None = None,
                 gravity_B0: np.ndarray | None = None, offsets: list | None = None):
        self.eq = eq
        self.name = name
        ch = eq.chain
        n = ch.n
        self.n = n
        sub = {}
        self.t = []
        self.td, self.tdd = [], []
        for i in range(1, n + 1):
            if ch.kinds[i - 1] == "revolute":
                t = sp.Symbol(f"t{i}")
                sub[sp.Symbol(str(ch.ct[i]))] = sp.cos(t)
                sub[sp.Symbol(str(ch.st[i]))] = sp.sin(t)
                self.td.append(sp.Symbol(f"td{i}"))
                self.tdd.append(sp.Symbol(f"tdd{i}"))
            else:
                t = sp.Symbol(str(ch.S[i]))
                self.td.append(sp.Symbol(f"Sd{i}"))
                self.tdd.append(sp.Symbol(f"Sdd{i}"))
            self.t.append(t)
            if isinstance(ch.ct[i], se.Symbol) and ch.kinds[i - 1] == "prismatic":
                th = sp.Symbol(f"t{i}")
                sub[sp.Symbol(str(ch.ct[i]))] = sp.cos(th)
                sub[sp.Symbol(str(ch.st[i]))] = sp.sin(th)
            if isinstance(ch.ca[i], se.Symbol):
                al = sp.Symbol(str(ch.ca[i])[2:])  # C_AL12 → AL12
                sub[sp.Symbol(str(ch.ca[i]))] = sp.cos(al)
                sub[sp.Symbol(str(ch.sa[i]))] = sp.sin(al)
        self.g = sp.Symbol("g")
        if gravity_B0 is not None:
            g0 = np.asarray(gravity_B0, float)
            mag = float(np.linalg.norm(g0))
            u = g0 / mag if mag > 0 else g0
            for s, v in zip(("G0X", "G0Y", "G0Z"), u):
                v = 0.0 if abs(v) < 1e-14 else (round(v) if abs(v - round(v)) < 1e-14 else v)
                sub[sp.Symbol(s)] = sp.Integer(int(v)) * self.g if float(v).is_integer() else sp.Float(v) * self.g
            self.defaults_g = {"g": mag}
        else:
            self.defaults_g = {}
        self.sub = sub
        self.defaults = dict(defaults or {})
        self.defaults.update(self.defaults_g)
        self.offsets = offsets or [0.0] * n
        self._cache: dict = {}

    # ------------------------------------------------------------------ conversion
    def sym(self, e) -> sp.Expr:
        key = e
        if key not in self._cache:
            x = e._sympy_() if isinstance(e, se.Basic) else sp.sympify(e)
            self._cache[key] = x.xreplace(self.sub) if self.sub else x
        return self._cache[key]

    def H(self):
        return [[self.sym(self.eq.H[i][j]) for j in range(self.n)] for i in range(self.n)]

    def C(self):
        return [[self.sym(e) for e in row] for row in self.eq.C]

    def G(self):
        return [self.sym(e) for e in self.eq.G]

    def ld_terms(self) -> list[tuple[sp.Symbol, sp.Expr]]:
        return [(sp.Symbol(str(s)), self.sym(v)) for s, v in self.eq.used_ld_symbols().items()]

    def equations(self):
        H, C, G = self.H(), self.C(), self.G()
        pr = pairs(self.n)
        out = []
        for i in range(self.n):
            e = sum((H[i][j] * self.tdd[j] for j in range(self.n)), sp.Integer(0))
            e += sum((C[i][k] * self.td[a] * self.td[b] for k, (a, b) in enumerate(pr)), sp.Integer(0))
            out.append(sp.expand(e + G[i]))
        return out

    def free_parameters(self) -> list[sp.Symbol]:
        """Symbols other than joint variables, rates and LD terms, sorted by name."""
        syms = set()
        for row in self.H() + self.C():
            for e in row:
                syms |= e.free_symbols
        for e in self.G():
            syms |= e.free_symbols
        for _, e in self.ld_terms():
            syms |= e.free_symbols
        lds = {s for s, _ in self.ld_terms()}
        skip = set(self.t) | lds
        return sorted((s for s in syms if s not in skip), key=lambda s: s.name)

    # ------------------------------------------------------------------ formats
    def header_lines(self) -> list[str]:
        eq = self.eq
        lines = [f"{self.name}: equations of motion H(q) q'' + C(q) q'^2 + G(q) = tau",
                 f"expansion level: {eq.level}; grouping: {'on' if eq.grouping else 'off'}; "
                 f"{eq.term_count()} terms (H upper triangle, C, G)"]
        for i, k in enumerate(eq.chain.kinds, start=1):
            off = self.offsets[i - 1]
            if k == "revolute":
                rhs = f" = q{i} + {off:.12g}" if off else f" = q{i}"
                lines.append(f"joint {i}: revolute, t{i} = theta_{i}" + rhs)
            else:
                lines.append(f"joint {i}: prismatic, S{i}{i}" + (f" = q{i} + {off:.12g}" if off else f" = q{i}"))
        return lines

    def text(self) -> str:
        n = self.n
        out = ["% " + s for s in self.header_lines()]
        lds = self.ld_terms()
        if lds:
            out += ["", "%***** LIPKIN-DUFFY TERMS (and duals, index 0) *****"]
            out += [f"{s} := {sp.sstr(tidy(v))}$" for s, v in lds]
        H = self.H()
        out += ["", "%***** INERTIAL MATRIX *****"]
        for i in range(n):
            for j in range(n):
                if j < i:
                    out.append(f"H({i + 1},{j + 1}) := H({j + 1},{i + 1})$")
                else:
                    out.append(f"H({i + 1},{j + 1}) := {sp.sstr(tidy(H[i][j]))}$")
        out += ["", "%***** CORIOLIS AND CENTRIFUGAL MATRIX *****",
                "% IN THE C(I,J) TERMS BELOW, I REFERS TO THE EQUATION",
                "% NUMBER AND J INDICATES THE Q-DOT TERMS GIVEN BELOW"]
        for k, (a, b) in enumerate(pairs(n)):
            out.append(f"% J={k + 1} ..... {self.td[a]}*{self.td[b]}")
        for i, row in enumerate(self.C()):
            for k, e in enumerate(row):
                out.append(f"C({i + 1},{k + 1}) := {sp.sstr(tidy(e))}$")
        out += ["", "%***** GRAVITATIONAL AND SPRING FORCE VECTOR *****"]
        for i, e in enumerate(self.G()):
            out.append(f"GRPSP({i + 1},1) := {sp.sstr(tidy(e))}$")
        out += ["", "%***** EQUATIONS OF MOTION *****"]
        for i, e in enumerate(self.equations()):
            out.append(f"EQUATION({i + 1},1) := {sp.sstr(tidy(e))}$")
        return "\n".join(out) + "\n"

    def latex(self) -> str:
        n = self.n
        names = {}
        for s, _ in self.ld_terms():
            nm = s.name
            letter, rest = nm[0], nm[1:]
            if rest.startswith("0"):
                names[s] = f"{letter}_{{0{rest[1:]}}}"
            else:
                names[s] = f"{letter}_{{{rest}}}"
        for i, t in enumerate(self.t, start=1):
            if t.name.startswith("t"):
                names[t] = rf"\theta_{{{i}}}"
        for i in range(n):
            names[self.td[i]] = rf"\dot{{q}}_{{{i + 1}}}"
            names[self.tdd[i]] = rf"\ddot{{q}}_{{{i + 1}}}"

        def L(e):
            return sp.latex(tidy(e), symbol_names=names)
        out = ["% " + s for s in self.header_lines()]
        out.append(r"\begin{align*}")
        rows = [f"{L(s)} &= {L(v)}" for s, v in self.ld_terms()]
        H = self.H()
        rows += [f"H_{{{i + 1}{j + 1}}} &= {L(H[i][j])}" for i in range(n) for j in range(i, n)]
        for i, row in enumerate(self.C()):
            rows += [f"C_{{{i + 1},{k + 1}}} &= {L(e)}" for k, e in enumerate(row)]
        rows += [f"G_{{{i + 1}}} &= {L(e)}" for i, e in enumerate(self.G())]
        out.append(" \\\\\n".join(rows))
        out.append(r"\end{align*}")
        return "\n".join(out) + "\n"

    # ------------------------------------------------------------------ code
    def _params(self):
        ps = self.free_parameters()
        return ps, {p.name: float(self.defaults[p.name]) for p in ps if p.name in self.defaults}

    def python(self) -> str:
        from sympy.printing.pycode import pycode
        n = self.n
        ps, defaults = self._params()
        lines = [f'"""H, C, G of {py_doc_text(self.name)} (linearity equations, level {self.eq.level}).',
                 "",
                 "Generated code.  Each function takes q (N joint values; revolute rad, prismatic m)",
                 "and optional keyword values of the free parameters (PARAMETERS; DEFAULTS are the",
                 'model\'s own values where known).  C uses the report layout (columns = PAIRS)."""',
                 "import math", "from math import cos, sin, sqrt", "",
                 f"N = {n}",
                 f"PAIRS = {pairs(n)!r}",
                 f"PARAMETERS = {[p.name for p in ps]!r}",
                 f"DEFAULTS = {defaults!r}", "", "",
                 "def _vars(q, p):",
                 "    v = dict(DEFAULTS)",
                 "    v.update(p)",
                 "    missing = [k for k in PARAMETERS if k not in v]",
                 "    if missing:",
                 "        raise ValueError('no value for parameter(s) ' + ', '.join(missing))",
                 ]
        for i, t in enumerate(self.t):
            lines.append(f"    v[{t.name!r}] = q[{i}] + {float(self.offsets[i])!r}")
        for s, _ in self.ld_terms():
            lines.append(f"    v[{s.name!r}] = _ld_{s.name}(v)")
        lines += ["    return v", ""]
        for s, e in self.ld_terms():
            lines += ["", f"def _ld_{s.name}(v):", *self._py_unpack(e), f"    return {pycode(e)}"]

        def fn(name, exprs, shape):
            body = [f"def {name}(q, **p):", "    v = _vars(q, p)"]
            syms = set()
            for e in exprs:
                syms |= e.free_symbols
            body += [f"    {s.name} = v[{s.name!r}]" for s in sorted(syms, key=lambda s: s.name)]
            items = [pycode(e) for e in exprs]
            if shape[1] == 0:
                body.append("    return [" + ", ".join(items) + "]")
            else:
                rows = [items[r * shape[1]:(r + 1) * shape[1]] for r in range(shape[0])]
                body.append("    return [" + ",\n            ".join("[" + ", ".join(r) + "]" for r in rows) + "]")
            return ["", ""] + body
        H = self.H()
        lines += fn("H", [H[i][j] for i in range(n) for j in range(n)], (n, n))
        C = self.C()
        lines += fn("C", [e for row in C for e in row], (n, len(C[0])))
        lines += fn("G", self.G(), (n, 0))
        lines += ["", "", "def tau(q, qd, qdd, **p):",
                  "    h, c, g = H(q, **p), C(q, **p), G(q, **p)",
                  "    q2 = [qd[i] * qd[j] for i, j in PAIRS]",
                  "    return [sum(h[r][k] * qdd[k] for k in range(N))"
                  " + sum(c[r][k] * q2[k] for k in range(len(PAIRS))) + g[r]",
                  "            for r in range(N)]", ""]
        return "\n".join(lines)

    @staticmethod
    def _py_unpack(e):
        return [f"    {s.name} = v[{s.name!r}]" for s in sorted(e.free_symbols, key=lambda s: s.name)]

    def c(self) -> str:
        from sympy.printing.c import ccode
        n = self.n
        ps, defaults = self._params()
        cname = c_identifier(self.name)
        lines = [f"/* H, C, G of {c_comment_text(self.name)} (linearity equations, level {self.eq.level}).",
                 " * Generated code.  q: N joint values (rad or m); p: the free parameters in this order:",
                 " *   " + (", ".join(p.name for p in ps) or "(none)"),
                 f" * Outputs are row-major: H N×N, C N×{n * (n + 1) // 2} (report layout), G N. */",
                 "#include <math.h>", "",
                 f"#define {cname.upper()}_N {n}",
                 f"#define {cname.upper()}_NPARAMS {len(ps)}", ""]
        unpack = [f"  const double {t.name} = q[{i}] + {float(self.offsets[i])!r};" for i, t in enumerate(self.t)]
        unpack += [f"  const double {p.name} = p[{k}];" for k, p in enumerate(ps)]
        unpack += [f"  const double {s.name} = {ccode(e)};" for s, e in self.ld_terms()]
        unpack += ["  (void)q; (void)p;"]
        H = self.H()
        C = self.C()
        G = self.G()
        for fname, exprs in (("H", [H[i][j] for i in range(n) for j in range(n)]),
                             ("C", [e for row in C for e in row]), ("G", G)):
            lines.append(f"void {cname}_{fname}(const double *q, const double *p, double *out)")
            lines.append("{")
            lines += unpack
            lines += [f"  out[{k}] = {ccode(e)};" for k, e in enumerate(exprs)]
            lines += ["}", ""]
        return "\n".join(lines)

    def render(self, fmt: str) -> str:
        if fmt not in FORMATS:
            raise ValueError(fmt)
        return getattr(self, fmt)()


def py_doc_text(name: str) -> str:
    """``name`` for the inside of a generated triple-quoted docstring: backslashes, quotes and
    control characters escaped, so that the docstring holds ``name`` and nothing runs."""
    return name.encode("unicode_escape").decode("ascii").replace('"', '\\"')


def c_comment_text(name: str) -> str:
    """``name`` for the inside of a C ``/* comment */``: ASCII, printable, no ``*/``, no ``??``
    (trigraphs) and no backslash."""
    out = "".join(ch if 32 <= ord(ch) < 127 and ch != "\\" else f"<U+{ord(ch):04X}>" for ch in name)
    return out.replace("*/", "*_/").replace("/*", "/_*").replace("??", "?_?")


def c_identifier(name: str) -> str:
    """``name`` as a C identifier: ASCII letters, digits and ``_``, not starting with a digit."""
    out = "".join(ch if (ch.isascii() and ch.isalnum()) else "_" for ch in name) or "robot"
    return "_" + out if out[0].isdigit() else out

