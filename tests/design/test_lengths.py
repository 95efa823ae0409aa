"""Kinematic dimensions as design variables (``[[lengths]]``, docs/method.md §5.8): the index
as an exact function of joint-origin offsets, its gradient, the rod links, the written URDF,
the planar 3R of the report and bad input."""
from __future__ import annotations

import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from _support.chains import random_chain

from linearity.cli.main import main
from linearity.design import load_design, loads_design, optimize
from linearity.design.lengths import rod_params
from linearity.design.urdf_out import optimised_urdf_text
from linearity.index.le import LinearityIndex
from linearity.index.lengths import LengthIndex
from linearity.model.robot import load_robot

DESIGNS = Path(__file__).resolve().parents[2] / "studies" / "designs"


def _reload(robot, shifts, tmp_path, pi=None):
    """The robot written as a URDF with its joint origins moved, loaded back."""
    text = optimised_urdf_text(robot, robot.pi if pi is None else pi, shifts=shifts)
    path = tmp_path / f"moved_{len(list(tmp_path.iterdir()))}.urdf"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_robot(str(path), lock=[])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_index_of_lengths_equals_index_of_the_moved_urdf(seed, tmp_path):
    """R and P joints: at random offsets the polynomial equals the exact index of the URDF
    written with those origins, to 1e-10 relative."""
    robot = random_chain(seed, 4, prismatic_prob=0.45)
    rng = np.random.default_rng(100 + seed)
    d = rng.normal(size=(2, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    bounds = np.array([[-0.1, 0.15], [-0.2, 0.05]])
    li = LengthIndex(robot, [1, 3], d, bounds)
    for _ in range(2):
        s = rng.uniform(bounds[:, 0], bounds[:, 1])
        back = _reload(robot, li.shifts(s), tmp_path)
        exact = LinearityIndex(back).value()
        assert li.value(s=s) == pytest.approx(exact, rel=1e-10)
        pi = robot.pi * rng.uniform(0.5, 1.5, robot.pi.size)
        assert li.value(pi, s=s) == pytest.approx(LinearityIndex(back).value(pi), rel=1e-10)
    assert "prismatic" in robot.joint_types or seed == 0


def test_index_of_lengths_with_springs_equals_the_moved_robot():
    """Designed-spring features σ too: zᵀ Qz(s) z against the exact index of the moved robot."""
    robot = load_robot("ur5")
    opts = {"spring_groups": [(2, 3)]}
    li = LengthIndex(robot, [2, 3], [[0, 0, 1], [0, 0, 1]], [[-0.08, 0.08], [-0.08, 0.08]], **opts)
    rng = np.random.default_rng(3)
    s = rng.uniform(-0.08, 0.08, 2)
    sigma = rng.normal(size=16) * 100
    exact = li.at(s, cache=False).value(None, sigma)
    assert li.value(None, sigma, s) == pytest.approx(exact, rel=1e-10)


def test_length_gradient_matches_finite_differences():
    robot = random_chain(5, 4, prismatic_prob=0.5)
    d = np.array([[0.0, 0.6, 0.8], [1.0, 0.0, 0.0]])
    li = LengthIndex(robot, [1, 2], d, [[-0.1, 0.1], [-0.1, 0.1]])
    s_sym = ca.SX.sym("s", 2)
    pi = ca.SX(robot.pi)
    f = li.expression(pi, None, s_sym)
    grad = ca.Function("g", [s_sym], [ca.gradient(f, s_sym)])
    s0 = np.array([0.03, -0.04])
    g = np.asarray(grad(s0)).reshape(-1)
    h = 1e-5
    fd = [(li.at(s0 + h * e, cache=False).value() - li.at(s0 - h * e, cache=False).value()) / (2 * h)
          for e in np.eye(2)]
    assert g == pytest.approx(fd, rel=1e-6, abs=1e-8 * max(1.0, abs(li.value(s=s0))))


def test_rod_parameters_equal_a_hand_computation():
    # rod along z from (0, 0, 0.4) to (0, 0, 0.5), 6 kg/m: m = 0.6 kg, centre at z = 0.45 m,
    # XX = YY = ρ ∫ z² dz = 6 (0.5³ − 0.4³)/3 = 0.122 kg·m², ZZ = 0
    r = np.array([float(v) for v in rod_params(6.0, [0, 0, 0.4], [0, 0, 1], 0.1)])
    hand = np.array([0.122, 0, 0, 0.122, 0, 0, 0, 0, 0.6 * 0.45, 0.6])
    assert r == pytest.approx(hand, abs=1e-15)
    # any direction and a shortening: two Gauss points integrate the quadratic integrand exactly
    rng = np.random.default_rng(0)
    for s in (0.13, -0.07):
        p, d = rng.normal(size=3), rng.normal(size=3)
        d /= np.linalg.norm(d)
        rho = 2.5
        ref = np.zeros(10)
        for u, w in zip(*np.polynomial.legendre.leggauss(2)):
            x = p + (0.5 * s * (u + 1)) * d
            m = rho * 0.5 * s * w                     # signed: removal for s < 0
            I = m * ((x @ x) * np.eye(3) - np.outer(x, x))
            ref += np.r_[I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2], m * x, m]
        got = np.array([float(v) for v in rod_params(rho, p, d, s)])
        assert got == pytest.approx(ref, rel=1e-12, abs=1e-15)


def test_planar_3r_lengths_only_optimum():
    """Step 1 of studies/planar_3r_kinematic_design.py: both lengths at their lower bound 0.1 m,
    LE 192.4615 → 55.91538 (the LD engine's KinematicLE gives the same, see the slow test)."""
    run = optimize(DESIGNS / "planar_3r_lengths.toml")
    rows = {r["name"]: r for r in run.report["lengths"]}
    assert rows["a12"]["length_after"] == pytest.approx(0.1, abs=1e-7)
    assert rows["a23"]["length_after"] == pytest.approx(0.1, abs=1e-7)
    assert run.le_before == pytest.approx(192.4615105, rel=1e-9)
    assert run.le_after == pytest.approx(55.91538004, rel=1e-8)
    assert run.report["LE_after_exact"] == pytest.approx(run.le_after, rel=1e-10)


def test_planar_3r_lengths_and_first_moments_reach_le_zero_with_eq_2_47_49(tmp_path):
    run = optimize(DESIGNS / "planar_3r_lengths_moments.toml", out=tmp_path / "o", plots=False)
    assert run.le_after < 1e-10 and run.report["LE_after_exact"] < 1e-10
    assert abs(run.report["urdf"]["LE_reloaded"]) < 1e-9
    rows = {r["name"]: r for r in run.report["lengths"]}
    a12, a23 = rows["a12"]["length_after"], rows["a23"]["length_after"]
    p = run.pi_after.reshape(3, 10)
    m = p[:, 9]
    x, y = p[:, 6] / m, p[:, 7] / m
    assert max(abs(y[0]), abs(y[1]), abs(x[2]), abs(y[2])) < 1e-8
    assert m[1] == pytest.approx(m[0] * x[0] * a23 / (a12 * (x[1] - a23)), rel=1e-7)
    assert m[2] == pytest.approx(-m[0] * x[0] * x[1] / (a12 * (x[1] - a23)), rel=1e-7)


@pytest.mark.slow
def test_planar_3r_design_file_equals_the_ld_kinematic_study():
    """The design module's optimum and the LD engine's symbolic-length minimisation agree."""
    from linearity.dynamics.ld.dh import dh_params_from_robot, table_from_robot
    from linearity.dynamics.ld.index_symbolic import KinematicLE
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("planar_3r")
    tab = table_from_robot(robot)
    pi = dh_params_from_robot(robot, tab)
    kle = KinematicLE(tab, [(2, "a"), (3, "a")], region=robot.limits(), gravity_B0=tab.base_R.T @ robot.gravity)
    r = kle.minimize([0.4, 0.3], pi, [(0.1, 1.0), (0.1, 1.0)])
    run = optimize(DESIGNS / "planar_3r_lengths.toml")
    # the LD study's IPOPT relaxes bounds by its default 1e-8 (relative): its optimum sits that far
    # outside the bounds, at a slightly lower LE; the design module keeps the bounds exactly
    assert run.le_after == pytest.approx(r["LE"], rel=1e-6)
    lens = [x["length_after"] for x in run.report["lengths"]]
    assert lens == pytest.approx([r["kappa"]["A12"], r["kappa"]["A23"]], abs=1e-6)
    # and at the design's own lengths the LD polynomial equals the design's LE
    assert kle.value(lens, pi) == pytest.approx(run.le_after, rel=1e-9)


def test_rod_design_urdf_reloads_to_the_reported_le(tmp_path):
    """UR5 upper arm and forearm as rods with counterweights and a total-length budget: the
    written URDF (moved origins, rod masses) reloads to the reported LE; the mass changes are ρ·s."""
    run = optimize(DESIGNS / "ur5_lengths_counterweights.toml", out=tmp_path / "o", plots=False)
    rep = run.report
    assert rep["urdf"]["LE_reloaded"] == pytest.approx(run.le_after, rel=1e-9)
    tl = rep["total_length"]
    assert 0.819 - 1e-9 <= tl["after"] <= 0.849 + 1e-9
    spec = load_design(DESIGNS / "ur5_lengths_counterweights.toml")
    dens = {ls.name: ls.density for ls in spec.lengths}
    links = {lk["link"]: lk for lk in rep["links"]}
    for row in rep["lengths"]:
        assert row["mass_change"] == pytest.approx(dens[row["name"]] * row["offset"], rel=1e-12)
        added = sum(b["mass_total"] for b in rep["bodies"] if b["link"] == row["parent_link"])
        lk = links[row["parent_link"]]
        assert lk["mass_after"] - lk["mass_before"] == pytest.approx(row["mass_change"] + added, abs=1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        back = load_robot(rep["urdf"]["path"])
    for row in rep["lengths"]:
        t = np.asarray(back.model.jointPlacements[row["joint"]].translation)
        assert t == pytest.approx(row["origin_after"], abs=1e-12)


BASE = """model = "planar_3r"
[[lengths]]
name = "a12"
joint = 2
offset = [-0.3, 0.6]
link_model = "rod"
density = 2.0
"""


@pytest.mark.parametrize("patch, words", [
    (("joint = 2", "joint = 7"), "lengths[0].joint: joint 7 does not exist"),
    (("joint = 2", 'joint = "elbow"'), "lengths[0].joint: no moving joint named 'elbow'"),
    (("joint = 2", "joint = 1"), "lengths[0].joint: joint 1 (joint1) hangs from the base"),
    (("link_model", "colour = 1\nlink_model"), "lengths[0].colour: unknown key"),
    (("link_model = \"rod\"", "link_model = \"tube\""), 'lengths[0].link_model: must be "fixed" or "rod"'),
    (("joint = 2", "joint = 2\ndirection = [0, 0, 0]"), "lengths[0].direction: is zero"),
    (("offset = [-0.3, 0.6]", "offset = [0.6, -0.3]"), "lengths[0].offset: lower bound 0.6 exceeds upper bound"),
    (("density = 2.0", ""), "lengths[0].density: missing"),
    (("density = 2.0", "density = 2.0\n[constraints]\ntotal_length = [1.5, 2]"),
     "constraints.total_length: [1.5, 2] m cannot be met"),
])
def test_bad_length_input_is_one_line_exit_2_nothing_written(tmp_path, capsys, patch, words):
    design = tmp_path / "bad.toml"
    design.write_text(BASE.replace(*patch))
    out = tmp_path / "o"
    assert main(["optimize", str(design), "--out", str(out)]) == 2
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if not ln.startswith("linearity optimize:")]
    assert len(err) == 1 and words in err[0], err
    assert not out.exists()


def test_locked_joint_is_refused():
    from linearity.design.lengths import resolve_lengths
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("ur5", lock=["wrist_3_joint"])
    spec = loads_design('model = "ur5"\n[[lengths]]\njoint = "wrist_3_joint"\noffset = [0, 0.1]\n')
    with pytest.raises(Exception, match=r"lengths\[0\]\.joint: joint 'wrist_3_joint' is locked"):
        resolve_lengths(spec, robot)


def test_fixed_offset_with_free_lengths_and_links_reloads(tmp_path):
    """A fixed offset (a number) with a rod, a free length and free link parameters together."""
    text = (BASE.replace("offset = [-0.3, 0.6]", "offset = -0.1")
            + '[[lengths]]\nname = "a23"\njoint = 3\noffset = [-0.2, 0.2]\n'
            + '[[links]]\nlink = 3\nfree = ["com", "inertia"]\n[solve]\nmultistart = 2\n')
    run = optimize(loads_design(text), out=tmp_path / "o", plots=False)
    rows = {r["name"]: r for r in run.report["lengths"]}
    assert rows["a12"]["offset"] == pytest.approx(-0.1, abs=1e-15)
    assert rows["a12"]["mass_change"] == pytest.approx(-0.2, rel=1e-12)
    assert run.report["urdf"]["LE_reloaded"] == pytest.approx(run.le_after, rel=1e-9, abs=1e-12)
    assert run.le_after < run.le_before


@pytest.mark.slow
def test_ur5_lengths_with_springs_reload_and_limits(tmp_path):
    """Springs across moved joints: the files reload to the reported LE and the force limit
    holds with the moved kinematics."""
    run = optimize(DESIGNS / "ur5_lengths_springs.toml", out=tmp_path / "o", plots=False)
    assert run.report["urdf"]["LE_reloaded"] == pytest.approx(run.le_after, rel=1e-9)
    for sp in run.report["springs"]:
        assert sp["max_force"] <= 1000 * (1 + 1e-6)
    assert run.le_after < 0.8 * 272.95
