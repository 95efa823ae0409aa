"""Springs as design variables (``[[springs]]``): convexity and certificate, multistart,
limits over the region, spring mass, the files written and reloaded, bad input."""
from __future__ import annotations

import json
import tomllib
import warnings

import numpy as np
import pytest

from linearity._util.errors import InfeasibleDesignError, UserError
from linearity.cli.main import main
from linearity.design import loads_design, optimize
from linearity.index.le import LinearityIndex
from linearity.model.springs import Spring, feature_vector, length_max, spring_lengths

UR5_FIXED = """
model = "ur5"
name = "fixed"
[[springs]]
name = "sh"
from = 1
to = 2
stiffness = [0, 5000]
at_from = [0.0, 0.1358, 0.15]
at_to = [0.0, 0.0, 0.15]
max_force = 1000
"""

PLANAR_FREE = """
model = "planar_3r"
name = "free"
[[springs]]
name = "s02"
from = 0
to = 2
stiffness = [10, 400]
box_from = [[-0.15, 0.0, -0.15], [0.15, 0.0, 0.15]]  # base xz: the motion plane
box_to = [[-0.15, -0.15, 0.0], [0.15, 0.15, 0.0]]
max_force = 60
max_length = 0.9
mass = 0.2
[[springs]]
name = "s23"
to = 3
stiffness = 50
box_to = [[-0.1, -0.1, 0.0], [0.1, 0.1, 0.0]]
at_from = [0.1, 0.05, 0.0]
[solve]
multistart = 3
seed = 2
"""


def test_fixed_points_convex_certificate_and_closed_form_optimum(ur5):
    spec = loads_design(UR5_FIXED)
    run = optimize(spec, robot=ur5)
    res = run.result
    assert res.convex and res.certificate["global"]
    # LE(k) along σ = k σ̂ is a parabola: its minimiser from three values of the index
    ix = res.problem.index
    sp = run.report["springs"][0]
    # sample the parabola at k = 0, h, 2h on the scale of the optimum (h = the reported
    # stiffness): a wider extrapolation from tiny k would amplify the rounding of Q
    h = sp["stiffness"]
    base = h * feature_vector(Spring(2, [0.0, 0.1358, 0.15], [0.0, 0.0, 0.15], 1.0, from_link=1))
    f0, f1, f2 = (ix.value(None, k * base) for k in (0.0, 1.0, 2.0))
    alpha, beta = (f2 - 2 * f1 + f0) / 2, (f1 - f0) - (f2 - 2 * f1 + f0) / 2
    k_star = -beta / (2 * alpha) * h
    alpha, beta = alpha / h ** 2, beta / h
    assert sp["stiffness"] == pytest.approx(k_star, rel=1e-6)
    assert run.le_after == pytest.approx(alpha * k_star ** 2 + beta * k_star + f0, rel=1e-9)
    assert run.le_after < 0.25 * run.le_before
    # the largest force over the region is k · l_max with l_max = √(r_a + r_d)² + δ²) (δ = 5e-5 m:
    # the joint-2 origin is at y = 0.13585 m, the point at y = 0.1358 m)
    l_exact = np.hypot(0.3, ur5.model.jointPlacements[2].translation[1] - 0.1358)
    assert sp["max_length"] == pytest.approx(l_exact, rel=1e-12)
    assert sp["max_force"] == pytest.approx(sp["stiffness"] * l_exact, rel=1e-12)


def test_force_limit_binds_and_is_reported(ur5):
    spec = loads_design(UR5_FIXED.replace("max_force = 1000", "max_force = 300"))
    run = optimize(spec, robot=ur5)
    sp = run.report["springs"][0]
    assert sp["max_force"] == pytest.approx(300.0, rel=1e-7)
    assert any("max_force" in a for a in sp["active"])
    assert run.result.certificate["global"]


