"""Sweeps: vary a model parameter, or step through designs, and relate PI to LE (Fig. 3.5).

For every variant the arm is simulated (:func:`~linearity.simulation.run.simulate`) and its
Linearity Index computed; the Spearman rank correlation of (LE, PI) says whether PI falls as
LE falls, as the report found (ch. 3, docs/method.md §6).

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

LE defaults to :class:`linearity.index.le.LinearityIndex` over the robot's joint limits (for
ODTÜ-ASELSAN the shipped limits are the report's LE region); since LE is quadratic in π
and a parameter sweep keeps the kinematics, the index is built once and evaluated per π.
Pass ``le_fn(robot) -> float`` to use anything else.
"""
from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._util.errors import UserError
from .._util.result import Result
from ..model import params as P
from .run import simulate

RULES = ("scale", "com-inertia")
#: Imported by the first simulation, lazily: worker processes import them before their first
#: point (:func:`linearity._util.parallel.ordered_map`), while the first points run here.
WORKER_IMPORTS = ("scipy.integrate", "linearity.simulation.friction", "linearity.model.actuators")
#: Values a ``--values`` range may expand to at all (sweeps past :data:`MAX_POINTS` need force).
MAX_VALUES = 1_000_000
_PARAM = re.compile(r"^(XX|XY|XZ|YY|YZ|ZZ|MX|MY|MZ|M|X|Y|Z)(\d+)$")


def parse_values(text: str | ArrayLike, what: str = "--values") -> np.ndarray:
    """``"0:10:0.5"`` (start:stop:step, stop included) or ``"1,2,5"`` → array."""
    if not isinstance(text, str):
        return np.asarray(text, dtype=float).reshape(-1)
    from ..model.robot import parse_number
    s = text.strip()
    if ":" in s:
        parts = s.split(":")
        if len(parts) != 3:
            raise UserError(f"{what}: '{text}' should be start:stop:step, e.g. 0:10:0.5")
        a, b, h = (parse_number(p, what) for p in parts)
        if h == 0 or (b - a) / h < 0:
            raise UserError(f"{what}: step {h:g} does not go from {a:g} to {b:g}")
        k = (b - a) / h + 1e-9
        if not math.isfinite(k) or k >= MAX_VALUES:
            raise UserError(f"{what}: '{text}' gives {k + 1:.3g} values; at most {MAX_VALUES} "
                            f"(and more than {MAX_POINTS} need --force)")
        k = math.floor(k)
        return a + h * np.arange(k + 1)
    from .._util.numbers import parse_list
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
                from .._util.pin import pin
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


def spearman(le: ArrayLike, pi: ArrayLike) -> dict:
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
class SweepResult(Result):
    """Rows of ``{label, value, LE, PI, final_error, limit_violations, error}`` and the
    Spearman correlation of LE and PI."""

    text_renderer = "linearity.present.text:sweep_text"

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

    def to_dict(self) -> dict:
        """JSON-ready: the swept parameter, the rule, one row per point, Spearman ρ, settings."""
        return {"param": self.param, "rule": self.rule, "rows": self.rows,
                "spearman": self.correlation, "settings": self.settings}



class IndexLE:
    """``robot' ↦ LE(π')``: the index's quadratic form ``[π;1]ᵀ[[Q, b],[bᵀ, c]][π;1]`` (clipped
    at 0 like :meth:`LinearityIndex.value`), holding only Q, b, c so that it is small to send
    to worker processes (``--jobs``)."""

    def __init__(self, index):
        Q, b = np.asarray(index.Q, dtype=float), np.asarray(index.b, dtype=float).reshape(-1)
        self.Qt = np.block([[Q, b[:, None]], [b[None, :], np.array([[float(index.c)]])]])

    def __call__(self, robot) -> float:
        pi = np.asarray(robot.pi, dtype=float).reshape(-1)
        if pi.size + 1 != self.Qt.shape[0]:
            raise UserError(f"{robot.name} has {pi.size} parameters; the index has {self.Qt.shape[0] - 1}")
        p = np.append(pi, 1.0)
        return float(max(p @ self.Qt @ p, 0.0))


