"""A swivel pulley in a design: the key is parsed and reaches the realised spring (and its
springs file), the design puts a free hook on the best mount line, the checks use the
deflection θ, and a swivel key without a pulley mount is a one-line error naming the spring."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from linearity._util.errors import UserError
from linearity.design.pipeline import optimize
from linearity.design.spec import loads_design
from linearity.model.pulley import WRAP_MARGIN, deflection_angles

DESIGN = Path(__file__).resolve().parents[2] / "studies" / "designs" / "planar_3r_catalogue.toml"
BOX = "box_hook = [[-0.45, -0.45, 0.0], [0.1, 0.05, 0.0]]"


def _text(edit):
    return edit(DESIGN.read_text())


@pytest.fixture(scope="module")
def swivel_run():
    text = _text(lambda t: t.replace(BOX, "swivel = true"))
    return optimize(loads_design(text, source=str(DESIGN), base=DESIGN.parent), out=None, plots=False)


def test_free_swivel_hook_on_the_best_mount_line_and_the_springs_file(swivel_run, tmp_path):
    import pinocchio as pin

    from linearity.design.parts import realise_springs
    from linearity.model.springs import load_springs
    res = swivel_run.result
    s = realise_springs(res)[1]
    assert s.swivel and s.pulley_axis is None and s.mount == "pulley"
    u = (s.pulley - s.hook) / np.linalg.norm(s.pulley - s.hook)
    assert abs(u[2]) == pytest.approx(1.0, abs=1e-6)        # planar arm: the mount line normal to the plane
    # θ over 20,000 independent configurations (Pinocchio's kinematics): π/2 everywhere
    lo, hi = np.asarray(res.problem.index.region, float).T
    Q = np.random.default_rng(7).uniform(lo, hi, size=(20000, 3))
    model = res.problem.robot.model
    data = model.createData()
    A = []
    for q in Q:
        pin.forwardKinematics(model, data, q)
        A.append(data.oMi[1].actInv(data.oMi[2].act(np.asarray(s.point, float))) - s.pulley)
    th = deflection_angles(s.hook - s.pulley, np.array(A))
    assert th.min() >= WRAP_MARGIN and th.max() <= math.pi - WRAP_MARGIN
    assert np.abs(th - math.pi / 2).max() < 1e-3
    elbow = next(p for p in swivel_run.report["parts"] if p["spring"] == "elbow")
    assert elbow["hook"]["breaks"] is None and elbow["hook"]["cable_off_pulley"] == 0
    assert elbow["hook"]["margins"]["wrap"] > 1.3
    from linearity.model.springs import write_springs
    again = load_springs(write_springs(tmp_path / "springs.toml", realise_springs(res)))
    assert again[1] == s and again[1].swivel and not again[0].swivel


def test_swivel_without_a_pulley_mount_is_one_line():
    text = _text(lambda t: t.replace('count = [1, 4]\nhook = [0.0, 0.0, 0.9]',
                                     'count = [1, 4]\nhook = [0.0, 0.0, 0.9]\nmount = "direct"\nswivel = true'))
    with pytest.raises(UserError, match=r"springs\[0\]\.swivel: spring 'shoulder'.*needs mount = \"pulley\"") as e:
        loads_design(text, source=str(DESIGN), base=DESIGN.parent)
    assert "\n" not in str(e.value)
    text = _text(lambda t: t.replace(BOX, 'swivel = "yes"'))
    with pytest.raises(UserError, match=r"'elbow'.*true or false"):
        loads_design(text, source=str(DESIGN), base=DESIGN.parent)


def test_swivel_hook_along_the_anchor_sweep_is_flagged_with_the_mount_line_that_works():
    """A fixed hook putting the mount line along the anchor's directions (θ near 0 at the region's
    centre): the final check flags the swivel's deflection and says where the hook should go."""
    text = _text(lambda t: t.replace(BOX, "hook = [-0.1, 0.05, 0.0]\nswivel = true"))
    run = optimize(loads_design(text, source=str(DESIGN), base=DESIGN.parent), out=None, plots=False)
    v = run.report["limits_check"]
    assert not v["all_hold"]
    wrap = [x for x in v["violations"] if x["limit"] == "wrap"]
    assert len(wrap) == 1 and wrap[0]["spring"] == "elbow" and wrap[0]["value"] < WRAP_MARGIN
    assert "swivel pulley's cable deflection" in wrap[0]["what"]
    assert "along the best swivel direction" in wrap[0]["hint"]
    elbow = next(p for p in run.report["parts"] if p["spring"] == "elbow")
    assert elbow["hook"]["swivel"] and elbow["hook"]["margins"]["wrap"] < 0
    assert "swivel pulley's cable deflection runs" in elbow["hook"]["breaks"]


def test_swivel_hook_in_its_box_holds_the_cable():
    """box_hook kept (in the arm's plane): the grid and the best mount line clipped into the box;
    the hook stays in the box and the deflection keeps its margin."""
    text = _text(lambda t: t.replace(BOX, BOX + "\nswivel = true"))
    run = optimize(loads_design(text, source=str(DESIGN), base=DESIGN.parent), out=None, plots=False)
    from linearity.design.parts import realise_springs
    s = realise_springs(run.result)[1]
    assert s.swivel
    lo, hi = np.array([-0.45, -0.45, 0.0]), np.array([0.1, 0.05, 0.0])
    assert np.all(s.hook >= lo - 1e-12) and np.all(s.hook <= hi + 1e-12)
    elbow = next(p for p in run.report["parts"] if p["spring"] == "elbow")
    assert elbow["hook"]["margins"]["wrap"] >= 0 and elbow["hook"]["cable_off_pulley"] == 0
    assert not [x for x in run.report["limits_check"]["violations"] if x["limit"] == "wrap"]
