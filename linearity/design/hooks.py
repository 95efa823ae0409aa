"""The hook H of a pulley-mounted catalogue spring (docs/springs.md, "Catalogue parts"): chosen
in its ``box_hook`` / ``rail_hook``, or a fixed ``hook`` checked.

A hook must, over the whole region and at every payload level:

* keep the cable on its pulley: the wrap arc (:func:`linearity.model.pulley.wrap_angles`) within
  [:data:`~linearity.model.pulley.WRAP_MARGIN`, π − WRAP_MARGIN] (below, the anchor nears the
  line H P and the cable lifts off; above, it doubles back over the body);
* lie in the pulley's plane: the hook's and the cable's out-of-plane (fleet) angles at most
  :data:`~linearity.model.pulley.FLEET_LIMIT` (the pulley's axis: the joints' common axis when
  the spring spans parallel revolute joints, :func:`~linearity.model.pulley.natural_axis`; the
  wrap direction, the axis' sign, is chosen with the hook);
* hold the stretched body: ``|H − P| − ρ ≥`` the part's longest body;
* sit on its link: a bracket of at most ``max_offset`` from the link's collision surface;
* keep the body (a capsule from H towards P of the part's longest body, the radius of the
  bundle of ``count`` parts, :func:`~linearity.model.pulley.bundle_radius`) ``clearance`` from
  its own link beyond the hook and pulley brackets, from every other link and from the other
  springs' lines and bodies.

The search: a grid over the box (:data:`HOOK_GRID` per edge; a rail: :data:`RAIL_POINTS`), the
cheap limits at every grid point, the body's clearance over :data:`CLEARANCE_POINTS` region
configurations at the :data:`CLEARANCE_CANDIDATES` best, and a Nelder–Mead polish of the best
within the box; the hook kept maximises the smallest margin, each scaled by its limit
(:func:`score`).  The final check of the design (:func:`linearity.design.geometry.limits_verdict`)
measures every one again over the dense region search.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .geometry import body_distances, sobol

#: grid points per edge of a ``box_hook``
HOOK_GRID = 9
#: grid points along a ``rail_hook``
RAIL_POINTS = 41
#: region configurations of the hook search (wrap arc; scrambled Sobol)
WRAP_POINTS = 512
#: region configurations of the hook search's body clearance
CLEARANCE_POINTS = 256
#: grid points whose body clearance is measured (the best by the other margins)
CLEARANCE_CANDIDATES = 12
#: the scale (m) of the body-fit margin in :func:`score`
FIT_SCALE = 0.05
#: a swivel pulley's free hook: room (m) on the mount line beyond the longest body and the
#: pulley radius (the end loops and the block)
SWIVEL_ROOM = 0.02
#: weight of the mean margin in :func:`score` (a tie-break between hooks that hold)
TIE_BREAK = 0.01


@dataclass
class HookFit:
    """A hook and how it keeps its limits: ``margins`` (wrap and fleet in rad, fit, bracket and
    clearance in m; the smallest over the region and the levels), ``score`` (:func:`score`),
    ``breaks`` (the first limit broken, a sentence with numbers; None: all hold) and ``advice``
    (what would work)."""

    hook: np.ndarray
    axis: np.ndarray
    margins: dict
    score: float
    breaks: str | None = None
    advice: str | None = None
    where: dict = field(default_factory=dict)


def score(m: dict, clearance: float | None, max_offset: float | None) -> float:
    """The smallest margin, each scaled by its limit: wrap / WRAP_MARGIN, fleet / FLEET_LIMIT,
    fit / :data:`FIT_SCALE`, bracket / max_offset, clearance / clearance (≥ 0: all hold), each
    counted up to 1 (the fleet and bracket margins cannot pass it), plus :data:`TIE_BREAK` times
    their mean (each up to 10: the more central hook of those that hold); when some are broken,
    the sum of the broken ones (< 0), so that a search reduces every one."""
    from ..model.pulley import FLEET_LIMIT, WRAP_MARGIN
    vals = [m["wrap"] / WRAP_MARGIN, m["fleet"] / FLEET_LIMIT, m["fit"] / FIT_SCALE]
    if max_offset and "bracket" in m:
        vals.append(m["bracket"] / max_offset)
    if clearance is not None and "clearance" in m:
        vals.append(m["clearance"] / max(clearance, 1e-3))
    bad = [v for v in vals if v < 0]
    if bad:
        return float(sum(bad))
    return float(min(min(v, 1.0) for v in vals) + TIE_BREAK * np.mean([min(v, 10.0) for v in vals]))


class HookProblem:
    """The data of one spring's hook search: the pulley P and the anchor's positions A − P (body
    link frame) at the search configurations, per payload level; the part's longest body and
    radius; the links' geometry; the other springs' lines and bodies to keep clear of."""

    def __init__(self, robot, sp, springs_by_level: list, region: np.ndarray, body_length: float,
                 radius: float, others: list[tuple], cm=None):
        import dataclasses

        from ..model.pulley import anchor_positions, body_link, natural_axis
        self.robot, self.sp, self.region = robot, sp, np.asarray(region, float)
        self.s_lev = [dataclasses.replace(s, body=sp.body) for s in springs_by_level]
        self.link = body_link(robot, self.s_lev[0])
        self.Q = np.vstack([0.5 * (self.region[:, 0] + self.region[:, 1]), sobol(self.region, WRAP_POINTS, seed=29)])
        self.P = [s.pulley for s in self.s_lev]
        self.A = [anchor_positions(robot, s, self.Q) for s in self.s_lev]
        self.axis0 = natural_axis(robot, self.s_lev[0])
        self.body_length, self.radius, self.rho = float(body_length), float(radius), float(sp.pulley_radius)
        self.others = others           # (from link, to link, point, point, radius) of other lines and bodies
        self.cm = cm
        self.Qc = sobol(self.region, CLEARANCE_POINTS, seed=2929)

    def add_configurations(self, Q: np.ndarray) -> None:
        """Configurations (rows, rad) where the design's final check found a limit broken: the
        search measures the wrap arc and the body's clearance there too."""
        from ..model.pulley import anchor_positions
        Q = np.atleast_2d(np.asarray(Q, float))
        if not len(Q):
            return
        self.Q = np.vstack([self.Q, Q])
        self.Qc = np.vstack([self.Qc, Q])
        self.A = [anchor_positions(self.robot, s, self.Q) for s in self.s_lev]

    # ---------------------------------------------------------------- the limits of one hook
    def axes(self, H: np.ndarray) -> list[np.ndarray]:
        """The pulley axes tried: ± the natural axis, or ± ``â × ĥ`` at the region's centre."""
        from ..model.pulley import _axis
        if self.axis0 is not None:
            return [self.axis0, -self.axis0]
        n = _axis(H - self.P[0], self.A[0][0])
        return [n, -n]

    def swivel_hooks(self) -> list[np.ndarray]:
        """A swivel pulley's two best hooks ``P ∓ L u``: ``u`` from
        :func:`~linearity.model.pulley.swivel_direction` over every level's anchor directions,
        ``L`` the part's longest body + the pulley radius + :data:`SWIVEL_ROOM`."""
        from ..model.pulley import swivel_direction
        D = np.vstack([A / np.linalg.norm(A, axis=1)[:, None] for A in self.A])
        u, _ = swivel_direction(D)
        L = self.body_length + self.rho + SWIVEL_ROOM
        return [self.P[0] - L * u, self.P[0] + L * u]

    def _swivel_cheap(self, H: np.ndarray) -> tuple[dict, np.ndarray, dict]:
        """:meth:`cheap` of a swivel pulley: the deflection θ's margin (no fleet angle: the block
        turns into the cable's plane); the axis reported is the plane's normal at the centre."""
        from ..model.pulley import FLEET_LIMIT, WRAP_MARGIN, deflection_angles, wrap_margin
        wm, arcs = math.inf, []
        for P, A in zip(self.P, self.A):
            th = deflection_angles(H - P, A)
            wm = min(wm, wrap_margin(th))
            arcs.append((float(th.min()), float(th.max()), int((th < WRAP_MARGIN).sum())))
        n = np.cross(self.A[0][0], H - self.P[0])
        n = n / np.linalg.norm(n) if np.linalg.norm(n) > 1e-12 else np.array([0.0, 0.0, 1.0])
        fit = min(float(np.linalg.norm(H - P)) for P in self.P) - self.rho - self.body_length
        m = {"wrap": wm, "fleet": FLEET_LIMIT, "fit": fit}
        where = {"arc_range": [min(a[0] for a in arcs), max(a[1] for a in arcs)],
                 "cable_off_pulley": sum(a[2] for a in arcs), "fleet_angle": 0.0, "swivel": True}
        if self.sp.max_offset is not None and self.cm is not None:
            from ..model.collision import surface_distance
            m["bracket"] = self.sp.max_offset - surface_distance(self.cm.hulls[self.link], H)
        return m, n, where

    def cheap(self, H: np.ndarray) -> tuple[dict, np.ndarray, dict]:
        """Wrap, fleet, fit and bracket margins of hook ``H`` (the better wrap direction)."""
        from ..model.pulley import FLEET_LIMIT, wrap_angles, wrap_margin
        from ..model.springs import SpringError
        if getattr(self.sp, "swivel", False):
            return self._swivel_cheap(H)
        best = None
        for n in self.axes(H):
            wm, fl, arcs = math.inf, 0.0, []
            try:
                for P, A in zip(self.P, self.A):
                    arc, fleet, tilt = wrap_angles(H - P, A, self.rho, n)
                    wm = min(wm, wrap_margin(arc))
                    fl = max(fl, float(fleet.max()), tilt)
                    arcs.append((float(arc.min()), float(arc.max()), int((arc < 0).sum())))
            except SpringError:    # the hook inside the pulley's radius
                wm, fl, arcs = -math.pi, math.pi, [(-math.pi, math.pi, len(self.Q))]
            if best is None or wm > best[0]:
                best = (wm, fl, n, arcs)
        assert best is not None
        wm, fl, n, arcs = best
        fit = min(float(np.linalg.norm(H - P)) for P in self.P) - self.rho - self.body_length
        m = {"wrap": wm, "fleet": FLEET_LIMIT - fl, "fit": fit}
        where = {"arc_range": [min(a[0] for a in arcs), max(a[1] for a in arcs)],
                 "cable_off_pulley": sum(a[2] for a in arcs), "fleet_angle": fl}
        if self.sp.max_offset is not None and self.cm is not None:
            from ..model.collision import surface_distance
            m["bracket"] = self.sp.max_offset - surface_distance(self.cm.hulls[self.link], H)
        return m, n, where

    def body_ends(self, H: np.ndarray, P: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The body capsule's ends (body link frame): H and H + (longest body) · u."""
        P = self.P[0] if P is None else P
        u = (P - H) / max(float(np.linalg.norm(P - H)), 1e-12)
        return H, H + self.body_length * u

    def clearance(self, H: np.ndarray) -> tuple[float, str]:
        """The body's smallest clearance margin (m) at the search configurations and against
        what: own link beyond the brackets (static), other links, other springs."""
        sp = self.sp
        if sp.clearance is None or self.cm is None:
            return math.inf, ""
        worst = (math.inf, "")
        for P in self.P:
            Hb, E = self.body_ends(H, P)
            for what, dist, _q in body_distances(self.robot, self.cm, self.link, Hb, E, P, self.radius,
                                                 float(sp.max_offset or 0.0), self.Qc, self.others):
                worst = min(worst, (dist - sp.clearance, what))
        return worst

    def evaluate(self, H: np.ndarray, with_clearance: bool = True) -> HookFit:
        m, n, where = self.cheap(H)
        if with_clearance and self.sp.clearance is not None and self.cm is not None:
            m["clearance"], where["clearance_against"] = self.clearance(H)
        return HookFit(np.asarray(H, float), n, m, score(m, self.sp.clearance, self.sp.max_offset), where=where)

    # ---------------------------------------------------------------- the search
    def candidates(self) -> list[np.ndarray]:
        if getattr(self.sp, "swivel", False):
            ideal = self.swivel_hooks()
            if self.sp.hook is None:
                return ideal
            if self.sp.hook[0] != "at":           # a fixed hook is checked as it is
                return self._grid() + [self._into(H) for H in ideal]
        return self._grid()

    def _into(self, H: np.ndarray) -> np.ndarray:
        """``H`` moved into the hook's box (clipped) or onto its rail (the nearest point)."""
        kind, where = self.sp.hook
        if kind == "at":
            return np.asarray(where, float)
        p0, p1 = (np.asarray(p, float) for p in where)
        if kind == "rail":
            t = float(np.clip((H - p0) @ (p1 - p0) / max(float((p1 - p0) @ (p1 - p0)), 1e-300), 0.0, 1.0))
            return p0 + t * (p1 - p0)
        return np.clip(H, p0, p1)

    def _grid(self) -> list[np.ndarray]:
        kind, where = self.sp.hook
        if kind == "at":
            return [np.asarray(where, float)]
        if kind == "rail":
            p0, p1 = (np.asarray(p, float) for p in where)
            return [p0 + t * (p1 - p0) for t in np.linspace(0.0, 1.0, RAIL_POINTS)]
        lo, hi = (np.asarray(p, float) for p in where)
        g = [np.linspace(lo[k], hi[k], HOOK_GRID if hi[k] > lo[k] else 1) for k in range(3)]
        return [np.array([x, y, z]) for x in g[0] for y in g[1] for z in g[2]]

    def search(self) -> HookFit:
        """The best hook (module docstring)."""
        cands = self.candidates()
        if len(cands) == 1:
            return self.evaluate(cands[0])
        cheap = sorted((self.evaluate(H, with_clearance=False) for H in cands), key=lambda f: -f.score)
        full = [self.evaluate(f.hook) for f in cheap[:CLEARANCE_CANDIDATES]]
        best = max(full, key=lambda f: f.score)
        if self.sp.hook is None:          # a swivel's free hook: the two best mount lines, no box to polish in
            return best
        return self.polish(best)

    def polish(self, start: HookFit) -> HookFit:
        """Nelder–Mead on the score within the box / along the rail from ``start``."""
        from scipy.optimize import minimize
        kind, where = self.sp.hook
        if kind == "rail":
            p0, p1 = (np.asarray(p, float) for p in where)
            t0 = float(np.clip((start.hook - p0) @ (p1 - p0) / max(float((p1 - p0) @ (p1 - p0)), 1e-300), 0, 1))

            def point(x):
                return p0 + float(np.clip(x[0], 0.0, 1.0)) * (p1 - p0)
            x0 = np.array([t0])
            bounds = [(0.0, 1.0)]
        else:
            lo, hi = (np.asarray(p, float) for p in where)

            def point(x):
                return np.clip(x, lo, hi)
            x0 = start.hook.copy()
            bounds = list(zip(lo, hi))
        r = minimize(lambda x: -self.evaluate(point(x)).score, x0, method="Nelder-Mead", bounds=bounds,
                     options={"maxfev": 80, "xatol": 1e-4, "fatol": 1e-4})
        cand = self.evaluate(point(r.x))
        return cand if cand.score > start.score else start

    def advice(self, fit: HookFit) -> str:
        """What would work for a hook that breaks a limit: the hook direction (in the pulley's
        plane, the same mount-line length) with the largest wrap margin, or why none exists."""
        from ..model.pulley import WRAP_MARGIN
        P = self.P[0]
        if getattr(self.sp, "swivel", False):
            from ..model.pulley import swivel_direction
            u, worst = swivel_direction(np.vstack([A / np.linalg.norm(A, axis=1)[:, None] for A in self.A]))
            L = float(np.linalg.norm(fit.hook - P))
            if worst - WRAP_MARGIN < 0:
                return (f"no mount line keeps the swivel's cable on: the best deflects it within {worst:.3g} rad of "
                        f"0 or π, less than the {WRAP_MARGIN:g} rad margin; move the pulley or narrow the region")
            if fit.margins["wrap"] >= 0:
                return (f"the swivel's mount line runs along [{', '.join(f'{v:.3g}' for v in u)}] (deflection margin "
                        f"{worst - WRAP_MARGIN:.3g} rad); a box_hook or rail_hook near the link lets the design trade "
                        "that margin for the other limits, or move the pulley")
            H = P - L * u
            return (f"a hook at [{', '.join(f'{v:.4g}' for v in H)}] (the same {L:.3g} m mount line along the "
                    f"best swivel direction) keeps the deflection {worst - WRAP_MARGIN:.3g} rad inside its limits")
        n = fit.axis
        h = fit.hook - P
        L = float(np.linalg.norm(h))
        e1 = h - (h @ n) * n
        e1 = e1 / np.linalg.norm(e1) if np.linalg.norm(e1) > 1e-12 else np.cross(n, [1.0, 0.0, 0.0])
        e2 = np.cross(n, e1)
        best: tuple[float, np.ndarray] = (-math.inf, fit.hook)
        from ..model.pulley import wrap_angles, wrap_margin
        for axis in (n, -n):
            for psi in np.linspace(-math.pi, math.pi, 721)[:-1]:
                H = P + L * (math.cos(psi) * e1 + math.sin(psi) * e2)
                wm = min(wrap_margin(wrap_angles(H - Pl, A, self.rho, axis)[0]) for Pl, A in zip(self.P, self.A))
                if wm > best[0]:
                    best = (wm, H)
        wm, H = best
        if wm >= 0:
            return (f"a hook at [{', '.join(f'{v:.4g}' for v in H)}] (the same {L:.3g} m mount line, in the pulley's "
                    f"plane) keeps the wrap arc {wm:.3g} rad inside its limits")
        spread = self.direction_spread()
        return (f"no hook keeps the cable on its pulley: seen from the pulley the anchor's directions span "
                f"{math.degrees(spread):.0f}° of the pulley's plane over the region, more than the "
                f"{math.degrees(math.pi - 2 * WRAP_MARGIN):.0f}° a wrap can take (180° − 2 × the wrap margin, less the "
                "tangent angles); put the pulley outside the anchor's path (or the body on the other link: "
                "body = \"to\"), or narrow the region")

    def direction_spread(self) -> float:
        """The angle (rad) of the smallest sector of the pulley's plane that holds every
        direction P → A over the search configurations and levels."""
        n = self.axis0 if self.axis0 is not None else self.axes(self.P[0] + np.array([0.0, 0.0, 1.0]))[0]
        e1 = np.cross(n, [1.0, 0.0, 0.0])
        if np.linalg.norm(e1) < 1e-6:
            e1 = np.cross(n, [0.0, 1.0, 0.0])
        e1 = e1 / np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        ang = np.sort(np.concatenate([np.arctan2(A @ e2, A @ e1) for A in self.A]))
        gaps = np.diff(np.concatenate([ang, [ang[0] + 2 * math.pi]]))
        return float(2 * math.pi - gaps.max())


def describe(fit: HookFit, sp) -> str | None:
    """The first limit a hook breaks, a sentence with numbers (None: every limit holds)."""
    from ..model.pulley import FLEET_LIMIT, WRAP_MARGIN
    m, w = fit.margins, fit.where
    tol = 1e-6
    if m["wrap"] < -tol and w.get("swivel"):
        lo, hi = w["arc_range"]
        return (f"the swivel pulley's cable deflection runs {lo:.3g}…{hi:.3g} rad over the region, outside "
                f"[{WRAP_MARGIN:g}, π − {WRAP_MARGIN:g}] (below it in {w['cable_off_pulley']} of the search "
                "configurations)")
    if m["wrap"] < -tol:
        lo, hi = w["arc_range"]
        return (f"the cable's wrap arc on the pulley runs {lo:.3g}…{hi:.3g} rad over the region, outside "
                f"[{WRAP_MARGIN:g}, π − {WRAP_MARGIN:g}] (the cable leaves the pulley in {w['cable_off_pulley']} of "
                "the search configurations)")
    if m["fleet"] < -tol:
        return (f"the cable or hook leaves the pulley's plane by {math.degrees(w['fleet_angle']):.2f}° "
                f"(limit {math.degrees(FLEET_LIMIT):g}°)")
    if m["fit"] < -tol:
        return f"the stretched body needs {-m['fit'] * 1e3:.3g} mm more mount line (hook farther from the pulley)"
    if m.get("bracket", 0.0) < -tol:
        return (f"the hook lies {sp.max_offset - m['bracket']:.4g} m from its link's surface, beyond max_offset "
                f"= {sp.max_offset:g} m")
    if m.get("clearance", 0.0) < -tol:
        return (f"the spring body comes {sp.clearance + m['clearance']:.4g} m from {w.get('clearance_against')}, "
                f"below clearance = {sp.clearance:g} m")
    return None
