"""The whole design chain as one library call: ``optimize(spec, out)``.

Specification → robot → Linearity Index (``spec.index_options(robot)``: region, weights,
targets, designed springs) → problem → IPOPT → (springs with free attachment points: the
exchange step, below) → report → files (``report.json``, the optimised URDF,
``springs.toml``, figures), with the written files reloaded and checked to give the reported
LE to 1e-9.  ``linearity optimize`` and the design studies are thin callers.

Exchange step.  The realism limits of a spring with free attachment points (largest force
``k·l``, largest length ``l`` over the whole region) are imposed at a grid of sample
configurations (:func:`linearity.model.springs.sample_configurations`).  After each solve the
largest length of every such spring is searched over the region
(:func:`linearity.model.springs.length_max`); where a limit is exceeded by more than 1e-6
(relative), that configuration joins the samples, the limit imposed at the samples is
tightened by the ratio found (limit / largest value), and the design is solved again from the
best design found (one warm start; at most ``MAX_EXCHANGE`` rounds).  The starts of every
round are kept in the result (``starts``, ``spread``).  The report gives the largest force and length found at the
end, and any violation left.

Geometry limits (:mod:`linearity.design.geometry`) join the same loop: the configurations of
every violated distance found by the region search (at every payload level) join the clearance
samples, the planes are refreshed at the design found, and a warm-started round that IPOPT finds
infeasible is solved again from the design file's starts.  ``res.exchange`` records the rounds
and why the loop stopped early; ``report["limits_check"]`` (:func:`~linearity.design.geometry.limits_verdict`)
says whether every limit holds.
"""
from __future__ import annotations

import json
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._util.errors import InfeasibleDesignError, UserError
from .._util.result import Result
from .geometry import geometry_violations
from .loads import JOINT_LOAD_CHECK, JOINT_LOAD_SAMPLES, JOINT_ROW_MARGIN, KIND, exchange_configurations, level_maxima
from .parts import HOOK_ROUNDS, choose, fixed_rate_spec, realise_springs, refit_hooks, spring_catalogue, write_bom_csv
from .report import report_dict
from .solve import solve_design
from .spec import DesignSpec, build_index, load_design, parse_design
from .urdf_out import write_urdf
from .variables import build_problem

#: rounds of the exchange step for sampled spring limits
MAX_EXCHANGE = 6
#: relative tolerance of the spring limits at the final check
LIMIT_RTOL = 1e-6


if TYPE_CHECKING:
    from .solve import DesignResult


@dataclass
class DesignRun(Result):
    """What :func:`optimize` did: the :class:`~linearity.design.solve.DesignResult`, its report
    (JSON-ready, ``to_dict()``) and the files written (``{kind: path}``).  The result's figures a
    caller reads most are properties here; everything else is ``run.result``'s."""

    text_renderer = "linearity.present.text:design_run_text"

    result: DesignResult
    report: dict
    files: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The design report (``report.json``)."""
        return self.report

    @property
    def status(self) -> str:
        """IPOPT's status of the best start."""
        return self.result.status

    @property
    def le_before(self) -> float:
        """LE of the robot as published (or the objective before: expected LE with a payload)."""
        return self.result.le_before

    @property
    def le_after(self) -> float:
        """LE of the design found."""
        return self.result.le_after

    @property
    def reduction_pct(self) -> float:
        """How much lower LE is after the design (%)."""
        return self.result.reduction_pct

    @property
    def pi_after(self) -> np.ndarray:
        """The inertial parameters after the design (report order, 10 per link)."""
        return self.result.pi_after

    @property
    def robot_after(self):
        """The robot with the design applied."""
        return self.result.robot_after

    @property
    def time_s(self) -> float:
        """IPOPT's wall time over all starts (s)."""
        return self.result.time_s

    @property
    def spread(self) -> dict:
        """The starts' spread (best, worst, median LE, how many reached the best)."""
        return self.result.spread

    @property
    def certificate(self) -> dict:
        """The optimality certificate (convex or not, global or best of the starts)."""
        return self.result.certificate

    def bodies(self) -> list[dict]:
        """The bolt-on bodies found (:meth:`DesignResult.bodies`)."""
        return self.result.bodies()

    def springs(self, level: int = 0) -> list[dict]:
        """The springs found at payload level ``level`` (:meth:`DesignResult.springs`)."""
        return self.result.springs(level)


