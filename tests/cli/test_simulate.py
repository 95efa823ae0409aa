"""Gains, references and IK, sweep, CSV/JSON/plots and the CLI of the simulator."""
from __future__ import annotations

import csv
import json
import warnings

import numpy as np
import pytest

from linearity import cli
from linearity._util.errors import UserError
from linearity.model.robot import load_robot
from linearity.simulation import (
    PD,
    GainError,
    JointTrajectory,
    QuinticJoint,
    cartesian_point_to_point,
    check_gains,
    ik_position,
    simulate,
    tool_frame,
    tool_position,
)
from linearity.simulation import sweep as S
from linearity.simulation.output import csv_columns, write_csv
from linearity.present.simulation_plots import plot_pi_le, plot_response

TOOL = (0.3, 0.0, 0.0)   # an assumed tool point on link 3 of ODTÜ-ASELSAN (m, frame B_3)


# ------------------------------------------------------------------ gains
@pytest.mark.parametrize("bad, words", [("10,10", "needs 3 comma-separated gains (one per joint), got 2"),
                                        ("10,-1,1", "must be >= 0, got -1 for joint 2"),
                                        ("10,abc,1", "'abc' is not a number"), ("10,,1", "empty"),
                                        ("10,nan,1", "not")])
def test_bad_gains_name_the_option(bad, words):
    with pytest.raises(GainError) as ei:
        check_gains(bad, 3, "--kv")
    assert "--kv" in str(ei.value) and words in str(ei.value)


def test_gains_in_api_broadcast_and_validate():
    assert check_gains(2.0, 3, "kp").tolist() == [2, 2, 2]
    with pytest.raises(GainError):
        PD([1, 2], [1, 2, 3], 3)
    with pytest.raises(GainError):
        check_gains([1, float("inf"), 1], 3, "kp")


@pytest.mark.parametrize("opt, val", [("--kp", "10,10"), ("--kv", "1,-1,1"), ("--kp", "x,1,1")])
def test_cli_bad_gains_exit_2_with_one_line(capsys, opt, val):
    argv = ["simulate", "odtu_aselsan", "--step", "30,45,60", "--kp", "10,10,10", "--kv", "1,1,1",
            "--duration", "0.1"]
    argv[argv.index(opt) + 1] = val
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rc = cli.main(argv)
    err = capsys.readouterr().err
    assert rc == 2
    line = [ln for ln in err.splitlines() if "error" in ln]
    assert len(line) == 1 and opt in line[0] and "Traceback" not in err


def test_cli_pid_requires_ki(capsys):
    rc = cli.main(["simulate", "double_pendulum", "--kp", "1,1", "--kv", "1,1", "--controller", "pid"])
    assert rc == 2 and "--ki" in capsys.readouterr().err


# ------------------------------------------------------------------ references and IK
def test_quintic_reference_is_rest_to_rest():
    ref = QuinticJoint([0, 1], [1, -1], 2.0)
    q, v, a = ref(0.0)
    assert np.allclose(q, [0, 1]) and np.allclose(v, 0) and np.allclose(a, 0)
    q, v, a = ref(2.0)
    assert np.allclose(q, [1, -1]) and np.allclose(v, 0) and np.allclose(a, 0)
    h = 1e-6
    qm, qp = ref(0.7 - h)[0], ref(0.7 + h)[0]
    assert np.allclose((qp - qm) / (2 * h), ref(0.7)[1], atol=1e-7)


def test_ik_position_recovers_points_within_limits(odtu):
    rng = np.random.default_rng(3)
    fid = tool_frame(odtu)
    for _ in range(5):
        q = rng.uniform(odtu.lower, odtu.upper)
        p = tool_position(odtu, q, fid, TOOL)
        qs = ik_position(odtu, p, q0=np.clip(q + rng.normal(0, 0.2, 3), odtu.lower, odtu.upper),
                         offset=TOOL)
        assert np.linalg.norm(tool_position(odtu, qs, fid, TOOL) - p) < 1e-8
        assert np.all(qs >= odtu.lower) and np.all(qs <= odtu.upper)


def test_ik_unreachable_point_is_a_clear_error(odtu):
    with pytest.raises(UserError, match="not reached"):
        ik_position(odtu, [2.0, 0, 0], offset=TOOL)


