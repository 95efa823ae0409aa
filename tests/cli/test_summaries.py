"""Summaries that mean something (docs/cli.md): settling only for a joint that reaches its
band, the motor's columns for a constant-voltage run, the payload echoed."""
from __future__ import annotations

import json

import numpy as np
import pytest

from linearity.cli.main import main

STEP = ["simulate", "odtu_aselsan", "--step", "30,-45,-60", "--kp", "10,10,10", "--kv", "1,1,1",
        "--duration", "5"]
VOLTAGE = ["simulate", "odtu_aselsan", "--actuators", "models/odtu_aselsan_actuators.toml",
           "--voltage", "1.5,0.5,1.1", "--q0", "0,-90deg,-225deg", "--duration", "7"]


def test_a_joint_far_from_its_target_is_not_settled(capsys):
    """The README's step: joint 2 ends 43° short (gravity against kp = 10); it settled at its
    final value but never reached its band about the target: 'not settled', not '1.637 s'."""
    assert main(STEP + ["--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert abs(np.degrees(d["final_error"][1])) > 40 and d["settling_time"][1] is None
    assert main(STEP) == 0
    row = next(ln for ln in capsys.readouterr().out.splitlines() if ln.split()[:2] == ["2", "joint2"])
    assert row.endswith("not settled") and "-43.2" in row


def test_settling_time_is_when_the_joint_stays_in_its_band():
    """No gravity, a well-damped PD: every joint settles; after its settling time it stays
    within 2 % of its motion about the target, and just before it was outside."""
    from linearity import PD, load_robot, simulate
    robot = load_robot("planar_3r", gravity=[0, 0, 0])
    target = np.radians([10.0, -20.0, 30.0])
    res = simulate(robot, PD([50, 50, 50], [12, 12, 12]), target, t_final=4.0)
    grid = np.linspace(0.0, 4.0, 40001)
    q = res.sampler(grid)["q"]
    for k, ts in enumerate(res.settling_time):
        assert ts is not None and 0 < ts < 3.6
        band = 0.02 * abs(target[k])
        assert np.all(np.abs(q[grid >= ts + 1e-3, k] - target[k]) <= band * (1 + 1e-6))
        assert np.any(np.abs(q[(grid < ts) & (grid > ts - 0.01), k] - target[k]) > band * (1 - 1e-3))


def test_voltage_run_reports_rate_current_and_stall(capsys):
    """The report's constant-voltage run from rest: the current starts at V/R (R = 2 Ω, no
    back-EMF at rest), joint 2 sticks (friction) and is stalled; no motion/error/settling."""
    assert main(VOLTAGE + ["--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    m = d["motor"]
    volts = np.array([1.5, 0.5, 1.1])
    assert np.all(np.abs(m["peak_current"]) >= volts / 2.0 - 1e-12)
    assert m["peak_current"] == pytest.approx((volts / 2.0).tolist(), rel=1e-9)   # back-EMF only lowers it
    assert m["stalled"] == [False, True, False] and d["solver"]["stuck_at_end"] == [2]
    assert abs(m["final_rate"][1]) < 1e-3 and abs(m["final_rate"][0]) > 0.1
    assert main(VOLTAGE) == 0
    out = capsys.readouterr().out
    head = next(ln for ln in out.splitlines() if ln.startswith("joint"))
    assert head.split() == ["joint", "name", "final", "q", "final", "rate", "/s", "peak", "current", "A", "stall"]
    assert "settling" not in out and "final error" not in out


def test_a_torque_run_has_no_motor_summary(capsys):
    assert main(STEP[:-1] + ["0.2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["motor"] is None


@pytest.mark.parametrize("cmd", [
    ["index", "planar_3r"],
    ["dynamics", "planar_3r", "--q", "0,0,0"],
    ["simulate", "planar_3r", "--kp", "1,1,1", "--kv", "1,1,1", "--duration", "0.2"],
    ["sweep", "planar_3r", "--param", "M3", "--values", "1,2", "--kp", "1,1,1", "--kv", "1,1,1",
     "--duration", "0.2"]])
def test_every_payload_command_echoes_it(cmd, capsys):
    assert main(cmd + ["--payload", "0.5@3:0.1,0,0"]) == 0
    out = capsys.readouterr().out
    assert "payload: 0.5 kg on link 3 (" in out and "at (0.1, 0, 0) m in that link's frame" in out
    assert main(cmd + ["--payload", "0.5@3:0.1,0,0", "--json"]) == 0
    used = json.loads(capsys.readouterr().out)["payload"]
    assert used["mass"] == 0.5 and used["link"] == 3 and used["point"] == [0.1, 0.0, 0.0]
