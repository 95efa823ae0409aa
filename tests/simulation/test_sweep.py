"""Sweeps on local processes and on a Dask cluster equal the serial sweep; caps; designs of
another robot are refused."""
from __future__ import annotations

import functools
import warnings

import numpy as np
import pytest

from linearity._util.errors import UserError
from linearity.cli.main import main
from linearity.model.robot import load_robot
from linearity.simulation import sweep as S
from linearity.simulation.controllers import make_controller

PD = functools.partial(make_controller, "pd", kp=[10.0] * 3, kv=[1.0] * 3)
STEPS = np.radians([30, 45, 60])


@pytest.fixture(scope="module")
def serial(odtu):
    return S.sweep_parameter(odtu, "M3", [0.0, 0.5, 1.0, 2.0, 4.0], PD, STEPS, t_final=0.5)


def test_jobs_equal_serial(odtu, serial):
    par = S.sweep_parameter(odtu, "M3", [0.0, 0.5, 1.0, 2.0, 4.0], PD, STEPS, t_final=0.5, jobs=2)
    assert par.rows == serial.rows and par.correlation == serial.correlation
    assert serial.rows[0]["error"] and all(r["PI"] > 0 for r in serial.rows[1:])


def test_dask_equals_serial(odtu, serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as c:
        par = S.sweep_parameter(odtu, "M3", [0.0, 0.5, 1.0, 2.0, 4.0], PD, STEPS, t_final=0.5,
                                scheduler=c.scheduler_address)
    assert par.rows == serial.rows


def test_designs_in_parallel_equal_serial(odtu):
    designs = [("heavy", odtu.with_pi(odtu.pi * 1.5)), ("light", odtu.with_pi(odtu.pi * 0.8))]
    a = S.sweep_designs(designs, PD, STEPS, t_final=0.5)
    b = S.sweep_designs(designs, PD, STEPS, t_final=0.5, jobs=2)
    assert a.rows == b.rows and a.rows[0]["LE"] != a.rows[1]["LE"]


def test_designs_share_one_quadratic_form(odtu, ur5):
    from linearity.index.le import LinearityIndex
    robots = [odtu.with_pi(odtu.pi * 1.5), ur5, odtu.with_pi(odtu.pi * 0.8), odtu]
    forms, which = S._shared_indexes(robots)
    assert len(forms) == 2 and which == [0, 1, 0, 0]   # one form per robot, not one per design
    for r, k in zip(robots, which):
        assert forms[k](r) == S.IndexLE(LinearityIndex(r))(r)


def test_index_le_equals_the_index(odtu):
    from linearity.index.le import LinearityIndex
    idx = LinearityIndex(odtu)
    for pi in (odtu.pi, odtu.pi * 1.3):
        assert S.IndexLE(idx)(odtu.with_pi(pi)) == pytest.approx(idx.value(pi), rel=1e-14)


def test_a_lambda_factory_with_jobs_is_a_clear_error(odtu):
    with pytest.raises(UserError, match="picklable"):
        S.sweep_parameter(odtu, "M3", [1.0, 2.0], lambda r: PD(r), STEPS, t_final=0.2, jobs=2)


def test_cap_refuses_with_an_estimate_unless_forced(odtu, monkeypatch):
    monkeypatch.setattr(S, "MAX_POINTS", 2)
    with pytest.raises(UserError, match=r"3 sweep points is past the cap of 2: one took .* "
                                        r"so all would take about .*--force"):
        S.sweep_parameter(odtu, "M3", [1.0, 2.0, 3.0], PD, STEPS, t_final=0.2)
    assert len(S.sweep_parameter(odtu, "M3", [1.0, 2.0, 3.0], PD, STEPS, t_final=0.2, force=True).rows) == 3


def test_values_range_limits():
    assert S.parse_values("0:10:1e-4").size == 100001          # allowed; the sweep cap decides
    with pytest.raises(UserError, match="at most"):
        S.parse_values("0:10:1e-7")
    with pytest.raises(UserError, match="at most"):
        S.parse_values("0:1e300:1e-300")


def test_cli_values_past_the_cap_is_one_line_with_estimate(capsys):
    rc = main(["sweep", "odtu_aselsan", "--param", "M3", "--values", "0.1:10:1e-3", "--kp", "10,10,10",
               "--kv", "1,1,1", "--duration", "0.1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and err[-1].startswith("linearity: error: 9901 sweep points is past the cap")
    assert "would take about" in err[-1]


def test_cli_designs_of_another_robot_with_as_many_joints_are_refused(tmp_path, capsys):
    from linearity.model.names import resolve
    planar = str(resolve("planar_3r")[1])
    rc = main(["sweep", "odtu_aselsan", "--designs", planar, "--kp", "10,10,10", "--kv", "1,1,1",
               "--duration", "0.1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and err[-1].startswith("linearity: error: design ") and "not a design of" in err[-1]


def test_kinematic_difference(odtu, tmp_path):
    assert S.kinematic_difference(odtu, odtu) is None
    assert S.kinematic_difference(odtu.with_pi(odtu.pi * 2), odtu) is None
    planar = load_robot("planar_3r")
    assert planar.n == odtu.n and S.kinematic_difference(planar, odtu)
    # same joint names and types, one joint moved by 1 cm: another robot
    text = odtu.urdf_text
    assert text
    import re
    m = re.search(r'<joint name="joint2" type="revolute">[\s\S]*?<origin xyz="([^"]+)"', text)
    assert m
    xyz = [float(v) for v in m.group(1).split()]
    xyz[0] += 0.01
    moved = text[:m.start(1)] + " ".join(repr(v) for v in xyz) + text[m.end(1):]
    f = tmp_path / "moved.urdf"
    f.write_text(moved)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(UserError, match="placed differently"):
            S.load_design_robot(f, odtu)
        same = tmp_path / "same.urdf"
        same.write_text(text)
        assert S.load_design_robot(same, odtu).n == 3
