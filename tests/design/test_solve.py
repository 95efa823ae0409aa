"""Design optimisation: constraints, physical validity, known optimum, convexity, URDF round trip,
infeasible specifications."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from _support import DESIGNS
from _support.quadrature_index import QuadratureIndex
from scipy.optimize import minimize

from linearity._util.errors import InfeasibleDesignError, UserError
from linearity.design import loads_design
from linearity.design.bodies import body_params, pair_params, unit_inertia
from linearity.design.solve import FEAS_TOL, solve_design
from linearity.design.urdf_out import write_urdf
from linearity.design.variables import build_problem
from linearity.index.le import LinearityIndex
from linearity.model.params import InconsistentInertiaError, consistency_problems, report_vector
from linearity.model.robot import load_robot
from linearity.model.validity import min_eig_pseudo
from linearity.testing.reference import planar_3r_linear_masses


@pytest.fixture(scope="module")
def planar_index():
    r = load_robot("planar_3r")
    return r, LinearityIndex(r)


@pytest.fixture(scope="module")
def odtu_li(odtu):
    return odtu, LinearityIndex(odtu)


def _solve(text, robot, index, **kw):
    spec = loads_design(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return solve_design(build_problem(spec, robot, index), **kw)


PLANAR_FREE = """
model = "planar_3r"
[[links]]
link = 1
free = ["all"]
mass = [3, 3]
[[links]]
link = 2
free = ["all"]
mass = [1, 10]
[[links]]
link = 3
free = ["all"]
mass = [1, 10]
"""


def test_quadrature_index_matches_exact_index(planar_index, odtu_li):
    """Two independent computations of Q (closed form vs regressor quadrature) agree."""
    for r, ix in (planar_index, odtu_li):
        q = QuadratureIndex(r, region=ix.region)
        assert np.allclose(q.Q, ix.Q, rtol=0, atol=1e-11 * np.abs(ix.Q).max())
        assert q.value() == pytest.approx(ix.value(), rel=1e-12)


def test_body_parameters_match_report_vector():
    U = unit_inertia("cylinder", radius=0.03, length=0.1, axis="y")
    p = np.array([0.1, -0.2, 0.05])
    m = 2.5
    assert np.allclose(body_params(m, p, U), report_vector(m, p, m * U), atol=1e-15)
    assert np.allclose(np.diag(U), [(3 * 0.03**2 + 0.01) / 12, 0.5 * 0.03**2, (3 * 0.03**2 + 0.01) / 12])
    both = np.array(pair_params(m, list(p), U, "xz"))
    q = p * np.array([1, -1, 1])
    assert np.allclose(both, report_vector(m, p, m * U) + report_vector(m, q, m * U), atol=1e-15)
    assert both[7] == pytest.approx(0.0, abs=1e-15)  # MY cancels for a pair mirrored about xz
    assert not consistency_problems(np.array(body_params(1.0, p, unit_inertia("box", size=(0.1, 0.2, 0.3)))))


def test_planar_3r_known_optimum_LE_zero_at_report_conditions(planar_index):
    """Free masses, CoMs and inertias: LE reaches 0, at eq. 2.44–2.46 (y1=y2=x3=y3=0 and the
    mass relations), and IPOPT's answer is certified global (convex problem)."""
    r, ix = planar_index
    res = _solve(PLANAR_FREE, r, ix)
    assert res.le_before > 100
    assert res.le_after < 1e-9 * res.le_before
    assert res.convex and res.certificate["global"]
    p = res.pi_after.reshape(3, 10)
    m = p[:, 9]
    x, y = p[:, 6] / m, p[:, 7] / m
    a12, a23 = 0.4, 0.3
    assert np.allclose([y[0], y[1], x[2], y[2]], 0, atol=1e-5)
    assert m[1:] == pytest.approx(planar_3r_linear_masses(a12, a23, m[0], x[0], x[1]), rel=1e-5)
    _check_valid(res)


