"""Pulley mounts: the wrap arc against an independent tangent construction, the bodies'
clearance against brute-force coal, a fixed hook that lets the cable leave its pulley is
flagged, and a hook chosen in a box keeps the cable on its pulley over an independent denser
sample."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from linearity.design.pipeline import optimize
from linearity.design.spec import loads_design
from linearity.model.pulley import WRAP_MARGIN, wrap_angles

DESIGN = Path(__file__).resolve().parents[2] / "studies" / "designs" / "planar_3r_catalogue.toml"


def _frame(n):
    n = np.asarray(n, float) / np.linalg.norm(n)
    t = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(n, t)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1), n


def construct_arc(h, a, rho, n) -> float:
    """The counter-clockwise (about n) wrap from the tangent points, built explicitly: the
    tangent point from H where the cable arrives moving counter-clockwise, the one towards A
    where it leaves counter-clockwise, and the angle between them in [0, 2π)."""
    e1, e2, n = _frame(n)
    H = np.array([h @ e1, h @ e2])
    A = np.array([a @ e1, a @ e2])

    def tangents(X):
        r, phi = np.linalg.norm(X), math.atan2(X[1], X[0])
        c = math.acos(rho / r)
        return [rho * np.array([math.cos(phi + s * c), math.sin(phi + s * c)]) for s in (1, -1)]

    def cross(u, v):
        return u[0] * v[1] - u[1] * v[0]
    th = next(t for t in tangents(H) if cross(t, t - H) > 0)        # arriving: moving counter-clockwise
    ta = next(t for t in tangents(A) if cross(t, A - t) > 0)        # leaving counter-clockwise
    return (math.atan2(ta[1], ta[0]) - math.atan2(th[1], th[0])) % (2 * math.pi)


def test_wrap_arc_against_an_explicit_tangent_construction():
    rng = np.random.default_rng(3)
    for _ in range(300):
        n = rng.normal(size=3)
        e1, e2, n = _frame(n)
        rho = rng.uniform(0.005, 0.03)
        h = rng.uniform(0.1, 0.8) * (math.cos(t := rng.uniform(0, 2 * math.pi)) * e1 + math.sin(t) * e2)
        a = np.array([rng.uniform(0.05, 0.6) * (math.cos(s) * e1 + math.sin(s) * e2)
                      for s in rng.uniform(0, 2 * math.pi, 5)])
        arc, fleet, tilt = wrap_angles(h, a, rho, n)
        for k in range(len(a)):
            ref = construct_arc(h, a[k], rho, n)
            assert (arc[k] - ref) % (2 * math.pi) == pytest.approx(0.0, abs=1e-9) or \
                (arc[k] - ref) % (2 * math.pi) == pytest.approx(2 * math.pi, abs=1e-9)
        assert fleet.max() < 1e-9 and tilt < 1e-9
        # out of the plane: the fleet angle is the cable's elevation above the pulley's plane
        z = rng.uniform(-0.05, 0.05)
        _, fl, _ = wrap_angles(h, a + z * n, rho, n)
        assert np.allclose(fl, np.arcsin(abs(z) / np.linalg.norm(a + z * n, axis=1)), atol=1e-12)


def _design(text_edit=None):
    text = DESIGN.read_text()
    if text_edit:
        text = text_edit(text)
    return optimize(loads_design(text, source=str(DESIGN), base=DESIGN.parent), out=None, plots=False)


def test_fixed_hook_that_lets_the_cable_leave_its_pulley_is_flagged():
    run = _design(lambda t: t.replace("box_hook = [[-0.45, -0.45, 0.0], [0.1, 0.05, 0.0]]",
                                      "hook = [-0.4, 0.05, 0.0]"))
    rep = run.report
    v = rep["limits_check"]
    assert not v["all_hold"] and v["verdict"].startswith("NOT buildable")
    wrap = [x for x in v["violations"] if x["limit"] == "wrap"]
    assert len(wrap) == 1 and wrap[0]["spring"] == "elbow" and wrap[0]["value"] < 0
    assert "a hook at [" in wrap[0]["hint"]                     # the point that would work
    assert any("wrap arc" in w for w in rep["warnings"])
    line = next(w for w in rep["warnings"] if w.startswith("spring 'elbow': its hook [-0.4, 0.05, 0]"))
    # 125 of the 513 search configurations, and the final check's smallest arc (refit_hooks adds it)
    assert "leaves the pulley in 126 of" in line and "a hook at [" in line and "\n" not in line
    elbow = next(p for p in rep["parts"] if p["spring"] == "elbow")
    assert elbow["hook"]["breaks"] and elbow["hook"]["margins"]["wrap"] < 0


@pytest.fixture(scope="module")
def box_run():
    return _design()


def test_hook_chosen_in_its_box_keeps_the_cable_on_the_pulley_over_20000_configurations(box_run):
    """An independent check: 20,000 uniform random configurations (not the design's Sobol set),
    the anchor placed by Pinocchio's forward kinematics, the arc built from the tangents."""
    import pinocchio as pin

    from linearity.design.parts import realise_springs
    res = box_run.result
    assert box_run.report["limits_check"]["all_hold"]
    s = realise_springs(res)[1]                               # the elbow: body on link 1, anchor on 2
    assert s.mount == "pulley" and s.body == "from" and s.from_link == 1
    ch = next(c for c in res.parts if c.name == "elbow")
    lo, hi = np.asarray(res.problem.index.region, float).T
    Q = np.random.default_rng(20000).uniform(lo, hi, size=(20000, 3))
    model = res.problem.robot.model
    data = model.createData()
    n = np.asarray(s.pulley_axis, float)
    arcs = []
    for q in Q:
        pin.forwardKinematics(model, data, q)
        M1, M2 = data.oMi[1], data.oMi[2]
        a = M1.actInv(M2.act(np.asarray(s.point, float))) - s.pulley
        arcs.append(construct_arc(s.hook - s.pulley, a - (a @ n) * n, s.pulley_radius, n))
    arcs = np.array(arcs)
    arcs = np.where(arcs > 1.5 * math.pi, arcs - 2 * math.pi, arcs)
    assert int((arcs < 0).sum()) == 0                        # never off its pulley
    assert arcs.min() >= WRAP_MARGIN - 1e-6 and arcs.max() <= math.pi - WRAP_MARGIN + 1e-6
    assert np.allclose(ch.hook, s.hook)
    kind, (blo, bhi) = res.problem.springs[1]["spec"].hook
    assert kind == "box" and np.all(s.hook >= np.array(blo) - 1e-12) and np.all(s.hook <= np.array(bhi) + 1e-12)
    rep = next(p for p in box_run.report["parts"] if p["spring"] == "elbow")
    assert rep["hook"]["breaks"] is None and rep["hook"]["cable_off_pulley"] == 0


def test_a_hook_the_re_solve_broke_is_searched_again_and_then_holds(box_run):
    """refit_hooks on the solved design: the elbow's hook moved to a point of its box where the
    cable leaves its pulley is measured as broken (without search, nothing is proposed), and
    with search a hook is proposed in the box whose cable stays on over 2,000 independent
    random configurations (the explicit tangent construction); the design's own hooks hold."""
    import copy
    import dataclasses

    import pinocchio as pin

    from linearity.design.parts import refit_hooks
    res = copy.copy(box_run.result)          # refit_hooks caches the final check on the result it measures
    k = next(i for i, c in enumerate(res.parts) if c.name == "elbow")
    bad = list(res.parts)
    bad[k] = dataclasses.replace(bad[k], hook=np.array([-0.4, 0.05, 0.0]))
    current, proposed, moved = refit_hooks(copy.copy(res), bad, search=False)
    assert not moved and proposed == current
    assert current[k].hook_fit.margins["wrap"] < 0 and "wrap arc" in current[k].hook_fit.breaks
    assert np.allclose(current[k].hook, [-0.4, 0.05, 0.0])
    current, proposed, moved = refit_hooks(copy.copy(res), bad)
    fit = proposed[k].hook_fit
    assert moved and fit.score >= 0 and fit.breaks is None and current[k].hook_fit.score < 0
    kind, (blo, bhi) = res.problem.springs[res.parts[k].index]["spec"].hook
    assert np.all(fit.hook >= np.array(blo) - 1e-12) and np.all(fit.hook <= np.array(bhi) + 1e-12)
    spring = res.spring_objects(0)[res.parts[k].index]
    lo, hi = np.asarray(res.problem.index.region, float).T
    model = res.problem.robot.model
    data = model.createData()
    n = np.asarray(fit.axis, float)
    rho = res.problem.springs[res.parts[k].index]["spec"].pulley_radius
    arcs = []
    for q in np.random.default_rng(2000).uniform(lo, hi, size=(2000, 3)):
        pin.forwardKinematics(model, data, q)
        a = data.oMi[1].actInv(data.oMi[2].act(np.asarray(spring.point, float))) - spring.point_prev
        arcs.append(construct_arc(fit.hook - spring.point_prev, a - (a @ n) * n, rho, n))
    arcs = np.array(arcs)
    arcs = np.where(arcs > 1.5 * math.pi, arcs - 2 * math.pi, arcs)
    assert arcs.min() >= WRAP_MARGIN - 1e-3 and arcs.max() <= math.pi - WRAP_MARGIN + 1e-3
    current, proposed, moved = refit_hooks(copy.copy(res), res.parts)   # the design's own hooks hold
    assert not moved and all(np.allclose(a.hook, b.hook) for a, b in zip(current, res.parts))
    assert all(c.hook_fit.score >= 0 for c in current)


def test_body_clearance_against_brute_force_coal_at_2000_configurations():
    """A body on the UR5's upper arm: the static own-link distance (beyond the brackets) and the
    final check's smallest distance to every other link against coal at 2,000 random
    configurations, the capsule and the hulls placed in the world frame."""
    import coal

    from linearity.design.geometry import body_check, own_body_segment
    from linearity.model.collision import load_collision
    from linearity.model.robot import load_robot
    robot = load_robot("ur5")
    cm = load_collision(robot)
    P = np.array([0.0, -0.085, 0.205])
    H = np.array([0.11, -0.085, -0.05])
    u = (P - H) / np.linalg.norm(P - H)
    E = H + 0.2 * u
    radius, trim, c = 0.03, 0.06, 0.005
    region = np.array([[-math.pi, math.pi], [-math.pi, 0.0], [-2.0, 2.0], [-math.pi, math.pi], [-math.pi, math.pi],
                       [-math.pi, math.pi]])
    chk = body_check(robot, cm, 2, H, E, P, radius, trim, region, [], c)
    X, Y = own_body_segment(H, E, P, trim)
    rng = np.random.default_rng(2000)
    Q = rng.uniform(region[:, 0], region[:, 1], size=(2000, 6))
    brute = {g: math.inf for g in range(len(cm.hulls))}
    req = coal.DistanceRequest()
    for q in Q:
        pl = cm.placements(robot, q)
        R2, p2 = pl[2]
        for g, (Rg, pg) in enumerate(pl):
            A_, D_ = (R2 @ X + p2, R2 @ Y + p2) if g == 2 else (R2 @ H + p2, R2 @ E + p2)
            v = D_ - A_
            L = float(np.linalg.norm(v))
            z = v / L
            t = np.cross([0.0, 0.0, 1.0], z)
            ang = math.acos(max(-1.0, min(1.0, z[2])))
            Rc = pin_rot(t, ang)
            res = coal.DistanceResult()
            d = coal.distance(coal.Capsule(radius, L), coal.Transform3s(Rc, 0.5 * (A_ + D_)), cm.hulls[g].shape,
                              coal.Transform3s(Rg, pg), req, res)
            brute[g] = min(brute[g], float(d))
    by = {item["link"]: item["distance"] for item in chk}
    assert by[2] == pytest.approx(brute[2], abs=1e-7)          # own link: static, the same at every pose
    for g in range(len(cm.hulls)):
        if g != 2:
            assert by[g] <= brute[g] + 1e-7                       # the final check finds the smallest
            assert by[g] >= brute[g] - 0.02                       # and it is near the sampled minimum


def pin_rot(axis, angle):
    n = float(np.linalg.norm(axis))
    if n < 1e-12:
        return np.eye(3) if angle < 1.0 else np.diag([1.0, -1.0, -1.0])
    k = np.asarray(axis) / n
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def test_pulley_law_le_is_numerical_and_tends_to_the_exact_le_with_a_small_pulley(box_run):
    import dataclasses

    from linearity.design.parts import realise_springs
    from linearity.index.real_springs import spring_index
    res = box_run.result
    pr = res.problem
    pl = box_run.report["pulley_law"]
    assert len(pl["levels"]) == 1 and pl["LE_expected"] > 0 and pl["error_estimate"] >= 0
    robot = pr.robot.with_pi(res.pi_after)
    springs = realise_springs(res)
    spec = pr.spec
    kw = dict(region=pr.index.region, weights=spec.weights, h_target=spec.h_target, c_target=spec.c_target,
              g_target=spec.g_target, points=128, scramblings=8)
    robot.springs = springs
    exact = spring_index(robot, **kw)
    assert exact.is_exact and exact.value == pytest.approx(res.le_after, rel=1e-9)
    # another pulley is another cable: its wrap allowance is centred anew (None)
    robot.springs = [dataclasses.replace(s, pulley_radius=1e-7, wrap_allowance=None) for s in springs]
    small = spring_index(robot, pulley_law=True, **kw)
    assert small.numeric_springs and abs(small.value - exact.value) <= 3 * small.error + 1e-6 * exact.value
    # a pulley is visible: at 50 mm by ~10 error estimates (the 15 mm of this design moves its LE by
    # ~1 %, under the estimate since its hardware masses are in the design)
    robot.springs = [dataclasses.replace(s, pulley_radius=0.05, wrap_allowance=None) for s in springs]
    big = spring_index(robot, pulley_law=True, **kw)
    assert abs(big.value - exact.value) > 3 * big.error
    robot.springs = springs
    real = spring_index(robot, pulley_law=True, **kw)
    assert pl["levels"][0]["LE"] == pytest.approx(real.value, abs=3 * (real.error + pl["error_estimate"]))


def test_no_hook_can_hold_a_cable_whose_anchor_sweeps_more_than_a_half_turn():
    """UR5 'sh' of ur5_payload_catalogue_fixed: the pulley at (x, z) = (0, 0.115) on the
    shoulder link, the anchor on a circle of radius 0.17 about the shoulder-lift axis over
    q2 ∈ [−π, 0] (the upper half): seen from the pulley it spans 180° + 2 atan(0.115/0.17)."""
    from linearity.design.hooks import HookProblem, describe
    from linearity.design.spec import SpringSpec
    from linearity.model.pulley import bundle_radius, natural_axis
    from linearity.model.robot import load_robot
    from linearity.model.springs import Spring
    robot = load_robot("ur5")
    s = Spring(2, [0.0, 0.05, 0.115], [0.0, -0.085, 0.17], 1000.0, from_link=1)
    assert np.allclose(np.abs(natural_axis(robot, s)), [0.0, 1.0, 0.0])
    assert natural_axis(robot, Spring(4, [0.0, 0.0, 0.1], [0.0, 0.0, 0.0], 1.0, from_link=1)) is not None
    assert natural_axis(robot, Spring(5, [0.0, 0.0, 0.1], [0.0, 0.0, 0.0], 1.0, from_link=1)) is None   # q5 ⟂
    sp = SpringSpec(name="sh", to_link=2, from_link=1, hook=("box", ((-0.3, 0.05, -0.6), (0.3, 0.05, 0.8))))
    region = np.array([[-math.pi, math.pi], [-math.pi, 0.0], [-2.0, 2.0], [-math.pi, math.pi], [-math.pi, math.pi],
                       [-math.pi, math.pi]])
    hp = HookProblem(robot, sp, [s], region, 0.2, 0.02, [], None)
    assert math.degrees(hp.direction_spread()) == pytest.approx(180 + 2 * math.degrees(math.atan(0.115 / 0.17)),
                                                                abs=1.0)
    fit = hp.search()
    assert fit.margins["wrap"] < 0 and "wrap arc" in describe(fit, sp)
    assert hp.advice(fit).startswith("no hook keeps the cable on its pulley") and "248°" in hp.advice(fit)
    assert bundle_radius(0.03, 1) == 0.015 and bundle_radius(0.03, 2) == pytest.approx(0.03)
    assert bundle_radius(0.03, 4) == pytest.approx(0.015 * (1 + math.sqrt(2)))


def test_static_torque_with_the_pulley_law_moves_by_at_most_the_pulley_error(box_run):
    """|RMS(τ + d) − RMS(τ)| ≤ max |d| per joint, with d the pulleys' tangent law less the ideal
    pull, computed here at the static-torque configurations."""
    from linearity.design.parts import realise_springs
    from linearity.design.torques import torque_configurations
    from linearity.model.pulley import pulley_forces, wrap_allowance
    from linearity.model.springs import spring_force
    res = box_run.result
    lv = box_run.report["static_torque"]["levels"][0]
    region = np.asarray(res.problem.index.region, float)
    Q = torque_configurations(region)
    robot = res.robot_after
    d = np.zeros((len(Q), robot.n))
    for s in realise_springs(res):
        w0 = wrap_allowance(robot, s, region, Q=Q)
        d += pulley_forces(robot, s, Q, w0) - np.array([spring_force(robot, [s.ideal()], q) for q in Q])
    gap = np.abs(np.array(lv["rms_after_pulley_law"]) - np.array(lv["rms_after"]))
    assert np.all(gap <= np.abs(d).max(axis=0) + 1e-12) and gap.max() > 0
    assert lv["rms_all_after_pulley_law"] > 0 and np.all(np.isfinite(lv["rms_after_pulley_law"]))


UR5_LAYOUT = DESIGN.parent / "ur5_payload_catalogue_layout.toml"


@pytest.fixture(scope="module")
def ur5_layout():
    return optimize(UR5_LAYOUT, out=None, plots=False)


@pytest.mark.slow
def test_ur5_catalogue_layout_is_buildable_with_every_cable_on_its_pulley(ur5_layout):
    """studies/designs/ur5_payload_catalogue_layout.toml (docs/springs.md), with each spring's
    mounting hardware (pulley blocks, brackets) carried as fixed masses in the re-solve: every
    limit holds at every level, bodies included; the expected LE over the payload ≥ 95 % below
    the original's (95.09 % measured); the parts plus the hardware on the arm 4.74 kg, 25.8 % of
    the arm's 18.4 kg (the 20 % target, 3.68 kg, is MISSED by 1.06 kg: fa's part and its 0.46 m
    hook outrigger, the seven pulley blocks); and the cable of fa (the tightest wrap: its anchor
    across two joints) stays on its pulley over 20,000 uniform random configurations (an
    independent sample, the arc built from the tangents)."""
    import pinocchio as pin

    from linearity.design.realised import realise_springs
    run = ur5_layout
    rep, res = run.report, run.result
    v = rep["limits_check"]
    assert v["all_hold"] and v["geometry_checked"] and not v["violations"]
    assert v["smallest_margin"]["margin"] > 0
    assert rep["payload"]["reduction_pct"] >= 95.0                # measured 95.09 %
    assert all(p["hook"]["breaks"] is None and p["hook"]["cable_off_pulley"] == 0 for p in rep["parts"])
    on_arm = rep["added_mass_parts_on_arm"] + rep["added_mass_hardware"]
    assert on_arm <= 4.76      # measured 3.03 + 1.71 = 4.74 kg: 25.8 % of the UR5's 18.4 kg (target 20 %: missed)
    en = rep["energy"]          # why: the parts store 344 J (113-116 J/kg); these lines need >= 1.99 kg of parts
    assert 320.0 < en["energy_max"] < 370.0 and en["parts_mass_floor"] <= en["parts_mass"]
    assert all(r["capacity_used"] <= 1.0 + 1e-9 for r in en["springs"])
    assert en["gravity_swing"][0]["swing"] < en["swing"]    # the springs swing by more than the gravity they balance
    names = [rec["spec"].name for rec in res.problem.springs]
    s = realise_springs(res)[names.index("fa")]
    assert s.mount == "pulley" and s.body == "to" and (s.from_link, s.link) == (1, 3)
    lo, hi = np.asarray(res.problem.index.region, float).T
    Q = np.random.default_rng(20000).uniform(lo, hi, size=(20000, len(lo)))
    model = res.problem.robot.model
    data = model.createData()
    n = np.asarray(s.pulley_axis, float)
    arcs = []
    for q in Q:
        pin.forwardKinematics(model, data, q)
        M1, M3 = data.oMi[1], data.oMi[3]
        a = M3.actInv(M1.act(np.asarray(s.point_prev, float))) - s.pulley
        arcs.append(construct_arc(s.hook - s.pulley, a - (a @ n) * n, s.pulley_radius, n))
    arcs = np.array(arcs)
    arcs = np.where(arcs > 1.5 * math.pi, arcs - 2 * math.pi, arcs)
    assert arcs.min() >= WRAP_MARGIN - 1e-6 and arcs.max() <= math.pi - WRAP_MARGIN + 1e-6


@pytest.mark.slow
def test_ur5_catalogue_layout_holds_under_an_independent_20000_configuration_check(ur5_layout):
    """The issue's check of the verdict "buildable" (tests/_support/dense_catalogue.py): coal at
    20,000 random configurations and the 64 corners, cables and bodies against every link
    (their own beyond the brackets) and each other."""
    from _support.dense_catalogue import dense_catalogue_check
    worst, bad = dense_catalogue_check(ur5_layout.result)
    assert not bad, bad
    assert len(worst) >= 40                          # 3 cables and 3 bodies against 7 hulls, and 12 pairs
    assert min(worst.values()) > 0.005               # measured: el's body to wrist 3, 16.0 mm
    # the final check is at least as pessimistic as the oracle (its smallest margin +9.9 mm: 14.9 mm)
    assert ur5_layout.report["limits_check"]["smallest_margin"]["margin"] <= min(worst.values()) - 0.005 + 1e-4


UR5_ADJUSTABLE = DESIGN.parent / "ur5_payload_catalogue_adjustable.toml"


@pytest.fixture(scope="module")
def ur5_adjustable():
    return optimize(UR5_ADJUSTABLE, out=None, plots=False)


@pytest.mark.slow
def test_ur5_catalogue_adjustable_is_buildable_and_97_percent_below_at_every_level(ur5_adjustable):
    """studies/designs/ur5_payload_catalogue_adjustable.toml (docs/springs.md): the UR5 layout
    with each spring's anchor re-set per payload level and the rates fixed to the parts': every
    limit holds at every level, bodies included (smallest margin +9.1 mm measured); the expected
    LE 97.37 % below the original's and every level >= 97 % below (issue 29's target; 97.03 % at
    5 kg, where fa's anchor is at its box's top); fa's anchor moves with the payload, the hooks
    and parts are one for every level; parts + hardware on the arm 5.08 kg (27.6 % of the arm's
    18.4 kg: the 20 % target is missed)."""
    rep = ur5_adjustable.report
    v, pl = rep["limits_check"], rep["payload"]
    assert v["all_hold"] and v["geometry_checked"] and not v["violations"], v["verdict"]
    assert v["smallest_margin"]["margin"] > 0.008                 # measured +9.1 mm
    assert pl["reduction_pct"] >= 97.3                             # measured 97.37 %
    assert min(lv["reduction_pct"] for lv in pl["levels"]) >= 97.0  # measured 97.03 % (5 kg)
    assert all(p["hook"]["breaks"] is None for p in rep["parts"])
    assert [(p["spring"], p["chosen"]["part"], p["chosen"]["count"]) for p in rep["parts"]] == [
        ("sh", "5108N778", 3), ("fa", "9654K929", 3), ("el", "9654K772", 4)]
    fa = [next(a["value"] for a in lv["adjusted_values"] if a["spring"] == "fa") for lv in pl["levels"]]
    assert fa[-1][2] - fa[0][2] > 0.07                             # 0.136 m (0 kg) -> 0.215 m (5 kg)
    on_arm = rep["added_mass_parts_on_arm"] + rep["added_mass_hardware"]
    assert on_arm <= 5.09                                          # measured 3.25 + 1.83 = 5.08 kg


@pytest.mark.slow
def test_ur5_catalogue_adjustable_holds_under_an_independent_check_at_its_extreme_levels(ur5_adjustable):
    """The dense coal check (tests/_support/dense_catalogue.py) at 0 and 5 kg, where fa's anchor
    is at the ends of its travel: 20,000 random configurations and the corners each."""
    from _support.dense_catalogue import dense_catalogue_check
    for level in (0, 5):
        worst, bad = dense_catalogue_check(ur5_adjustable.result, level=level)
        assert not bad, (level, bad)
        assert min(worst.values()) > 0.005
