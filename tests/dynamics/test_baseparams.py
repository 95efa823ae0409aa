"""Numeric base parameters (report eq. 2.17–2.19)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from linearity._util.errors import UserError
from linearity._util.pin import pin
from linearity.cli.main import main
from linearity.dynamics.baseparams import base_parameters, format_combination, report_regressor
from linearity.model.names import shipped_models
from linearity.model.regressor import random_regressor
from linearity.model.robot import from_pinocchio, load_robot
from linearity.testing.reference import PUMA560_BASE_PARAMETERS

# Craig's modified DH table of the PUMA 560 (Introduction to Robotics, 3rd ed., Fig. 3.21):
# (alpha_{i-1}, a_{i-1}, d_i)
PUMA_DH = [(0.0, 0.0, 0.0), (-math.pi / 2, 0.0, 0.0), (0.0, 0.4318, 0.15005),
           (-math.pi / 2, 0.0203, 0.4318), (math.pi / 2, 0.0, 0.0), (-math.pi / 2, 0.0, 0.0)]


def dh_chain(dh, name="dh", prismatic=(), seed=0):
    """A serial chain from modified DH rows: B_{i-1} → B_i = RotX(α)·TransX(a)·TransZ(d)·joint."""
    rng = np.random.default_rng(seed)
    model = pin.Model()
    parent = 0
    for i, (alpha, a, d) in enumerate(dh, start=1):
        placement = pin.SE3(pin.rpy.rpyToMatrix(alpha, 0.0, 0.0), np.array([a, 0.0, 0.0])) \
            * pin.SE3(np.eye(3), np.array([0.0, 0.0, d]))
        jm = pin.JointModelPZ() if i in prismatic else pin.JointModelRZ()
        jid = model.addJoint(parent, jm, placement, f"j{i}")
        fid = model.addJointFrame(jid)
        model.appendBodyToJoint(jid, pin.Inertia(1.0 + rng.random(), rng.normal(scale=0.05, size=3),
                                                 np.diag([0.02, 0.03, 0.04])), pin.SE3.Identity())
        model.addBodyFrame(f"link{i}", jid, pin.SE3.Identity(), fid)
        if i in prismatic:
            model.lowerPositionLimit[i - 1], model.upperPositionLimit[i - 1] = -0.5, 0.5
        parent = jid
    return from_pinocchio(model, name=name)


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


@pytest.fixture(scope="module")
def puma_dh():
    return dh_chain(PUMA_DH, "puma560_craig")


# ---------------------------------------------------------------- the report's counts
def test_puma560_craig_dh_36_of_60(puma_dh):
    bp = base_parameters(puma_dh)
    assert (bp.n_full, bp.rank) == PUMA560_BASE_PARAMETERS
    assert bp.check_error < 1e-10


@pytest.mark.skipif("puma560" not in shipped_models(), reason="models/puma560.urdf not there yet")
def test_puma560_shipped_36_of_60():
    bp = base_parameters(load_robot("puma560"))
    assert (bp.n_full, bp.rank) == PUMA560_BASE_PARAMETERS
    assert bp.check_error < 1e-10


def test_ur5_36_of_60(ur5):
    bp = base_parameters(ur5)
    assert (bp.n_full, bp.rank) == (60, 36)
    assert bp.check_error < 1e-10


def test_panda_arm_43_of_70(panda):
    assert panda.n == 7  # fingers locked
    bp = base_parameters(panda)
    assert (bp.n_full, bp.rank) == (70, 43)
    assert bp.check_error < 1e-10


def _rank(W, tol=1e-10):
    s = np.linalg.svd(W, compute_uv=False)
    return int(np.sum(s > tol * s[0])), s / s[0]


def test_rank_matches_svd_of_raw_regressor(ur5, panda, puma_dh):
    """Rank of the plain (unscaled, SI units) stacked regressor, with a clear gap."""
    for robot, r in ((ur5, 36), (panda, 43), (puma_dh, 36)):
        rank, s = _rank(random_regressor(robot, 60, seed=123))
        assert rank == r
        assert s[r - 1] > 1e-4 and s[r] < 1e-13  # a gap, not a tolerance artefact


# ---------------------------------------------------------------- structure and exactness
@pytest.mark.parametrize("which", ["ur5", "panda", "puma_dh", "chain"])
def test_base_regressor_reproduces_full_on_fresh_samples(which, request):
    robot = (dh_chain([(0.3, 0.1, 0.2), (-1.1, 0.25, 0.0), (0.7, 0.0, 0.15), (1.4, 0.2, -0.1)],
                      "chain", prismatic=(3,), seed=2)
             if which == "chain" else request.getfixturevalue(which))
    bp = base_parameters(robot, seed=5)
    rng = np.random.default_rng(99)
    data = robot.model.createData()
    for _ in range(10):
        q = rng.uniform(-3, 3, robot.n)
        v, a = rng.normal(size=robot.n), rng.normal(size=robot.n)
        Y = report_regressor(robot, q, v, a, data=data)
        for pi in (robot.pi, rng.normal(size=bp.n_full)):
            full = Y @ pi
            base = Y[:, bp.base_index] @ bp.beta(pi)
            assert np.abs(full - base).max() <= 1e-10 * np.abs(full).max()


def test_regressor_is_pinocchio_rnea(ur5):
    rng = np.random.default_rng(3)
    q, v, a = rng.uniform(-3, 3, 6), rng.normal(size=6), rng.normal(size=6)
    Y = report_regressor(ur5, q, v, a)
    tau = pin.rnea(ur5.model, ur5.model.createData(), q, v, a)
    assert np.allclose(Y @ ur5.pi, tau, rtol=1e-12, atol=1e-12)


def test_partition_and_K(ur5):
    bp = base_parameters(ur5)
    allidx = np.concatenate([bp.base_index, bp.dependent_index, bp.absent_index])
    assert sorted(allidx.tolist()) == list(range(bp.n_full))
    assert np.array_equal(bp.K[:, bp.base_index], np.eye(bp.rank))
    assert np.all(bp.K[:, bp.absent_index] == 0)
    # every dependent parameter acts through some base parameter
    assert np.all(np.abs(bp.K[:, bp.dependent_index]).sum(axis=0) > 0)
    W = random_regressor(ur5, 30, seed=8)
    assert np.all(np.linalg.norm(W[:, bp.absent_index], axis=0) == 0)
    # combinations and K agree
    for i, name in enumerate(bp.names):
        row = {bp.param_names[k]: bp.K[i, k] for k in np.flatnonzero(bp.K[i])}
        assert row == bp.combinations[name]
    assert len(set(bp.names)) == bp.rank


def test_deterministic_and_seed_independent(ur5):
    a, b = base_parameters(ur5, seed=0), base_parameters(ur5, seed=17, n_samples=60)
    assert a.names == b.names and a.dependent == b.dependent and a.absent == b.absent
    for n in a.names:
        assert b.combinations[n] == pytest.approx(a.combinations[n], rel=1e-9)


def test_first_link_about_vertical_keeps_only_zz1(ur5, puma_dh):
    """Joint 1 about the vertical z axis: link 1's parameters other than ZZ1 never appear."""
    for robot in (ur5, puma_dh):
        bp = base_parameters(robot)
        assert bp.absent[:9] == ["XX1", "XY1", "XZ1", "YY1", "YZ1", "MX1", "MY1", "MZ1", "M1"]
        assert bp.names[0] == "ZZR1"


