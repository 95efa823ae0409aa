"""The Linearity Index on coupled mimic coordinates (``--mimic couple``, linearity/index/coupled.py):
a standalone two-finger mimic gripper (one independent joint) and a 4R chain with a mimic
joint (three independent joints) against Pinocchio's own mimic model (buildModelFromXML(…,
mimic=True)) integrated on a dense Gauss–Legendre grid and by Monte Carlo; the default
keeps a standalone gripper coupled, ``--mimic lock`` refuses it in one line."""
from __future__ import annotations

import json

import numpy as np
import pytest

import linearity as L
from linearity._util.pin import pin
from linearity.cli.main import main
from linearity.index.coupled import CoupledCoordinates, axis_rule
from linearity.model.errors import ModelError, ModelNote
from linearity.model.robot import load_robot

INERTIAL = ('<inertial><origin xyz="{c} 0.01 0.02" rpy="0.1 0.2 0"/><mass value="{m}"/>'
            '<inertia ixx="0.001" ixy="0.0001" ixz="0.00005" iyy="0.002" iyz="0" izz="0.0015"/></inertial>')


def _link(name: str, m: float = 0.1, c: float = 0.02) -> str:
    return f'<link name="{name}">{INERTIAL.format(m=m, c=c)}</link>'


def _joint(name, parent, child, xyz, kind="revolute", axis="0 1 0", rpy="0 0 0", lo=-0.1, hi=0.8, mimic=None):
    extra = "" if mimic is None else f'<mimic joint="{mimic[0]}" multiplier="{mimic[1]}" offset="{mimic[2]}"/>'
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
            f'<limit lower="{lo}" upper="{hi}" effort="5" velocity="2"/>{extra}</joint>')


def gripper(tip: float = 1.0) -> str:
    """A two-finger gripper like the Robotiq 2F: finger_joint drives the left knuckle; the left
    tip (−1, the parallel linkage), the right knuckle (1) and the right tip (``tip``, offset
    0.05 rad) mimic it.  No other joint: locking it leaves nothing."""
    return ('<robot name="grip">' + _link("palm", 0.5) + _link("lk", 0.08) + _link("lf", 0.05, 0.03)
            + _link("rk", 0.08, 0.01) + _link("rf", 0.06, 0.04)
            + _joint("finger_joint", "palm", "lk", "0.03 0 0.06")
            + _joint("left_tip", "lk", "lf", "0 0 0.05", lo=-0.8, hi=0.1, mimic=("finger_joint", -1, 0))
            + _joint("right_knuckle", "palm", "rk", "-0.03 0 0.06", rpy="0 0 3.14159", axis="0 1 0.2",
                     mimic=("finger_joint", 1, 0))
            + _joint("right_tip", "rk", "rf", "0 0 0.05", lo=-1.5, hi=1.5, rpy="0.3 0 0",
                     mimic=("finger_joint", tip, 0.05))
            + "</robot>")


def chain() -> str:
    """4R chain where j3 mimics j1 (multiplier −1, offset 0.3 rad) and j4 hangs below j3."""
    links = "".join(_link(f"l{k}", 1.0 + 0.3 * k, 0.05 * k) for k in range(1, 5))
    return ('<robot name="chain">' + _link("base") + links
            + _joint("j1", "base", "l1", "0 0 0.3", axis="0 0 1", lo=-2, hi=2)
            + _joint("j2", "l1", "l2", "0 0 0.3", rpy="0.4 0 0", lo=-2, hi=2)
            + _joint("j3", "l2", "l3", "0 0 0.3", axis="1 0 0", lo=-2, hi=2, mimic=("j1", -1, 0.3))
            + _joint("j4", "l3", "l4", "0.1 0 0.2", lo=-2, hi=2) + "</robot>")


def _mimic_hcg(pm, q):
    """H, C (report layout, pairs a ≤ b) and G of Pinocchio's mimic model at q."""
    n = pm.nv
    H = pin.crba(pm, pm.createData(), q)    # a fresh Data per call (Pinocchio 4.1's mimic CRBA)
    H = np.triu(H) + np.triu(H, 1).T
    G = np.array(pin.computeGeneralizedGravity(pm, pm.createData(), q))

    def c(v):
        return np.array(pin.rnea(pm, pm.createData(), q, v, np.zeros(n))) - G
    eye = np.eye(n)
    cols = [c(eye[a]) if a == b else c(eye[a] + eye[b]) - c(eye[a]) - c(eye[b])
            for a in range(n) for b in range(a, n)]
    return H, np.column_stack(cols), G