def default_le_fn(robot) -> IndexLE:
    """``robot' ↦ LE(π')`` with the index built once for ``robot``'s kinematics and limits."""
    from ..index.le import LinearityIndex  # lazy: keeps the sweep's import light
    return IndexLE(LinearityIndex(robot))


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


@dataclass
class _PointTask:
    """What every sweep point shares (sent once to each worker with ``--jobs``)."""

    robot: object
    param: str
    rule: str
    controller_factory: Callable
    reference: object
    le_fn: Callable
    sim_kwargs: dict


def _point_row(task: _PointTask, value: float) -> dict:
    label = f"{task.param}={value:g}"
    try:
        variant = vary(task.robot, task.param, value, task.rule)
    except UserError as e:
        return {"label": label, "value": float(value), "LE": None, "PI": None,
                "final_error": None, "settling_time": None, "limit_violations": 0,
                "stopped": None, "error": str(e)}
    return _one(variant, label, float(value), task.controller_factory, task.reference, task.le_fn,
                task.sim_kwargs)


#: Sweep points allowed without ``force`` (``--force``): beyond, the first point is timed and
#: the refusal gives the estimated total.
MAX_POINTS = 1000


def _check_count(n: int, row: Callable[[int], dict], force: bool, jobs: int, what: str) -> None:
    """Refuse ``n`` points past :data:`MAX_POINTS` unless ``force``: time the first point that
    simulates (at most the first 5; a refused value costs nothing) for the estimate."""
    if n <= MAX_POINTS or force:
        return
    import time
    t = 0.0
    for i in range(min(n, 5)):
        t0 = time.perf_counter()
        r = row(i)
        t = max(t, time.perf_counter() - t0)
        if r.get("error") is None:
            break
    total = t * n / max(jobs, 1)
    est = f"{total:.0f} s" if total < 120 else (f"{total / 60:.0f} min" if total < 7200 else f"{total / 3600:.1f} h")
    raise UserError(f"{n} {what} is past the cap of {MAX_POINTS}: one took {t:.3g} s, so all "
                    f"would take about {est}; use fewer values or pass --force")


def _progress_adapter(progress, labels: list[str]):
    """The ordered map's (done, total) and (i, row) callbacks → ``progress(done, total, label)``."""
    if progress is None:
        return None, None
    state = {"label": ""}

    def on_result(i: int, row) -> None:
        state["label"] = labels[i]

    def bar(done: int, total: int) -> None:
        progress(done, total, state["label"])
    return bar, on_result


def sweep_parameter(robot, param: str, values: ArrayLike, controller_factory: Callable,
                    reference, le_fn: Callable | None = None, rule: str = "scale",
                    progress: Callable[[int, int, str], None] | None = None, *,
                    jobs: int | None = 1, scheduler=None, force: bool = False,
                    **sim_kwargs) -> SweepResult:
    """Simulate ``robot`` with ``param`` at each of ``values`` and compute LE for each.

    ``controller_factory(robot) -> Controller`` builds the controller for each variant (a
    computed-torque controller must see the variant); ``reference``: a Reference or step
    targets; ``sim_kwargs`` go to :func:`simulate` (t_final, dt, method, rtol, atol …).
    ``progress(done, total, label)`` as points finish.  ``jobs``/``scheduler``: run the points
    on local processes or a Dask cluster (:func:`linearity._util.parallel.ordered_map`; the
    factory, reference and ``le_fn`` must then be picklable); the rows are those of the serial
    run, in the same order.  More than :data:`MAX_POINTS` points need ``force``, which also
    lifts each simulation's caps (:func:`linearity.simulation.simulate`)."""
    from .._util.parallel import check_jobs, ordered_map
    values = np.asarray(values, dtype=float).reshape(-1)
    parse_param(param, robot)
    jobs = check_jobs(jobs, scheduler)
    if le_fn is None:
        le_fn = default_le_fn(robot)
    task = _PointTask(robot, param, rule, controller_factory, reference, le_fn, dict(sim_kwargs, force=force))
    _check_count(values.size, lambda i: _point_row(task, float(values[i])), force, jobs, "sweep points")
    labels = [f"{param}={v:g}" for v in values]
    bar, on_result = _progress_adapter(progress, labels)
    rows = ordered_map(_point_row, [float(v) for v in values], shared=task, jobs=jobs,
                       scheduler=scheduler, progress=bar, on_result=on_result)
    res = SweepResult(param=param, rows=rows, correlation={}, rule=rule,
                      settings={k: (v if np.isscalar(v) else None) for k, v in sim_kwargs.items()})
    res.correlation = spearman(res.le, res.pi)
    return res


