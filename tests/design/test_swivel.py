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
