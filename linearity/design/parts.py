"""Catalogue parts for designed springs, the bill of materials and the loads on the joints
(docs/springs.md, "Catalogue parts").

After the continuous optimum each ``[[springs]]`` with a ``catalogue`` gets a part: the
candidates whose rate × count / ratio² is within 30 % of the continuous rate and whose load,
extension, slack margin and stretched body fit over the region (at every payload level), the
nearest rate first (:func:`linearity.model.catalogue.choose_parts`).  The design is then solved
again with those rates fixed and each part's body as a point mass on its link at the body's
centre at mid-travel (the spring's ``mass`` key is replaced by the part's); the alternatives'
LE is the exact LE of the re-solved design with only that spring's rate and body mass swapped
(its points and everything else kept), so they compare parts, not designs.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._util.errors import UserError
from ..model.collision import load_collision
from .bodies import body_params
from .energy import energy_report
from .geometry import GEOMETRY_TOL, bracket_length, part_checks
from .hardware import MODEL as HARDWARE_MODEL
from .hardware import spring_hardware
from .hooks import HookProblem, describe
from .realised import realise_springs
from .spec import BodySpec, build_index
from .torques import torque_configurations

#: rate window of the candidates, relative to the continuous rate
RATE_WINDOW = 0.3
#: alternatives listed per spring
ALTERNATIVES = 4
#: candidate parts (nearest rate first) whose hook is searched before the best one is kept
HOOK_PART_TRIES = 6


@dataclass
class Choice:
    """The part chosen for one designed spring, its hook and alternatives."""

    index: int
    name: str
    catalogue: str
    chosen: Any            # linearity.model.catalogue.Candidate
    alternatives: list
    hook: np.ndarray
    rate_continuous: float
    d_range: tuple[float, float]
    axis: np.ndarray | None = None      # the pulley's axis (body link frame), chosen with the hook
    hook_fit: Any = None                # linearity.design.hooks.HookFit


def _hook_point(sp, pulley: np.ndarray) -> np.ndarray:
    """The fixed hook, or the end of its rail / the corner of its box farthest from the pulley
    (the longest mount line any hook can give: the room the part search allows)."""
    kind, where = sp.hook
    if kind == "at":
        return np.asarray(where, float)
    if kind == "rail":
        pts = [np.asarray(p, float) for p in where]
    else:
        lo, hi = (np.asarray(p, float) for p in where)
        pts = [np.array([(lo, hi)[b >> k & 1][k] for k in range(3)]) for b in range(8)]
    return max(pts, key=lambda p: float(np.linalg.norm(p - pulley)))


def _line_range(robot, springs, region) -> tuple[float, float]:
    """Shortest and longest ``|P − A|`` over ``region`` of the same spring at every level."""
    from ..model.springs import length_max, length_min, proximal_link
    lo, hi = math.inf, 0.0
    for s in springs:
        i = proximal_link(robot, s)
        lo = min(lo, length_min(robot, i, s.link, s.point_prev, s.point, region)[0])
        hi = max(hi, length_max(robot, i, s.link, s.point_prev, s.point, region)[0])
    return lo, hi


def choose(res) -> list[Choice]:
    """A part for every designed spring with a ``catalogue`` (module docstring); a one-line
    error naming the spring when none fits."""
    from ..model.catalogue import choose_parts
    pr = res.problem
    region = np.asarray(pr.index.region, float)
    levels = len(pr.level_sigma) if getattr(pr, "adjusted", False) else 1
    per_level = [res.spring_objects(lev) for lev in range(levels)]
    used = [d["used"] for d in res.springs()]
    from ..model.pulley import bundle_radius
    cm = None
    if any(rec["spec"].geometric and rec["spec"].catalogue for rec in pr.springs):
        from ..model.collision import load_collision
        cm = load_collision(pr.robot)
    others = [(s.from_link, s.link, s.point_prev, s.point, rec["spec"].radius, f"spring {rec['spec'].name}")
              for s, rec, u in zip(per_level[0], pr.springs, used) if u]
    out = []
    for i, rec in enumerate(pr.springs):
        sp = rec["spec"]
        if sp.catalogue is None or not used[i]:   # an unused spring (k = 0) gets no part
            continue
        if sp.adjust == "stiffness":
            raise UserError(f"{sp.label}: a catalogue part has a fixed rate; adjust a point instead of the stiffness")
        parts = spring_catalogue(pr.spec, sp)
        s0 = per_level[0][i]
        pulleys = [lv[i].point_prev if sp.body == "from" else lv[i].point for lv in per_level]
        if sp.hook is None:          # a swivel's free hook: on the best mount line, as long as the part needs
            room = math.inf
        else:
            far = _hook_point(sp, pulleys[0])
            room = min(float(np.linalg.norm(far - p)) for p in pulleys) - sp.pulley_radius   # at every level
        shortest = min(parts, key=lambda p: p.free_length)
        if room < shortest.free_length:
            raise UserError(f"{sp.label}: the mount line from the hook to the pulley leaves {room:.3g} m, shorter "
                            f"than the shortest part ({shortest.part}, free length {shortest.free_length:.3g} m); "
                            "move the hook farther from the pulley")
        d_lo, d_hi = _line_range(pr.robot, [lv[i] for lv in per_level], region)
        fits, near = choose_parts(parts, s0.stiffness, d_lo, d_hi, sp.count, sp.ratio, room, sp.slack_margin,
                                  RATE_WINDOW, sp.label)
        if not fits:
            why = (f"the nearest, {near.part.part} × {near.count} (ratio {near.ratio:g}, {near.rate:.4g} N/m): "
                   f"{near.breaks}") if near else f"no part within ±{RATE_WINDOW:.0%} of the rate"
            raise UserError(f"{sp.label}: no part of catalogue '{sp.catalogue}' fits {s0.stiffness:.4g} N/m over "
                            f"lines {d_lo:.3g}…{d_hi:.3g} m; {why}; widen count or ratio, or move the points")
        mine = [o for o in others if o[5] != f"spring {sp.name}"]
        best = None
        for cand in fits[:HOOK_PART_TRIES]:      # a part that fits no hook gives way to the next
            hp = HookProblem(pr.robot, sp, [lv[i] for lv in per_level], region, cand.body_length,
                             bundle_radius(cand.part.outer_diameter or 0.0, cand.count), mine, cm)
            fit = hp.search()
            if best is None or fit.score > best[1].score:
                best = (cand, fit, hp)
            if fit.score >= 0 or fit.margins["wrap"] < 0 or fit.margins["fleet"] < 0:
                break        # it fits, or what breaks (the cable's path) does not depend on the part
        assert best is not None
        cand, fit, hp = best
        fit.breaks = describe(fit, sp)
        if fit.breaks:
            fit.advice = hp.advice(fit)
        alts = [c for c in fits if c is not cand][:ALTERNATIVES]
        out.append(Choice(i, sp.name, sp.catalogue, cand, alts, fit.hook, s0.stiffness, (d_lo, d_hi), fit.axis, fit))
        H, E = hp.body_ends(fit.hook)
        others.append((hp.link, hp.link, H, E, hp.radius, f"spring {sp.name}'s body"))
    return out


def spring_catalogue(spec, sp) -> list:
    """The parts of ``sp``'s catalogue; a bad catalogue is a one-line error naming the spring."""
    from ..model.catalogue import CatalogueError, read_catalogue
    try:
        return read_catalogue(sp.catalogue if sp.catalogue == "builtin" else _resolve(spec, sp.catalogue))
    except CatalogueError as e:
        raise CatalogueError(f"{sp.label}: {e}") from None