def test_cartesian_path_is_a_straight_line_and_can_be_tracked(odtu):
    fid = tool_frame(odtu)
    qa, qb = np.array([0.3, -0.6, -1.2]), np.array([1.0, -0.2, -0.6])
    pa, pb = tool_position(odtu, qa, fid, TOOL), tool_position(odtu, qb, fid, TOOL)
    traj = cartesian_point_to_point(odtu, pa, pb, 2.0, q_start=qa, offset=TOOL)
    d = (pb - pa) / np.linalg.norm(pb - pa)
    for t in np.linspace(0, 2.0, 37):
        p = tool_position(odtu, traj(t)[0], fid, TOOL)
        off = (p - pa) - np.dot(p - pa, d) * d
        assert np.linalg.norm(off) < 2e-5          # spline between IK samples
    assert np.linalg.norm(tool_position(odtu, traj(2.0)[0], fid, TOOL) - pb) < 1e-8
    from linearity.simulation import ComputedTorque
    res = simulate(odtu, ComputedTorque(odtu, [100] * 3, [20] * 3), traj, t_final=2.5,
                   q0=traj(0.0)[0], rtol=1e-9, atol=1e-11)
    assert np.max(np.abs(res.e)) < 1e-5


def test_joint_trajectory_from_waypoints():
    tr = JointTrajectory([0, 1, 2], np.array([[0, 0], [1, 2], [0, 1]]))
    assert np.allclose(tr(1.0)[0], [1, 2]) and np.allclose(tr(0.0)[1], 0) and np.allclose(tr(5)[0], [0, 1])
    with pytest.raises(UserError):
        JointTrajectory([0, 0], np.zeros((2, 2)))


# ------------------------------------------------------------------ sweep
def test_parse_values():
    v = S.parse_values("0:10:0.5")
    assert v.size == 21 and v[0] == 0 and v[-1] == pytest.approx(10)
    assert S.parse_values("1, 2,5").tolist() == [1, 2, 5]
    for bad in ("0:10", "0:10:-1", "a:b:c"):
        with pytest.raises(UserError):
            S.parse_values(bad)


def test_vary_mass_rules_keep_link_consistent(odtu):
    from linearity.model.params import LinkInertia, consistency_problems
    base = LinkInertia.from_report(odtu.pi[20:30])
    r = S.vary(odtu, "M3", 6.592, "scale")
    li = LinkInertia.from_report(r.pi[20:30])
    assert li.mass == pytest.approx(6.592)
    assert np.allclose(li.com, base.com) and np.allclose(li.inertia_com, 2 * base.inertia_com)
    assert np.allclose(r.pi[:20], odtu.pi[:20])
    assert not consistency_problems(r.pi[20:30])
    r = S.vary(odtu, "m3", 10.0, "com-inertia")
    li = LinkInertia.from_report(r.pi[20:30])
    assert np.allclose(li.inertia_com, base.inertia_com) and np.allclose(li.com, base.com)
    r0 = S.vary(odtu, "M3", 0.0, "com-inertia")         # simulable: the CoM inertia remains
    assert np.isfinite(simulate(r0, PD([10] * 3, [1] * 3), [0.1, 0.1, 0.1], t_final=0.5).PI)
    with pytest.raises(UserError, match="removes link 3"):
        S.vary(odtu, "M3", 0.0, "scale")
    r = S.vary(odtu, "Z3", 0.05)
    assert LinkInertia.from_report(r.pi[20:30]).com[2] == pytest.approx(0.05)
    for bad in ("M4", "Q3", "M"):
        with pytest.raises(UserError):
            S.vary(odtu, bad, 1.0)


