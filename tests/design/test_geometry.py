"""Geometry limits of designed springs (min_length, max_offset, clearance) against brute force:
coal distances called directly at 2,000 random configurations, and bracket lengths from an
independent quadratic programme (scipy) on the hull's faces."""
from __future__ import annotations

import warnings

import coal
import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize

from linearity.design.geometry import spec_sheets, spring_check
from linearity.design.spec import SpringSpec, loads_design
from linearity.model.collision import CollisionGeometryWarning, load_collision, segment_distance
from linearity.model.robot import load_robot

N_BRUTE = 2000


@pytest.fixture(scope="module")
def planar():
    robot = load_robot("planar_3r")
    with pytest.warns(CollisionGeometryWarning, match=r"link 2 \(link2\) has no collision geometry"):
        cm = load_collision(robot)
    return robot, cm


def _capsule(radius, A, D):
    """A coal capsule (or sphere at a point) from A to D and its placement."""
    from _support.dense_catalogue import coal_capsule
    return coal_capsule(radius, np.asarray(A, float), np.asarray(D, float))


def _brute(robot, cm, i, j, a, d, radius, Q, trim=0.05):
    """Smallest capsule distance to each other link, and to its own links j (key -1) and i
    (key -2) leaving out the ``trim`` m next to that link's anchor, by coal directly."""
    data = robot.model.createData()
    out: dict[int, float] = {}
    for q in Q:
        pin.forwardKinematics(robot.model, data, q)
        M = [data.oMi[k] for k in range(robot.model.njoints)]
        A, D = M[i].act(np.asarray(a, float)), M[j].act(np.asarray(d, float))
        L = np.linalg.norm(D - A)
        f = min(trim / L, 1.0) if L > 0 else 1.0
        for g, h in enumerate(cm.hulls):
            tf = coal.Transform3s(M[g].rotation, M[g].translation)
            keys = [(g, A, D)] if g not in (i, j) else []
            if g == j:
                keys.append((-1, A, A + (1 - f) * (D - A)))
            if g == i:
                keys.append((-2, A + f * (D - A), D))
            for key, X, Y in keys:
                shape, ctf = _capsule(radius, X, Y)
                dist = coal.distance(shape, ctf, h.shape, tf, coal.DistanceRequest(), coal.DistanceResult())
                out[key] = min(out.get(key, np.inf), dist)
    return out


def _brute_pair(robot, s1, s2, r1, r2, Q):
    """Smallest distance between two springs' capsules by coal directly (capsule vs capsule)."""
    data = robot.model.createData()
    best = np.inf
    for q in Q:
        pin.forwardKinematics(robot.model, data, q)
        ends = [(data.oMi[i].act(np.asarray(a, float)), data.oMi[j].act(np.asarray(d, float)))
                for i, j, a, d in (s1, s2)]
        c1, t1 = _capsule(r1, *ends[0])
        c2, t2 = _capsule(r2, *ends[1])
        best = min(best, coal.distance(c1, t1, c2, t2, coal.DistanceRequest(), coal.DistanceResult()))
    return best


def _offset_qp(hull, p) -> float:
    """Distance (m) from p to {y : A y + b ≤ 0} by SLSQP (independent of coal)."""
    p = np.asarray(p, float)
    if np.all(hull.A @ p + hull.b <= 0):
        return 0.0
    r = minimize(lambda y: float(np.sum((y - p) ** 2)), hull.vertices.mean(0), method="SLSQP",
                 constraints=[{"type": "ineq", "fun": lambda y: -(hull.A @ y + hull.b),
                               "jac": lambda y: -hull.A}], options={"ftol": 1e-14, "maxiter": 500})
    return float(np.sqrt(r.fun))