def load_spec(spec):
    """A :class:`~linearity.design.spec.DesignSpec` from itself, a path, or a dict holding the
    design file's tables; :class:`UserError` for anything else."""
    if isinstance(spec, (str, Path)):
        return load_design(spec)
    if isinstance(spec, dict):
        return parse_design(spec, source="<design dict>")
    if not isinstance(spec, DesignSpec):
        raise UserError(f"expected a design (a DesignSpec, a design file path or a dict of its tables), "
                        f"got {type(spec).__name__}")
    return spec


def solve(spec, robot=None, index=None, multistart: int | None = None,
          progress: Callable[[str], None] | None = None, *, bar=None, final_check: bool = True, **solve_options):
    """Load the robot and index for ``spec`` (unless given), build, solve, and run the exchange
    step for sampled spring limits.  Returns the :class:`~linearity.design.solve.DesignResult`.

    ``solve_options`` go to :func:`~linearity.design.solve.solve_design` (``jobs``,
    ``scheduler``, ``force``); ``bar``: a per-start progress callback (TTY bars).
    ``final_check = False``: the exchange step's quick search only, not the final dense check
    of the geometry limits (the continuous stage of a design with catalogue parts, whose design
    is solved again, and checked, with the parts)."""
    from ..model.robot import load_robot

    spec = load_spec(spec)
    if robot is None:
        robot = load_robot(spec.model, lock=spec.lock, gravity=spec.gravity)
    if robot.coupling is not None:       # a standalone mimic gripper stays coupled by default
        robot.require_uncoupled("a design")
    if index is None:
        if progress:
            progress("building the Linearity Index")
        index = build_index(spec, robot)
    samples: dict[int, list] = {}
    scales: dict[int, float] = {}
    problem = build_problem(spec, robot, index)
    if progress:
        progress(f"solving: {problem.n_vars} variables, {len(problem.constraints)} constraints"
                 + ("" if problem.convex else f", {multistart or spec.multistart} starts"))
    geo: dict = {"lin": {}, "samples": {}}
    res = _first_solve(problem, spec, robot, index, geo, multistart, bar, solve_options, progress)
    geometric = any(sp.geometric or sp.min_length is not None for sp in spec.springs)
    relinearise = any(rec["free_points"] and rec["spec"].clearance is not None for rec in problem.springs)
    rounds, stopped = 0, None
    for _ in range(MAX_EXCHANGE):
        worst = _limit_violations(res)
        dense = final_check and not relinearise      # a round that re-solves anyway: its successor is checked
        gworst = (geometry_violations(res, full=False) or (geometry_violations(res) if dense else [])) \
            if geometric else []
        jworst = exchange_configurations(res)
        if not worst and not gworst and not jworst and not relinearise:
            break
        relinearise = False
        geo.setdefault("joint_loads", []).extend(jworst)
        for s_idx, q, ratio in worst:
            samples.setdefault(s_idx, []).append(q)
            scales[s_idx] = scales.get(s_idx, 1.0) * ratio
        for key, qg in gworst:
            if isinstance(key, str) and key.startswith("foot:"):   # a bracket over a pocket of the mesh
                geo.setdefault("mesh_feet", set()).add(key[5:])
            elif qg is not None:
                geo["samples"].setdefault(key, []).append(qg)
        geo["lin"] = res.variables
        if progress:
            progress(f"spring limits: {len(worst) + len(gworst) + len(jworst)} configuration(s) added, clearance "
                     "planes refreshed at the design found, solving again")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            problem = build_problem(spec, robot, index, spring_samples=samples, spring_scales=scales,
                                    geometry_state=geo)
        starts = multistart
        problem.spec_x0 = problem.x0.copy()
        if res.problem.names == problem.names:   # refine the best design found: one warm start
            problem.x0 = np.clip(res.x, problem.lbx, problem.ubx)
            starts = 1
        previous = res
        rounds += 1
        try:
            res = _solve_round(problem, starts, multistart, bar, solve_options)
        except InfeasibleDesignError as e:
            if not gworst and not geo["samples"] and not jworst:
                raise
            # the refreshed geometry planes admit no design: keep the last one (its check in the
            # report shows what is left)
            stopped = f"geometry exchange stopped: {str(e).split(': ', 1)[-1]}"
            previous.warnings.append(stopped)
            res = previous
            break
        res.starts = previous.starts + res.starts
    else:
        if _limit_violations(res) or (geometric and geometry_violations(res)) or exchange_configurations(res):
            stopped = f"geometry exchange stopped after {MAX_EXCHANGE} rounds with limits still violated"
            res.warnings.append(stopped)
    res.exchange = {"rounds": rounds, "max_rounds": MAX_EXCHANGE, "stopped": stopped}
    out = _without_unused_masses(res, spec, robot, index, samples, scales, geo, bar, solve_options)
    _count_every_start(out, rounds if out is res else rounds + 1)
    if getattr(spec, "max_joint_load", None) is not None:
        out.joint_load = joint_load_cost(out, bar, **solve_options)
    return out