def _check_valid(res):
    pr = res.problem
    assert np.all(res.x >= pr.lbx - FEAS_TOL) and np.all(res.x <= pr.ubx + FEAS_TOL)
    assert res.max_violation <= FEAS_TOL
    for j in pr.modified_links:
        pj = res.pi_after[10 * j:10 * j + 10]
        assert pj[9] > 0
        assert min_eig_pseudo(pj) >= -FEAS_TOL
    for entry in res.validity:
        if entry["modified"]:
            assert entry["problems"] == []


def test_bounded_design_satisfies_constraints_and_validity(planar_index):
    """CoM boxes and mass bounds that bind; the link inertia fixed, so validity binds too."""
    r, ix = planar_index
    text = """
model = "planar_3r"
[[links]]
link = 2
free = ["mass", "com"]
mass = [0.5, 4]
com_lower = [-0.1, -0.02, -0.01]
com_upper = [0.3, 0.02, 0.01]
[[links]]
link = 3
free = ["all"]
mass = [0.8, 3]
com_lower = [-0.05, -0.05, -0.01]
com_upper = [0.2, 0.05, 0.01]
"""
    res = _solve(text, r, ix)
    _check_valid(res)
    p = res.pi_after.reshape(3, 10)
    c2, c3 = p[1, 6:9] / p[1, 9], p[2, 6:9] / p[2, 9]
    assert np.all(c2 >= np.array([-0.1, -0.02, -0.01]) - 1e-9) and np.all(c2 <= np.array([0.3, 0.02, 0.01]) + 1e-9)
    assert np.all(c3 >= np.array([-0.05, -0.05, -0.01]) - 1e-9) and np.all(c3 <= np.array([0.2, 0.05, 0.01]) + 1e-9)
    assert res.le_after < res.le_before
    assert res.active  # something binds


def test_convex_counterweights_match_independent_solve(odtu_li):
    """Bolt-on masses at fixed places: a convex QP; scipy (SLSQP) from another start agrees."""
    r, ix = odtu_li
    text = """
model = "odtu_aselsan"
[[bodies]]
name = "a"
link = 2
mass = [0, 5]
at = [-0.15, 0.0, 0.06]
mirror = "xy"
[[bodies]]
name = "b"
link = 2
shape = "box"
size = [0.04, 0.04, 0.04]
mass = [0, 5]
at = [0.25, 0.0, 0.0]
[[bodies]]
name = "c"
link = 3
mass = [0, 4]
at = [0.1, 0.0, 0.0]
[constraints]
total_added_mass = [0, 8]
"""
    res = _solve(text, r, ix)
    assert res.convex and res.certificate["global"]
    _check_valid(res)
    pr = res.problem
    import casadi as ca
    fpi = ca.Function("pi", [pr.x], [pr.pi_expr])
    f = lambda x: ix.value(np.asarray(fpi(x)).ravel())
    counts = np.array([2, 1, 1])
    sol = minimize(f, np.array([0.1, 0.1, 0.1]), method="SLSQP", bounds=list(zip(pr.lbx, pr.ubx)),
                   constraints=[{"type": "ineq", "fun": lambda x: 8 - counts @ x}],
                   options={"ftol": 1e-14, "maxiter": 500})
    assert sol.success
    assert res.le_after <= sol.fun + 1e-9 * max(1, sol.fun)
    assert res.le_after == pytest.approx(sol.fun, rel=1e-7)


def test_rail_design_multistart_and_urdf_round_trip(odtu_li, tmp_path):
    """Sliders on rails (non-convex): multistart spread reported; the written URDF loads back and
    its recomputed LE equals the optimum to 1e-9."""
    r, ix = odtu_li
    text = """
model = "odtu_aselsan"
[[bodies]]
name = "s2"
link = 2
shape = "cylinder"
radius = 0.03
length = 0.04
axis = "x"
mass = [0, 5]
rail = [[-0.2, 0, 0.06], [0.3, 0, 0.06]]
mirror = "xy"
[[bodies]]
name = "s3"
link = 3
shape = "cylinder"
radius = 0.03
length = 0.04
axis = "x"
mass = [0, 5]
rail = [[-0.15, 0, 0.04], [0.25, 0, 0.04]]
mirror = "xy"
[solve]
multistart = 4
"""
    res = _solve(text, r, ix)
    assert not res.convex and not res.certificate["global"]
    assert res.spread["converged"] >= 1 and res.spread["best"] == pytest.approx(res.le_after)
    assert res.le_after < 0.2 * res.le_before
    _check_valid(res)
    path = write_urdf(r, res.pi_after, tmp_path / "odtu_opt.urdf")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        back = load_robot(str(path))
    assert np.allclose(back.pi, res.pi_after, rtol=0, atol=1e-12)
    le_back = LinearityIndex(back, region=ix.region).value()
    assert abs(le_back - res.le_after) <= 1e-9 * max(1.0, res.le_after)