def _samples(pm, qs):
    """Per sample: H (flattened, both triangles), C, G as one row."""
    return np.array([np.concatenate([m.reshape(-1) for m in _mimic_hcg(pm, q)]) for q in qs])


def _le_from_samples(rows, w, n):
    """LE with the default targets from sample rows (weights ``w`` summing to 1): the H and G
    entries minus their means, the C entries against zero."""
    nh, nc = n * n, n * n * (n + 1) // 2
    mean = w @ rows
    dev = rows.copy()
    dev[:, :nh] -= mean[:nh]
    dev[:, nh + nc:] -= mean[nh + nc:]
    return float(w @ (dev ** 2).sum(axis=1)), dev


def _gauss_grid(region, nodes):
    xs, ws = [], []
    for (lo, hi), k in zip(region, nodes):
        t, w = np.polynomial.legendre.leggauss(k)
        xs.append(0.5 * (hi - lo) * t + 0.5 * (hi + lo))
        ws.append(0.5 * w)
    X = np.stack(np.meshgrid(*xs, indexing="ij"), axis=-1).reshape(-1, len(region))
    W = np.ones(1)
    for w in ws:
        W = np.multiply.outer(W, w).reshape(-1)
    return X, W


@pytest.mark.parametrize("tip", [1.0, 0.5])
def test_gripper_coupled_le_equals_pinocchio_mimic_model_quadrature_and_monte_carlo(tmp_path, tip):
    """tip = 1: integer multipliers (the exact rule); 0.5: Gauss–Legendre.  The reduced H, C, G
    equal Pinocchio's mimic model at random q; LE equals a 120-node Gauss–Legendre integral of
    that model to 1e-10 and a Monte Carlo estimate within 4 standard errors."""
    f = tmp_path / "grip.urdf"
    text = gripper(tip)
    f.write_text(text)
    with pytest.warns(ModelNote, match=r"only a mimic gripper moves: kept as coupled coordinates"):
        robot = load_robot(str(f))
    cp = robot.coupling
    assert robot.n == 4 and cp is not None and cp.n == 1 and cp.names == ["finger_joint"]
    pm = pin.buildModelFromXML(text, True)
    assert pm.nv == 1
    dyn = L.build_dynamics(robot)
    rng = np.random.default_rng(7)
    for q in rng.uniform(-0.1, 0.8, (4, 1)):
        qf = cp.full_q(q)
        for ours, theirs in zip((cp.reduce_H(dyn.H(qf)), cp.reduce_C(dyn.C(qf)), cp.reduce_G(dyn.G(qf))),
                                _mimic_hcg(pm, q)):
            np.testing.assert_allclose(ours, theirs, atol=1e-14, rtol=0)
    li = L.LinearityIndex(robot)
    assert li.rules == (["exact"] if tip == 1.0 else ["Gauss-Legendre"])
    region = li.region
    np.testing.assert_allclose(region, [[-0.1, 0.8]])
    le = li.value()
    X, W = _gauss_grid(region, [120])
    ref, _ = _le_from_samples(_samples(pm, X), W, 1)
    assert le > 1e-6 and le == pytest.approx(ref, rel=1e-10, abs=0)
    assert sum(float(v.sum()) for v in li.contributions().values()) == pytest.approx(le, rel=1e-12)
    # Monte Carlo over the region (uniform), with its own error estimate
    qs = rng.uniform(region[0, 0], region[0, 1], (4000, 1))
    rows = _samples(pm, qs)
    mc, dev = _le_from_samples(rows, np.full(len(qs), 1 / len(qs)), 1)
    se = (dev ** 2).sum(axis=1).std() / np.sqrt(len(qs))
    assert abs(le - mc) <= 4 * se, (le, mc, se)
    # the form in π: another (unphysical) π through the full model's regressor, reduced by A
    pi2 = robot.pi * rng.uniform(0.5, 1.5, robot.pi.size)
    rows2 = np.array([np.concatenate([cp.reduce_H(dyn.H(cp.full_q(x), pi2)).reshape(-1),
                                      cp.reduce_C(dyn.C(cp.full_q(x), pi2)).reshape(-1),
                                      cp.reduce_G(dyn.G(cp.full_q(x), pi2))]) for x in X])
    assert li.value(pi2) == pytest.approx(_le_from_samples(rows2, W, 1)[0], rel=1e-10)


