"""studies/designs/panda_payload_catalogue_layout.toml: the Panda's catalogue-spring layout for
fixed pulleys is buildable by the design's own final check, reaches its measured reduction, and
sh's cable (the tighter wrap of the two) stays on its pulley over an independent random sample."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from linearity.design.pipeline import optimize
from linearity.model.pulley import FLEET_LIMIT, WRAP_MARGIN

LAYOUT = Path(__file__).resolve().parents[2] / "studies" / "designs" / "panda_payload_catalogue_layout.toml"


def _tangent_arc(h: np.ndarray, a: np.ndarray, rho: float, n: np.ndarray) -> float:
    """The counter-clockwise (about ``n``) wrap of a cable from ``h`` over a pulley of radius
    ``rho`` at the origin to ``a`` (both in the pulley's plane), from the tangent points: where
    the cable from H touches the pulley moving counter-clockwise, where it leaves it towards A
    moving counter-clockwise; the angle between them in [0, 2π)."""
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)

    def polar(x):
        u, v = x @ e1, x @ e2
        return math.hypot(u, v), math.atan2(v, u)
    rh, ph = polar(h)
    ra, pa = polar(a)
    # seen from the centre, the tangent point from X lies acos(ρ/r) from X's direction; the
    # counter-clockwise arrival from H is the one ahead of H, the counter-clockwise departure
    # towards A the one behind A
    t_h = ph + math.acos(rho / rh)
    t_a = pa - math.acos(rho / ra)
    return (t_a - t_h) % (2 * math.pi)


@pytest.fixture(scope="module")
def layout_run():
    return optimize(LAYOUT, out=None, plots=False)


@pytest.mark.slow
def test_panda_catalogue_layout_holds_under_an_independent_20000_configuration_check(layout_run):
    """The verdict "buildable" against coal at 20,000 random configurations and the 128 corners
    (tests/_support/dense_catalogue.py): cables and bodies against every link (their own beyond
    the brackets) and each other; the final check at least as pessimistic as the oracle."""
    from _support.dense_catalogue import dense_catalogue_check
    worst, bad = dense_catalogue_check(layout_run.result)
    assert not bad, bad
    assert min(worst.values()) > 0.005
    assert layout_run.report["limits_check"]["smallest_margin"]["margin"] <= min(worst.values()) - 0.005 + 1e-4


@pytest.mark.slow
def test_panda_catalogue_layout_is_buildable_with_every_cable_on_its_pulley(layout_run):
    """Every limit holds at every payload level (bodies, own links, spring pairs); every hook
    holds with its cable on the pulley in every configuration of the final check; expected LE
    2158.28 → 783.83 over 0-3 kg (−63.68 %); the parts and their hardware 1.856 kg on the arm,
    within 20 % of the arm's moving mass (from the model); sh's wrap arc within its limits and
    its cable in the pulley's plane over 20,000 uniform random configurations, the arc rebuilt
    here from the tangent points."""
    import pinocchio as pin

    from linearity.design.realised import realise_springs
    run = layout_run
    rep, res = run.report, run.result
    v = rep["limits_check"]
    assert v["all_hold"] and v["geometry_checked"] and not v["violations"]
    assert v["smallest_margin"]["margin"] > 0
    assert all(p["hook"]["breaks"] is None and p["hook"]["cable_off_pulley"] == 0 for p in rep["parts"])
    assert [(b["spring"], b["part"], b["count"], b["ratio"]) for b in rep["bom"]] == \
        [("sh", "5108N91", 4, 2.0), ("el", "9044K431", 4, 2.0)]
    assert rep["payload"]["LE_expected_before"] == pytest.approx(2158.279, abs=1e-3)
    assert rep["payload"]["reduction_pct"] == pytest.approx(63.683, abs=0.01)     # measured 63.6827
    model = res.problem.robot.model
    arm = sum(model.inertias[k].mass for k in range(1, model.njoints))            # 16.82 kg
    assert rep["added_mass"] == pytest.approx(1.856, abs=0.005)                   # measured 1.8558
    assert rep["added_mass"] <= 0.2 * arm

    names = [rec["spec"].name for rec in res.problem.springs]
    s = realise_springs(res)[names.index("sh")]
    assert s.mount == "pulley" and s.body == "to" and (s.from_link, s.link) == (1, 2)
    lo, hi = np.asarray(res.problem.index.region, float).T
    Q = np.random.default_rng(20000).uniform(lo, hi, size=(20000, len(lo)))
    data = model.createData()
    n = np.asarray(s.pulley_axis, float)
    h = np.asarray(s.hook, float) - np.asarray(s.pulley, float)
    arcs, fleet = [], []
    for q in Q:
        pin.forwardKinematics(model, data, q)
        a = data.oMi[2].actInv(data.oMi[1].act(np.asarray(s.point_prev, float))) - s.pulley
        fleet.append(math.asin(min(1.0, abs(a @ n) / np.linalg.norm(a))))
        arcs.append(_tangent_arc(h, a - (a @ n) * n, s.pulley_radius, n))
    arcs = np.array(arcs)
    arcs = np.where(arcs > 1.5 * math.pi, arcs - 2 * math.pi, arcs)    # a negative arc: the cable off
    assert arcs.min() >= WRAP_MARGIN - 1e-6 and arcs.max() <= math.pi - WRAP_MARGIN + 1e-6
    assert abs(h @ n) < 1e-9 and max(fleet) <= FLEET_LIMIT