def test_urdf_round_trip_with_locked_joints_and_fixed_links(tmp_path):
    """panda: fingers locked (merged into link 7 by Pinocchio), the hand hangs on a fixed joint."""
    r = load_robot("panda")
    pi = r.pi.copy()
    rng = np.random.default_rng(3)
    for j in (1, 6):  # add a consistent body to links 2 and 7
        pi[10 * j:10 * j + 10] += report_vector(0.7, rng.uniform(-0.05, 0.05, 3), 1e-3 * np.eye(3))
    path = write_urdf(r, pi, tmp_path / "panda_opt.urdf")
    back = load_robot(str(path), lock=r.locked)
    assert back.n == r.n
    assert np.allclose(back.pi, pi, rtol=0, atol=1e-12)


@pytest.mark.parametrize("text, words", [
    ("""model = "odtu_aselsan"
[[bodies]]
name = "a"
link = 2
mass = [3, 5]
at = [0.1, 0, 0]
mirror = "xy"
[constraints]
total_added_mass = [0, 4]
""", ["total_added_mass", "lower mass bounds", "6"]),
    ("""model = "planar_3r"
[[links]]
link = 2
free = ["com"]
com_lower = [0.5, -0.1, -0.1]
com_upper = [0.6, 0.1, 0.1]
[[links]]
link = 3
free = ["mass"]
mass = [5, 2]
""", ["links[1].mass", "exceeds"]),
    ("""model = "planar_3r"
[[links]]
link = 2
free = ["mass", "com"]
mass = [1, 2]
com_lower = [0.1, 0, -0.1]
com_upper = [0.2, 0, 0.1]
[constraints]
link_mass = { 2 = [3, 4] }
""", ["link 2 total mass", "link_mass"]),
])
def test_infeasible_specification_is_a_clear_error(planar_index, odtu_li, text, words):
    r, ix = odtu_li if "odtu_li" in text else planar_index
    with pytest.raises(UserError) as e:
        _solve(text, r, ix)
    msg = str(e.value)
    for w in words:
        assert w in msg


def test_link_mass_infeasible_after_ipopt_names_constraint(planar_index):
    r, ix = planar_index
    text = """model = "planar_3r"
[[links]]
link = 2
free = ["mass"]
mass = [1, 2]
[constraints]
link_mass = { 2 = [3, 4] }
"""
    with pytest.raises(InfeasibleDesignError, match="link 2 total mass"):
        _solve(text, r, ix)


def test_bodies_on_inconsistent_link_are_an_error_but_untouched_link_warns(odtu_li):
    r, ix = odtu_li
    text = """model = "odtu_aselsan"
[[bodies]]
name = "a"
link = 1
mass = [0, 1]
at = [0.1, 0, 0]
"""
    with pytest.raises(InconsistentInertiaError, match="link 1"):
        build_problem(loads_design(text), r, ix)
    text2 = text.replace("link = 1", "link = 2")
    with pytest.warns(Warning, match="link 1"):
        build_problem(loads_design(text2), r, ix)


def test_free_inconsistent_link_becomes_consistent(odtu_li):
    r, ix = odtu_li
    text = """model = "odtu_aselsan"
[[links]]
link = 1
free = ["inertia"]
"""
    res = _solve(text, r, ix)
    assert consistency_problems(res.pi_after[:10]) == []
    assert min_eig_pseudo(res.pi_after[:10]) >= -FEAS_TOL


