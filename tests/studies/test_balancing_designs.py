"""The balancing studies' design files through the library pipeline (fast cases), and the
computed-torque controller with a sprung model."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from _support import DESIGNS

from linearity.design import load_design, optimize


def _axis_distance(robot, link: int, p: np.ndarray) -> float:
    """Distance (m) from a point of link ``link`` (its frame) to the nearest joint axis on that
    link: its own joint's (through the frame origin) or its child joint's."""
    from linearity.model.springs import joint_axis
    m = robot.model
    out = []
    if link >= 1:
        _, e = joint_axis(m, link)
        out.append(np.linalg.norm(p - (p @ e) * e))
    for child in range(1, m.njoints):
        if m.parents[child] == link:
            pl = m.jointPlacements[child]
            _, e = joint_axis(m, child)
            e = np.asarray(pl.rotation) @ e
            r = p - np.asarray(pl.translation)
            out.append(np.linalg.norm(r - (r @ e) * e))
    return min(out)


@pytest.mark.slow
def test_ur5_nonadjacent_springs_balance_statically(tmp_path):
    spec = load_design(DESIGNS / "ur5_springs_nonadjacent.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = optimize(spec, out=tmp_path, plots=False)
    rep = run.report
    assert rep["global_optimum"] and rep["convex"]
    assert rep["reduction_pct"] > 99.0                       # study: −99.26 %
    assert rep["contributions_after"]["totals"]["G"] < 1e-3 * rep["contributions_before"]["totals"]["G"]
    # three 0.2 kg springs, one unused (k ≈ 0: not built, solved again without its mass)
    assert rep["urdf"]["unused_springs_left_out"] == 1
    assert rep["added_mass"] == pytest.approx(0.4) and rep["added_mass"] <= 0.2 * 16.99
    for s in rep["springs"]:
        assert 0 <= s["stiffness"] <= 5000 * (1 + 1e-9)
        assert s["max_force"] <= 1000 * (1 + 1e-9)
        for p, link in ((s["point_from"], s["from"]), (s["point_to"], s["to"])):
            assert _axis_distance(run.result.problem.robot, link, np.asarray(p)) <= 0.15 + 1e-9
    assert abs(rep["urdf"]["difference"]) <= 1e-9 * rep["LE_after"]
    assert (tmp_path / "springs.toml").is_file()


def test_computed_torque_model_includes_springs():
    """With an exact model, computed torque holds a sprung robot still at rest: τ = G + G_spring."""
    from linearity._util.pin import pin
    from linearity.model.robot import load_robot
    from linearity.model.springs import Spring, spring_force
    from linearity.simulation.controllers import ComputedTorque
    robot = load_robot("planar_3r")
    robot.springs = [Spring(3, [0.1, 0, 0], [0.1, 0.05, 0], 300.0, from_link=0)]
    ct = ComputedTorque(robot, [10.0] * 3, [5.0] * 3)
    q = np.array([0.3, -0.5, 0.9])
    z = np.zeros(3)
    tau = ct.torque(0.0, q, z, q, z, z, None)
    expect = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q) + spring_force(robot, None, q)
    assert np.allclose(tau, expect, atol=1e-10)


@pytest.mark.slow
@pytest.mark.parametrize("file, kind", [("ur5_payload_fixed.toml", "fixed"),
                                        ("ur5_payload_adjustable.toml", "adjustable")])
def test_ur5_payload_designs_meet_their_targets(tmp_path, file, kind):
    """UR5 over 0–5 kg: the fixed design's expected LE ≥ 95 % below the original arm's, the
    adjustable one ≥ 97 % below at every level; limits hold at every level; files reload."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = optimize(load_design(DESIGNS / file), out=tmp_path, plots=False)
    pl = run.report["payload"]
    if kind == "fixed":
        assert pl["reduction_pct"] >= 95.0                    # study: −96.24 %
    else:
        assert min(lv["reduction_pct"] for lv in pl["levels"]) >= 97.0   # study: worst level −97.88 %
    for lev in range(len(pl["levels"])):
        for s in run.result.springs(lev):
            assert 0 <= s["stiffness"] <= 5000 * (1 + 1e-9) and s["max_force"] <= 1000 * (1 + 1e-6)
    assert run.report["added_mass"] <= 0.2 * 16.99
    for lv in pl["levels"]:
        assert (tmp_path / lv["springs"]).is_file()
        assert lv["LE_reloaded"] == pytest.approx(lv["LE_after"], rel=1e-9, abs=1e-9)


