"""The real-data Panda study: its reader of generated MATLAB expressions (checked against NumPy,
refusing anything but arithmetic), the published friction law, the clean skip without the
data, and (only when a local copy is named by PANDA_DYN_MODEL) the study itself."""
from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from _support import ROOT


def _load(name):
    sys.path.insert(0, str(ROOT / "studies"))
    spec = importlib.util.spec_from_file_location(name, ROOT / "studies" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


X = _load("_matlab_expr")

GENERATED = """% a generated function, as a Symbolic Math Toolbox export looks
function out = get_Thing(q,dq)
%GET_THING
q1 = q(1);
q2 = q(2);
dq1 = dq(1);
g0 = 9.80665;
t2 = cos(q2);
t3 = sin(q1).^2;
t4 = t2.*t3.*2.5e-1-g0./(1.0+exp(-dq1)) + q1^2 - -3.0;
v = [t2;t3;...
     t4];
out = [v(1), v(2).*2.0;...
       v(3), 7];
unused = fp(1,:);
"""


def test_generated_expressions_match_numpy(tmp_path):
    f = tmp_path / "get_Thing.m"
    f.write_text(GENERATED)
    rng = np.random.default_rng(0)
    q, dq = rng.normal(size=(2, 5)), rng.normal(size=(1, 5))
    out = X.evaluate(f, "out", {"q": q, "dq": dq})
    t2, t3 = np.cos(q[1]), np.sin(q[0]) ** 2
    t4 = t2 * t3 * 0.25 - 9.80665 / (1.0 + np.exp(-dq[0])) + q[0] ** 2 + 3.0
    want = np.array([[t2, 2 * t3], [t4, np.full(5, 7.0)]])
    assert out.shape == (2, 2, 5)
    assert np.allclose(out, want, rtol=1e-14, atol=1e-14)


def test_long_sums_do_not_recurse(tmp_path):
    n = 20000
    f = tmp_path / "get_Long.m"
    f.write_text("x = q(1);\ny = " + "+".join(["x.*2.0"] * n) + ";\n")
    assert float(X.evaluate(f, "y", {"q": [1.5]})) == pytest.approx(3.0 * n)


@pytest.mark.parametrize("body,msg", [
    ("y = q.real;", "Attribute"),
    ("y = open(1);", "unknown function"),
    ("y = [q(1) for q in x];", "ListComp"),
    ("y = 'rm -rf';", "cannot read the statement"),
    ("y = q(z);", "constant k"),
    ("y = w + 1;", "'w' is not defined"),
])
def test_anything_but_arithmetic_is_refused(tmp_path, body, msg):
    f = tmp_path / "get_Bad.m"
    f.write_text(body + "\n")
    with pytest.raises(X.MatlabError, match=msg):
        X.evaluate(f, "y", {"q": [1.0]})


def test_published_friction_law_and_model_assembly(tmp_path):
    """M q̈ + c + g + τ_f from tiny stand-in files: the assembly and the friction law."""
    study = _load("panda_real_identification")
    d = tmp_path / "repo" / "matlab" / "dyn_model_panda"
    d.mkdir(parents=True)
    rows = ";".join(",".join(("2.0" if i == j else "0") + f"+q({i + 1}).*0" for j in range(7)) for i in range(7))
    (d / "get_MassMatrix.m").write_text(f"MassMatrix = [{rows}];\n")
    (d / "get_CoriolisVector.m").write_text("cqdq = [" + ";".join(f"dq({k}).*1.0" for k in range(1, 8)) + "];\n")
    (d / "get_GravityVector.m").write_text("g_li_hat = [" + ";".join(f"q({k})+0.5" for k in range(1, 8)) + "];\n")
    phi = np.array([[0.5] * 7, [0.0] * 7, [0.04] * 7, [5.0] * 7])
    (d / "get_FrictionTorque.m").write_text(
        "function tau_F = get_FrictionTorque(qdot)\n    fp = [...\n"
        + ";...\n".join(",".join(repr(float(x)) for x in r) for r in phi) + "];\n"
        "    for i=1:7\n        tau_F(i) = 0;\n    end\n")
    rng = np.random.default_rng(1)
    q, v, a = rng.normal(size=(3, 4, 7))
    tau = study.published_torques(tmp_path / "repo", q, v, a)
    f = 0.5 / (1 + np.exp(-5.0 * (v + 0.04))) - 0.5 / (1 + np.exp(-5.0 * 0.04))
    assert np.allclose(tau, 2 * a + v + q + 0.5 + f, rtol=1e-13, atol=1e-13)


def test_study_skips_cleanly_without_the_data(tmp_path, capsys):
    study = _load("panda_real_identification")
    assert study.main(["--data-dir", str(tmp_path / "absent")]) == 0
    out = capsys.readouterr().out.strip()
    assert out.count("\n") == 0 and "skipped" in out and "git clone" in out
    assert study.main([]) == 0 and "skipped" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.skipif(not os.environ.get("PANDA_DYN_MODEL"), reason="set PANDA_DYN_MODEL to a local copy")
def test_real_log_beats_published_model(tmp_path):
    study = _load("panda_real_identification")
    res = study.run(Path(os.environ["PANDA_DYN_MODEL"]), out=tmp_path, plot=False)
    assert res["n_base_parameters"] == 64 and res["n_inertial_base_parameters"] == 43
    assert res["consistent_no_worse_than_published"]
    assert res["index"]["LE_identified"] > 0