def test_sweep_with_stand_in_le(odtu):
    le_fn = lambda r: float(r.pi[29]) ** 2          # stand-in: grows with m3
    calls = []
    res = S.sweep_parameter(odtu, "M3", [0.0, 1.0, 2.0, 3.0], lambda r: PD([10] * 3, [1] * 3, 3),
                            np.radians([30, 45, 60]), le_fn=le_fn, t_final=1.0,
                            progress=lambda i, n, lab: calls.append((i, n)))
    assert len(res.rows) == 4 and calls[-1] == (4, 4)
    assert res.rows[0]["PI"] is None and "removes link 3" in res.rows[0]["error"]
    assert all(r["PI"] > 0 for r in res.rows[1:])
    assert res.rows[2]["LE"] == pytest.approx(4.0)
    # each PI is the one simulate() gives for that variant
    direct = simulate(S.vary(odtu, "M3", 2.0), PD([10] * 3, [1] * 3), np.radians([30, 45, 60]), t_final=1.0)
    assert res.rows[2]["PI"] == pytest.approx(direct.PI, rel=1e-12)
    c = S.spearman(res.le, res.pi)
    assert c == res.correlation and c["n"] == 3
    assert json.dumps(res.to_dict())


def test_spearman_sign():
    assert S.spearman([1, 2, 3, 4], [1, 4, 9, 16])["rho"] == pytest.approx(1.0)
    assert S.spearman([1, 2, 3, 4], [4, 3, 2, 1])["rho"] == pytest.approx(-1.0)
    assert S.spearman([1, 2], [1, 2])["rho"] is None


def test_sweep_designs(odtu):
    designs = [("orig", odtu), ("heavy", S.vary(odtu, "M3", 6.0))]
    res = S.sweep_designs(designs, lambda r: PD([10] * 3, [1] * 3, 3), np.radians([30, 45, 60]),
                          le_fn=lambda r: float(r.pi[29]), t_final=0.5)
    assert [r["label"] for r in res.rows] == ["orig", "heavy"]
    assert res.rows[1]["LE"] == pytest.approx(6.0)


# ------------------------------------------------------------------ output
def test_csv_is_complete(odtu, tmp_path):
    res = simulate(odtu, PD([10] * 3, [1] * 3), np.radians([30, 45, 60]), t_final=5.0, dt=0.1)
    path = write_csv(res, tmp_path / "sub" / "out.csv")
    rows = list(csv.reader(open(path)))
    assert rows[0] == csv_columns(res) and len(rows[0]) == 1 + 7 * 3
    assert len(rows) == 1 + 51
    data = np.array(rows[1:], dtype=float)
    assert np.allclose(data[:, 0], np.arange(51) * 0.1)
    assert np.allclose(data[:, 1:4], res.q, rtol=1e-9, atol=1e-12)
    assert np.allclose(data[:, 7:10], res.a, rtol=1e-9, atol=1e-9)
    assert np.allclose(data[:, 19:22], res.tau, rtol=1e-9, atol=1e-12)
    # torques are the PD law of the logged errors
    assert np.allclose(data[:, 19:22], 10 * data[:, 13:16] + 1 * data[:, 16:19], atol=1e-8)
    assert not list(tmp_path.joinpath("sub").glob(".*tmp"))


def test_plots_written(odtu, tmp_path):
    res = simulate(odtu, PD([10] * 3, [1] * 3), np.radians([30, 45, 60]), t_final=1.0)
    assert plot_response(res, tmp_path / "r.png").stat().st_size > 1000
    assert plot_pi_le([1, 2, 3], [3, 2, 1], tmp_path / "p.png").stat().st_size > 1000


def test_cli_simulate_json_csv(tmp_path, capsys):
    out = tmp_path / "o.csv"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rc = cli.main(["simulate", "odtu_aselsan", "--step", "30,45,60", "--kp", "10,10,10",
                       "--kv", "1,1,1", "--duration", "5", "--json", "--csv", str(out)])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert isinstance(d["PI"], float) and len(d["final_error"]) == 3
    assert {v["joint"] for v in d["limit_violations"]} >= {2, 3}
    assert out.is_file()
    res = simulate(load_robot("odtu_aselsan"), PD([10] * 3, [1] * 3), np.radians([30, 45, 60]))
    assert d["PI"] == pytest.approx(res.PI, rel=1e-12)


def test_cli_stop_at_limits(capsys):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rc = cli.main(["simulate", "odtu_aselsan", "--step", "30,45,60", "--kp", "10,10,10",
                       "--kv", "1,1,1", "--stop-at-limits"])
    cap = capsys.readouterr()
    assert rc == 1 and "joint 3 'joint3'" in cap.err and "t = " in cap.err


