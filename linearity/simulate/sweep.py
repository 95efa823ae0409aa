"""Sweeps: vary a model parameter, or step through designs, and relate PI to LE (Fig. 3.5).

For every variant the arm is simulated (:func:`~linearity.simulate.run.simulate`) and its
Linearity Index computed; the Spearman rank correlation of (LE, PI) says whether PI falls as
LE falls, as the report found (ch. 3, METHOD.md §6).

Parameters are named in the report's way with a 1-based link number:

* ``M3`` — mass of link 3 (kg), moved with a **rule** that keeps the link consistent:
  ``scale`` (default): the whole 10-vector π₃ is multiplied by m/m₃ — centre of mass kept,
  inertia (about the CoM and about O₃) proportional to the mass, like a denser material;
  ``com-inertia``: centre of mass and inertia about the CoM kept, only the mass changes
  (a point mass added at the CoM). Under ``scale`` a zero mass removes the link entirely,
  so its joint has no inertia and cannot be simulated; such points are recorded with the
  reason and left out of the correlation.
* ``X3``, ``Y3``, ``Z3`` — centre-of-mass coordinate (m, link frame), mass and CoM inertia kept.
* ``XX3 … MZ3`` — one report-order entry of π (kg·m², kg·m) set directly, others kept;
  this can make the link physically inconsistent (then a warning is recorded).

LE defaults to :class:`linearity.index.LinearityIndex` over the robot's joint limits (for
ODTÜ-ASELSAN the shipped limits are the report's LE region); since LE is quadratic in π
and a parameter sweep keeps the kinematics, the index is built once and evaluated per π.
Pass ``le_fn(robot) -> float`` to use anything else.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from .. import params as P
from ..errors import UserError
from .run import simulate

RULES = ("scale", "com-inertia")
_PARAM = re.compile(r"^(XX|XY|XZ|YY|YZ|ZZ|MX|MY|MZ|M|X|Y|Z)(\d+)$")


def parse_values(text: str | Sequence[float], what: str = "--values") -> np.ndarray:
    """``"0:10:0.5"`` (start:stop:step, stop included) or ``"1,2,5"`` → array."""
    if not isinstance(text, str):
        return np.asarray(text, dtype=float).reshape(-1)
    from ..models import parse_number
    s = text.strip()
    if ":" in s:
        parts = s.split(":")
        if len(parts) != 3:
            raise UserError(f"{what}: '{text}' should be start:stop:step, e.g. 0:10:0.5")
        a, b, h = (parse_number(p, what) for p in parts)
        if h == 0 or (b - a) / h < 0:
            raise UserError(f"{what}: step {h:g} does not go from {a:g} to {b:g}")
        k = int(math.floor((b - a) / h + 1e-9))
        if k > 100000:
            raise UserError(f"{what}: {k + 1} values is too many")
        return a + h * np.arange(k + 1)
    from ..numbers import parse_list
    return parse_list(s, what)


def parse_param(name: str, robot) -> tuple[str, int]:
    """``"M3"`` → ``("M", 2)`` (kind, 0-based link); :class:`UserError` if unknown."""
    m = _PARAM.match(name.strip().upper())
    if not m:
        raise UserError(f"--param '{name}': use a report name with a link number, e.g. M3 (mass), "
                        "X3/Y3/Z3 (centre of mass), XX3, MX3 …")
    kind, j = m.group(1), int(m.group(2)) - 1
    if not 0 <= j < robot.n:
        raise UserError(f"--param '{name}': {robot.name} has links 1…{robot.n}")
    return kind, j


def vary(robot, param: str, value: float, rule: str = "scale"):
    """A copy of ``robot`` with parameter ``param`` set to ``value`` (see the module doc)."""
    if rule not in RULES:
        raise UserError(f"unknown mass rule '{rule}'; choose {', '.join(RULES)}")
    kind, j = parse_param(param, robot)
    pi = robot.pi.reshape(robot.n, P.N_PARAMS).copy()
    p = pi[j]
    value = float(value)
    if kind == "M":
        if value < 0:
            raise UserError(f"{param} = {value:g}: a mass cannot be negative")
        if rule == "scale":
            if p[9] <= 0:
                raise UserError(f"{param}: link {j + 1} has no mass to scale; use --rule com-inertia")
            if value == 0:
                raise UserError(f"{param} = 0 under the 'scale' rule removes link {j + 1} entirely "
                                f"(no mass, no inertia), so joint {j + 1} cannot be simulated; "
                                "use --rule com-inertia or a positive mass")
            pi[j] = p * (value / p[9])
        else:
            li = P.LinkInertia.from_report(p)
            pi[j] = P.report_vector(value, li.com, li.inertia_com)
            if value == 0:   # Inertia.FromDynamicParameters would divide 0/0 for the CoM
                out = robot.with_pi(pi.reshape(-1), name=f"{robot.name} {param}={value:g}")
                from .._pin import pin
                out.model.inertias[j + 1] = pin.Inertia(0.0, li.com, li.inertia_com)
                return out
    elif kind in ("X", "Y", "Z"):
        li = P.LinkInertia.from_report(p)
        com = li.com.copy()
        com["XYZ".index(kind)] = value
        pi[j] = P.report_vector(li.mass, com, li.inertia_com)
    else:
        pi[j, P.PARAM_NAMES.index(kind)] = value
    return robot.with_pi(pi.reshape(-1), name=f"{robot.name} {param}={value:g}")


def spearman(le: Sequence[float], pi: Sequence[float]) -> dict:
    """Spearman rank correlation of the finite (LE, PI) pairs: ``{"rho", "p_value", "n"}``;
    rho > 0 means PI falls as LE falls. ``rho`` is None with fewer than 3 pairs or a constant."""
    from scipy.stats import spearmanr
    le = np.asarray(le, dtype=float)
    pi = np.asarray(pi, dtype=float)
    ok = np.isfinite(le) & np.isfinite(pi)
    n = int(ok.sum())
    if n < 3 or np.ptp(le[ok]) == 0 or np.ptp(pi[ok]) == 0:
        return {"rho": None, "p_value": None, "n": n}
    r = spearmanr(le[ok], pi[ok])
    return {"rho": float(r.statistic), "p_value": float(r.pvalue), "n": n}


@dataclass
class SweepResult:
    """Rows of ``{label, value, LE, PI, final_error, limit_violations, error}`` and the
    Spearman correlation of LE and PI."""

    param: str | None
    rows: list[dict]
    correlation: dict
    rule: str | None = None
    settings: dict = field(default_factory=dict)

    @property
    def le(self) -> np.ndarray:
        return np.array([np.nan if r["LE"] is None else r["LE"] for r in self.rows], dtype=float)

    @property
    def pi(self) -> np.ndarray:
        return np.array([np.nan if r["PI"] is None else r["PI"] for r in self.rows], dtype=float)

    def summary(self) -> dict:
        return {"param": self.param, "rule": self.rule, "rows": self.rows,
                "spearman": self.correlation, "settings": self.settings}


def default_le_fn(robot) -> Callable:
    """``robot' ↦ LE(π')`` with the index built once for ``robot``'s kinematics and limits."""
    from ..index import LinearityIndex  # lazy: the lead's module
    idx = LinearityIndex(robot)
    return lambda r: float(idx.value(r.pi))