#: rounds of :func:`refit_hooks` and the re-solve after the first one (a hook the re-solve broke
#: is searched again on the re-solved design, which is then solved again with its hardware there)
HOOK_ROUNDS = 2


def _hook_others(res, choices: list[Choice], skip: int) -> list[tuple]:
    """The lines of every used spring of ``res`` (level 0) and the bodies of ``choices`` but
    spring ``skip``'s: what one spring's body keeps clear of."""
    from ..model.pulley import bundle_radius
    pr = res.problem
    springs = res.spring_objects(0)
    out = [(s.from_link, s.link, s.point_prev, s.point, rec["spec"].radius, f"spring {rec['spec'].name}")
           for i, (s, rec, d) in enumerate(zip(springs, pr.springs, res.springs())) if d["used"] and i != skip]
    for ch in choices:
        if ch.index == skip:
            continue
        sp = pr.springs[ch.index]["spec"]
        hp = HookProblem(pr.robot, sp, [springs[ch.index]], np.asarray(pr.index.region, float),
                         ch.chosen.body_length, bundle_radius(ch.chosen.part.outer_diameter or 0.0, ch.chosen.count),
                         [], None)
        H, E = hp.body_ends(ch.hook)
        out.append((hp.link, hp.link, H, E, hp.radius, f"spring {sp.name}'s body"))
    return out