def load_design_robot(path, base):
    """A design for the robot ``base`` from a file: a URDF (same joints), or JSON holding a
    report-order π (10N numbers) as a list, as ``{"pi": […]}``, or as the ``parameters``
    list of a ``linearity optimize --json`` report (the ``after`` values)."""
    import json
    from pathlib import Path

    from ..model.robot import load_robot
    path = Path(path)
    if path.suffix.lower() == ".json":
        from .._util.reading import read_input_text
        try:
            data = json.loads(read_input_text(path, "design"))
        except RecursionError:
            raise UserError(f"design {path} is nested too deeply") from None
        except ValueError as e:  # UserError included
            raise UserError(str(e) if isinstance(e, UserError) else f"cannot read design {path}: {e}") from None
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
        except OverflowError:  # an integer of hundreds of digits
            raise UserError(f"design {path}: a number of π is beyond ±1.8e308") from None
        return base.with_pi(pi, name=path.stem)
    robot = load_robot(str(path), lock=list(base.locked), gravity=base.gravity)
    diff = kinematic_difference(robot, base)
    if diff:
        raise UserError(f"design {path} is not a design of {base.name}: {diff}")
    return robot


def kinematic_difference(robot, base, tol: float = 1e-9) -> str | None:
    """What makes ``robot`` another robot than ``base`` (a design may change inertial
    parameters only): joint count, names, types and axes, the tree, joint placements
    (m, rad; to ``tol``) and limits — the first difference as text, or None."""
    if robot.n != base.n:
        return f"{robot.n} joints, not {base.n}"
    if list(robot.joint_names) != list(base.joint_names):
        k = next(i for i, (a, b) in enumerate(zip(robot.joint_names, base.joint_names)) if a != b)
        return f"joint {k + 1} is '{robot.joint_names[k]}', not '{base.joint_names[k]}'"
    ma, mb = robot.model, base.model
    for k in range(1, mb.njoints):
        name = base.joint_names[k - 1]
        ja, jb = ma.joints[k], mb.joints[k]
        if ja.shortname() != jb.shortname():
            return f"joint '{name}' is {ja.shortname()}, not {jb.shortname()}"
        for attr in ("axis",):
            va, vb = getattr(ja, attr, None), getattr(jb, attr, None)
            if va is not None and vb is not None and not np.allclose(va, vb, rtol=0, atol=tol):
                return f"joint '{name}' has axis {np.round(va, 6).tolist()}, not {np.round(vb, 6).tolist()}"
        if ma.parents[k] != mb.parents[k]:
            return f"joint '{name}' hangs from joint {ma.parents[k]}, not {mb.parents[k]}"
        Ha, Hb = ma.jointPlacements[k].homogeneous, mb.jointPlacements[k].homogeneous
        if not np.allclose(Ha, Hb, rtol=0, atol=tol):
            dp = float(np.linalg.norm(Ha[:3, 3] - Hb[:3, 3]))
            ang = float(np.arccos(np.clip((np.trace(Ha[:3, :3].T @ Hb[:3, :3]) - 1) / 2, -1, 1)))
            return (f"joint '{name}' is placed differently ({dp:.3g} m and {ang:.3g} rad from "
                    f"its place in {base.name})")
    for what, a, b in (("lower", robot.lower, base.lower), ("upper", robot.upper, base.upper)):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        same = (a == b) | (np.isclose(a, b, rtol=0, atol=tol))
        if not np.all(same):
            k = int(np.argmin(same))
            return f"joint '{base.joint_names[k]}' has the {what} limit {a[k]:g}, not {b[k]:g}"
    if list(robot.joint_types) != list(base.joint_types):
        return f"joints {robot.joint_types}, not {base.joint_types}"
    return None