def test_gautier_khalil_groups_on_craig_puma(puma_dh):
    """Eq. 2.18 on the last joint (α56 = −90°, a56 = S66 = 0): YY6 folds into XXR5 (+1) and
    ZZR5 (s² = 1), MZ6 into MYR5 (−s = +1), XXR6 = XX6 − YY6; M6 folds into link 5 and
    further.  And MXR2 = MX2 + a23 (M3 + M4 + M5 + M6) (MXR_{j−1} = MX_{j−1} + a_ij m_j,
    cascaded)."""
    bp = base_parameters(puma_dh)
    c = bp.combinations
    assert c["XXR6"] == {"XX6": 1.0, "YY6": -1.0}
    assert c["XXR5"]["YY6"] == 1.0 and c["XXR5"]["YY5"] == -1.0
    assert c["ZZR5"] == {"ZZ5": 1.0, "YY6": 1.0}
    assert c["MYR5"] == {"MY5": 1.0, "MZ6": 1.0}
    assert c["MXR2"] == {"MX2": 1.0, "M3": 0.4318, "M4": 0.4318,
                                                     "M5": 0.4318, "M6": 0.4318}
    # The report (after eq. 2.19): of the PUMA 560's 60 parameters 11 never appear and 13 only
    # appear grouped.  With Craig's table (S22 = 0) O2 stays on axis 1, so MZ2 and M2 join
    # link 1's nine as absent.
    assert bp.absent == ["XX1", "XY1", "XZ1", "YY1", "YZ1", "MX1", "MY1", "MZ1", "M1", "MZ2", "M2"]
    assert bp.dependent == ["YY2", "YY3", "MZ3", "M3", "YY4", "MZ4", "M4", "YY5", "MZ5", "M5",
                            "YY6", "MZ6", "M6"]


def test_prismatic_joint_folds_inertia_tensor():
    """Eq. 2.19: behind a prismatic joint j, its link's inertia tensor only acts grouped with
    link j−1's (XX_j … ZZ_j are dependent or absent)."""
    robot = dh_chain([(0.0, 0.0, 0.0), (-math.pi / 2, 0.1, 0.2), (math.pi / 2, 0.0, 0.0),
                      (0.4, 0.3, 0.1)], "rpr", prismatic=(3,), seed=1)
    bp = base_parameters(robot)
    for p in ("XX3", "XY3", "XZ3", "YY3", "YZ3", "ZZ3"):
        assert p not in bp.base
    assert bp.check_error < 1e-10