@pytest.mark.slow
def test_search_matches_brute_force(planar):
    robot, cm = planar
    a, d = [0.2, 0.0, 0.06], [0.1, 0.02, 0.05]
    sp = SpringSpec(name="s", to_link=3, from_link=1, clearance=0.005, radius=0.01)
    region = np.asarray(robot.limits(), float)
    chk = spring_check(robot, cm, sp, 1, 3, a, d, region)
    Q = np.random.default_rng(3).uniform(region[:, 0], region[:, 1], (N_BRUTE, robot.n))
    brute = _brute(robot, cm, 1, 3, a, d, sp.radius, Q, trim=0.0)
    assert set(brute) == set(chk["links"])
    for g, v in chk["links"].items():
        # the search minimises: never above the random brute force (up to its polish tolerance)
        assert v["distance"] <= brute[g] + 1e-4, (g, v["distance"], brute[g])
        assert v["distance"] >= brute[g] - 0.02, (g, v["distance"], brute[g])
        again = _brute(robot, cm, 1, 3, a, d, sp.radius, np.array([v["q"]]), trim=0.0)[g]
        assert again == pytest.approx(v["distance"], abs=1e-9)
    for end, link, p in (("offset_from", 1, a), ("offset_to", 3, d)):
        assert chk[end] == pytest.approx(_offset_qp(cm.hulls[link], p), abs=1e-6)


DESIGN = """
model = "planar_3r"
name = "geom"
[[springs]]
name = "s"
from = 1
to = 3
stiffness = 200
box_from = [[0.1, -0.05, 0.0], [0.35, 0.05, 0.12]]
box_to = [[-0.05, -0.05, 0.0], [0.05, 0.05, 0.12]]
start_from = [0.25, 0.0, 0.07]
start_to = [0.0, 0.0, 0.07]
max_force = 100
min_length = 0.05
max_offset = 0.05
clearance = 0.005
radius = 0.01
[solve]
multistart = 1
"""


@pytest.mark.slow
def test_design_meets_limits_under_brute_force(planar):
    from linearity.design.pipeline import solve
    robot, cm = planar
    spec = loads_design(DESIGN)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = solve(spec)
    assert np.isfinite(res.le_after) and res.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    s = res.spring_objects()[0]
    region = np.asarray(res.problem.index.region, float)
    Q = np.random.default_rng(5).uniform(region[:, 0], region[:, 1], (N_BRUTE, robot.n))
    brute = _brute(robot, cm, 1, 3, s.point_prev, s.point, 0.01, Q)
    assert min(v for g, v in brute.items() if g >= 0) >= 0.005 - 1e-6, brute
    assert min(brute[-1], brute[-2]) >= 0.005 - 1e-6, brute
    assert _offset_qp(cm.hulls[1], s.point_prev) <= 0.05 + 1e-6
    assert _offset_qp(cm.hulls[3], s.point) <= 0.05 + 1e-6
    from linearity.model.springs import Spring, spring_lengths
    lengths = np.array([spring_lengths(robot, [Spring(3, s.point_prev, s.point, 1.0, from_link=1)], q)[0]
                        for q in Q])
    assert lengths.min() >= 0.05 - 1e-6
    sheet = spec_sheets(res)[0]
    assert sheet["length_min"] <= lengths.min() + 1e-9
    assert sheet["travel"] == pytest.approx(sheet["length_max"] - sheet["length_min"])
    assert sheet["force_max"] <= 100 * (1 + 1e-6)
    for item in sheet["distances"]:
        assert item["distance"] <= brute[item["link"]] + 1e-4


