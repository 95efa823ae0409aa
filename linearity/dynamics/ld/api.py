"""One call from a model (Robot or DH table) to printable LD equations."""
from __future__ import annotations

import contextlib
from collections.abc import Callable

import numpy as np
import symengine as se

from .chain import make_chain
from .dh import DHTable, dh_params_from_robot, table_from_robot
from .grouping import group
from .lagrange import Equations, derive
from .printing import Printer

SYMBOLIC = ("none", "kinematics", "inertia", "all")


def robot_equations(model, level: str = "semi", grouping: bool = False, symbolic: str = "none",
                    progress: Callable[[str], None] | None = None) -> tuple[Equations, Printer]:
    """Derive the equations of ``model`` (a :class:`linearity.model.robot.Robot` or a
    :class:`DHTable`) and a :class:`Printer` for them.

    ``symbolic``: which parameters stay symbols — ``none`` (the model's numbers),
    ``kinematics`` (α, a, S), ``inertia`` (the 10N inertial parameters), ``all``.  A bare DH
    table has no inertial numbers, so its inertia is always symbolic.  Gravity is printed
    as ``g`` times the model's unit gravity direction (in ``B_0``)."""
    if symbolic not in SYMBOLIC:
        raise ValueError(symbolic)
    if isinstance(model, DHTable):
        table, robot = model, None
        pi_dh = None
        g_base = np.array([0.0, 0.0, -9.81])
    else:
        robot = model
        table = table_from_robot(robot)
        pi_dh = dh_params_from_robot(robot, table)
        g_base = robot.gravity
    sym_kin = symbolic in ("kinematics", "all")
    sym_in = symbolic in ("inertia", "all") or pi_dh is None
    base = make_chain(table, symbolic_kinematics=sym_kin, symbolic_inertia=True)
    names = [str(s) for s in base.pi]
    defaults = {}
    if pi_dh is not None:
        defaults.update({nm: float(v) for nm, v in zip(names, pi_dh)})
    for i, j in enumerate(table.joints, start=1):
        from .chain import twist_name
        tn = twist_name(table.n, i)
        for key, nm in (("alpha", f"AL{tn}"), ("a", f"A{tn}"), ("S", f"S{i}{i}"), ("theta", f"t{i}")):
            v = getattr(j, key)
            with contextlib.suppress(TypeError, ValueError):
                defaults[nm] = float(v)
    if grouping:
        pi_g, params = group(base)
        import math
        env = {se.Symbol(k): v for k, v in defaults.items() if k in names}
        kin = {}
        for k, v in defaults.items():
            if k.startswith("AL"):
                kin[se.Symbol("C_" + k)] = math.cos(v)
                kin[se.Symbol("S_" + k)] = math.sin(v)
            elif k.startswith("t"):
                kin[se.Symbol("C_T" + k[1:])] = math.cos(v)
                kin[se.Symbol("S_T" + k[1:])] = math.sin(v)
            elif k not in names:
                kin[se.Symbol(k)] = v
        gdefaults = {}
        for p in params:
            with contextlib.suppress(RuntimeError, TypeError):
                gdefaults[p.name] = float(p.expr.xreplace({**env, **kin}))
        defaults.update(gdefaults)
        if sym_in:
            pi = pi_g
        else:  # numeric inertia: each grouped parameter is its combination (kinematics may be symbols)
            expr = {p.name: p.expr for p in params}
            pi = [se.Integer(0) if e == 0 else se.expand(expr[str(e)].xreplace(env)) for e in pi_g]
    else:
        pi = base.pi if sym_in or pi_dh is None else [se.RealDouble(float(v)) if float(v) != 0 else se.Integer(0)
                                                      for v in pi_dh]
    chain = make_chain(table, symbolic_kinematics=sym_kin, pi_symbols=pi)
    if robot is not None and robot.springs:
        from .springs_ld import spring_energy
        springs_U = spring_energy(chain, table, robot.springs)
    else:
        springs_U = None
    eq = derive(chain, level, springs_U=springs_U, progress=progress, grouping=grouping)
    offsets = [float(j.theta) if j.kind == "revolute" else float(j.S) for j in table.joints] \
        if table.is_numeric() or not sym_kin else [0.0] * table.n
    if sym_kin:
        offsets = [0.0] * table.n  # t_i is the DH angle itself
    name = table.name if robot is None else robot.name
    pr = Printer(eq, name=name, defaults=defaults, gravity_B0=table.base_R.T @ g_base, offsets=offsets)
    return eq, pr