def test_chain_with_a_mimic_joint_coupled_le_equals_pinocchio_mimic_model(tmp_path):
    """Three independent joints (j1 with its follower j3, j2, j4): LE, each option, equals a
    Gauss–Legendre tensor integral (14 × 10 × 10 nodes) of Pinocchio's mimic model."""
    f = tmp_path / "chain.urdf"
    text = chain()
    f.write_text(text)
    robot = load_robot(str(f), mimic="couple")
    assert robot.coupling is not None and robot.coupling.names == ["j1", "j2", "j4"]
    pm = pin.buildModelFromXML(text, True)
    region = np.array([[-1.0, 0.5], [-0.5, 1.2], [0.0, 1.0]])
    X, W = _gauss_grid(region, [14, 10, 10])
    rows = _samples(pm, X)
    li = L.LinearityIndex(robot, region=region)
    assert li.Q.shape == (40, 40) and li.rules == ["exact"] * 3
    ref, _ = _le_from_samples(rows, W, 3)
    assert li.value() == pytest.approx(ref, rel=1e-10)
    # g_target zero: G against zero; c_target constant: C against its mean
    gz = L.LinearityIndex(robot, region=region, g_target="zero", c_target="constant")
    nh, nc = 9, 18
    mean = W @ rows
    dev = rows.copy()
    dev[:, :nh + nc] -= mean[:nh + nc]
    assert gz.value() == pytest.approx(float(W @ (dev ** 2).sum(axis=1)), rel=1e-10)


def test_axis_rules_integrate_the_products_they_claim_exactly():
    """The exact rule of a group with multipliers (1, −1, 2) integrates e^{i·k·q} for
    |k| ≤ 16 exactly; the prismatic rule polynomials of degree 4·3; Gauss–Legendre for 0.5
    reaches rounding."""
    lo, hi = -0.3, 0.9
    x, w, name = axis_rule([("revolute", 1.0), ("revolute", -1.0), ("revolute", 2.0)], lo, hi)
    assert name == "exact" and abs(w.sum() - 1) < 1e-14
    for k in range(17):
        exact = (np.sin(k * hi) - np.sin(k * lo)) / (k * (hi - lo)) if k else 1.0
        assert abs(w @ np.cos(k * x) - exact) < 1e-13
    x, w, name = axis_rule([("prismatic", 1.0)] * 3, lo, hi)
    assert name == "exact"
    assert w @ x ** 12 == pytest.approx((hi ** 13 - lo ** 13) / (13 * (hi - lo)), rel=1e-13)
    x, w, name = axis_rule([("revolute", 1.0), ("revolute", 0.5)], -2.0, 2.0)
    assert name == "Gauss-Legendre" and w @ np.cos(6 * x) == pytest.approx(np.sin(12) / 12, abs=1e-15)


def test_default_region_keeps_followers_within_their_limits(tmp_path):
    """The driver's range is narrowed where a follower would leave its own limits."""
    f = tmp_path / "grip.urdf"
    f.write_text(gripper().replace('lower="-0.8" upper="0.1"', 'lower="-0.5" upper="0.1"'))
    robot = load_robot(str(f), mimic="couple")
    np.testing.assert_allclose(CoupledCoordinates(robot).limits(), [[-0.1, 0.5]])
    np.testing.assert_allclose(L.LinearityIndex(robot).region, [[-0.1, 0.5]])