def final_misses(res, choices: list[Choice], levels: int) -> dict[int, list[list[float]]]:
    """Per chosen spring, the configurations where the design's final check
    (:func:`linearity.design.geometry.part_checks`, cached on ``res`` for the verdict) finds its
    cable off its wrap limits or its body nearer a link or spring than ``clearance``: the places
    the hook search's sample missed.  Sets ``res.parts`` to ``choices`` (what is checked)."""
    from ..model.pulley import WRAP_MARGIN
    res.parts = choices
    out: dict[int, list[list[float]]] = {}
    for lev in range(levels):
        for item in part_checks(res, lev):
            sp = res.problem.springs[item["spring"]]["spec"]
            qs = out.setdefault(item["spring"], [])
            w = item["wrap"]
            lo, hi = w["arc_range"]
            if w["wrap_margin"] < -GEOMETRY_TOL:
                qs.append(w["q_extremes"][0 if lo - WRAP_MARGIN < math.pi - WRAP_MARGIN - hi else 1])
            qs += [b["q"] for b in item.get("body", []) if b["q"] is not None and sp.clearance is not None
                   and b["distance"] < sp.clearance - GEOMETRY_TOL]
    return out


def refit_hooks(res, choices: list[Choice], search: bool = True) -> tuple[list[Choice], list[Choice], bool]:
    """Every chosen part's hook measured again on ``res`` (the design solved with the parts'
    rates fixed, whose points moved from the continuous optimum the hooks were chosen at), on
    the search's configurations and on those where the design's final check finds a limit
    broken (:func:`final_misses`): ``current``, the choices with that fit (``hook_fit``, the
    margins the report gives).  With ``search``, a hook that breaks a limit is searched again in
    its box or rail for the same part and proposed when it scores better, with the line range of
    the design as solved (where the next solve puts the body's mass).  Returns ``(current,
    proposed, moved)``."""
    import dataclasses

    from ..model.collision import load_collision
    from ..model.pulley import bundle_radius
    pr = res.problem
    region = np.asarray(pr.index.region, float)
    levels = len(pr.level_sigma) if getattr(pr, "adjusted", False) else 1
    per_level = [res.spring_objects(lev) for lev in range(levels)]
    cm = load_collision(pr.robot)
    misses = final_misses(res, choices, levels)
    current, proposed, moved = list(choices), list(choices), False
    for k, ch in enumerate(choices):
        sp = pr.springs[ch.index]["spec"]
        lines = [lv[ch.index] for lv in per_level]
        d_range = _line_range(pr.robot, lines, region)
        c = ch.chosen          # its longest body over the lines of the design as solved
        body = c.part.free_length + d_range[1] / c.ratio - c.part.initial_tension / c.part.rate
        hp = HookProblem(pr.robot, sp, lines, region, max(body, c.body_length),
                         bundle_radius(c.part.outer_diameter or 0.0, c.count), _hook_others(res, choices, ch.index), cm)
        hp.add_configurations(np.array(misses.get(ch.index, []), float).reshape(-1, len(region)))
        fit = _described(hp, hp.evaluate(ch.hook), sp)
        current[k] = proposed[k] = dataclasses.replace(ch, hook_fit=fit)   # d_range: the one res was solved with
        if search and fit.score < 0 and sp.hook is not None and sp.hook[0] != "at":
            hp.others = _hook_others(res, proposed, ch.index)
            found = hp.search()
            if found.score > fit.score:
                proposed[k] = dataclasses.replace(ch, hook=found.hook, axis=found.axis,
                                                  hook_fit=_described(hp, found, sp), d_range=d_range)
                moved = True
    return current, proposed, moved


def _described(hp: HookProblem, fit, sp):
    """``fit`` with the limit it breaks and the advice (:func:`describe`)."""
    fit.breaks = describe(fit, sp)
    fit.advice = hp.advice(fit) if fit.breaks else None
    return fit


def _resolve(spec, path: str) -> str:
    from pathlib import Path
    p = Path(path).expanduser()
    if not p.is_absolute() and spec.source and Path(spec.source).exists():
        q = Path(spec.source).parent / p
        return str(q if q.exists() else p)
    return str(p)