@pytest.mark.slow
def test_former_ur5_buildable_springs_fail_the_corrected_check():
    """The springs that studies/designs/ur5_springs_buildable.toml gave before the own links,
    the other springs and the mesh surfaces were checked (shipped in tests/design/data, with the
    former file's limits and region here: brackets <= 0.05 m, 5 mm clearance, capsules of 0.01 m,
    |q3| <= 2.5 rad): every one meets its other-link clearance under brute-force coal at 2,000
    random configurations, as reported then, but each passes through one of its own links beyond
    its bracket, and the corrected check says so (its distance at most the brute force's, both
    below the limit).  (The file itself has since been re-designed, studies/designs/README.md.)"""
    from pathlib import Path

    from linearity.model.springs import load_springs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("ur5")
        cm = load_collision(robot)
    springs = load_springs(Path(__file__).parent / "data" / "ur5_springs_buildable.springs.toml")
    specs = [SpringSpec(name=n, to_link=s.link, from_link=s.from_link, max_offset=0.05, clearance=0.005,
                        radius=0.01, min_length=0.05) for n, s in zip(("sh", "fa", "el"), springs)]
    assert len(springs) == 3
    region = np.array([[-np.pi, np.pi], [-np.pi, 0.0], [-2.5, 2.5], [-np.pi, np.pi], [-np.pi, np.pi],
                       [-np.pi, np.pi]])
    Q = np.random.default_rng(7).uniform(region[:, 0], region[:, 1], (N_BRUTE, robot.n))
    for s, sp in zip(springs, specs):
        i, j = s.from_link, s.link
        brute = _brute(robot, cm, i, j, s.point_prev, s.point, 0.01, Q)
        assert min(v for g, v in brute.items() if g >= 0) >= 0.005 - 1e-6, (i, j, brute)
        own = min(brute[-1], brute[-2])
        assert own < 0.0, (i, j, brute)                           # inside its own link
        chk = spring_check(robot, cm, sp, i, j, s.point_prev, s.point, region)
        assert min(chk["links"][-1]["distance"], chk["links"][-2]["distance"]) <= own + 1e-4   # polish tolerance
        assert chk["clearance_violation"] > 0.005


def test_hulls_contain_the_urdf_collision_geometry():
    """Every vertex of UR5's collision meshes (loaded here by Pinocchio directly) lies in its
    link's hull, and a point beyond a hull face is as far from it as coal says."""
    from pathlib import Path

    from linearity.model.collision import point_distance
    robot = load_robot("ur5")
    cm = load_collision(robot)
    gm = pin.buildGeomFromUrdf(robot.model, robot.source, pin.GeometryType.COLLISION,
                               package_dirs=[str(p) for p in Path(robot.source).resolve().parents])
    seen = set()
    for g in gm.geometryObjects:
        if not hasattr(g.geometry, "vertices"):
            continue
        V = np.asarray(g.geometry.vertices()) @ g.placement.rotation.T + g.placement.translation
        h = cm.hulls[g.parentJoint]
        assert np.max(V @ h.A.T + h.b) <= 1e-9
        seen.add(g.parentJoint)
    assert seen == set(range(robot.n + 1))
    h = cm.hulls[3]
    k = int(np.argmax(h.A[:, 2]))           # a face looking along +z of the forearm
    foot = h.vertices[np.argmin(np.abs(h.vertices @ h.A[k] + h.b[k]))]
    p = foot + 0.03 * h.A[k]
    d = point_distance(h, (np.eye(3), np.zeros(3)), p)[0]
    assert d <= 0.03 + 1e-9 and d == pytest.approx(_offset_qp(h, p), abs=1e-6)


def test_screened_minima_equal_coal_at_every_sample():
    """The face-bound screening finds the same smallest distance (and row) as coal at every
    one of 600 configurations, for each link and each point, on UR5's meshes."""
    from linearity.design.geometry import _distances, screened_minima
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("ur5")
        cm = load_collision(robot)
    Q = np.random.default_rng(4).uniform(-3, 3, (600, robot.n))
    for i, j, a, d in ((1, 2, [0.05, 0.1, 0.05], [0.1, 0.0, 0.15]), (1, 3, [0.0, 0.05, 0.1], [0.0, 0.02, 0.1])):
        full = _distances(robot, cm, i, j, a, d, 0.01, Q)
        fast = screened_minima(robot, cm, i, j, a, d, 0.01, Q)
        assert set(full) == set(fast)
        for g, vals in full.items():
            assert fast[g][0] == pytest.approx(float(vals.min()), abs=1e-12)
            assert vals[fast[g][1]] == pytest.approx(float(vals.min()), abs=1e-12)


def _planar_problem():
    from linearity.design.spec import build_index
    from linearity.design.variables import build_problem
    spec = loads_design(DESIGN)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(spec.model)
        return build_problem(spec, robot, build_index(spec, robot)), robot