def test_cli_index_on_a_standalone_gripper_default_couple_and_lock(tmp_path, capsys):
    """`linearity index FILE` keeps the gripper coupled (a note), `--mimic couple` gives the
    same LE, `--region` is one interval per independent joint, and `--mimic lock` is one line
    naming --mimic couple."""
    f = tmp_path / "grip.urdf"
    f.write_text(gripper())
    le = L.LinearityIndex(load_robot(str(f), mimic="couple")).value()
    assert main(["index", str(f), "--json"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["LE"] == pytest.approx(le, rel=1e-12)
    assert "only a mimic gripper moves" in out.err
    assert main(["index", str(f), "--mimic", "couple", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["LE"] == pytest.approx(le, rel=1e-12) and data["joints"] == ["finger_joint"]
    assert main(["index", str(f), "--mimic", "couple", "--region", "0:0.5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["region"] == [[0.0, 0.5]]
    assert main(["index", str(f), "--mimic", "couple", "--region", "0:0.5,0:1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "1 joints" in err[0]
    assert main(["index", str(f), "--mimic", "lock"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("linearity: error: ") and "--mimic couple" in err[-1]
    assert not any("Traceback" in ln for ln in err)
    with pytest.warns(ModelNote, match="locked mimic gripper"), \
            pytest.raises(ModelError, match="no moving joints once its mimic gripper is locked"):
        load_robot(str(f), mimic="lock")


def test_mimic_group_in_an_arm_is_unchanged_by_the_default(tmp_path):
    """Regression: the default still locks a gripper on an arm and refuses a mimic joint inside
    the arm; only a URDF where nothing else moves stays coupled."""
    f = tmp_path / "chain.urdf"
    f.write_text(chain())
    with pytest.raises(ModelError, match=r"'j3'.*mimics 'j1'.*--lock j1.*--mimic couple"):
        load_robot(str(f))
    g = tmp_path / "arm.urdf"
    arm = chain().replace('<mimic joint="j1" multiplier="-1" offset="0.3"/>', "")
    arm = arm.replace("</robot>", _link("f1") + _link("f2") + _joint("fa", "l4", "f1", "0 0.02 0.1")
                      + _joint("fb", "l4", "f2", "0 -0.02 0.1", mimic=("fa", -1, 0)) + "</robot>")
    g.write_text(arm)
    with pytest.warns(ModelNote, match="locked mimic gripper joints"):
        r = load_robot(str(g))
    assert r.n == 4 and r.coupling is None and set(r.locked) == {"fa", "fb"}


def test_shipped_example_gripper_loads_coupled_and_its_le_equals_the_mimic_model():
    """models/mimic/two_finger_gripper.urdf (docs/models.md): one coordinate, LE equal to a
    Gauss–Legendre integral of Pinocchio's mimic model of the same file."""
    from _support import ROOT
    path = ROOT / "models" / "mimic" / "two_finger_gripper.urdf"
    with pytest.warns(ModelNote, match="only a mimic gripper moves"):
        robot = load_robot(str(path))
    assert robot.coupling is not None and robot.coupling.names == ["finger_joint"]
    li = L.LinearityIndex(robot)
    np.testing.assert_allclose(li.region, [[0.0, 0.8]])
    X, W = _gauss_grid(li.region, [80])
    ref, _ = _le_from_samples(_samples(pin.buildModelFromXML(path.read_text(), True), X), W, 1)
    assert li.value() == pytest.approx(ref, rel=1e-10)


def test_a_design_on_a_standalone_gripper_is_one_line(tmp_path, capsys):
    f = tmp_path / "grip.urdf"
    f.write_text(gripper())
    spec = tmp_path / "d.toml"
    spec.write_text(f'model = "{f}"\n[[links]]\nlink = 1\nfree = ["mass"]\nmass = [0.05, 0.2]\n')
    assert main(["optimize", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "a design does not support coupled mimic joints" in err[-1] and "Traceback" not in "".join(err)


def test_coupled_index_weights_have_the_reduced_shapes_and_ld_is_refused(tmp_path):
    f = tmp_path / "chain.urdf"
    f.write_text(chain())
    robot = load_robot(str(f), mimic="couple")
    region = [[-1.0, 0.5], [-0.5, 1.2], [0.0, 1.0]]
    li = L.LinearityIndex(robot, region=region)
    w = L.LinearityIndex(robot, region=region, weights={"G": [2.0, 0.0, 1.0]})
    c = li.contributions()
    assert w.value() == pytest.approx(li.value() + c["G"][0] - c["G"][1], rel=1e-10)
    with pytest.raises(L.UserError, match="weights G must have shape"):
        L.LinearityIndex(robot, region=region, weights={"G": [1.0] * 4})
    with pytest.raises(L.UserError, match="uses Pinocchio.s regressor, not the ld engine"):
        L.LinearityIndex(robot, region=region, engine="ld")