def body_centre(choice: Choice, spring, body: str = "from") -> np.ndarray:
    """The body's centre at mid-travel (body link frame): ``H + (s_min + s_max)/4 · u``."""
    c, d_lo, d_hi = choice.chosen, *choice.d_range
    k, f0, l0, r = c.part.rate, c.part.initial_tension, c.part.free_length, c.ratio
    s_lo, s_hi = l0 + max(d_lo / r - f0 / k, 0.0), l0 + d_hi / r - f0 / k
    pulley = spring.point_prev if body == "from" else spring.point
    u = (pulley - choice.hook) / np.linalg.norm(pulley - choice.hook)
    return choice.hook + 0.25 * (s_lo + s_hi) * u


def fixed_rate_spec(spec, res, choices: list[Choice]):
    """``spec`` with each chosen spring's rate fixed, its body as a point mass on its link, and
    its mounting hardware (:mod:`linearity.design.hardware`: pulley blocks, brackets) as point
    masses on theirs, all at the continuous optimum's points (``spec.hardware`` lists them)."""
    new = copy.deepcopy(spec)
    springs = res.spring_objects(0)
    new.hardware = []
    for ch in choices:
        sp = new.springs[ch.index]
        # [k, k (1 + 1e-12)]: a variable still, so that a design with nothing else free is evaluated
        # by the same solve (the LE moves by ~1e-12 relative at most; the files carry k exactly)
        sp.stiffness = (ch.chosen.rate, ch.chosen.rate * (1.0 + 1e-12))
        sp.mass = 0.0
        s = springs[ch.index]
        link = s.from_link if sp.body == "from" else s.link
        centre = body_centre(ch, s, sp.body)
        if link != 0:      # a body on the ground does not move
            new.bodies.append(BodySpec(name=f"{sp.name}_body", link=int(link), mass=(ch.chosen.mass, ch.chosen.mass),
                                       position=("at", tuple(float(v) for v in centre)), key=f"{sp.key}.body"))
        items = _hardware(res, ch, s, sp, centre)
        new.hardware += items
        for k, it in enumerate(items):
            if it.link != 0 and it.mass > 0:
                new.bodies.append(BodySpec(name=f"{sp.name}_hw{k + 1}", link=it.link, mass=(it.mass, it.mass),
                                           position=("at", it.point), key=f"{sp.key}.{it.what}"))
    return new


def _hardware(res, ch: Choice, s, sp, centre) -> list:
    """The pulley blocks and brackets of spring ``ch`` (:func:`linearity.design.hardware.spring_hardware`)."""
    robot = res.problem.robot
    body_from = sp.body == "from"
    body_link, anchor_link = (s.from_link, s.link) if body_from else (s.link, s.from_link)
    pulley, anchor = (s.point_prev, s.point) if body_from else (s.point, s.point_prev)
    cm = load_collision(robot)
    lengths = {what: bracket_length(cm.hulls[link], p) for what, link, p in
               (("pulley", body_link, pulley), ("hook", body_link, ch.hook), ("anchor", anchor_link, anchor))}
    return spring_hardware(sp.name, body_link=int(body_link), anchor_link=int(anchor_link), pulley=pulley,
                           hook=ch.hook, anchor=anchor, body_centre=centre, ratio=ch.chosen.ratio,
                           tension_max=ch.chosen.rate * ch.d_range[1], pulley_radius=sp.pulley_radius,
                           block_mass=sp.pulley_mass, lengths=lengths)


# ---------------------------------------------------------------------- bill of materials
#: the keys of every ``report.json → bom`` entry (SI; points in their link's URDF frame)
BOM_KEYS = ("spring", "part", "count", "rate", "free_length", "initial_tension", "max_load", "max_length",
            "outer_diameter", "wire_diameter", "mass", "mount", "ratio", "body_link", "hook", "pulley",
            "anchor_link", "anchor", "cable_length", "pulley_radius")