def joint_load_cost(res, bar=None, **solve_options) -> dict | None:
    """``[constraints] max_joint_load`` (:mod:`linearity.design.loads`): the LE the limit costs
    (the minimised value: LE, or the expected LE over the payload).  With a row of the limit
    active at the design, the same problem without those rows is solved once from the design
    found (a warm start: the global optimum of a convex problem, a local one otherwise); None
    without the limit."""
    import dataclasses

    pr = res.problem
    lim = getattr(pr.spec, "max_joint_load", None)
    rows = [k for k, c in enumerate(pr.constraints) if c.kind == KIND]
    if lim is None:
        return None

    def value(r) -> float:   # the minimised value: LE, or the expected LE over the payload
        return float(r.objective if r.objective is not None else r.le_after)
    out: dict[str, Any] = {"limit": lim, "rows": len(rows), "samples": JOINT_LOAD_SAMPLES,
                           "largest": [dict(item, level=lev + 1)
                                       for lev in range(len(pr.level_sigma) if pr.adjusted else 1)
                                       for item in level_maxima(res, lev)],
                           "of": "LE" if res.objective is None else "the minimised objective (expected LE)",
                           "LE_with_limit": value(res), "LE_without_limit": value(res), "cost": 0.0,
                           "cost_pct": 0.0, "active": False,
                           "method": (f"rows |F_joint(q)|² ≤ ((1 − {JOINT_ROW_MARGIN:g}) max_joint_load)² at "
                                      f"{JOINT_LOAD_SAMPLES} Sobol configurations and the exchange step's worst; "
                                      f"checked over {JOINT_LOAD_CHECK} random configurations and the corners, the "
                                      "worst polished locally")}
    if not rows:
        return out
    g = np.asarray(pr.functions()[2](res.x), float).reshape(-1)[rows]
    ub = np.array([pr.constraints[k].ub for k in rows])
    if not np.any(g >= ub * (1 - 1e-6)):
        return out
    relaxed = dataclasses.replace(pr, constraints=[dataclasses.replace(c, ub=np.inf) if c.kind == KIND else c
                                                   for c in pr.constraints])
    relaxed.x0 = np.asarray(res.x, float).copy()
    try:
        free = solve_design(relaxed, multistart=1, progress=bar, **solve_options)
    except InfeasibleDesignError:   # pragma: no cover - the design found is feasible for it
        return out
    with_, without = value(res), value(free)
    out.update({"active": True, "LE_without_limit": without, "cost": with_ - without,
                "cost_pct": 100.0 * (with_ / without - 1.0) if without > 0 else 0.0})
    return out