def test_free_points_nonconvex_multistart_limits_and_mass(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = optimize(loads_design(PLANAR_FREE), out=tmp_path, plots=False)
    res = run.result
    assert not res.convex and not res.certificate["global"]
    assert len(res.starts) >= 3 and res.spread["converged"] >= 1   # 3 starts (+ exchange refinements)
    assert res.le_after < res.le_before
    robot = res.problem.robot
    region = np.asarray(res.problem.index.region)
    s02 = res.spring_objects()[0]
    # limits hold over the region: an independent dense grid over the spring's path (q1, q2)
    g = np.linspace(region[0, 0], region[0, 1], 61)
    h = np.linspace(region[1, 0], region[1, 1], 61)
    ls = [spring_lengths(robot, [s02], [x, y, 0.0])[0] for x in g for y in h]
    assert max(ls) <= 0.9 * (1 + 1e-6)
    assert s02.stiffness * max(ls) <= 60 * (1 + 1e-6)
    assert length_max(robot, 0, 2, s02.point_prev, s02.point, region)[0] >= max(ls) - 1e-9
    # the spring mass: half on link 2 at its attachment point (the ground half is not moving)
    masses = res.pi_after.reshape(-1, 10)[:, 9] - res.pi_before.reshape(-1, 10)[:, 9]
    assert masses[1] == pytest.approx(0.1, abs=1e-12) and abs(masses[0]) < 1e-12
    assert run.report["added_mass"] == pytest.approx(0.2)
    # files: URDF + springs.toml reload to the reported LE
    assert run.report["urdf"]["difference"] == pytest.approx(0.0, abs=1e-9 * max(1, run.le_after))
    assert (tmp_path / "springs.toml").is_file()


def test_springs_toml_and_urdf_reload_through_the_cli(tmp_path, capsys):
    design = tmp_path / "d.toml"
    design.write_text(UR5_FIXED)
    assert main(["optimize", str(design), "--out", str(tmp_path / "o"), "--json", "--no-plots"]) == 0
    rep = json.loads(capsys.readouterr().out)
    urdf = rep["urdf"]["path"]
    assert main(["index", urdf, "--springs", str(tmp_path / "o" / "springs.toml"), "--json"]) == 0
    le = json.loads(capsys.readouterr().out)["LE"]
    assert le == pytest.approx(rep["LE_after"], rel=1e-9)
    assert le < rep["LE_before"]


def test_design_le_with_springs_equals_quadrature(ur5):
    """The reported LE after equals an independent Gauss–Legendre/trapezoid quadrature of the
    designed robot (URDF parameters + springs through Pinocchio)."""
    from _support.quadrature_index import QuadratureIndex
    spec = loads_design(UR5_FIXED.replace('name = "fixed"', 'name = "fixed"\nlock = ["wrist_1_joint", '
                                          '"wrist_2_joint", "wrist_3_joint"]\n[region]\nlower = [0, -1.5, -1]\n'
                                          'upper = [1, 0.5, 1]'))
    run = optimize(spec)
    r = run.robot_after
    assert r.n == 3 and len(r.springs) == 1
    qd = QuadratureIndex(r, region=run.result.problem.index.region, points=10)
    assert qd.value() == pytest.approx(run.le_after, rel=1e-9)


@pytest.mark.parametrize("patch, words", [
    (("from = 1", "from = 2"), "from = 2 is not before to = 2"),
    (("stiffness = [0, 5000]", "stiffness = [-1, 5000]"), "negative"),
    (("stiffness = [0, 5000]", "stiffness = [6000, 5000]"), "exceeds upper bound"),
    (("at_to = [0.0, 0.0, 0.15]", "box_to = [[0.1, 0, 0], [0.0, 0.1, 0.1]]"), "lower corner exceeds"),
    (("stiffness = [0, 5000]", "stiffness = [4000, 5000]"), "max_force = 1000 N cannot be met at the lower stiffness"),
    (("to = 2", "to = 2\ncolour = 1"), "unknown key"),
    (("to = 2", "to = 9"), "link 9 does not exist"),
])
def test_bad_spring_input_is_one_line_exit_2_nothing_written(tmp_path, capsys, patch, words):
    design = tmp_path / "bad.toml"
    design.write_text(UR5_FIXED.replace(*patch))
    out = tmp_path / "o"
    assert main(["optimize", str(design), "--out", str(out)]) == 2
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if not ln.startswith("linearity optimize:")]
    assert len(err) == 1 and words in err[0] and "springs[0]" in err[0]
    assert not out.exists()


def test_index_without_spring_groups_is_refused(ur5):
    from linearity.design.variables import build_problem
    spec = loads_design(UR5_FIXED)
    with pytest.raises(UserError, match="index was built without"):
        build_problem(spec, ur5, LinearityIndex(ur5))


def test_fixed_points_length_limit_infeasible(ur5):
    spec = loads_design(UR5_FIXED + "max_length = 0.2\n")
    with pytest.raises(InfeasibleDesignError, match="sh.*0.3 m.*max_length = 0.2"):
        optimize(spec, robot=ur5)


def test_unused_spring_is_reported_and_left_out(tmp_path, capsys):
    """UR5's non-adjacent design ends with spring 'sh' at k ≈ 1e-8 N/m (its bound is 5000):
    reported as unused, not written to springs.toml, and the files still reload to their LE."""
    from _support import DESIGNS
    assert main(["optimize", str(DESIGNS / "ur5_springs_nonadjacent.toml"), "--out", str(tmp_path / "o"),
                 "--json", "--no-plots"]) == 0
    rep = json.loads(capsys.readouterr().out)
    by_name = {s["name"]: s for s in rep["springs"]}
    assert by_name["sh"]["stiffness"] < 1e-6 * 5000 and not by_name["sh"]["used"]
    assert by_name["fa"]["used"] and by_name["el"]["used"]
    assert any("unused" in a for a in by_name["sh"]["active"])
    written = tomllib.loads((tmp_path / "o" / "springs.toml").read_text())["spring"]
    assert sorted(s["stiffness"] for s in written) == pytest.approx(
        sorted([by_name["fa"]["stiffness"], by_name["el"]["stiffness"]]), rel=1e-15)
    u = rep["urdf"]
    assert u["unused_springs_left_out"] == 1
    assert abs(u["difference"]) <= 1e-9 * max(1.0, u["LE_without_unused_springs"])
    assert u["LE_without_unused_springs"] == pytest.approx(rep["LE_after"], rel=1e-6)
