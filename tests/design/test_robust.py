"""Designs over a payload and under tolerances (linearity.design.robust, docs/payload.md): the exact
expected LE over a payload range against Gauss–Legendre quadrature in the mass, the exact expected
LE under tolerances against Monte Carlo, every level's springs file reloaded through
``linearity index --springs --payload``, robust designs, and bad input in design files."""
from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from linearity.cli.main import main
from linearity.design import loads_design, optimize
from linearity.design.robust import expected_tolerance, payload_constant
from linearity.index.le import LinearityIndex
from linearity.model.payload import Payload, payload_direction, with_payload
from linearity.model.robot import load_robot
from linearity.model.springs import Spring, feature_vector

PLANAR = """
model = "planar_3r"
name = "pl"
[payload]
mass = [0, 2]
link = 3
point = [0.3, 0.0, 0.0]
levels = 3
[[springs]]
name = "s01"
from = 0
to = 1
stiffness = [0, 5000]
at_from = [0.0, 0.0, 0.1]
at_to = [0.1, 0.0, 0.0]
adjust = "stiffness"
[[springs]]
name = "s12"
from = 1
to = 2
stiffness = [0, 5000]
at_from = [0.5, 0.0, 0.0]
rail_to = [[0.05, 0.0, 0.0], [0.2, 0.0, 0.0]]
adjust = "to"
"""


@pytest.fixture(scope="module")
def ur5q():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_robot("ur5")


def test_expected_le_over_the_payload_equals_gauss_legendre(ur5q):
    """E[LE] over m ~ U[lo, hi] (closed form) = the mean of exact LEs at 3 Gauss–Legendre nodes
    (exact: LE is quadratic in m)."""
    li = LinearityIndex(ur5q)
    lo, hi = 0.5, 4.0
    f = payload_direction(ur5q, 6, (0.0, 0.05, 0.02))
    closed = li.value(ur5q.pi + 0.5 * (lo + hi) * f) + payload_constant(li, f, (hi - lo) ** 2 / 12)
    x, w = np.polynomial.legendre.leggauss(3)
    m = 0.5 * (hi - lo) * x + 0.5 * (hi + lo)
    quad = sum(wi * li.value(with_payload(ur5q, Payload(mi, 6, (0.0, 0.05, 0.02))).pi) for wi, mi in zip(w, m)) / 2
    assert closed == pytest.approx(quad, rel=1e-12)
    assert closed > li.value() * 1.2     # the payload matters


@pytest.fixture(scope="module")
def planar_run():
    spec = loads_design(PLANAR)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return optimize(spec)


def test_design_expectation_and_levels_against_gauss_legendre(planar_run):
    """The report's levels are exact LEs of the designed robot with the level's payload; for the
    shared (level-1) springs the expectation equals Gauss–Legendre quadrature in the mass."""
    res, rep = planar_run.result, planar_run.report["payload"]
    li = res.problem.index
    f = res.problem.payload["direction"]
    assert [lv["mass"] for lv in rep["levels"]] == pytest.approx([0.0, 1.0, 2.0])
    x, w = np.polynomial.legendre.leggauss(3)
    m = x + 1.0
    sig = res.sigma_after
    quad = sum(wi * li.value(res.pi_after + mi * f, sig) for wi, mi in zip(w, m)) / 2
    closed = li.value(res.pi_after + 1.0 * f, sig) + payload_constant(li, f, 4 / 12)
    assert closed == pytest.approx(quad, rel=1e-12)
    # adjusted: the objective is the mean LE over the levels, each at its own springs
    assert rep["LE_expected_after"] == pytest.approx(np.mean([lv["LE_after"] for lv in rep["levels"]]), rel=1e-12)
    assert planar_run.report["objective"] == pytest.approx(rep["LE_expected_after"], rel=1e-7)
    ks = [res.spring_objects(lev)[0].stiffness for lev in range(3)]
    assert len({round(k, 6) for k in ks}) == 3                    # re-set per level
    assert all(lv["LE_after"] < lv["LE_before"] for lv in rep["levels"])