def bom_entry(robot, spring, name: str, region, cost: float | None = None) -> dict:
    """One ``bom`` entry of a realised pulley-mounted spring (:data:`BOM_KEYS`, then the
    details: cost, line, load and extension ranges, body length, the preset, the pulley error).

    ``cable_length``: the cable from the spring's end over a point pulley to A (times the
    ratio) that nulls the initial tension, ``ratio (|H − P| − l0 + F0/k)``; with the pulley's
    radius the cable is ``ratio · wrap_allowance`` longer (``cable_length_with_wrap``)."""
    from ..model.pulley import anchor_link, body_link, pulley_summary
    from ..model.springs import length_max, length_min, proximal_link
    s = spring
    k, f0, l0, r = s.stiffness, s.initial_tension, s.free_length, s.ratio
    i = proximal_link(robot, s)
    d_lo = length_min(robot, i, s.link, s.point_prev, s.point, region)[0]
    d_hi = length_max(robot, i, s.link, s.point_prev, s.point, region)[0]
    h = float(np.linalg.norm(s.hook - s.pulley))
    cable = r * (h - l0 + f0 / k)
    summ = pulley_summary(robot, s, region)
    centre = 0.5 * (np.asarray(region)[:, 0] + np.asarray(region)[:, 1])
    e_lo, e_hi = float(s.extension(d_lo)), float(s.extension(d_hi))
    anchor = s.point if s.body == "from" else s.point_prev
    out = {"spring": name, "part": s.part, "count": s.count, "rate": k, "free_length": l0, "initial_tension": f0,
           "max_load": s.max_load, "max_length": s.max_length, "outer_diameter": s.outer_diameter,
           "wire_diameter": s.wire_diameter, "mass": s.mass, "mount": s.mount, "ratio": r,
           "body_link": body_link(robot, s), "hook": s.hook.tolist(), "pulley": s.pulley.tolist(),
           "anchor_link": anchor_link(robot, s), "anchor": anchor.tolist(), "cable_length": cable,
           "pulley_radius": s.pulley_radius}
    out["details"] = {
        "cost": cost, "effective_rate": s.effective_rate, "line_range": [d_lo, d_hi],
        "load_range_per_part": [float(s.tension(d_lo)) * r / s.count, float(s.tension(d_hi)) * r / s.count],
        "extension_range": [e_lo, e_hi], "body_length_range": [l0 + e_lo, l0 + e_hi],
        "mount_line": h, "slack_margin": d_lo - s.slack_length,
        "cable_length_with_wrap": cable + r * summ["wrap_allowance"],
        "preset": {"how": "a turnbuckle in the cable: pose the arm at the centre of the region and set the "
                          "turnbuckle so that the spring measures the length below from hook to hook",
                   "body_length_at_centre": l0 + float(s.extension(_line_at(robot, s, centre))),
                   "initial_tension_shift": r * s.tension_tolerance * f0 / k,
                   "note": f"±{s.tension_tolerance:.0%} initial tension moves the pull's zero by ±ratio·ΔF0/k; "
                           "measuring the body length at a known pose sets the zero whatever F0 is"},
        "pulley": summ}
    return out


def _line_at(robot, s, q) -> float:
    from ..model.springs import spring_lengths
    return float(spring_lengths(robot, [s], q)[0])


#: configurations of :func:`joint_loads` (seeded random, plus the region's corners)
JOINT_LOAD_SAMPLES = 256


def joint_loads(robot, springs, region, samples: int = JOINT_LOAD_SAMPLES) -> list[dict]:
    """Per joint, the largest force (N) and tilting moment (N·m, about the joint origin, the
    part normal to its axis) the springs add to the joint over ``region`` (seeded random
    configurations and the region's corners, as the static torque figures; numerical, NumPy
    only, so that every design's report loads no SciPy).  A spring from link i to link j loads
    every joint of its path with its pull at its point on the distal side."""
    from .._util.pin import pin
    from ..model.springs import joint_axis, path_joints, proximal_link
    model = robot.model
    data = model.createData()
    Q = torque_configurations(region, samples)
    n = robot.n
    fmax, mmax = np.zeros(n), np.zeros(n)
    axes = [joint_axis(model, k)[1] for k in range(1, n + 1)]
    paths = [path_joints(robot, proximal_link(robot, s), s.link) for s in springs]
    for q in Q:
        pin.forwardKinematics(model, data, q)
        F = np.zeros((n, 3))
        M = np.zeros((n, 3))
        for s, path in zip(springs, paths):
            i = proximal_link(robot, s)
            Mi = pin.SE3.Identity() if i == 0 else data.oMi[i]
            y, x = Mi.act(s.point_prev), data.oMi[s.link].act(s.point)
            l = float(np.linalg.norm(y - x))
            f = float(s.tension(l)) * (y - x) / l if l > 0 else np.zeros(3)
            for k in path:
                F[k - 1] += f
                M[k - 1] += np.cross(x - data.oMi[k].translation, f)
        for k in range(n):
            z = data.oMi[k + 1].rotation @ axes[k]
            fmax[k] = max(fmax[k], float(np.linalg.norm(F[k])))
            mmax[k] = max(mmax[k], float(np.linalg.norm(M[k] - (M[k] @ z) * z)))
    return [{"joint": k + 1, "name": robot.joint_names[k], "max_force": float(fmax[k]),
             "max_tilting_moment": float(mmax[k])} for k in range(n)]