def _one(robot, label, value, controller_factory, reference, le_fn, sim_kwargs) -> dict:
    row: dict = {"label": label, "value": value, "LE": None, "PI": None, "final_error": None,
                 "settling_time": None, "limit_violations": 0, "stopped": None, "error": None}
    try:
        row["LE"] = float(le_fn(robot))
    except UserError as e:
        row["error"] = f"LE: {e}"
    try:
        res = simulate(robot, controller_factory(robot), reference, **sim_kwargs)
        row.update(PI=res.PI, final_error=res.final_error.tolist(), settling_time=res.settling_time,
                   limit_violations=len(res.limit_violations), stopped=res.stopped)
    except UserError as e:
        row["error"] = (row["error"] + "; " if row["error"] else "") + str(e)
    return row


def sweep_parameter(robot, param: str, values: Sequence[float], controller_factory: Callable,
                    reference, le_fn: Callable | None = None, rule: str = "scale",
                    progress: Callable[[int, int, str], None] | None = None,
                    **sim_kwargs) -> SweepResult:
    """Simulate ``robot`` with ``param`` at each of ``values`` and compute LE for each.

    ``controller_factory(robot) -> Controller`` builds the controller for each variant (a
    computed-torque controller must see the variant); ``reference``: a Reference or step
    targets; ``sim_kwargs`` go to :func:`simulate` (t_final, dt, method, rtol, atol …)."""
    values = np.asarray(values, dtype=float).reshape(-1)
    parse_param(param, robot)
    if le_fn is None:
        le_fn = default_le_fn(robot)
    rows = []
    for i, v in enumerate(values):
        if progress:
            progress(i, values.size, f"{param}={v:g}")
        try:
            variant = vary(robot, param, v, rule)
        except UserError as e:
            rows.append({"label": f"{param}={v:g}", "value": float(v), "LE": None, "PI": None,
                         "final_error": None, "settling_time": None, "limit_violations": 0,
                         "stopped": None, "error": str(e)})
            continue
        rows.append(_one(variant, f"{param}={v:g}", float(v), controller_factory, reference, le_fn, sim_kwargs))
    if progress:
        progress(values.size, values.size, "done")
    res = SweepResult(param=param, rows=rows, correlation={}, rule=rule,
                      settings={k: (v if np.isscalar(v) else None) for k, v in sim_kwargs.items()})
    res.correlation = spearman(res.le, res.pi)
    return res