def test_study_pd_pi_agrees_with_mujoco_with_payload_and_springs():
    """The payload study's MuJoCo PD run (exported MJCF, springs as tendons, PD as position
    actuators) gives the toolkit's PI, with a payload and a spring."""
    pytest.importorskip("mujoco")
    import importlib.util
    import sys

    from _support import STUDIES

    from linearity.model.payload import with_payload
    from linearity.model.robot import load_robot
    from linearity.model.springs import Spring
    sys.path.insert(0, str(STUDIES))
    spec = importlib.util.spec_from_file_location("_payload", STUDIES / "_payload.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    r = load_robot("planar_3r")
    r.springs = [Spring(2, [0.0, 0.0, 0.1], [0.1, 0.0, 0.0], 300.0, from_link=0)]
    r = with_payload(r, 1.5, 3, (0.3, 0.0, 0.0))
    gains = {"kp": [60.0, 40.0, 20.0], "kv": [6.0, 4.0, 2.0]}
    step = np.radians([20.0, -30.0, 40.0])
    tk, mj = mod.toolkit_pd_pi(r, gains, step, 1.0), mod.mujoco_pd_pi(r, gains, step, 1.0)
    assert mj == pytest.approx(tk, rel=1e-6)


def _payload_module():
    import importlib.util
    import sys

    from _support import ROOT
    sys.path.insert(0, str(ROOT / "studies"))
    spec = importlib.util.spec_from_file_location("_payload", ROOT / "studies" / "_payload.py")
    pay = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(pay)
    return pay


FORMER_SH = """
model = "ur5"
name = "former_sh"
[region]
lower = ["-pi", "-pi", -2.5, "-pi", "-pi", "-pi"]
upper = ["pi", 0.0, 2.5, "pi", "pi", "pi"]
[[springs]]
name = "sh"
from = 1
to = 2
stiffness = [0, 5000]
at_from = [-0.103170401, 0.031790384, 0.062613535]
at_to = [0.073517015, -0.055414327, 0.088900437]
max_force = 1000
min_length = 0.05
max_offset = 0.05
clearance = 0.005
radius = 0.01
"""


def test_former_ur5_adjustable_sh_point_is_refused_by_the_corrected_geometry(tmp_path, capsys):
    """The fixed ``sh`` point of the former UR5 adjustable buildable files (before their
    re-design) is 50.7 mm from the shoulder's mesh surface, beyond max_offset = 50 mm (it was on
    the hull): refused before solving, exit 2, the last stderr line says so."""
    from linearity.cli.main import main
    f = tmp_path / "former_sh.toml"
    f.write_text(FORMER_SH)
    assert main(["optimize", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    last = err.strip().splitlines()[-1]
    assert "Traceback" not in err and last.startswith("linearity: error: springs[0] ('sh')")
    assert "shoulder_link" in last and "max_offset = 0.05 m" in last
    assert float(last.split(" lies ")[1].split(" m ")[0]) == pytest.approx(0.0507, abs=1e-4)
    assert not (tmp_path / "o" / "report.json").exists()


@pytest.mark.slow
@pytest.mark.parametrize("file, fixed_pct, worst_pct", [
    ("ur5_payload_buildable_fixed.toml", 95.0, 86.0),           # study: −96.44 %, worst level −86.60 %
    ("ur5_payload_buildable_adjustable.toml", 98.0, 97.0),      # −98.45 %, worst −97.50 % (el at 1 kN)
    ("ur5_payload_buildable_adjustable_force.toml", 98.0, 98.0)])   # −98.67 %, worst −98.25 %
def test_ur5_buildable_payload_designs_hold_and_meet_their_numbers(tmp_path, file, fixed_pct, worst_pct):
    """The re-designed UR5 buildable payload files (issue 28): every geometry limit holds by the
    dense final check (own links beyond the brackets, the other springs, mesh-surface brackets),
    with a positive smallest margin, and the LE reductions are those of
    studies/designs/README.md; the forces and rates stay within their limits at every level."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = optimize(load_design(DESIGNS / file), out=tmp_path, plots=False)
    rep = run.report
    lim, pl = rep["limits_check"], rep["payload"]
    assert lim["geometry_checked"] and lim["all_hold"] and not lim["violations"], lim["verdict"]
    assert lim["smallest_margin"]["margin"] > 0.004               # study: +4.5 mm
    assert pl["reduction_pct"] >= fixed_pct
    assert min(lv["reduction_pct"] for lv in pl["levels"]) >= worst_pct
    force = 1200 if "force" in file else 1000
    for lev in range(len(pl["levels"])):
        for s in run.result.springs(lev):
            assert 0 <= s["stiffness"] <= 5000 * (1 + 1e-9) and s["max_force"] <= force * (1 + 1e-6)
    assert rep["added_mass"] <= 3.40


@pytest.mark.slow
@pytest.mark.parametrize("file, pct, worst_pct", [
    ("panda_payload_buildable_fixed.toml", 63.5, 60.5),        # README: −64.01 %, worst level −60.85 %
    ("panda_payload_buildable_adjustable.toml", 64.0, 61.5)])  # mean −64.28 %, worst −61.86 %
def test_panda_buildable_payload_designs_hold_and_meet_their_numbers(tmp_path, file, pct, worst_pct):
    """The re-designed Panda buildable payload files (issue 28): fixed points (convex, certified),
    every geometry limit holds by the dense final check with a positive smallest margin (README:
    +9.4 mm, sh to its own link 1), the region keeps the elbow at q4 >= -2.4 rad, and the LE
    reductions are those of studies/designs/README.md; rates and forces within their limits."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = optimize(load_design(DESIGNS / file), out=tmp_path, plots=False)
    rep = run.report
    lim, pl = rep["limits_check"], rep["payload"]
    assert rep["global_optimum"]
    assert lim["geometry_checked"] and lim["all_hold"] and not lim["violations"], lim["verdict"]
    assert lim["smallest_margin"]["margin"] > 0.008
    assert rep["region"][3][0] == pytest.approx(-2.4)
    assert pl["LE_expected_before"] == pytest.approx(2158.28, rel=1e-4)
    assert pl["reduction_pct"] >= pct
    assert min(lv["reduction_pct"] for lv in pl["levels"]) >= worst_pct
    for lev in range(len(pl["levels"])):
        for s in run.result.springs(lev):
            assert 0 <= s["stiffness"] <= 5000 * (1 + 1e-9) and s["max_force"] <= 1000 * (1 + 1e-6)
    assert rep["added_mass"] <= 3.36 * (1 + 1e-9)


def test_study_geometry_verdict_is_the_designs_own():
    """The study's geometry line repeats the design's ``limits_check``: the spec sheets' link
    distances can all clear while the own links, the other springs or the brackets do not."""
    pay = _payload_module()
    sheets = [{"name": "sh", "limits": {"clearance": 0.005},
               "distances": [{"name": "wrist_3_link", "distance": 0.03}]}]
    refused = {"geometry_checked": True, "all_hold": False,
               "verdict": "NOT buildable: 1 limit(s) violated; worst: spring sh clearance from its own link 1",
               "smallest_margin": {"margin": -0.012, "spring": "sh", "against": "link 1 (own)", "level": 1}}
    lines = pay.geometry_verdict("x", {"spec_sheets": sheets, "limits_check": refused})
    assert lines[0] == "geometry of 'x': smallest margin -12.0 mm (sh to link 1 (own)) — NOT buildable"
    assert lines[1] == "  why: " + refused["verdict"]
    held = dict(refused, all_hold=True, smallest_margin=dict(refused["smallest_margin"], margin=0.0004))
    assert pay.geometry_verdict("x", {"spec_sheets": sheets, "limits_check": held}) == [
        "geometry of 'x': smallest margin +0.4 mm (sh to link 1 (own)) — every limit holds (numerical check, "
        "docs/springs.md)"]
    unchecked = {"geometry_checked": False, "all_hold": True, "verdict": "geometry not checked"}
    assert pay.geometry_verdict("x", {"spec_sheets": sheets, "limits_check": unchecked}) == []