def _without_unused_masses(res, spec, robot, index, samples, scales, geo, bar, solve_options):
    """A spring left unused (k ≈ 0 at every level: not built, left out of springs.toml) adds no
    mass: the design is solved again without its mass (warm start from the design found)."""
    from dataclasses import replace

    pr = res.problem
    n_lev = len(pr.level_sigma) if pr.adjusted else 1
    unused = [k for k, rec in enumerate(pr.springs)
              if rec["spec"].mass > 0 and not any(res.springs(lev)[k]["used"] for lev in range(n_lev))]
    if not unused:
        return res
    names = [pr.springs[k]["spec"].name for k in unused]
    spec2 = replace(spec, springs=[replace(sp, mass=0.0) if k in unused else sp for k, sp in enumerate(spec.springs)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        problem = build_problem(spec2, robot, index, spring_samples=samples, spring_scales=scales,
                                geometry_state=geo)
    if problem.names != pr.names:   # pragma: no cover - only masses changed
        return res
    problem.spec_x0 = problem.x0.copy()
    problem.x0 = np.clip(res.x, problem.lbx, problem.ubx)
    try:
        out = _solve_round(problem, 1, 1, bar, solve_options)
    except InfeasibleDesignError:
        res.warnings.append(f"spring(s) {', '.join(names)} unused, but the design without their mass is "
                            "infeasible: their mass is kept")
        return res
    out.starts = res.starts + out.starts
    out.exchange = dict(res.exchange)
    out.warnings.append(f"spring(s) {', '.join(names)} unused (k ≈ 0, not built): solved again without their "
                        f"mass (LE {res.le_after:.6g} with it)")
    return out


#: times the geometry planes are recomputed at IPOPT's least infeasible point before a design
#: is given up as infeasible
REFINE_ROUNDS = 2


def _first_solve(problem, spec, robot, index, geo: dict, multistart, bar, solve_options, progress):
    """The first solve; when IPOPT finds no feasible design and the problem has linearised
    geometry rows (planes computed at the design file's starts), the planes are recomputed at
    IPOPT's least infeasible point and the design solved again from it (≤ :data:`REFINE_ROUNDS`
    times; the exchange state ``geo`` keeps that linearisation point) before giving up."""
    try:
        return solve_design(problem, multistart=multistart, progress=bar, **solve_options)
    except InfeasibleDesignError as e:
        first, x = e, getattr(e, "x", None)
    if x is None or not any(c.kind == "geometry" for c in problem.constraints):
        raise first
    for attempt in range(REFINE_ROUNDS):
        if progress:
            progress(f"no feasible design with the planes at the starts: recomputing them at IPOPT's least "
                     f"infeasible point ({attempt + 1}/{REFINE_ROUNDS})")
        geo["lin"] = {nm: float(v) for nm, v in zip(problem.names, x)}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            refined = build_problem(spec, robot, index, geometry_state=geo)
        if refined.names != problem.names:   # pragma: no cover - the same variables
            raise first
        refined.x0 = np.clip(x, refined.lbx, refined.ubx)
        try:
            res = solve_design(refined, multistart=1, progress=bar, **solve_options)
        except InfeasibleDesignError as e:
            x = getattr(e, "x", x)
            continue
        res.warnings.append(f"the first solve found no feasible design (planes at the starts); refined: the "
                            f"planes recomputed at IPOPT's least infeasible point ({attempt + 1} time(s))")
        return res
    raise InfeasibleDesignError(f"{first}; refined: the geometry planes recomputed {REFINE_ROUNDS} times at "
                                "IPOPT's least infeasible point, still no feasible design") from None


def _count_every_start(res, rounds: int) -> None:
    """The optimality note counts the starts of every exchange round, as the spread does (the
    last round alone is one warm start): one start count in the report."""
    if rounds and not res.certificate.get("convex", True):
        res.certificate["note"] = re.sub(r"best of \d+ starts", f"best of {len(res.starts)} starts over "
                                         f"{rounds + 1} solves", res.certificate.get("note", ""))


def _solve_round(problem, starts, multistart, bar, solve_options):
    """One exchange round: the warm start from the last design; when IPOPT finds that start's
    problem infeasible (a refreshed plane far from it), the design file's starts again."""
    try:
        return solve_design(problem, multistart=starts, progress=bar, **solve_options)
    except InfeasibleDesignError:
        if starts != 1:
            raise
    problem.x0 = problem.spec_x0.copy()
    return solve_design(problem, multistart=multistart, progress=bar, **solve_options)


def _limit_violations(res) -> list[tuple[int, list, float]]:
    """``(spring index, configuration of the largest length, limit/value ratio < 1)`` for every
    sampled spring whose limits are exceeded over the region."""
    worst: dict[int, tuple[int, list, float]] = {}
    pr = res.problem
    for lev in range(len(pr.level_sigma) if pr.adjusted else 1):   # every payload level's springs
        for s_idx, (rec, sp) in enumerate(zip(pr.springs, res.springs(lev))):
            if rec["samples"] is None:
                continue
            ratios = [1.0]
            if sp["limit_force"] is not None and sp["max_force"] > 0:
                ratios.append(sp["limit_force"] / sp["max_force"])
            if sp["limit_length"] is not None and sp["max_length"] > 0:
                ratios.append(sp["limit_length"] / sp["max_length"])
            r = min(ratios)
            if r < 1 - LIMIT_RTOL and (s_idx not in worst or r < worst[s_idx][2]):
                worst[s_idx] = (s_idx, sp["q_at_max_length"], r)
    return list(worst.values())


def optimize(spec, out: str | Path | None = None, robot=None, index=None, multistart: int | None = None,
             plots: Any = True, html: bool = False, progress: Callable[[str], None] | None = None,
             **solve_options) -> DesignRun:
    """Everything ``linearity optimize`` does: solve ``spec`` (a DesignSpec or a path) and, with
    ``out``, write ``report.json``, ``<model>_<design>.urdf``, ``springs.toml`` (when the
    design has springs), the figures and (``html``) ``report.html``, reload the URDF
    (+ springs) and check that it gives the reported LE to 1e-9.  The folder appears at once
    (:func:`linearity._util.outputs.output_folder`): built in a hidden sibling ``.OUT.tmp-*``,
    locked against a concurrent run, then renamed to ``out`` or swapped with the previous
    run's folder in one step (the user's own files in it are carried over).  ``plots``:
    ``True`` draws the figures in this process, ``False`` skips them, a
    :class:`linearity.present.plot_worker.FigureWorker` draws them in its child process while
    the files are written.  ``solve_options``: ``jobs``, ``scheduler``, ``force``, ``bar`` (see
    :func:`solve`).  Returns a :class:`DesignRun`.

    >>> import linearity as L
    >>> run = L.optimize("studies/designs/planar_3r_free.toml")     # doctest: +SKIP
    >>> run.le_before, run.le_after, run.convex                    # doctest: +SKIP
    (192.46..., 1e-..., True)
    """
    from .._util.outputs import output_folder

    spec = load_spec(spec)
    if multistart is not None and multistart < 1:
        raise UserError("multistart must be a positive integer")
    if progress:
        progress(f"loading {spec.model}")
    if out is None:
        res = solve_with_parts(spec, robot, index, multistart, progress, **solve_options)
        return DesignRun(res, report_dict(res))
    out = Path(out)
    with output_folder(out, "optimize") as folder:
        res = solve_with_parts(spec, robot, index, multistart, progress, **solve_options)
        return _write_run(res, spec, out, folder, plots, html)


def solve_with_parts(spec, robot=None, index=None, multistart: int | None = None, progress=None, **solve_options):
    """:func:`solve`, then (``[[springs]]`` with a ``catalogue``) catalogue parts for the
    continuous rates and the design solved again with those rates fixed and the parts' bodies
    on their links (:mod:`linearity.design.parts`); ``res.parts`` holds the choices and
    ``res.continuous`` the continuous optimum's LE."""
    for sp in spec.springs:
        if sp.catalogue:
            spring_catalogue(spec, sp)      # a bad catalogue fails before the solve
    with_parts = any(sp.catalogue for sp in spec.springs)
    res = solve(spec, robot=robot, index=index, multistart=multistart, progress=progress,
                final_check=not with_parts, **solve_options)
    if not with_parts:
        return res
    choices = choose(res)
    if progress:
        progress("catalogue parts: " + ", ".join(f"{c.name} {c.chosen.part.part} × {c.chosen.count}" for c in choices)
                 + "; solving again with the rates fixed")
    note = None
    while True:
        spec2 = fixed_rate_spec(spec, res, choices)
        try:
            res2 = solve(spec2, robot=res.problem.robot, index=res.problem.index, multistart=multistart,
                         progress=progress, **solve_options)
            break
        except UserError as e:
            softer = _softer_parts(choices) if isinstance(e, InfeasibleDesignError) and note is None and \
                getattr(spec, "max_joint_load", None) is not None and "spring load" in str(e) else None
            if softer is None:
                parts = ", ".join(f"{c.name} {c.chosen.part.part} × {c.chosen.count} ({c.chosen.mass:.3g} kg)"
                                  for c in choices)
                raise type(e)(f"with the catalogue parts ({parts}; continuous LE {res.le_after:.6g}): {e}") from None
            note = ("the nearest parts' rates broke max_joint_load; softer parts (rate below the continuous one) "
                    "instead: " + ", ".join(f"{c.name} {c.chosen.part.part} × {c.chosen.count} (ratio "
                                            f"{c.chosen.ratio:g}, {c.chosen.rate:.5g} N/m)" for c in softer))
            if progress:
                progress(note)
            choices = softer
    res2, choices = _refit_hooks(spec, res2, choices, multistart, progress, **solve_options)
    if note:
        res2.warnings.append(note)
    res2.parts = choices
    res2.continuous = {"LE_after": res.le_after, "reduction_pct": res.reduction_pct}
    if getattr(res, "joint_load", None) is not None:   # what max_joint_load cost the continuous optimum
        res2.joint_load_continuous = res.joint_load
    return res2


def _refit_hooks(spec, res, choices: list, multistart, progress, **solve_options):
    """The hooks measured on the design solved with the parts' rates fixed; while a hook breaks
    a limit and a better one is found, the design is solved again with its hardware there, up
    to :data:`linearity.design.parts.HOOK_ROUNDS` times
    (:func:`~linearity.design.parts.refit_hooks`); the round whose worst hook scores best is kept."""
    best = None
    for rounds in range(HOOK_ROUNDS + 1):
        current, proposed, moved = refit_hooks(res, choices, search=rounds < HOOK_ROUNDS)
        worst = min((c.hook_fit.score for c in current), default=0.0)
        if best is None or worst > best[0]:
            best = (worst, res, current)
        if not moved:
            break
        if progress:
            progress("a hook breaks a limit on the design solved with the parts: hooks searched again ("
                     + ", ".join(f"{c.name} [{', '.join(f'{v:.3g}' for v in c.hook)}]" for c in proposed)
                     + "); solving again")
        choices = proposed
        res = solve(fixed_rate_spec(spec, res, choices), robot=res.problem.robot, index=res.problem.index,
                    multistart=multistart, progress=progress, **solve_options)
    assert best is not None
    _, res, choices = best
    res.parts = choices
    return res, choices


def _softer_parts(choices: list) -> list | None:
    """For ``max_joint_load``: each part stiffer than its spring's continuous rate replaced by
    the nearest of its fitting alternatives that is not (a spring's pull is its rate times its
    line, so a softer part pulls less on the joints of its path); None when none changes."""
    import dataclasses
    out, changed = [], False
    for ch in choices:
        pool = [ch.chosen, *ch.alternatives]
        soft = [c for c in pool if c.rate <= ch.rate_continuous * (1 + 1e-12)]
        if ch.chosen.rate <= ch.rate_continuous * (1 + 1e-12) or not soft:
            out.append(ch)
            continue
        best = min(soft, key=lambda c: ch.rate_continuous - c.rate)
        out.append(dataclasses.replace(ch, chosen=best, alternatives=[c for c in pool if c is not best]))
        changed = True
    return out if changed else None


def _write_run(res, spec, out: Path, folder, plots: Any, html: bool) -> DesignRun:
    """The files of one run, staged in ``folder`` (paths reported as they will be in ``out``)."""
    from .._util.atomic import atomic_write
    from .._util.jsonable import jsonable
    from .._util.result import writer

    rep = report_dict(res)
    run = DesignRun(res, rep)
    figures = _start_figures(plots, rep, folder.path, res)   # a worker draws them while the files are checked
    try:
        run.files.update(write_design_files(res, rep, folder))
        rep["figures"] = [str(folder.final(p)) for p in figures()]
    except BaseException:
        if callable(getattr(plots, "close", None)):
            plots.close()   # the worker stops before the staged folder is removed
        raise
    atomic_write(folder.path("report.json"), json.dumps(jsonable(rep), indent=2) + "\n")
    rep["report"] = str(out / "report.json")
    run.files["report"] = rep["report"]
    if html:
        staged = folder.path("report.html")
        writer("design.html")(jsonable(rep), res.problem.robot, res.robot_after, staged, spec=spec)
        run.files["html"] = str(folder.final(staged))
    return run


def _start_figures(plots, rep: dict, path_of: Callable[[str], Path], res=None) -> Callable[[], list]:
    """The design figures and (a design with catalogue parts) the mounting drawings, whose data
    the ``design.drawings`` writer prepares from ``res`` (and names in ``rep["drawings"]``):
    none (``plots`` false), drawn now in this process (``True``: the ``design.figures`` writer
    that :mod:`linearity.present` registers), or handed to a worker with ``submit(rep, path_of,
    drawings)`` (:class:`linearity.present.plot_worker.FigureWorker`); returns the function
    giving the paths written (it waits for a worker)."""
    from .._util.result import writer
    if not plots:
        return list
    drawings = writer("design.drawings")(res, rep) if res is not None and rep.get("bom") else []
    if hasattr(plots, "submit"):
        return plots.submit(rep, path_of, drawings)
    figs = writer("design.figures")(rep, path_of, drawings)
    return lambda: figs


def write_design_files(res, rep: dict, folder) -> dict[str, str]:
    """Write the optimised URDF (and ``springs.toml``) into the staged ``folder``
    (:func:`linearity._util.outputs.output_folder`), reload them, recompute the design's index and
    record the check in ``rep["urdf"]``; a mismatch above 1e-9 is an error (a bug)."""
    from .._util.paths import safe_name
    from ..model.robot import load_robot
    from ..model.springs import write_springs

    pr = res.problem
    robot, spec, index = pr.robot, pr.spec, pr.index
    stem = safe_name(f"{robot.name}_{spec.name}", "URDF name (model and design name)")
    shifts = index.shifts(res.lengths_after) if pr.lengths else None
    staged = write_urdf(robot, res.pi_after, folder.path(f"{stem}.urdf"), name=stem, shifts=shifts)
    urdf_path = folder.final(staged)
    files = {"urdf": str(urdf_path)}
    designed = [sp for sp, d in zip(realise_springs(res), res.springs()) if d["used"]]
    dropped = len(res.problem.springs) - len(designed)
    springs = list(robot.springs) + designed
    if springs:
        sp_path = write_springs(folder.path("springs.toml"), springs,
                                header=springs_header(spec.name, robot.name, urdf_path.name))
        files["springs"] = str(folder.final(sp_path))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        back = load_robot(str(staged), lock=robot.locked, gravity=robot.gravity)
    back.springs = springs
    le_back = build_index(spec, back, lengths=False, region=index.region, spring_groups=()).value()
    le_files = res.le_after
    if dropped and not pr.lengths:   # the files hold the design without its unused springs: its own LE
        r = robot.with_pi(res.pi_after)
        r.springs = springs
        le_files = build_index(spec, r, lengths=False, region=index.region, spring_groups=()).value()
    rep["urdf"] = {"path": str(urdf_path), "load_with_lock": list(robot.locked), "LE_reloaded": le_back,
                   "difference": le_back - le_files, "springs": files.get("springs"),
                   "unused_springs_left_out": dropped, "LE_without_unused_springs": le_files}
    if abs(le_back - le_files) > 1e-9 * max(1.0, abs(le_files)):
        raise UserError(f"the written URDF {urdf_path}{' and springs.toml' if springs else ''} give LE = "
                        f"{le_back:.12g}, not the optimum {res.le_after:.12g}; report this as a bug")
    if rep.get("payload"):
        files.update(write_level_files(res, rep, folder, back, urdf_path.name))
    if rep.get("bom"):
        files["bom"] = str(folder.final(write_bom_csv(folder.path("bom.csv"), rep["bom"])))
    return files


def write_level_files(res, rep: dict, folder, back, urdf_name: str) -> dict[str, str]:
    """``springs_<i>.toml`` for every payload level i = 1…levels (the level's springs; the same
    as ``springs.toml`` unless a spring is adjusted), each reloaded with the written URDF and the
    level's payload (:func:`linearity.model.payload.with_payload`) and checked to give the level's
    reported LE to 1e-9; the file names go into ``rep["payload"]["levels"]``."""
    from ..model.payload import Payload, with_payload
    from ..model.springs import load_springs, write_springs

    pr = res.problem
    pl = rep["payload"]
    files: dict[str, str] = {}
    indexes: dict[str, Any] = {}
    for lev, item in enumerate(pl["levels"]):
        name = f"springs_{lev + 1}.toml"
        designed = [sp for sp, d in zip(realise_springs(res, lev), res.springs(lev)) if d["used"]]
        dropped = len(pr.springs) - len(designed)
        springs = list(pr.robot.springs) + designed
        payload = f"{item['mass']!r}@{pl['link']}:{','.join(repr(float(v)) for v in pl['point'])}"
        staged = write_springs(folder.path(name), springs,
                               header=f"springs of design '{pr.spec.name}' of {pr.robot.name} at payload level "
                                      f"{lev + 1} ({item['mass']:g} kg);\nuse: linearity index {urdf_name} "
                                      f"--springs {name} --payload {payload}")
        files[f"springs_{lev + 1}"] = str(folder.final(staged))
        item["springs"] = name
        text = staged.read_text(encoding="utf-8").split("\n", 2)[-1]   # without the header
        if text not in indexes:
            back.springs = load_springs(staged)
            indexes[text] = build_index(pr.spec, back, region=pr.index.region, spring_groups=())
        loaded = with_payload(back, Payload(item["mass"], pl["link"], tuple(pl["point"])))
        le = indexes[text].value(loaded.pi)
        item["LE_reloaded"] = le
        if dropped:   # as for springs.toml: the file holds the design without its unused springs
            item["unused_springs_left_out"], item["LE_with_unused_springs"] = dropped, item["LE_after"]
            item["LE_after"] = le
        if abs(le - item["LE_after"]) > 1e-9 * max(1.0, abs(item["LE_after"])):
            raise UserError(f"the written URDF and {name} with a {item['mass']:g} kg payload give LE = {le:.12g}, "
                            f"not the reported {item['LE_after']:.12g}; report this as a bug")
    return files


def springs_header(design: str, model: str, urdf: str) -> str:
    """The comment lines of a design's ``springs.toml``; the names are escaped
    (:func:`~linearity._util.text.printable`) so that a comment holds no control character."""
    from .._util.text import printable
    return (f"springs of design '{printable(design)}' of {printable(model)} (linearity optimize);\n"
            f"use: linearity index {printable(urdf)} --springs springs.toml")