def write_bom_csv(path, entries: list[dict]):
    """``bom.csv``: one row per spring (the :data:`BOM_KEYS`, points as ``x y z``, then cost)."""
    import csv
    import io

    from .._util.atomic import atomic_write
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow([*BOM_KEYS, "cost"])
    for e in entries:
        w.writerow([" ".join(repr(float(v)) for v in e[k]) if isinstance(e[k], list) else
                    ("" if e[k] is None else e[k]) for k in BOM_KEYS] + [e["details"]["cost"] or ""])
    return atomic_write(path, buf.getvalue())


def _le_swapped(res, ch: Choice, alt) -> float:
    """The exact LE of the design with spring ``ch`` as ``alt`` (rate and body mass swapped)."""
    pr = res.problem
    springs = realise_springs(res, 0)
    s = springs[ch.index]
    sp = pr.springs[ch.index]["spec"]
    pi = np.array(res.pi_after, float)
    link = s.from_link if sp.body == "from" else s.link
    if link:
        dm = alt.mass - ch.chosen.mass
        pi[10 * (link - 1):10 * link] += body_params(dm, body_centre(ch, s, sp.body).tolist(), np.zeros((3, 3)))
    robot = pr.robot.with_pi(pi)
    ideal = [x.ideal() if x.mount == "pulley" else x for x in springs]
    ideal[ch.index] = type(s)(s.link, s.point_prev, s.point, alt.rate, 0.0, s.from_link)
    robot.springs = list(pr.robot.springs) + ideal
    return float(build_index(pr.spec, robot, lengths=False, region=pr.index.region, spring_groups=()).value())


def _hook_report(ch: Choice) -> dict | None:
    """The hook search's result (:mod:`linearity.design.hooks`) of one part, JSON-ready."""
    f = ch.hook_fit
    if f is None:
        return None
    return {"hook": f.hook.tolist(), "pulley_axis": f.axis.tolist(), "margins": dict(f.margins), "score": f.score,
            "breaks": f.breaks, "advice": f.advice, "arc_range": f.where.get("arc_range"),
            "cable_off_pulley": f.where.get("cable_off_pulley"), "fleet_angle": f.where.get("fleet_angle"),
            "clearance_against": f.where.get("clearance_against"), "swivel": bool(f.where.get("swivel", False)),
            "method": "the hook search's configurations (the final check, limits_check, measures them densely)"}


def parts_report(res) -> dict | None:
    """``parts`` (per spring: chosen part, alternatives with LE, mass and cost), ``bom`` and
    ``joint_loads`` of a design with catalogue parts (None without)."""
    choices = getattr(res, "parts", None)
    if not choices:
        return None
    pr = res.problem
    region = np.asarray(pr.index.region, float)
    springs = realise_springs(res, 0)
    parts = []
    for ch in choices:
        def row(c, le):
            return {"part": c.part.part, "count": c.count, "ratio": c.ratio, "rate": c.part.rate,
                    "effective_rate": c.rate, "rate_error": c.rate_error, "mass": c.mass, "cost": c.cost,
                    "LE": le, "load": c.load, "extension": c.extension, "body_length": c.body_length,
                    "slack_margin": c.slack_margin, "mass_from": c.part.mass_from}
        alts = [row(a, _le_swapped(res, ch, a)) for a in ch.alternatives]
        parts.append({"spring": ch.name, "catalogue": ch.catalogue, "rate_continuous": ch.rate_continuous,
                      "line_range_continuous": list(ch.d_range), "chosen": row(ch.chosen, res.le_after),
                      "alternatives": alts,
                      "alternatives_note": "LE with only this spring's rate and body mass swapped (points kept)",
                      "hook": _hook_report(ch),
                      "body_mass_at": "the body's centre at mid-travel, fixed on its link (it moves ±(s_max − "
                                      "s_min)/4 along the mount line)"})
    bom = [_bom_entry(res, springs[ch.index], ch.name, region, ch.chosen.cost) for ch in choices]
    fits = []
    for ch, e in zip(choices, bom):
        lo, hi = e["details"]["line_range"]
        from ..model.catalogue import candidate
        c = candidate(ch.chosen.part, ch.chosen.count, ch.chosen.ratio, ch.chosen.rate, lo, hi,
                      e["details"]["mount_line"] - e["pulley_radius"], pr.springs[ch.index]["spec"].slack_margin)
        if c.breaks:
            fits.append(f"spring '{ch.name}' after the re-solve: {c.breaks}")
        f = ch.hook_fit
        if f is not None and f.breaks:
            fits.append(f"spring '{ch.name}': its hook [{', '.join(f'{v:.4g}' for v in f.hook)}]: {f.breaks}; "
                        f"{f.advice}")
    loads = joint_loads(pr.robot, list(pr.robot.springs) + springs, region)
    tol = {"rate": rate_tolerance(res), "initial_tension": tension_tolerance(res, springs),
           "initial_tension_note": "the cable keeps the preset computed from the nominal F0; setting the "
                                   "turnbuckle by the body length at a known pose (bom preset) removes it"}
    cats = [spring_catalogue(pr.spec, pr.springs[ch.index]["spec"]) for ch in choices]
    return {"parts": parts, "bom": bom, "joint_loads": loads, "part_warnings": fits, "part_tolerance": tol,
            "energy": energy_report(res, springs, bom, cats),
            "pulley_law": pulley_law_le(res),
            "added_mass_parts": float(sum(c.chosen.mass for c in choices)),
            "added_mass_parts_on_arm": float(sum(e["mass"] for e in bom if e["body_link"] != 0)),
            "hardware": [it.to_dict() for it in getattr(pr.spec, "hardware", [])],
            "added_mass_hardware": float(sum(it.mass for it in getattr(pr.spec, "hardware", []) if it.link != 0)),
            "hardware_model": HARDWARE_MODEL}


