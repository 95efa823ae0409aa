"""Output formats of the LD equations: report listing, generated Python and C, LaTeX, CLI."""
from __future__ import annotations

import ctypes
import math
import shutil
import subprocess
import warnings

import numpy as np
import pytest

from linearity.dynamics.ld.api import robot_equations
from linearity.dynamics.ld.dh import DHJoint, DHTable
from linearity.dynamics.ld.engine import LDDynamics
from linearity.model.robot import load_robot


def _robot(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_robot(name)


def _exec(code: str) -> dict:
    ns: dict = {}
    exec(compile(code, "<generated>", "exec"), ns)
    return ns


def test_report_listing_H11_odtu_aselsan():
    """Appendix 4 (ODAS32): our full-level H(1,1) has the report's 13 terms and coefficients.

    The OCR'd listing divides by 50000000000000; the numbers fit 500000000000 (two zeros
    lost in the OCR), and the sign of the sin(t3)cos(t2)² term is +, as the report's own
    C(1,2) = ∂H(1,1)/∂t2 (term −77116512/1.25e9 sin t2 sin t3 cos t2) confirms."""
    import sympy as sp
    eq, pr = robot_equations(_robot("odtu_aselsan"), level="full")
    h11 = sp.Poly(pr.H()[0][0], *[f(sp.Symbol(f"t{i}")) for i in (2, 3) for f in (sp.sin, sp.cos)])
    s2, c2, s3, c3 = sp.sin(sp.Symbol("t2")), sp.cos(sp.Symbol("t2")), sp.sin(sp.Symbol("t3")), sp.cos(sp.Symbol("t3"))
    report = {s2 * s3 * c2 * c3: 40755130000, s2 * s3 * c2: -731712000, s2 * c2 * c3 ** 2: -1447280000,
              s2 * c2 * c3: 15423302400, s2 * c2: 895930000, s3 * c2 ** 2 * c3: -1447280000,
              s3 * c2 ** 2: +15423302400, s3 * c3: 723640000, c2 ** 2 * c3 ** 2: -40755130000,
              c2 ** 2 * c3: 731712000, c2 ** 2: 217947495000, c3 ** 2: 20377565000, sp.Integer(1): 108320731817}
    ours = dict(zip([sp.Mul(*[g ** k for g, k in zip(h11.gens, m)]) for m in h11.monoms()], h11.coeffs()))
    assert len(ours) == len(report) == 13
    for mono, num in report.items():
        assert abs(float(ours[mono]) - num / 5e11) < 1e-9, mono


def test_text_listing_layout():
    txt = robot_equations(_robot("odtu_aselsan"), level="semi")[1].text()
    for key in ("H(1,1) := ", "H(2,1) := H(1,2)$", "C(1,6) := ", "% J=6 ..... td3*td3",
                "GRPSP(3,1) := ", "EQUATION(3,1) := "):
        assert key in txt
    assert "g" in txt.split("GRPSP(2,1) := ")[1].split("$")[0]


@pytest.mark.parametrize("level", ["full", "semi", "none"])
def test_generated_python_matches_engine(level):
    robot = _robot("odtu_aselsan")
    dyn = LDDynamics(robot)
    _, pr = robot_equations(robot, level=level, symbolic="inertia")
    ns = _exec(pr.python())
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = rng.uniform(-3, 3, 3)
        assert np.allclose(ns["H"](q), dyn.H(q), rtol=1e-12, atol=1e-14)
        assert np.allclose(ns["C"](q), dyn.C(q), rtol=1e-12, atol=1e-14)
        assert np.allclose(ns["G"](q), dyn.G(q), rtol=1e-12, atol=1e-14)
    # parameters can be overridden
    assert not np.allclose(ns["H"](q, M3=10.0), dyn.H(q))


def test_generated_python_prismatic_and_symbolic_kinematics():
    """A mixed R/P chain with all kinematics symbolic: the code takes AL, A, S values."""
    from linearity.dynamics.ld.chain import make_chain
    from linearity.dynamics.ld.engine import equations_functions
    from linearity.dynamics.ld.lagrange import derive
    tab = DHTable([DHJoint("revolute", 0.0, 0.0, 0.1, 0.0), DHJoint("prismatic", -math.pi / 2, 0.2, 0.3, 0.4),
                   DHJoint("revolute", 0.7, 0.25, -0.1, 0.0)], name="rpr")
    eq, pr = robot_equations(tab, level="semi", symbolic="all")
    ns = _exec(pr.python())
    assert "AL12" in ns["PARAMETERS"] and "A23" in ns["PARAMETERS"]
    rng = np.random.default_rng(1)
    pi = rng.uniform(0.1, 1.0, 30)
    names = [f"{p}{j}" for j in (1, 2, 3) for p in ("XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M")]
    kin = {"AL41": 0.0, "AL12": -math.pi / 2, "AL23": 0.7, "A41": 0.0, "A12": 0.2, "A23": 0.25,
           "S11": 0.1, "S33": -0.1, "t2": 0.4}
    # independent reference: numeric-kinematics derivation through CasADi
    ref = derive(make_chain(tab, symbolic_inertia=True), "semi")
    Hf, Cf, Gf = equations_functions(ref)
    for _ in range(2):
        q = rng.uniform(-1, 1, 3)
        p = dict(zip(names, pi), g=9.81, **kin)
        qs = q + np.array([0.0, 0.3, 0.0])  # symbolic kinematics: the variables are θ_i and S_ii themselves
        assert np.allclose(ns["H"](qs, **p), np.array(Hf(q, pi)), rtol=1e-11, atol=1e-12)
        assert np.allclose(ns["C"](qs, **p), np.array(Cf(q, pi)), rtol=1e-11, atol=1e-12)
        assert np.allclose(ns["G"](qs, **p), np.array(Gf(q, pi, [0, 0, -9.81])).ravel(), rtol=1e-11, atol=1e-12)


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_generated_c_compiles_and_matches(tmp_path):
    robot = _robot("planar_3r")
    dyn = LDDynamics(robot)
    _, pr = robot_equations(robot, level="semi")
    src = tmp_path / "eq.c"
    src.write_text(pr.c())
    lib = tmp_path / "eq.so"
    subprocess.run(["cc", "-shared", "-fPIC", "-O0", "-o", str(lib), str(src), "-lm"], check=True)
    so = ctypes.CDLL(str(lib))
    ps, _ = pr._params()
    p = (ctypes.c_double * max(len(ps), 1))(*[pr.defaults[s.name] for s in ps])
    q = np.array([0.3, -1.2, 2.0])
    qa = (ctypes.c_double * 3)(*q)
    out = (ctypes.c_double * 18)()
    so.planar_3r_H(qa, p, out)
    assert np.allclose(np.array(out[:9]).reshape(3, 3), dyn.H(q), rtol=1e-12)
    so.planar_3r_C(qa, p, out)
    assert np.allclose(np.array(out[:18]).reshape(3, 6), dyn.C(q), rtol=1e-12, atol=1e-14)
    so.planar_3r_G(qa, p, out)
    assert np.allclose(np.array(out[:3]), dyn.G(q), rtol=1e-12, atol=1e-12)


def test_latex_and_cli(tmp_path, capsys):
    from linearity.cli.main import main
    tex = robot_equations(_robot("planar_3r"), level="none", grouping=True)[1].latex()
    assert r"\begin{align*}" in tex and "H_{11}" in tex
    out = tmp_path / "eq.py"
    assert main(["equations", "planar_3r", "--expand", "semi", "--grouping", "--symbolic", "inertia",
                 "--format", "python", "-o", str(out)]) == 0
    ns = _exec(out.read_text())
    assert "ZZR1" in ns["PARAMETERS"] and "XX1" not in ns["PARAMETERS"]
    dyn = LDDynamics(_robot("planar_3r"))
    q = np.array([0.1, 0.2, 0.3])
    assert np.allclose(ns["H"](q), dyn.H(q), rtol=1e-11)
    assert main(["equations", "planar_3r", "--json"]) == 0
    assert '"H(1,1)"' in capsys.readouterr().out
    assert main(["equations", "nonexistent_model_xyz"]) == 2


def test_dh_table_file(tmp_path):
    from linearity.cli.main import main
    f = tmp_path / "rr.toml"
    f.write_text('name = "rr"\n[[joint]]\ntype = "revolute"\nalpha = 0\na = 0\nS = 0\ntheta = 0\n'
                 '[[joint]]\ntype = "revolute"\nalpha = "-pi/2"\na = "sym"\nS = "sym"\ntheta = 0\n')
    assert main(["equations", str(f), "--expand", "semi", "-o", str(tmp_path / "o.txt")]) == 0
    txt = (tmp_path / "o.txt").read_text()
    assert "A12" in txt and "S22" in txt and "XX2" in txt


@pytest.mark.parametrize("level,grouping,symbolic", [
    ("full", True, "none"), ("semi", True, "all"), ("none", True, "kinematics"), ("none", False, "all"),
    ("semi", False, "kinematics"), ("full", False, "inertia")])
def test_option_combinations_give_the_same_dynamics(level, grouping, symbolic):
    """Every expansion level / grouping / symbolic choice prints equations that, run with the
    model's own values (DEFAULTS), are the model's dynamics."""
    robot = _robot("odtu_aselsan")
    dyn = LDDynamics(robot)
    _, pr = robot_equations(robot, level=level, grouping=grouping, symbolic=symbolic)
    ns = _exec(pr.python())
    q = np.array([0.4, -0.7, 1.9])
    assert np.allclose(ns["H"](q), dyn.H(q), rtol=1e-10, atol=1e-13)
    assert np.allclose(ns["C"](q), dyn.C(q), rtol=1e-10, atol=1e-13)
    assert np.allclose(ns["G"](q), dyn.G(q), rtol=1e-10, atol=1e-12)


def test_equations_repr_str_and_dict():
    """Equations: a one-line repr, the report listing as str, JSON-ready to_dict."""
    import json

    from linearity import load_robot, robot_equations
    eq, printer = robot_equations(load_robot("planar_3r"))
    assert repr(eq) == f"Equations('planar_3r', n=3, level='semi', grouping=False, terms={eq.term_count()})"
    assert str(eq).split("\n")[:2] == printer.text().split("\n")[:2]
    d = json.loads(json.dumps(eq.to_dict()))
    assert d["terms"] == eq.term_count() and len(d["entries"]) == 6 + 18 + 3