def test_cli_sweep_with_stand_in_le(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(S, "default_le_fn", lambda robot: (lambda r: float(r.pi[29])))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rc = cli.main(["sweep", "odtu_aselsan", "--param", "M3", "--values", "1:3:1", "--step",
                       "30,45,60", "--kp", "10,10,10", "--kv", "1,1,1", "--duration", "1", "--json",
                       "--plot", str(tmp_path / "f.png")])
    cap = capsys.readouterr()
    assert rc == 0 and cap.err.count("[") == 0            # no progress bar with --json
    d = json.loads(cap.out)
    assert [r["value"] for r in d["rows"]] == [1, 2, 3] and d["spearman"]["n"] == 3
    assert (tmp_path / "f.png").is_file()
    rc = cli.main(["sweep", "odtu_aselsan", "--param", "M3", "--values", "1,2", "--kp", "10,10,10",
                   "--kv", "1,1,1", "--duration", "0.2"])
    cap = capsys.readouterr()
    assert rc == 0 and "2/2" not in cap.err and "Spearman" in cap.out   # no bar: stderr is no TTY


def test_cli_cartesian_and_quintic_references(capsys):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rc = cli.main(["simulate", "odtu_aselsan", "--cartesian", "0.4,0.25,0.1", "--move-time", "2",
                       "--tool-offset", "0.3,0,0", "--kp", "100,100,100", "--kv", "20,20,20",
                       "--controller", "computed-torque", "--duration", "2.5", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["PI"] < 1e-8 and d["reference"]["reference"] == "trajectory"
    robot = load_robot("odtu_aselsan")
    fid = tool_frame(robot)
    assert np.allclose(tool_position(robot, np.array(d["final_q"]), fid, TOOL), [0.4, 0.25, 0.1], atol=1e-6)
    rc = cli.main(["simulate", "odtu_aselsan", "--step", "10,10,10", "--move-time", "1", "--kp",
                   "10,10,10", "--kv", "1,1,1", "--duration", "1.5", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["reference"]["reference"] == "quintic"
    rc = cli.main(["simulate", "odtu_aselsan", "--cartesian", "5,0,0", "--move-time", "1",
                   "--kp", "1,1,1", "--kv", "1,1,1"])
    assert rc == 2 and "not reached" in capsys.readouterr().err


def test_load_design_from_json_and_urdf(odtu, tmp_path):
    heavy = S.vary(odtu, "M3", 5.0)
    (tmp_path / "a.json").write_text(json.dumps({"pi": heavy.pi.tolist()}))
    (tmp_path / "b.json").write_text(json.dumps(heavy.pi.tolist()))
    (tmp_path / "c.json").write_text(json.dumps({"parameters": [{"name": nm, "before": 0, "after": v}
                                                                 for nm, v in zip(odtu.param_names, heavy.pi)]}))
    for f in ("a.json", "b.json", "c.json"):
        d = S.load_design_robot(tmp_path / f, odtu)
        assert np.allclose(d.pi, heavy.pi)
    (tmp_path / "d.urdf").write_text(odtu.urdf_text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        d = S.load_design_robot(tmp_path / "d.urdf", odtu)
    assert np.allclose(d.pi, odtu.pi)
    (tmp_path / "e.json").write_text("{\"x\": 1}")
    with pytest.raises(UserError):
        S.load_design_robot(tmp_path / "e.json", odtu)
    with pytest.raises(UserError):
        S.load_design_robot(tmp_path / "missing.urdf", odtu)
    res = S.sweep_designs([("vec", heavy.pi)], lambda r: PD([10] * 3, [1] * 3, 3), [0.1, 0.1, 0.1],
                          le_fn=lambda r: float(r.pi[29]), base=odtu, t_final=0.2)
    assert res.rows[0]["LE"] == pytest.approx(5.0)


@pytest.mark.parametrize("extra, words", [(["--model-error", "0.2"], "--model-error"),
                                          (["--method", "Euler"], "LSODA"),
                                          (["--duration", "-1"], "--duration"),
                                          (["--step", "1,2,3"], "--step")])
def test_cli_bad_options(capsys, extra, words):
    rc = cli.main(["simulate", "double_pendulum", "--kp", "1,1", "--kv", "1,1", *extra])
    err = capsys.readouterr().err
    assert rc == 2 and words in err and "Traceback" not in err