def test_clearance_rows_are_the_separating_planes():
    """Every clearance row of the planar design, at the linearisation point (the starts), from
    coal directly: for each measured segment (the whole spring against another link, the
    spring beyond the 0.05 m bracket against its own links) the smaller of its two end rows is
    the segment's distance to that link (the plane through the nearest point supports the
    hull); the rows ask clearance + radius plus ROW_MARGIN; and no (sample, link) within
    PLANE_BAND of its limit is missing."""
    import re

    import casadi as ca

    from linearity.design.geometry import CLEARANCE_SAMPLES, PLANE_BAND, ROW_MARGIN, sobol
    pr, robot = _planar_problem()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cm = load_collision(robot)
    g = np.asarray(ca.Function("g", [pr.x], [pr.g_expr])(pr.x0)).reshape(-1)
    rows: dict[tuple, list] = {}
    for k, c in enumerate(pr.constraints):
        m = re.search(r"spring s (spring|spring beyond its brackets) clearance .* from link (\d+) .* sample (\d+)$",
                      c.name)
        if m:
            assert c.lb == pytest.approx(0.005 + 0.01 + ROW_MARGIN)
            rows.setdefault((m.group(1), int(m.group(2)), int(m.group(3)) - 1), []).append(g[k])
    assert rows
    a, d = np.array([0.25, 0.0, 0.07]), np.array([0.0, 0.0, 0.07])
    Q = sobol(np.asarray(pr.index.region, float), CLEARANCE_SAMPLES, seed=0)
    seen = set()
    for s, q in enumerate(Q):
        P = cm.placements(robot, q)
        A, D = P[1][0] @ a + P[1][1], P[3][0] @ d + P[3][1]
        f = min(0.05 / np.linalg.norm(D - A), 1.0)
        own = "spring beyond its brackets"
        for what, link, X, Y in [("spring", 0, A, D), ("spring", 2, A, D), (own, 3, A, A + (1 - f) * (D - A)),
                                 (own, 1, A + f * (D - A), D)]:
            dist = segment_distance(cm.hulls[link], P[link], X, Y, 0.0)[0]
            if dist <= 0.015 + PLANE_BAND - 1e-9:
                seen.add((what, link, s))
                assert min(rows[(what, link, s)]) == pytest.approx(dist, abs=1e-6)   # coal GJK tolerance
    assert seen == set(rows)


@pytest.mark.slow
def test_verdict_names_the_violated_limit():
    """limits_check: every limit holds for the solved planar design; the same design judged
    against a clearance of 0.3 m is NOT buildable, with the spring, link, value, required value
    and by how much, and the text says so first."""
    from dataclasses import replace

    from linearity.design.geometry import limits_verdict
    from linearity.design.pipeline import solve
    from linearity.present.design_text import report_text
    spec = loads_design(DESIGN)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = solve(spec)
        rep = res.to_dict()
    lim = rep["limits_check"]
    assert lim["all_hold"] and lim["violations"] == [] and lim["smallest_clearance_margin"] >= -1e-6
    assert lim["exchange"]["rounds"] >= 1 and lim["exchange"]["stopped"] is None
    assert "buildable: every spring limit holds" in report_text(rep)
    rec = res.problem.springs[0]
    rec["spec"] = replace(rec["spec"], clearance=0.3)
    for key in [k for k in res.__dict__ if k.startswith("_geometry_checks")]:
        del res.__dict__[key]
    bad = limits_verdict(res)
    assert not bad["all_hold"] and bad["verdict"].startswith("NOT buildable")
    v = bad["violations"][0]
    assert v["spring"] == "s" and v["limit"] == "clearance" and v["level"] == 1 and v["mass"] is None
    assert v["by"] == pytest.approx(0.3 - v["value"], abs=1e-12) and v["value"] < 0.3
    assert v["link_name"] and v["q"] is not None and "lower clearance" in v["hint"]
    rep2 = res.to_dict()
    assert rep2["warnings"][0] == rep2["limits_check"]["verdict"]
    text = report_text(rep2)
    assert text.splitlines()[3].startswith("!!! NOT buildable")


