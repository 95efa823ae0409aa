"""Inertia repair (linearity.model.repair): the repaired link is consistent, passes the triangle
inequality and gives the same H, C, G (Pinocchio CRBA, RNEA and the toolkit's dynamics); with no
equivalent consistent link the repair refuses in one line."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from linearity._util.pin import pin
from linearity.model import params as P
from linearity.model.repair import RepairError, link_null_space, repair_robot
from linearity.model.robot import load_robot


def _triangle_ok(p) -> bool:
    li = P.LinkInertia.from_report(p)
    e = np.linalg.eigvalsh(0.5 * (li.inertia_com + li.inertia_com.T))
    return bool(e[0] > 0 and e[0] + e[1] >= e[2] and e[0] + e[2] >= e[1] and e[1] + e[2] >= e[0])


def test_odtu_link1_null_space_is_everything_but_zz1(odtu):
    r = odtu
    N = link_null_space(r, 0)
    assert N.shape == (10, 9)
    # ZZ1 (index 5) is the only combination the torques see: orthogonal to every null direction
    assert np.abs(N[5]).max() < 1e-12


def test_repaired_odtu_is_consistent_and_dynamically_identical(odtu):
    r0 = odtu
    assert not _triangle_ok(r0.pi[:10])
    r, reps = repair_robot(r0)
    assert [x.link for x in reps] == [1]
    p = r.pi[:10]
    assert _triangle_ok(p) and not P.consistency_problems(p)
    assert np.linalg.eigvalsh(P.pseudo_inertia(p))[0] > 0
    assert r.pi[5] == pytest.approx(r0.pi[5], abs=1e-15)          # ZZ1 untouched
    np.testing.assert_array_equal(r.pi[10:], r0.pi[10:])          # other links untouched
    assert "ZZ1" not in reps[0].changes and reps[0].changes        # something did change
    rng = np.random.default_rng(7)
    d0, d1 = r0.model.createData(), r.model.createData()
    for _ in range(10):
        q, v, a = rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(pin.crba(r.model, d1, q), pin.crba(r0.model, d0, q), atol=1e-13, rtol=0)
        np.testing.assert_allclose(pin.rnea(r.model, d1, q, v, a), pin.rnea(r0.model, d0, q, v, a), atol=1e-12, rtol=0)
        # C: velocity terms alone
        z = np.zeros(3)
        np.testing.assert_allclose(pin.rnea(r.model, d1, q, v, z) - pin.computeGeneralizedGravity(r.model, d1, q),
                                   pin.rnea(r0.model, d0, q, v, z) - pin.computeGeneralizedGravity(r0.model, d0, q),
                                   atol=1e-12, rtol=0)


def test_repaired_odtu_same_closed_form_H_C_G(odtu):
    from linearity.dynamics import build_dynamics

    r0 = odtu
    r, _ = repair_robot(r0)
    d0, d1 = build_dynamics(r0, engine="regressor"), build_dynamics(r, engine="regressor")
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 3)
        for f in ("H", "C", "G"):
            np.testing.assert_allclose(getattr(d1, f)(q), getattr(d0, f)(q), atol=1e-12, rtol=0)


def test_load_robot_repair_option_reports_changes():
    with warnings.catch_warnings():
        warnings.simplefilter("error", P.PhysicalConsistencyWarning)  # no warning with the repair
        r = load_robot("odtu_aselsan", repair_inertia=True)
    assert [x.link for x in r.repairs] == [1] and not r.consistency
    assert "link 1 (link1)" in r.repairs[0].text()
    ok = load_robot("planar_3r", repair_inertia=True)
    assert ok.repairs == []


def test_no_equivalent_link_is_an_error(odtu):
    r0 = odtu
    pi = r0.pi.copy()
    pi[5] = -0.01   # ZZ about the joint axis < 0: no mass distribution has it, and it is what the torques see
    bad = r0.with_pi(pi)
    with pytest.raises(RepairError, match="no consistent link has the same dynamics"):
        repair_robot(bad)