def test_gravity_matters(ur5, panda, puma_dh):
    """With g = 0 parameters acting only through gravity are lost; the dynamic part (g = 0) and
    the static gravity part together span exactly the g ≠ 0 regressor's rows."""
    for robot in (ur5, panda, puma_dh):
        r_g = base_parameters(robot).rank
        r_0 = base_parameters(robot.with_gravity([0, 0, 0])).rank
        assert r_0 < r_g
        W0 = random_regressor(robot.with_gravity([0, 0, 0]), 40, seed=1)
        rng = np.random.default_rng(2)
        data = robot.model.createData()
        Ws = np.vstack([report_regressor(robot, rng.uniform(-3, 3, robot.n), np.zeros(robot.n),
                                         np.zeros(robot.n), data=data) for _ in range(40)])
        assert _rank(np.vstack([W0, Ws]))[0] == r_g
        assert _rank(W0)[0] == r_0
    # a horizontal planar arm: gravity along the joint axes does nothing at all
    robot = dh_chain([(0, 0, 0), (0, 0.4, 0), (0, 0.3, 0)], "planar")
    assert base_parameters(robot).rank == base_parameters(robot.with_gravity([0, 0, 0])).rank == 7


def test_planar_3r_closed_form_groups():
    """Vertical-plane planar 3R (gravity in the plane): the textbook 9 base parameters
    ZZ1 + a12²(m2 + m3), MX1 + a12(m2 + m3), MY1, ZZ2 + a23² m3, MX2 + a23 m3, MY2, ZZ3, MX3, MY3."""
    a12, a23 = 0.4, 0.3
    robot = dh_chain([(math.pi / 2, 0, 0), (0, a12, 0), (0, a23, 0)], "p3r")
    # joint axes horizontal (first row turns z to horizontal): gravity in the plane of motion
    bp = base_parameters(robot)
    assert bp.rank == 9
    c = bp.combinations
    assert c["ZZR1"] == pytest.approx({"ZZ1": 1.0, "M2": a12 ** 2, "M3": a12 ** 2}, rel=1e-12)
    assert c["MXR1"] == pytest.approx({"MX1": 1.0, "M2": a12, "M3": a12}, rel=1e-12)
    assert c["ZZR2"] == pytest.approx({"ZZ2": 1.0, "M3": a23 ** 2}, rel=1e-12)
    assert c["MXR2"] == pytest.approx({"MX2": 1.0, "M3": a23}, rel=1e-12)
    assert {"MY1", "MY2", "ZZ3", "MX3", "MY3"} <= set(bp.names)


def test_format_combination():
    assert format_combination({"XX1": 1.0, "YY2": 1.0, "MZ2": -0.3}) == "XX1 + YY2 - 0.3 MZ2"
    assert format_combination({"XX1": -1.0}) == "-XX1"


def test_too_few_samples_is_user_error(ur5):
    with pytest.raises(UserError, match="at least"):
        base_parameters(ur5, n_samples=3)


# ---------------------------------------------------------------- CLI
def test_cli_json(capsys):
    assert main(["baseparams", "ur5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_params"] == 60 and out["rank"] == 36 and len(out["base"]) == 36
    assert out["absent"][:2] == ["XX1", "XY1"]
    first = out["base"][0]
    assert first["name"] == "ZZR1" and first["combination"]["ZZ1"] == 1.0


def test_cli_text(capsys):
    assert main(["baseparams", "panda"]) == 0
    out = capsys.readouterr().out
    assert "43 of 70" in out
    assert "absent:" in out
    assert any(line.startswith("ZZR1") and "=" in line for line in out.splitlines())


def test_cli_bad_input(capsys):
    assert main(["baseparams", "ur5", "--samples", "0"]) == 2
    assert "samples" in capsys.readouterr().err


def test_numeric_set_equals_symbolic_grouping_on_planar_3r():
    """Where the symbolic Gautier-Khalil set (linearity.dynamics.ld.grouping) is already minimal — the
    shipped planar 3R, built in modified DH, all axes parallel — the numeric set is the same."""
    grouping = pytest.importorskip("linearity.dynamics.ld.grouping")
    import sympy as sp
    robot = load_robot("planar_3r")
    bp = base_parameters(robot)
    sym = {p.name: p for p in grouping.robot_grouped_set(robot) if p.appears}
    assert set(sym) == set(bp.names)
    for name, comb in bp.combinations.items():
        e = sp.expand(sp.sympify(str(sym[name].expr)))
        coeffs = {str(s): float(e.coeff(s)) for s in e.free_symbols}
        assert coeffs == pytest.approx(comb, rel=1e-12)


def test_cli_prints_symbolic_grouping_unless_numeric_only(capsys):
    pytest.importorskip("linearity.dynamics.ld.grouping")
    assert main(["baseparams", "planar_3r"]) == 0
    assert "symbolic Gautier-Khalil" in capsys.readouterr().out
    assert main(["baseparams", "planar_3r", "--numeric-only"]) == 0
    assert "symbolic" not in capsys.readouterr().out.split("absent:")[1]