@pytest.mark.slow
def test_adjusted_points_are_checked_at_every_level(planar):
    """With ``adjust = "from"`` each payload level has its own point: the checks (and the
    verdict) are per level, each level's spring keeps its limits under brute-force coal, and
    the report says so."""
    from linearity.design.geometry import geometry_checks
    from linearity.design.pipeline import solve
    robot, cm = planar
    text = DESIGN.replace('radius = 0.01\n', 'radius = 0.01\nadjust = "from"\n') + \
        "[payload]\nmass = [0, 1]\nlevels = 2\n"
    spec = loads_design(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = solve(spec)
        rep = res.to_dict()
    region = np.asarray(res.problem.index.region, float)
    Q = np.random.default_rng(9).uniform(region[:, 0], region[:, 1], (N_BRUTE // 2, robot.n))
    for lev in range(2):
        s = res.spring_objects(lev)[0]
        chk = geometry_checks(res, lev)[0]
        direct = spring_check(robot, cm, res.problem.springs[0]["spec"], 1, 3, s.point_prev, s.point, region,
                              final=True)   # the report's check is the dense final one
        assert chk["offset_from"] == pytest.approx(direct["offset_from"], abs=1e-12)
        for g, v in direct["links"].items():
            assert chk["links"][g]["distance"] == pytest.approx(v["distance"], abs=1e-12)
        if rep["limits_check"]["all_hold"]:
            brute = _brute(robot, cm, 1, 3, s.point_prev, s.point, 0.01, Q)
            assert min(brute.values()) >= 0.005 - 1e-6, (lev, brute)
    assert {v["level"] for v in rep["limits_check"]["violations"]} <= {1, 2}


UR5_SPRINGS = ((1, 2, [0.05, 0.1, 0.05], [0.1, 0.0, 0.15]), (1, 3, [0.0, 0.05, 0.1], [0.0, 0.02, 0.1]),
               (2, 3, [0.07, -0.03, 0.45], [0.07, 0.0, 0.12]))


@pytest.fixture(scope="module")
def ur5():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("ur5")
        return robot, load_collision(robot)


def test_own_link_and_spring_distances_equal_coal(ur5):
    """At 2,000 random configurations, every distance key of the checks (other links, the own
    links beyond the 0.05 m brackets) and the spring-to-spring distance (closed form) equal coal
    called directly, configuration by configuration."""
    from linearity.design.geometry import _distances, pair_distances
    robot, cm = ur5
    Q = np.random.default_rng(21).uniform(-3, 3, (N_BRUTE, robot.n))
    for i, j, a, d in UR5_SPRINGS:
        mine = _distances(robot, cm, i, j, a, d, 0.01, Q, trim=0.05)
        for s in range(0, N_BRUTE, 5):      # coal per configuration (every fifth: the test's time)
            brute = _brute(robot, cm, i, j, a, d, 0.01, Q[s:s + 1], trim=0.05)
            for g, v in brute.items():
                assert mine[g][s] == pytest.approx(v, abs=1e-6), (i, j, g, s)
        assert min(mine[-1].min(), mine[-2].min()) < 0.005    # the own links are really measured
    (i1, j1, a1, d1), (i2, j2, a2, d2) = UR5_SPRINGS[0], UR5_SPRINGS[1]
    mine = pair_distances(robot, cm, (i1, j1, np.array(a1), np.array(d1)), (i2, j2, np.array(a2), np.array(d2)),
                          0.01, 0.01, Q)
    for s in range(N_BRUTE):
        assert mine[s] == pytest.approx(_brute_pair(robot, UR5_SPRINGS[0], UR5_SPRINGS[1], 0.01, 0.01, Q[s:s + 1]),
                                        abs=1e-6), s


@pytest.mark.slow
def test_final_check_agrees_with_a_dense_independent_check(ur5):
    """The final check (Sobol + corners + polish) against an independent oracle, coal at 20,000
    random configurations plus the region's corners: for every distance of three UR5 springs
    (other links, own links beyond the brackets) and every pair of springs, the final check
    finds a distance at least as small (so a verdict "holds" is never contradicted by the
    oracle, up to the local polish's tolerance: 0.01 mm within 20 mm of the limit, where the
    verdict is decided; 1 mm beyond, where it is polished loosely), and its configuration
    reproduces its value."""
    from itertools import product

    from linearity.design.geometry import pair_check
    robot, cm = ur5
    region = np.array([[-np.pi, np.pi], [-np.pi, 0.0], [-2.5, 2.5], [-np.pi, np.pi], [-np.pi, np.pi],
                       [-np.pi, np.pi]])
    corners = np.array(list(product(*region)))
    Q = np.vstack([np.random.default_rng(28).uniform(region[:, 0], region[:, 1], (20000, robot.n)), corners])
    sp = SpringSpec(name="s", to_link=2, clearance=0.005, radius=0.01, max_offset=0.05)
    for i, j, a, d in UR5_SPRINGS:
        chk = spring_check(robot, cm, sp, i, j, a, d, region, final=True)
        oracle = _brute(robot, cm, i, j, a, d, 0.01, Q, trim=0.05)
        for g, v in chk["links"].items():
            tol = 1e-5 if oracle[g] < 0.025 else 1e-3     # the polish: tight near the limit (0.005 + 0.02 m)
            assert v["distance"] <= oracle[g] + tol, (i, j, g, v["distance"], oracle[g])
            again = _brute(robot, cm, i, j, a, d, 0.01, np.array([v["q"]]), trim=0.05)[g]
            assert again == pytest.approx(v["distance"], abs=1e-6)
    for s1, s2 in ((0, 1), (0, 2), (1, 2)):
        t1, t2 = [(i, j, np.array(a), np.array(d)) for i, j, a, d in (UR5_SPRINGS[s1], UR5_SPRINGS[s2])]
        chk = pair_check(robot, cm, t1, t2, 0.01, 0.01, region, final=True, clearance=0.005)
        oracle = _brute_pair(robot, UR5_SPRINGS[s1], UR5_SPRINGS[s2], 0.01, 0.01, Q)
        assert chk["distance"] <= oracle + (1e-5 if oracle < 0.025 else 1e-3), (s1, s2, chk["distance"], oracle)


@pytest.mark.slow
def test_shipped_ur5_buildable_springs_hold_under_a_dense_independent_check(ur5):
    """The re-designed studies/designs/ur5_springs_buildable.toml (its fixed points, the layout
    of every UR5 buildable file): coal called directly at 20,000 random configurations plus the
    region's 64 corners keeps every spring 5 mm from every link, from its own links beyond its
    brackets and from the other springs, every bracket within its max_offset (to the mesh
    surface) and every spring at least min_length long; and the final check finds each distance
    at least as small as the oracle (studies/designs/README.md: smallest margin +4.5 mm, el to
    its own upper arm)."""
    from itertools import product

    from _support import DESIGNS

    from linearity.design.geometry import bracket_length
    from linearity.design.spec import load_design
    from linearity.index.le import check_region
    from linearity.model.springs import Spring, spring_lengths
    robot, cm = ur5
    spec = load_design(DESIGNS / "ur5_springs_buildable.toml")
    region = check_region(robot, spec.region)
    corners = np.array(list(product(*region)))
    Q = np.vstack([np.random.default_rng(2026).uniform(region[:, 0], region[:, 1], (20000, robot.n)), corners])
    ends = []
    for sp in spec.springs:
        i, j = int(sp.from_link), int(sp.to_link)
        a, d = np.asarray(sp.at_from[1], float), np.asarray(sp.at_to[1], float)
        ends.append((i, j, a, d))
        oracle = _brute(robot, cm, i, j, a, d, sp.radius, Q, trim=sp.max_offset)
        assert min(oracle.values()) >= sp.clearance + 0.004, (sp.name, oracle)    # +4.5 mm found
        assert bracket_length(cm.hulls[i], a) <= sp.max_offset and bracket_length(cm.hulls[j], d) <= sp.max_offset
        chk = spring_check(robot, cm, sp, i, j, a, d, region, final=True)
        for g, v in chk["links"].items():
            assert v["distance"] <= oracle[g] + (1e-5 if oracle[g] < 0.025 else 1e-3), (sp.name, g)
        lengths = [spring_lengths(robot, [Spring(j, a, d, 1.0, from_link=i)], q)[0] for q in Q[::10]]
        assert min(lengths) >= sp.min_length
    for s1, s2 in ((0, 1), (0, 2), (1, 2)):
        assert _brute_pair(robot, ends[s1], ends[s2], 0.01, 0.01, Q) >= 0.005 + 0.004, (s1, s2)


@pytest.mark.slow
def test_shipped_panda_buildable_springs_hold_under_a_dense_independent_check():
    """The re-designed studies/designs/panda_payload_buildable_fixed.toml (its fixed points, also
    those of the adjustable file): coal called directly at 20,000 random configurations plus the
    region's 128 corners keeps both springs 5 mm from every link, from their own links beyond
    the brackets and from each other, every bracket within max_offset (to the mesh surface) and
    every spring at least min_length long; and the final check finds each distance at least as
    small as the oracle (studies/designs/README.md: smallest margin +9.4 mm, sh to its own link 1;
    sh to the wrist, link 7, +12.4 mm at q4 = -2.4 rad)."""
    from itertools import product

    from _support import DESIGNS

    from linearity.design.geometry import bracket_length
    from linearity.design.spec import load_design
    from linearity.index.le import check_region
    from linearity.model.springs import Spring, spring_lengths
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("panda")
        cm = load_collision(robot)
    spec = load_design(DESIGNS / "panda_payload_buildable_fixed.toml")
    region = check_region(robot, spec.region)
    corners = np.array(list(product(*region)))
    Q = np.vstack([np.random.default_rng(2026).uniform(region[:, 0], region[:, 1], (20000, robot.n)), corners])
    ends = []
    for sp in spec.springs:
        i, j = int(sp.from_link), int(sp.to_link)
        a, d = np.asarray(sp.at_from[1], float), np.asarray(sp.at_to[1], float)
        ends.append((i, j, a, d))
        oracle = _brute(robot, cm, i, j, a, d, sp.radius, Q, trim=sp.max_offset)
        assert min(oracle.values()) >= sp.clearance + 0.008, (sp.name, oracle)    # +9.4 mm found
        assert bracket_length(cm.hulls[i], a) <= sp.max_offset and bracket_length(cm.hulls[j], d) <= sp.max_offset
        chk = spring_check(robot, cm, sp, i, j, a, d, region, final=True)
        for g, v in chk["links"].items():
            assert v["distance"] <= oracle[g] + (1e-5 if oracle[g] < 0.025 else 1e-3), (sp.name, g)
        lengths = [spring_lengths(robot, [Spring(j, a, d, 1.0, from_link=i)], q)[0] for q in Q[::10]]
        assert min(lengths) >= sp.min_length
    assert _brute_pair(robot, ends[0], ends[1], 0.01, 0.01, Q) >= 0.005 + 0.008    # +15.0 mm found


def test_design_without_geometry_limits_says_geometry_not_checked():
    """Springs without min_length, max_offset or clearance: the verdict and the text say
    "geometry not checked", never that every limit holds."""
    from linearity.design.pipeline import solve
    from linearity.present.design_text import report_text
    text = "\n".join(line for line in DESIGN.splitlines()
                     if not line.startswith(("min_length", "max_offset", "clearance", "radius")))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rep = solve(loads_design(text)).to_dict()
    lim = rep["limits_check"]
    assert lim["all_hold"] and not lim["geometry_checked"]
    assert lim["verdict"].startswith("geometry not checked")
    out = report_text(rep)
    assert "geometry not checked" in out and "every spring limit holds" not in out


@pytest.mark.slow
def test_unused_spring_adds_no_mass():
    """The README's design: spring sh ends unused (k ≈ 0, left out of springs.toml); the
    design is solved again without its mass, so the links carry only the used springs' halves
    and added_mass counts only them."""
    from _support import DESIGNS

    from linearity.design.pipeline import solve
    from linearity.design.spec import load_design
    spec = load_design(DESIGNS / "ur5_springs_nonadjacent.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = solve(spec)
        rep = res.to_dict()
    used = {s["name"]: s["used"] for s in rep["springs"]}
    assert not used["sh"] and used["fa"] and used["el"]
    assert rep["added_mass"] == pytest.approx(0.4, abs=1e-12)
    gained = sum(link["mass_after"] - link["mass_before"] for link in rep["links"])
    assert gained == pytest.approx(0.4, abs=1e-9)        # fa and el: 0.1 kg at each moving end
    assert any("sh unused" in w for w in rep["warnings"])