def load_design(path, base):
    """A design for the robot ``base`` from a file: a URDF (same joints), or JSON holding a
    report-order π (10N numbers) as a list, as ``{"pi": […]}``, or as the ``parameters``
    list of a ``linearity optimize --json`` report (the ``after`` values)."""
    import json
    from pathlib import Path
    from ..models import load_robot
    path = Path(path)
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise UserError(f"cannot read design {path}: {e}") from None
        if isinstance(data, dict) and "pi" in data:
            pi = data["pi"]
        elif isinstance(data, dict) and isinstance(data.get("parameters"), list):
            pi = [p["after"] for p in data["parameters"]]
        elif isinstance(data, list):
            pi = data
        else:
            raise UserError(f"design {path}: expected a π list, {{\"pi\": […]}}, or an optimize report")
        try:
            pi = np.asarray(pi, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise UserError(f"design {path}: π must be numbers") from None
        return base.with_pi(pi, name=path.stem)
    robot = load_robot(str(path), lock=[], gravity=base.gravity)
    if robot.n != base.n or robot.joint_types != base.joint_types:
        raise UserError(f"design {path} has joints {robot.joint_types}; {base.name} has {base.joint_types}")
    return robot


def sweep_designs(designs: Sequence[tuple[str, object]], controller_factory: Callable, reference,
                  le_fn: Callable | None = None,
                  progress: Callable[[int, int, str], None] | None = None, base=None,
                  **sim_kwargs) -> SweepResult:
    """The same for a list of ``(label, Robot)`` designs (LE built per design unless ``le_fn``);
    an entry may also be ``(label, π)`` with a report-order 10N vector applied to ``base``."""
    rows = []
    for i, (label, robot) in enumerate(designs):
        if not hasattr(robot, "model"):
            if base is None:
                raise UserError(f"design '{label}' is a parameter vector: pass base=the robot")
            robot = base.with_pi(np.asarray(robot, dtype=float), name=str(label))
        if progress:
            progress(i, len(designs), str(label))
        fn = le_fn
        if fn is None:
            try:
                fn = default_le_fn(robot)
            except UserError as e:
                msg = str(e)
                fn = (lambda r, msg=msg: (_ for _ in ()).throw(UserError(msg)))
        rows.append(_one(robot, str(label), None, controller_factory, reference, fn, sim_kwargs))
    if progress:
        progress(len(designs), len(designs), "done")
    res = SweepResult(param=None, rows=rows, correlation={},
                      settings={k: (v if np.isscalar(v) else None) for k, v in sim_kwargs.items()})
    res.correlation = spearman(res.le, res.pi)
    return res