def pulley_law_le(res, points: int = 256, scramblings: int = 4) -> dict:
    """The design's LE with each pulley's tangent law (its radius; the wrap allowance centring
    the length error) instead of the ideal ``k_eff |P − A|``, at every payload level and their
    mean: numerical (:func:`linearity.index.real_springs.spring_index_levels` with
    ``pulley_law``, its error estimate), against the exact LE of the design."""
    from ..index.real_springs import spring_index_levels
    pr = res.problem
    spec = pr.spec
    pl = pr.payload
    masses = pl["levels"] if pl else [None]
    pi = np.asarray(res.pi_after, float)
    pis = [pi if m is None else pi + m * np.asarray(pl["direction"], float) for m in masses]
    groups = [[lev] for lev in range(len(masses))] if pr.adjusted else [list(range(len(masses)))]
    vals: dict[int, tuple[float, float]] = {}
    for group in groups:
        robot = pr.robot.with_pi(pi)
        built = zip(realise_springs(res, group[0]), res.springs(group[0]))
        robot.springs = list(pr.robot.springs) + [s for s, d in built if d["used"]]
        for lev, v in zip(group, spring_index_levels(robot, [pis[k] for k in group], region=pr.index.region,
                                                     weights=spec.weights, h_target=spec.h_target,
                                                     c_target=spec.c_target, g_target=spec.g_target, points=points,
                                                     scramblings=scramblings, pulley_law=True)):
            vals[lev] = v
    levels: list[dict[str, Any]] = [{"mass": m, "LE": vals[k][0], "error_estimate": vals[k][1]}
                                    for k, m in enumerate(masses)]
    les = [vals[k][0] for k in range(len(masses))]
    errs = [vals[k][1] for k in range(len(masses))]
    return {"levels": levels, "LE_expected": float(np.mean(les)),
            "error_estimate": float(np.mean(errs)),   # the levels share their samples: not independent
            "method": f"randomised quasi-Monte Carlo ({scramblings} × {points} configurations per level) of the "
                      "pulley's tangent law; the rest in closed form (linearity index --springs' numerical path)"}


def level_boms(res, levels: int) -> list[list[dict]]:
    """The bom of every payload level (adjusted points differ by level)."""
    region = np.asarray(res.problem.index.region, float)
    out = []
    for lev in range(levels):
        springs = realise_springs(res, lev)
        out.append([_bom_entry(res, springs[ch.index], ch.name, region, ch.chosen.cost) for ch in res.parts])
    return out


def _spring_key(s) -> tuple:
    """A spring's every field, by value (arrays as bytes): equal keys, the same spring."""
    import dataclasses
    return tuple(np.asarray(v, float).tobytes() if isinstance(v, (np.ndarray, list, tuple)) else v
                 for v in (getattr(s, f.name) for f in dataclasses.fields(s)))