def test_every_level_springs_file_reloads_through_the_cli(tmp_path, capsys):
    design = tmp_path / "d.toml"
    design.write_text(PLANAR)
    out = tmp_path / "o"
    assert main(["optimize", str(design), "--out", str(out), "--json", "--no-plots"]) == 0
    rep = json.loads(capsys.readouterr().out)
    urdf = rep["urdf"]["path"]
    pl = rep["payload"]
    assert (out / "springs.toml").read_text() != (out / "springs_3.toml").read_text()
    for lv in pl["levels"]:
        arg = f"{lv['mass']!r}@{pl['link']}:" + ",".join(repr(v) for v in pl["point"])
        assert main(["index", urdf, "--springs", str(out / lv["springs"]), "--payload", arg, "--json"]) == 0
        le = json.loads(capsys.readouterr().out)["LE"]
        assert le == pytest.approx(lv["LE_after"], rel=1e-9, abs=1e-9)
    assert main(["index", urdf, "--springs", str(out / "springs_1.toml"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["LE"] == pytest.approx(rep["LE_after"], rel=1e-9)


def test_fixed_design_writes_identical_level_files(tmp_path):
    text = PLANAR.replace('adjust = "stiffness"\n', "").replace('adjust = "to"\n', "")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = optimize(loads_design(text), out=tmp_path / "o", plots=False)
    body = (tmp_path / "o" / "springs.toml").read_text().split("\n", 2)[-1]
    for i in (1, 2, 3):
        assert (tmp_path / "o" / f"springs_{i}.toml").read_text().split("\n", 2)[-1] == body
    assert all(not lv["adjusted"] for lv in run.report["payload"]["levels"])


def test_expected_le_under_tolerances_equals_monte_carlo(ur5q):
    """Uniform relative stiffness and absolute point errors: the closed form against 4000 draws."""
    groups = [(1, 2), (1, 3)]
    li = LinearityIndex(ur5q, spring_groups=groups)
    springs = [Spring(2, [0.0, 0.13585, 0.1], [0.0, 0.0, 0.15], 1500.0, from_link=1),
               Spring(3, [0.02, 0.13585, 0.15], [0.0, 0.01, 0.12], 900.0, from_link=1)]
    wk, wp = 0.05, 0.01
    nominal = li.value(None, np.concatenate([feature_vector(s) for s in springs]))
    exact = nominal + expected_tolerance(li, springs, wk, wp)
    rng = np.random.default_rng(3)
    s0 = np.concatenate([feature_vector(s) for s in springs])
    z0 = li._z(None, s0)
    grad = 2 * (li.Qz @ z0)[li.P:li.Z - 1]          # ∂LE/∂σ at the nominal springs
    vals, cv = [], []
    for _ in range(4000):
        sig = []
        for s in springs:
            k = s.stiffness * (1 + rng.uniform(-wk, wk))
            sig.append(feature_vector(Spring(s.link, s.point_prev + rng.uniform(-wp, wp, 3),
                                             s.point + rng.uniform(-wp, wp, 3), k, from_link=1)))
        sig = np.concatenate(sig)
        vals.append(li.value(None, sig))
        cv.append(vals[-1] - grad @ (sig - s0))     # minus a zero-mean control variate
    for v in (vals, cv):
        mean, se = float(np.mean(v)), float(np.std(v, ddof=1) / np.sqrt(len(v)))
        assert abs(exact - mean) < 4 * se
    assert exact - nominal > 20 * se          # the tolerance term is resolved by the control variate


def test_tolerance_report_and_robust_design():
    """``robust = true`` minimises the expected LE: lower than the nominal design's expectation."""
    text = PLANAR.replace('adjust = "stiffness"\n', "").replace('adjust = "to"\n', "")
    text = text.split("[payload]")[0] + "[[springs]]" + text.split("[[springs]]", 1)[1]
    nominal = optimize(loads_design(text + "[tolerance]\nstiffness = 0.1\npoint = 0.01\n")).report["tolerance"]
    robust = optimize(loads_design(text + "[tolerance]\nstiffness = 0.1\npoint = 0.01\nrobust = true\n")
                      ).report["tolerance"]
    assert nominal["LE_expected"] > nominal["LE_nominal"]
    assert robust["LE_expected"] < nominal["LE_expected"] * (1 - 1e-6)
    assert robust["LE_nominal"] >= nominal["LE_nominal"] * (1 - 1e-9)


@pytest.mark.parametrize("patch, words", [
    (("link = 3\n", "link = 7\n"), "link 7 does not exist"),
    (('adjust = "to"', 'adjust = "from"'), "the 'from' point is fixed"),
    (("levels = 3", "levels = 1"), "1 level with an adjustment"),
    (("mass = [0, 2]", "mass = [-1, 2]"), "negative"),
    (("mass = [0, 2]", "mass = [0, inf]"), "must be finite"),
    (("[[springs]]", "[tolerance]\nstiffness = -0.05\n[[springs]]"), "must be ≥ 0"),
])
def test_bad_payload_input_is_one_line_exit_2_nothing_written(tmp_path, capsys, patch, words):
    design = tmp_path / "bad.toml"
    text = PLANAR.replace(*patch, 1)
    if "tolerance" in patch[1]:
        text = text.replace("[tolerance]\nstiffness = -0.05\n", "", 1) + "[tolerance]\nstiffness = -0.05\n"
    design.write_text(text)
    out = tmp_path / "o"
    assert main(["optimize", str(design), "--out", str(out)]) == 2
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if not ln.startswith("linearity optimize:")]
    assert len(err) == 1 and words in err[0], err
    assert not out.exists()
