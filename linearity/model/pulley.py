"""A real spring mounted behind a pulley (docs/springs.md, "Real parts"): its body, its cable,
and the force-law error of a pulley of radius ρ.

Geometry, in the frame of the body link (``Spring.body``): the body lies along the mount line
from the hook H towards the pulley at P; the cable leaves the spring's end, runs over the
pulley and on to the anchor A on the other link.  With a pulley of radius 0 the cable's
length beyond P is ``d = |A − P|`` and the pull is exactly ``effective_rate · d`` (the nulling
preset).  With radius ρ > 0 the cable wraps the pulley and leaves it tangentially: in the plane
of H, P and A (a swivelling pulley) the path from H to A is

    L = √(h² − ρ²) + √(d² − ρ²) + ρ (2π − γ − acos(ρ/h) − acos(ρ/d))     (h = |H − P|, γ = ∠HPA)

(the straight ``|H − A|`` where that arc is negative: the cable misses the pulley), so the pull
is ``effective_rate · (L − h − w0)`` with ``w0`` the wrap allowance built into the cable, and it
acts along the tangent, ``∂L/∂A = (√(d² − ρ²) â + ρ ê⊥) / d``.  The pulley's axis is fixed on its
link (:func:`pulley_axis`); an anchor out of the plane normal to it adds a helix (MuJoCo's
cylinder wrap, the same law), so a spring whose anchor leaves that plane gets a larger error.
An anchor that crosses the line H P to the side the cable wraps lifts the cable off the pulley
(:func:`pulley_summary` counts those configurations).  :func:`pulley_force` gives the
generalized force of that law exactly, :func:`pulley_summary` its largest difference from the
ideal ``k d`` over a region.

A swivel pulley (``Spring.swivel``, a swivel-eye block turning about the mount line H → P)
keeps the cable in the plane of H, P and A at every configuration: no helix, and the cable holds
while its deflection θ = ∠(P − H, A − P) stays in [WRAP_MARGIN, π − WRAP_MARGIN]
(:func:`swivel_path_length`, :func:`deflection_angles`); :func:`cable_angles` gives the angle a
check needs for either kind, :func:`swivel_direction` the mount line that keeps θ farthest from
0 and π.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .springs import Spring, SpringError, _frame, check_springs, proximal_link

#: the cable's wrap arc on the pulley stays within [WRAP_MARGIN, π − WRAP_MARGIN] (rad) over the
#: region: below it the anchor nears the line H P (the cable lifts off the pulley), above it the
#: cable doubles back over the spring's body
WRAP_MARGIN = 0.15
#: the largest out-of-plane (fleet) angle of the cable, A → pulley, and of the hook (rad)
FLEET_LIMIT = math.radians(3.0)


@dataclass(frozen=True)
class SpringBody:
    """A spring body as a static capsule fixed on one link (for the geometry checks and the
    mass): ``link`` (1-based, 0 = ground), ``ends`` ((2, 3) m, in that link's frame: the hook H
    and the body's far end at its longest), ``radius`` (m, half the outer diameter), ``mass``
    (kg, all parts), ``centre`` ((3,) m, where the mass is put: the body's centre at mid-travel)."""

    spring: str
    link: int
    ends: np.ndarray
    radius: float
    mass: float
    centre: np.ndarray


def body_link(robot, spring: Spring) -> int:
    """The link (1-based, 0 = ground) that carries a pulley mount's body, hook and pulley."""
    return proximal_link(robot, spring) if spring.body == "from" else spring.link


def anchor_link(robot, spring: Spring) -> int:
    """The link of the cable's anchor A (the other end)."""
    return spring.link if spring.body == "from" else proximal_link(robot, spring)


def _anchor(spring: Spring) -> np.ndarray:
    return spring.point if spring.body == "from" else spring.point_prev


def path_length(h_vec: np.ndarray, a_vec: np.ndarray, rho: float, axis=None,
                swivel: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Cable path length H → pulley (radius ``rho``, centre at the origin, unit ``axis``) → A
    and its gradient with respect to A.  ``swivel``: a swivel pulley (no axis; the plane of H,
    P and A at every row, :func:`swivel_path_length`).

    ``h_vec`` (3,) = H − P, ``a_vec`` (n, 3) = A − P, m.  The cable wraps the pulley
    counter-clockwise about ``axis`` (default ``â₀ × ĥ`` at the first row: round the outside of
    the angle H P A).  In the plane normal to the axis the path is two tangents and the arc
    between them, ``arc = ψ_A − acos(ρ/d) − ψ_H − acos(ρ/h)`` (mod 2π, in (−π/2, 3π/2]); a
    negative arc means the cable misses the pulley (straight ``H → A``, as for an anchor inside
    the pulley's radius, a collision).  The axial offset adds
    as a helix: ``L = √(L_plane² + Δz²)`` (MuJoCo's cylinder wrap).  Returns ``(L (n,), dL/dA (n, 3))``."""
    if swivel:
        return swivel_path_length(h_vec, a_vec, rho)
    a_vec = np.atleast_2d(np.asarray(a_vec, float))
    n = _axis(h_vec, a_vec[0]) if axis is None else np.asarray(axis, float) / np.linalg.norm(axis)
    zh, za = float(h_vec @ n), a_vec @ n
    hp = h_vec - zh * n
    ap = a_vec - za[:, None] * n
    h, d = float(np.linalg.norm(hp)), np.linalg.norm(ap, axis=1)
    if h <= rho:
        raise SpringError(f"the hook is within the pulley radius {rho:g} m of the pulley axis")
    inside = d <= rho * (1 + 1e-9)          # the anchor inside the pulley: no wrap (a collision)
    d = np.where(inside, 2 * rho, d)
    e1 = hp / h
    e2 = np.cross(n, e1)
    psi = np.arctan2(ap @ e2, ap @ e1)                     # ψ_H = 0
    arc = psi - np.arccos(rho / d) - math.acos(rho / h)
    arc = np.mod(arc + 0.5 * math.pi, 2 * math.pi) - 0.5 * math.pi
    sd = np.sqrt(d * d - rho * rho)
    Lp = math.sqrt(h * h - rho * rho) + sd + rho * arc
    au = ap / d[:, None]
    grad_p = (sd[:, None] * au + rho * np.cross(n, au)) / d[:, None]
    dz = za - zh
    L = np.sqrt(Lp * Lp + dz * dz)
    grad = (Lp[:, None] * grad_p + dz[:, None] * n) / L[:, None]
    straight = (arc < 0) | inside
    if straight.any():
        ha = a_vec[straight] - h_vec
        L[straight] = np.linalg.norm(ha, axis=1)
        grad[straight] = ha / L[straight][:, None]
    return L, grad


def swivel_path_length(h_vec: np.ndarray, a_vec: np.ndarray, rho: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`path_length` of a swivel pulley: the block turns about the incoming cable (the
    mount line H → P), so at every row the cable runs in the plane of H, P and A, wraps round
    the outside of the angle γ = ∠HPA and the path is the module docstring's closed form
    ``L = √(h² − ρ²) + √(d² − ρ²) + ρ (2π − γ − acos(ρ/h) − acos(ρ/d))`` (no helix; the arc is
    θ + asin(ρ/h) + asin(ρ/d) ≥ 0 with θ = π − γ the cable's deflection, so the cable never
    misses the pulley).  Its gradient with respect to A is the unit direction of the last
    tangent, ``(√(d² − ρ²) â + ρ ê⊥) / d`` with ê⊥ the unit part of ĥ normal to â.  An anchor
    within ``rho`` of P: the straight ``H → A`` (a collision).  ``h_vec`` (3,) = H − P,
    ``a_vec`` (n, 3) = A − P, m; returns ``(L (n,), dL/dA (n, 3))``."""
    a_vec = np.atleast_2d(np.asarray(a_vec, float))
    h_vec = np.asarray(h_vec, float)
    h = float(np.linalg.norm(h_vec))
    if h <= rho:
        raise SpringError(f"the hook is within the pulley radius {rho:g} m of the pulley")
    d = np.linalg.norm(a_vec, axis=1)
    inside = d <= rho * (1 + 1e-9)
    d = np.where(inside, 2 * rho, d)
    hh = h_vec / h
    au = np.where(inside[:, None], hh, a_vec / d[:, None])
    cosg = np.clip(au @ hh, -1.0, 1.0)
    arc = 2 * math.pi - np.arccos(cosg) - math.acos(rho / h) - np.arccos(rho / d)
    sd = np.sqrt(d * d - rho * rho)
    L = math.sqrt(h * h - rho * rho) + sd + rho * arc
    perp = hh - cosg[:, None] * au
    pn = np.linalg.norm(perp, axis=1)
    flat = pn < 1e-12                        # H, P, A collinear: any plane through the line
    if flat.any():
        t = np.array([1.0, 0.0, 0.0]) if abs(hh[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        perp[flat] = np.cross(hh, t)
        pn[flat] = np.linalg.norm(perp[flat], axis=1)
    grad = (sd[:, None] * au + rho * perp / pn[:, None]) / d[:, None]
    if inside.any():
        ha = a_vec[inside] - h_vec
        L[inside] = np.linalg.norm(ha, axis=1)
        grad[inside] = ha / np.maximum(L[inside], 1e-300)[:, None]
    return L, grad


def deflection_angles(h_vec: np.ndarray, a_vec: np.ndarray) -> np.ndarray:
    """θ (rad, (n,), in [0, π]): the angle between the incoming cable P − H and the outgoing
    A − P (``h_vec`` = H − P (3,), ``a_vec`` = A − P (n, 3)); a swivel pulley holds its cable
    while θ stays in [WRAP_MARGIN, π − WRAP_MARGIN] (near 0 the block must flip about the mount
    line, near π the cable doubles back over the spring's body)."""
    a_vec = np.atleast_2d(np.asarray(a_vec, float))
    u = -np.asarray(h_vec, float) / np.linalg.norm(h_vec)
    d = np.maximum(np.linalg.norm(a_vec, axis=1), 1e-300)
    return np.arccos(np.clip((a_vec @ u) / d, -1.0, 1.0))


def cable_angles(robot, spring: Spring, Q) -> np.ndarray:
    """The angle (rad, (n,)) a design checks against [WRAP_MARGIN, π − WRAP_MARGIN] at the
    configurations ``Q``, for either pulley: a fixed pulley's signed wrap arc in its plane
    (:func:`wrap_angles` about :func:`pulley_axis`; negative: the cable is off the pulley), a
    swivel pulley's deflection θ (:func:`deflection_angles`)."""
    A = anchor_positions(robot, spring, np.atleast_2d(Q))
    hv = spring.hook - spring.pulley
    if getattr(spring, "swivel", False):
        return deflection_angles(hv, A)
    return wrap_angles(hv, A, spring.pulley_radius, pulley_axis(robot, spring))[0]


def swivel_direction(D) -> tuple[np.ndarray, float]:
    """The mount line's direction ``u`` = (P − H)/|P − H| (unit, (3,)) of a swivel pulley that
    keeps the deflection θ(q) = ∠(u, D(q)) farthest from 0 and π for the anchor directions
    ``D`` ((n, 3), A − P, normalised here), and that worst margin ``min_q min(θ, π − θ)`` (rad;
    the cable holds when it is ≥ WRAP_MARGIN).  It minimises ``max_q |u · D(q)|`` (the thinnest
    slab through P holding every D): a start at the normal of the best-fit plane through P of
    the directions (the smallest right singular vector of D, and the other two), polished by
    Nelder–Mead.  A planar sweep of any width gets its plane's normal, θ = π/2 everywhere.  The
    sign: u · mean(D) ≥ 0 (the smaller mean deflection); −u holds the same margin.  A design puts
    the hook at ``H = P − L u``."""
    from scipy.optimize import minimize
    D = np.atleast_2d(np.asarray(D, float))
    D = D / np.maximum(np.linalg.norm(D, axis=1), 1e-300)[:, None]

    def worst(u):
        return float(np.abs(D @ u).max())
    _, _, Vt = np.linalg.svd(D, full_matrices=True)
    best = None
    for u0 in Vt[::-1]:
        e1 = np.cross(u0, [1.0, 0.0, 0.0] if abs(u0[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(u0, e1)

        def point(x, u0=u0, e1=e1, e2=e2):     # the great circle from u0 towards (x0 e1 + x1 e2)
            r = math.hypot(x[0], x[1])
            if r < 1e-300:
                return u0
            return math.cos(r) * u0 + math.sin(r) * (x[0] * e1 + x[1] * e2) / r
        r = minimize(lambda x, point=point: worst(point(x)), np.zeros(2), method="Nelder-Mead",
                     options={"xatol": 1e-10, "fatol": 1e-13, "maxiter": 4000})
        u = point(r.x)
        if best is None or worst(u) < best[1]:
            best = (u, worst(u))
    assert best is not None
    u = best[0]
    if float(D.mean(axis=0) @ u) < 0:
        u = -u
    return u, float(0.5 * math.pi - math.asin(min(best[1], 1.0)))


def wrap_angles(h_vec: np.ndarray, a_vec: np.ndarray, rho: float, axis) -> tuple[np.ndarray, np.ndarray, float]:
    """The cable's wrap arc (rad, (n,)) on the pulley (radius ``rho``, centre at the origin,
    unit ``axis``; the cable wraps counter-clockwise about it, as in :func:`path_length`), the
    fleet angle of the cable P → A out of the pulley's plane (rad, (n,)) and the hook's
    out-of-plane angle (rad).  ``h_vec`` = H − P (3,), ``a_vec`` = A − P (n, 3).  The arc is
    ``ψ_A − acos(ρ/d) − ψ_H − acos(ρ/h)`` in the plane (mod 2π, in (−π/2, 3π/2]; negative: the
    cable has left the pulley); an anchor within ``rho`` of the axis gets ``−π/2``."""
    a_vec = np.atleast_2d(np.asarray(a_vec, float))
    n = np.asarray(axis, float) / np.linalg.norm(axis)
    zh, za = float(h_vec @ n), a_vec @ n
    hp, ap = h_vec - zh * n, a_vec - za[:, None] * n
    h, d = float(np.linalg.norm(hp)), np.linalg.norm(ap, axis=1)
    if h <= rho:
        raise SpringError(f"the hook is within the pulley radius {rho:g} m of the pulley axis")
    e1 = hp / h
    e2 = np.cross(n, e1)
    inside = d <= rho * (1 + 1e-9)
    psi = np.arctan2(ap @ e2, ap @ e1)
    arc = psi - np.arccos(np.minimum(rho / np.maximum(d, 1e-300), 1.0)) - math.acos(rho / h)
    arc = np.mod(arc + 0.5 * math.pi, 2 * math.pi) - 0.5 * math.pi
    arc = np.where(inside, -0.5 * math.pi, arc)
    fleet = np.arcsin(np.minimum(np.abs(za) / np.maximum(np.linalg.norm(a_vec, axis=1), 1e-300), 1.0))
    tilt = math.asin(min(abs(zh) / float(np.linalg.norm(h_vec)), 1.0))
    return arc, fleet, tilt


def wrap_margin(arc: np.ndarray) -> float:
    """The smallest margin (rad) of the wrap arcs ``arc`` to [WRAP_MARGIN, π − WRAP_MARGIN]
    (negative: broken)."""
    arc = np.asarray(arc, float)
    return float(min(arc.min() - WRAP_MARGIN, math.pi - WRAP_MARGIN - arc.max()))


def natural_axis(robot, spring: Spring) -> np.ndarray | None:
    """The pulley axis a spring's motion asks for (unit, body link frame): the common axis of
    the revolute joints between its two links when they are all parallel (the anchor then moves
    in planes normal to it), else None."""
    from .._util.pin import pin
    from .springs import joint_axis, path_joints
    i, j = proximal_link(robot, spring), spring.link
    bl = body_link(robot, spring)
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, np.zeros(model.nq))
    Rb = np.eye(3) if bl == 0 else np.asarray(data.oMi[bl].rotation)
    axes = []
    for k in path_joints(robot, i, j):
        kind, ax = joint_axis(model, k)
        if kind != "revolute":
            return None
        axes.append(Rb.T @ np.asarray(data.oMi[k].rotation) @ ax)
    if not axes:
        return None
    a0 = axes[0] / np.linalg.norm(axes[0])
    if any(np.linalg.norm(np.cross(a0, a)) > 1e-9 for a in axes[1:]):
        return None
    return a0


def wrap_summary(robot, spring: Spring, Q, axis=None) -> dict:
    """The wrap arc's range (rad) over the configurations ``Q``, its margin (:func:`wrap_margin`),
    the cable's largest fleet angle and the hook's out-of-plane angle (rad), and the number of
    configurations where the cable is off its pulley (arc < 0) or doubles back (arc > π).
    A swivel pulley (``spring.swivel``): the same keys for its deflection θ
    (:func:`deflection_angles`; no fleet angle: the block turns into the cable's plane), the
    cable counted off where θ < WRAP_MARGIN (the block can no longer follow the plane's turn
    about the mount line) and doubled back where θ > π − WRAP_MARGIN."""
    A = anchor_positions(robot, spring, np.atleast_2d(Q))
    if getattr(spring, "swivel", False):
        th = deflection_angles(spring.hook - spring.pulley, A)
        return {"arc_range": [float(th.min()), float(th.max())], "wrap_margin": wrap_margin(th),
                "fleet_angle": 0.0, "hook_out_of_plane": 0.0, "fleet_margin": FLEET_LIMIT,
                "cable_off_pulley": int((th < WRAP_MARGIN).sum()),
                "doubled_back": int((th > math.pi - WRAP_MARGIN).sum()), "samples": int(len(A)),
                "angle": "deflection", "limits": {"wrap_margin": WRAP_MARGIN, "fleet_limit": FLEET_LIMIT}}
    n = pulley_axis(robot, spring) if axis is None else np.asarray(axis, float)
    arc, fleet, tilt = wrap_angles(spring.hook - spring.pulley, A, spring.pulley_radius, n)
    return {"arc_range": [float(arc.min()), float(arc.max())], "wrap_margin": wrap_margin(arc),
            "fleet_angle": float(fleet.max()), "hook_out_of_plane": tilt,
            "fleet_margin": FLEET_LIMIT - max(float(fleet.max()), tilt),
            "cable_off_pulley": int((arc < 0).sum()), "doubled_back": int((arc > math.pi).sum()),
            "samples": int(len(A)), "limits": {"wrap_margin": WRAP_MARGIN, "fleet_limit": FLEET_LIMIT}}


def _axis(h_vec: np.ndarray, a_vec: np.ndarray) -> np.ndarray:
    """``â × ĥ`` normalised (any normal of ``h`` if they are parallel)."""
    n = np.cross(a_vec / np.linalg.norm(a_vec), h_vec / np.linalg.norm(h_vec))
    if np.linalg.norm(n) < 1e-9:
        t = np.array([1.0, 0.0, 0.0]) if abs(h_vec[0]) < 0.9 * np.linalg.norm(h_vec) else np.array([0.0, 1.0, 0.0])
        n = np.cross(h_vec, t)
    return n / np.linalg.norm(n)


#: |â × ĥ| below which H, P and A count as collinear at the region's centre (the plane of the
#: anchor's motion then gives the pulley's axis)
COLLINEAR = 0.1
#: smallest / largest singular value of the anchor's positions below which it moves in a plane
PLANAR = 1e-6
_AXES: dict = {}


def pulley_axis(robot, spring: Spring, region=None) -> np.ndarray:
    """A fixed pulley's axis (unit, body link frame): ``spring.pulley_axis`` if given; else the
    normal of the plane the anchor moves in (the least-variance direction of A − P over
    :func:`region_samples` of ``region``, default the joint limits; SVD) when it moves in a
    plane (:data:`PLANAR`) or when H, P and A are near collinear at the region's centre
    (|â × ĥ| < :data:`COLLINEAR`), its sign that of ``â × ĥ`` there (or, collinear, the one
    with the larger wrap margin); else ``â × ĥ`` at the centre.  A swivel pulley has none (a
    one-line error)."""
    if spring.pulley_axis is not None:
        return np.asarray(spring.pulley_axis, float)
    if getattr(spring, "swivel", False):
        raise SpringError(f"{spring.label}: a swivel pulley turns with the cable and has no fixed axis")
    if region is None:
        region = np.column_stack([np.clip(robot.lower, -math.pi, math.pi), np.clip(robot.upper, -math.pi, math.pi)])
    region = np.asarray(region, float)
    key = (id(robot.model), spring, region.tobytes())
    hit = _AXES.get(key)
    if hit is not None and hit[0] is robot.model:
        return hit[1].copy()
    hv = spring.hook - spring.pulley
    centre = 0.5 * (region[:, 0] + region[:, 1])
    a0 = anchor_positions(robot, spring, centre[None])[0]
    nc = np.cross(a0 / max(float(np.linalg.norm(a0)), 1e-300), hv / np.linalg.norm(hv))
    A = anchor_positions(robot, spring, region_samples(robot, region, 64))
    _, sv, Vt = np.linalg.svd(A - A.mean(axis=0))
    planar = sv[2] <= PLANAR * max(float(sv[0]), 1e-300)
    if planar or np.linalg.norm(nc) < COLLINEAR:
        n = Vt[2] / np.linalg.norm(Vt[2])
        if np.linalg.norm(nc) >= COLLINEAR:
            n = n if float(n @ nc) >= 0 else -n
        else:
            rho = spring.pulley_radius
            n = max((n, -n), key=lambda m: wrap_margin(wrap_angles(hv, A, rho, m)[0]))
    else:
        n = nc / np.linalg.norm(nc)
    if len(_AXES) > 256:
        _AXES.clear()
    _AXES[key] = (robot.model, n)
    return n.copy()


def _relative_jacobian(model, data, on: int, rel: int, local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position of a point fixed on joint frame ``on`` (``local`` in it) in frame ``rel``, and
    the Jacobian (3, nv) of its velocity relative to frame ``rel``, expressed in frame ``rel``."""
    Ro, po, Jvo, Jwo = _frame(model, data, on)
    Rr, pr, Jvr, Jwr = _frame(model, data, rel)
    w = Ro @ local + po

    def skew(r):
        return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    J = (Jvo - skew(w - po) @ Jwo) - (Jvr - skew(w - pr) @ Jwr)
    return Rr.T @ (w - pr), Rr.T @ J


def pulley_force(robot, spring: Spring, q, w0: float = 0.0) -> np.ndarray:
    """Generalized force (N,) of a pulley-mounted spring with its pulley's radius: the pull
    ``effective_rate · (L − h − w0)`` (0 when slack) times ``∂L/∂q`` (see the module docstring).
    ``w0``: the wrap allowance in the cable (m).  With ``pulley_radius → 0`` and ``w0 = 0`` this
    is :func:`linearity.model.springs.spring_force` of the spring."""
    return pulley_forces(robot, spring, np.asarray(q, float).reshape(1, -1), w0)[0]


def spring_path(robot, spring: Spring, a_vec) -> tuple[np.ndarray, np.ndarray]:
    """:func:`path_length` of ``spring``'s cable for the anchor positions ``a_vec`` = A − P
    ((n, 3), body link frame): a swivel pulley's plane of H, P, A, or about :func:`pulley_axis`."""
    hv = spring.hook - spring.pulley
    if getattr(spring, "swivel", False):
        return swivel_path_length(hv, a_vec, spring.pulley_radius)
    return path_length(hv, a_vec, spring.pulley_radius, pulley_axis(robot, spring))


def region_samples(robot, region, n: int = 512, seed: int = 7) -> np.ndarray:
    """``n`` scrambled-Sobol configurations over ``region`` ((N, 2)) plus its centre."""
    from scipy.stats import qmc
    region = np.asarray(region, float)
    u = qmc.Sobol(robot.n, scramble=True, seed=seed).random(n)
    Q = region[:, 0] + u * (region[:, 1] - region[:, 0])
    return np.vstack([0.5 * (region[:, 0] + region[:, 1]), Q])


def anchor_positions(robot, spring: Spring, Q) -> np.ndarray:
    """A − P (npts, 3) in the body link's frame at the configurations ``Q``."""
    from .springs import points_in_from_frame, relative_transforms
    bl, al = body_link(robot, spring), anchor_link(robot, spring)
    if spring.body == "from":
        return points_in_from_frame(robot, bl, al, _anchor(spring), Q) - spring.pulley
    R, p = relative_transforms(robot, al, bl, np.atleast_2d(Q))   # A on the proximal link, seen from the distal
    return np.einsum("ski,sk->si", R, _anchor(spring) - p) - spring.pulley


def pulley_summary(robot, spring: Spring, region, Q=None) -> dict:
    """The pulley's force-law error over ``region`` at the sample configurations ``Q``
    (default :func:`region_samples`): the wrap allowance ``w0`` (m; the spring's own, else the
    one that centres the length error), the largest length error (m), force error ``|F − F_ideal|`` at A (N), and
    generalized-force error per joint (N·m or N), each the largest over the samples; ``wrap``
    (:func:`wrap_summary`) and its ``cable_off_pulley`` count.  A swivel pulley: the path in the
    plane of H, P and A (:func:`swivel_path_length`), ``axis`` None."""
    Q = region_samples(robot, region) if Q is None else np.atleast_2d(Q)
    A = anchor_positions(robot, spring, Q)
    P, H = spring.pulley, spring.hook
    h = float(np.linalg.norm(H - P))
    L, grad = spring_path(robot, spring, A)
    d = np.linalg.norm(A, axis=1)
    err = L - h - d
    wrap = wrap_summary(robot, spring, Q)
    w0 = 0.5 * float(err.max() + err.min()) if spring.wrap_allowance is None else float(spring.wrap_allowance)
    k = spring.effective_rate
    ideal = spring.tension(d)[:, None] * (A / d[:, None])
    real = spring.tension(L - h - w0)[:, None] * grad
    f_err = np.linalg.norm(real - ideal, axis=1)
    g_err = _generalized_force_error(robot, spring, Q, w0)
    swivel = bool(getattr(spring, "swivel", False))
    return {"wrap_allowance": w0, "axis": None if swivel else pulley_axis(robot, spring).tolist(), "swivel": swivel,
            "length_error": float(np.abs(err - w0).max()),
            "force_error": float(f_err.max()), "force_error_share": float(f_err.max() / max(k * d.max(), 1e-300)),
            "generalized_force_error": g_err.tolist(), "samples": len(Q), "cable_off_pulley": wrap["cable_off_pulley"],
            "wrap": wrap,
            "method": "largest over scrambled-Sobol configurations of the region (numerical, not a bound "
                      "certificate)"}


def wrap_allowance(robot, spring: Spring, region, Q=None) -> float:
    """The wrap allowance ``w0`` (m) of :func:`pulley_summary` alone: the spring's own
    ``wrap_allowance`` (the cable as built), else the cable length that centres the path's
    length error ``L − h − |A − P|`` over ``region``."""
    if spring.wrap_allowance is not None:
        return float(spring.wrap_allowance)
    Q = region_samples(robot, region) if Q is None else np.atleast_2d(Q)
    A = anchor_positions(robot, spring, Q)
    h = float(np.linalg.norm(spring.hook - spring.pulley))
    L, _ = spring_path(robot, spring, A)
    err = L - h - np.linalg.norm(A, axis=1)
    return 0.5 * float(err.max() + err.min())


def _anchor_jacobians(robot, spring: Spring, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A in the body link's frame (S, 3) and the Jacobian of its velocity relative to that link
    (S, 3, nv) at every row of ``Q``: one Pinocchio pass per configuration."""
    import pinocchio as pin
    check_springs(robot, [spring])
    model = robot.model
    data = model.createData()
    bl, al = body_link(robot, spring), anchor_link(robot, spring)
    anchor = _anchor(spring)
    a = np.empty((len(Q), 3))
    J = np.empty((len(Q), 3, model.nv))
    for s, q in enumerate(Q):
        pin.computeJointJacobians(model, data, robot.check_q(q))
        a[s], J[s] = _relative_jacobian(model, data, al, bl, anchor)
    return a, J


def _cable_forces(robot, spring: Spring, Q, w0: float, ideal: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
    """At every row of ``Q``: the generalized force (S, nv) of the cable's tangent law with the
    wrap allowance ``w0`` (:func:`pulley_force`), and (``ideal``; else None) of the ideal pull
    ``k (A − P)`` (the gradient of ``½ k |A − P|²``, the spring without its pulley's radius)."""
    if spring.mount != "pulley":
        raise SpringError(f"{spring.label}: pulley_force needs mount = \"pulley\"")
    Q = np.atleast_2d(np.asarray(Q, float))
    a, J = _anchor_jacobians(robot, spring, Q)
    P, H = spring.pulley, spring.hook
    L, grad = spring_path(robot, spring, a - P)
    h = float(np.linalg.norm(H - P))
    real = np.einsum("si,sij->sj", spring.tension(L - h - w0)[:, None] * grad, J)
    if not ideal:
        return real, None
    ideal_spring, u = spring.ideal(), a - P
    if ideal_spring.polynomial:
        pull = ideal_spring.stiffness * u
    else:
        d = np.linalg.norm(u, axis=1)
        pull = np.where(d > 0, ideal_spring.tension(d) / np.where(d > 0, d, 1.0), 0.0)[:, None] * u
    return real, np.einsum("si,sij->sj", pull, J)


def pulley_forces(robot, spring: Spring, Q, w0: float = 0.0) -> np.ndarray:
    """:func:`pulley_force` at every row of ``Q`` ((S, N) → (S, N)), the cable law at all rows
    at once."""
    return _cable_forces(robot, spring, Q, w0)[0]


def pulley_force_gaps(robot, spring: Spring, Q, w0: float = 0.0) -> np.ndarray:
    """At every row of ``Q`` (S, N): :func:`pulley_force` less the ideal ``k |P − A|`` spring's
    generalized force (what the pulley's radius changes)."""
    real, ideal = _cable_forces(robot, spring, Q, w0, ideal=True)
    assert ideal is not None
    return real - ideal


def _generalized_force_error(robot, spring: Spring, Q: np.ndarray, w0: float) -> np.ndarray:
    """Per joint, the largest ``|pulley_force(q, w0) − spring_force(ideal, q)|`` over the rows of
    ``Q`` (:func:`pulley_force_gaps`)."""
    if not len(Q):
        return np.zeros(robot.model.nv)
    return np.max(np.abs(pulley_force_gaps(robot, spring, Q, w0)), axis=0)


def spring_body(robot, spring: Spring, region, Q=None) -> SpringBody:
    """The body of a pulley-mounted spring as a static capsule on its link: from H along
    the mount line to the body's far end at its longest over ``region``; the mass at the
    body's centre at mid-travel (it moves ±(s_max − s_min)/4 about it)."""
    if spring.mount != "pulley":
        raise SpringError(f"{spring.label}: only a pulley mount has a body on a link")
    Q = region_samples(robot, region) if Q is None else np.atleast_2d(Q)
    d = np.linalg.norm(anchor_positions(robot, spring, Q), axis=1)
    s = spring.free_length + np.maximum(spring.extension(d), 0.0)
    H, P = spring.hook, spring.pulley
    u = (P - H) / np.linalg.norm(P - H)
    ends = np.array([H, H + float(s.max()) * u])
    centre = H + 0.25 * float(s.min() + s.max()) * u
    return SpringBody(spring.label, body_link(robot, spring), ends,
                      bundle_radius(spring.outer_diameter or 0.0, spring.count), float(spring.mass or 0.0), centre)


def bundle_radius(outer_diameter: float, count: int = 1) -> float:
    """The radius (m) of the circle around ``count`` parallel bodies of ``outer_diameter``
    packed side by side (1: OD/2; 2: OD; 3: OD (1/2 + 1/√3); 4: OD (1 + √2)/2; more: a ring)."""
    r = 0.5 * outer_diameter
    if count <= 1:
        return r
    if count == 2:
        return 2 * r
    return r * (1.0 + 1.0 / math.sin(math.pi / count))


__all__ = ["COLLINEAR", "FLEET_LIMIT", "PLANAR", "WRAP_MARGIN", "SpringBody", "anchor_link", "anchor_positions",
           "body_link", "bundle_radius", "cable_angles", "deflection_angles", "natural_axis", "path_length",
           "pulley_axis", "pulley_force", "pulley_summary", "region_samples", "spring_body", "spring_path",
           "swivel_direction", "swivel_path_length", "wrap_allowance", "wrap_angles", "wrap_margin", "wrap_summary"]