def _bom_entry(res, spring, name: str, region, cost) -> dict:
    """:func:`bom_entry` of ``res``'s robot, kept on ``res`` by the spring's value: a spring the
    same at every payload level (its points not adjusted) is searched once, not per level."""
    import copy
    store = res.__dict__.setdefault("_bom_entries", {})
    key = (_spring_key(spring), name, np.asarray(region, float).tobytes(), cost)
    if key not in store:
        store[key] = bom_entry(res.problem.robot, spring, name, region, cost)
    return copy.deepcopy(store[key])


def rate_tolerance(res) -> dict | None:
    """The exact expected LE when each part's rate is off by an independent error uniform on
    ±``rate_tolerance`` (variance tol²/3): LE is quadratic in each spring's features
    σ_s = k_s f_s, so ``E[LE] = LE + Σ_s q_s tol_s²/3`` with ``q_s`` the exact curvature along
    σ_s, ``(LE(2σ_s) + LE(0) − 2 LE)/2``; with the design's index (design region and payload)."""
    choices = getattr(res, "parts", None)
    sig = np.asarray(res.sigma_after, float)
    if not choices or not len(sig):
        return None
    ix = res.index_after
    try:
        base = float(ix.value(res.pi_after, sig))
    except TypeError:
        return None
    extra, per = 0.0, []
    for ch in choices:
        sl = slice(16 * ch.index, 16 * ch.index + 16)
        vals = []
        for f in (2.0, 0.0):
            s2 = sig.copy()
            s2[sl] *= f
            vals.append(float(ix.value(res.pi_after, s2)))
        q = 0.5 * (vals[0] + vals[1] - 2.0 * base)
        tol = ch.chosen.part.rate_tolerance
        extra += q * tol * tol / 3.0
        per.append({"spring": ch.name, "rate_tolerance": tol, "curvature": q, "term": q * tol * tol / 3.0})
    return {"LE": base, "LE_expected": base + extra, "springs": per,
            "model": "independent rate errors, uniform on ±rate_tolerance (variance tol²/3); exact"}


def tension_tolerance(res, springs: list) -> list[dict]:
    """LE with each part's initial tension at ±``tension_tolerance`` while the cable keeps the
    nominal preset (the pull's zero moves by ratio·ΔF0/k): numerical
    (:func:`linearity.index.real_springs.spring_index`, with its error estimate).  Setting the
    turnbuckle by the body length at a known pose (the bom's preset) removes this error."""
    import dataclasses

    from ..index.real_springs import spring_index
    pr = res.problem
    spec = pr.spec
    out = []
    robot = pr.robot.with_pi(res.pi_after)
    for sign in (-1.0, 1.0):
        real = []
        for s in springs:
            if s.mount != "pulley":
                real.append(s)
                continue
            h = float(np.linalg.norm(s.hook - s.pulley))
            cable = max(s.ratio * (h - s.free_length + s.initial_tension / s.stiffness), 0.0)   # < 0: no fit (flagged)
            real.append(dataclasses.replace(s, cable_length=cable,
                                            initial_tension=s.initial_tension * (1 + sign * s.tension_tolerance)))
        robot.springs = list(pr.robot.springs) + real
        r = spring_index(robot, region=pr.index.region, weights=spec.weights, h_target=spec.h_target,
                         c_target=spec.c_target, g_target=spec.g_target, points=256, scramblings=8)
        out.append({"initial_tension": "F0 × (1 − tension_tolerance)" if sign < 0 else "F0 × (1 + tension_tolerance)",
                    "LE": r.value,
                    "error_estimate": r.error, "method": r.method})
    return out


def joint_load_check(res, loads: list[dict] | None = None) -> tuple[list[dict], list[str]]:
    """The joint loads of the design's springs (:func:`joint_loads`, computed unless given) and a
    warning per joint above ``[constraints] max_joint_load`` by this independent check (the
    limit is a constraint of the design, :mod:`linearity.design.loads`, whose final check
    decides the verdict)."""
    pr = res.problem
    if loads is None:
        springs = [s for s, d in zip(realise_springs(res), res.springs()) if d["used"]]
        loads = joint_loads(pr.robot, list(pr.robot.springs) + springs, np.asarray(pr.index.region, float))
    lim = getattr(pr.spec, "max_joint_load", None)
    warn = [] if lim is None else [
        f"joint {j['joint']} ({j['name']}) carries up to {j['max_force']:.4g} N from the springs, above "
        f"max_joint_load = {lim:g} N (the independent check over {JOINT_LOAD_SAMPLES} configurations)"
        for j in loads if j["max_force"] > lim * (1 + 1e-6)]
    return loads, warn
