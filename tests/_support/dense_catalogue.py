"""An independent dense check of a catalogue design's geometry (docs/springs.md, "Catalogue
parts"): coal called directly at 20,000 uniform random configurations plus the region's
corners, the cables (P → A, their spring's radius) and the part bodies (H → H + longest body,
the bundle's radius) as capsules placed by Pinocchio.  Every cable and body must keep its
spring's ``clearance`` from every link but its own, from its own links beyond the brackets
(``max_offset`` next to each attachment; a body on its link: all but both brackets, static), and
from the other springs' cables and bodies.  A bounding-sphere screen skips link pairs that are
certainly farther than 5 cm (a lower bound: nothing near is skipped)."""
from __future__ import annotations

import numpy as np


def coal_capsule(radius, X, Y):
    """A coal capsule from X to Y (world) and its placement."""
    import coal
    u = Y - X
    L = float(np.linalg.norm(u))
    if L < 1e-12:
        return coal.Sphere(radius), coal.Transform3s(np.eye(3), X)
    z = u / L
    x = np.cross([0.0, 0.0, 1.0] if abs(z[2]) < 0.9 else [1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    return coal.Capsule(radius, L), coal.Transform3s(np.stack([x, np.cross(z, x), z], 1), 0.5 * (X + Y))


def dense_catalogue_check(res, samples: int = 20000, seed: int = 20000, level: int = 0) -> tuple[dict, dict]:
    """``(worst, bad)``: the smallest distance (m) per (spring, cable|body, link) and per pair of
    capsules of different springs over the sample, and those below their clearance, for the
    springs as built at payload ``level`` (0-based; an adjustable design's points differ)."""
    from itertools import product

    import coal
    import pinocchio as pin

    from linearity.design.realised import realise_springs
    from linearity.model.collision import load_collision
    from linearity.model.pulley import anchor_link, body_link, bundle_radius
    from linearity.model.springs import length_max
    robot = res.problem.robot
    cm = load_collision(robot)
    region = np.asarray(res.problem.index.region, float)
    Q = np.vstack([np.random.default_rng(seed).uniform(region[:, 0], region[:, 1], (samples, robot.n)),
                   np.array(list(product(*region)))])
    items = []              # (spring, kind, link of X, X, link of Y, Y, radius, trim, clearance)
    for s, rec in zip(realise_springs(res, level), res.problem.springs):
        sp = rec["spec"]
        bl, al = body_link(robot, s), anchor_link(robot, s)
        anchor = s.point if s.body == "from" else s.point_prev
        d_hi = float(length_max(robot, s.from_link, s.link, s.point_prev, s.point, region)[0])
        longest = s.free_length + float(s.extension(d_hi))
        u = (s.pulley - s.hook) / np.linalg.norm(s.pulley - s.hook)
        items.append((sp.name, "cable", bl, s.pulley, al, anchor, sp.radius, sp.max_offset, sp.clearance))
        items.append((sp.name, "body", bl, s.hook, bl, s.hook + longest * u, bundle_radius(s.outer_diameter, s.count),
                      sp.max_offset, sp.clearance))
    centres = [h.vertices.mean(0) for h in cm.hulls]
    radii = [float(np.linalg.norm(h.vertices - c, axis=1).max()) for h, c in zip(cm.hulls, centres)]
    req, res_ = coal.DistanceRequest(), coal.DistanceResult()
    data = robot.model.createData()
    worst: dict[tuple, float] = {}

    def note(key, X, Y, r, shape, tf, centre, rad, need):
        mid, half = 0.5 * (X + Y), 0.5 * float(np.linalg.norm(Y - X))
        if np.linalg.norm(mid - centre) - half - r - rad > need + 0.05:
            return
        cap, ctf = coal_capsule(r, X, Y)
        worst[key] = min(worst.get(key, np.inf), coal.distance(cap, ctf, shape, tf, req, res_))
    for name, kind, lx, X, _ly, Y, r, trim, _c in items:     # a body on its own link: static, beyond both brackets
        if kind == "body":
            P = next(it[3] for it in items if it[0] == name and it[1] == "cable")
            u = (P - X) / np.linalg.norm(P - X)
            t1 = min(float(np.linalg.norm(Y - X)), float(np.linalg.norm(P - X)) - trim)
            if t1 > trim:
                cap, ctf = coal_capsule(r, X + trim * u, X + t1 * u)
                worst[(name, kind, lx)] = coal.distance(cap, ctf, cm.hulls[lx].shape, coal.Transform3s(), req, res_)
    for q in Q:
        pin.forwardKinematics(robot.model, data, q)
        M = [data.oMi[k] for k in range(robot.model.njoints)]
        world = [(name, kind, M[lx].act(np.asarray(X, float)), M[ly].act(np.asarray(Y, float)), lx, ly, r, trim, c)
                 for name, kind, lx, X, ly, Y, r, trim, c in items]
        for g, h in enumerate(cm.hulls):
            tf = coal.Transform3s(M[g].rotation, M[g].translation)
            centre = M[g].act(centres[g])
            for name, kind, X, Y, lx, ly, r, trim, c in world:
                if kind == "body":
                    segs = [] if g == lx else [(X, Y)]
                else:
                    f = min(trim / float(np.linalg.norm(Y - X)), 1.0)
                    segs = [(X, Y)] if g not in (lx, ly) else []
                    if g == lx and f < 1.0:
                        segs.append((X + f * (Y - X), Y))        # beyond the pulley's bracket
                    if g == ly and f < 1.0:
                        segs.append((X, X + (1 - f) * (Y - X)))  # short of the anchor's bracket
                for X2, Y2 in segs:
                    note((name, kind, g), X2, Y2, r, h.shape, tf, centre, radii[g], c)
        for a in range(len(world)):
            for b in range(a + 1, len(world)):
                if world[a][0] == world[b][0]:
                    continue                           # a spring's body meets its own cable at the pulley
                (n1, k1, X1, Y1), (n2, k2, X2, Y2) = world[a][:4], world[b][:4]
                c1, t1 = coal_capsule(world[a][6], X1, Y1)
                c2, t2 = coal_capsule(world[b][6], X2, Y2)
                key = (n1, k1, n2, k2)
                worst[key] = min(worst.get(key, np.inf), coal.distance(c1, t1, c2, t2, req, res_))
    need = {it[0]: it[8] for it in items}
    bad = {k: v for k, v in worst.items() if v < max(need[k[0]], need[k[2]] if len(k) == 4 else 0.0) - 1e-6}
    return worst, bad