@dataclass
class _DesignTask:
    """What every design shares (sent once to each worker): the controller factory, the
    reference, the simulation settings and the LE functions — ``le_fn``, or the quadratic forms
    (:class:`IndexLE`) built here once per distinct index, so that no worker compiles one."""

    controller_factory: Callable
    reference: object
    le_fn: Callable | None
    sim_kwargs: dict
    #: the distinct indexes of the designs (an item's third entry picks one), or an error text
    le_fns: list = field(default_factory=list)


def _raise_le(msg: str, robot):
    raise UserError(msg)


def _design_row(task: _DesignTask, item: tuple) -> dict:
    label, robot = item[0], item[1]
    fn = task.le_fn
    if fn is None:
        k = item[2] if len(item) > 2 else None
        if k is not None:
            fn = task.le_fns[k]
            if isinstance(fn, str):
                from functools import partial
                fn = partial(_raise_le, fn)
        else:
            try:
                fn = default_le_fn(robot)
            except UserError as e:
                from functools import partial
                fn = partial(_raise_le, str(e))
    return _one(robot, str(label), None, task.controller_factory, task.reference, fn, task.sim_kwargs)


def _shared_indexes(robots: Sequence) -> tuple[list, list[int]]:
    """The index of every design as its quadratic form, each distinct one once: ``(forms,
    which)`` with ``forms[which[i]]`` the :class:`IndexLE` of ``robots[i]`` (or the text of the
    :class:`UserError` that building it raised).  The designs of one robot share one form, so
    the workers get it once instead of compiling an index per design."""
    forms: list = []
    which: list[int] = []
    for robot in robots:
        try:
            f: IndexLE | str = default_le_fn(robot)
        except UserError as e:
            f = str(e)
        for k, g in enumerate(forms):
            if (isinstance(f, str) and f == g) or (isinstance(f, IndexLE) and isinstance(g, IndexLE)
                                                   and f.Qt.shape == g.Qt.shape
                                                   and np.array_equal(f.Qt, g.Qt)):
                which.append(k)
                break
        else:
            which.append(len(forms))
            forms.append(f)
    return forms, which


def sweep_designs(designs: Sequence[tuple[str, object]], controller_factory: Callable, reference,
                  le_fn: Callable | None = None,
                  progress: Callable[[int, int, str], None] | None = None, base=None, *,
                  jobs: int | None = 1, scheduler=None, force: bool = False,
                  **sim_kwargs) -> SweepResult:
    """The same for a list of ``(label, Robot)`` designs; an entry may also be ``(label, π)``
    with a report-order 10N vector applied to ``base``.
    ``jobs``/``scheduler``/``force`` as for :func:`sweep_parameter`.  Without ``le_fn``, LE is
    each design's Linearity Index, built here as its quadratic form (:class:`IndexLE`), once
    for all the designs of one robot and sent once to each worker; a task is then a design."""
    from .._util.parallel import check_jobs, ordered_map
    jobs = check_jobs(jobs, scheduler)
    items: list[tuple] = []
    for label, robot in designs:
        if not hasattr(robot, "model"):
            if base is None:
                raise UserError(f"design '{label}' is a parameter vector: pass base=the robot")
            robot = base.with_pi(np.asarray(robot, dtype=float), name=str(label))
        items.append((str(label), robot))
    task = _DesignTask(controller_factory, reference, le_fn, dict(sim_kwargs, force=force))
    if le_fn is None and items:   # LE is quadratic in π: one form per robot, not one index per design
        task.le_fns, which = _shared_indexes([robot for _, robot in items])
        items = [(label, robot, k) for (label, robot), k in zip(items, which)]
    if items:
        _check_count(len(items), lambda i: _design_row(task, items[i]), force, jobs, "designs")
    bar, on_result = _progress_adapter(progress, [it[0] for it in items])
    rows = ordered_map(_design_row, items, shared=task, jobs=jobs, scheduler=scheduler,
                       progress=bar, on_result=on_result)
    res = SweepResult(param=None, rows=rows, correlation={},
                      settings={k: (v if np.isscalar(v) else None) for k, v in sim_kwargs.items()})
    res.correlation = spearman(res.le, res.pi)
    return res