@pytest.mark.parametrize("text, key", [
    ('model = "planar_3r"\n[[links]]\nlink = 2\nfree = ["mass"]\nmas = [1, 2]\n', "links[0].mas"),
    ('model = "planar_3r"\n[[links]]\nlink = 2\nfree = ["MASS"]\n', "links[0].free[0]"),
    ('model = "planar_3r"\n[[bodies]]\nlink = 2\nmass = 1\nat = [0, 0, 0]\nrail = [[0,0,0],[1,0,0]]\n', "bodies[0]"),
    ('model = "planar_3r"\n[[bodies]]\nlink = 2\nshape = "cylinder"\nmass = 1\nat = [0, 0, 0]\n', "bodies[0].radius"),
    ('model = "planar_3r"\n[[bodies]]\nlink = 2\nmass = [2, 1]\nat = [0, 0, 0]\n', "bodies[0].mass"),
    ('model = "planar_3r"\n', "nothing to design"),
    ('[[links]]\nlink = 2\n', "model"),
])
def test_spec_errors_name_the_key(text, key):
    with pytest.raises(UserError, match=key.replace("[", r"\[").replace("]", r"\]").replace(".", r"\.")):
        loads_design(text)


def test_convex_design_on_validity_boundary_matches_independent_solve(odtu_li):
    """A convex design whose optimum lies on the physical-validity boundary (link 2 at its
    thickness margin): the polished IPOPT answer is certified and equals an independent SLSQP
    solve with the LMI written as a smallest-eigenvalue constraint."""
    from linearity.model.validity import min_eig_margin
    r, ix = odtu_li
    text = """model = "odtu_aselsan"
[[links]]
link = 3
free = ["inertia", "com"]
com_lower = [-0.1, -0.1, -0.1]
com_upper = [0.1, 0.1, 0.1]
[[links]]
link = 2
free = ["mass", "com"]
mass = [1, 6]
"""
    res = _solve(text, r, ix)
    _check_valid(res)
    assert res.certificate["global"]
    assert any("link 2 physical validity" in a for a in res.active)
    pr = res.problem
    free = [r.param_names.index(nm) for nm in pr.names if not nm.startswith(("L", "logL"))]
    names = [nm for nm in pr.names if not nm.startswith(("L", "logL"))]
    assert sorted(names) == sorted(["MX2", "MY2", "MZ2", "M2", "XX3", "XY3", "XZ3", "YY3", "YZ3", "ZZ3",
                                    "MX3", "MY3", "MZ3"])
    pi0 = r.pi.copy()

    def full(z):
        p = pi0.copy()
        p[free] = z
        return p

    t = pr.thickness
    cons = [{"type": "ineq", "fun": lambda z, j=j: min_eig_margin(full(z)[10 * j:10 * j + 10], t)} for j in (1, 2)]
    for a in range(3):  # link 3's centre-of-mass box ±0.1 m: |MX3| ≤ 0.1 M3 …
        cons.append({"type": "ineq", "fun": lambda z, a=a: full(z)[26 + a] + 0.1 * full(z)[29]})
        cons.append({"type": "ineq", "fun": lambda z, a=a: 0.1 * full(z)[29] - full(z)[26 + a]})
    bounds = [(1, 6) if nm == "M2" else (None, None) for nm in names]
    f = lambda z: ix.value(full(z))
    best = min((minimize(f, pi0[free] * s, method="SLSQP", bounds=bounds, constraints=cons,
                         options={"ftol": 1e-15, "maxiter": 1000}) for s in (1.0, 1.1)),
               key=lambda s: s.fun)
    assert res.le_after <= best.fun * (1 + 1e-7) + 1e-12
    assert res.le_after == pytest.approx(best.fun, rel=1e-5)


def test_optimize_entry_point_runs_a_design_file():

    from linearity.design import optimize
    res = optimize(DESIGNS / "planar_3r_free.toml")
    assert res.le_after < 1e-9 * res.le_before and res.certificate["global"]
