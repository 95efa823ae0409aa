"""One CSV dialect for joint data (docs/data.md): what ``simulate --csv`` and
``identify --save-data`` write is what ``identify --data`` reads, and the old names still read."""
from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from linearity.cli import main as cli_main
from linearity.identification import Measurements, read_csv
from linearity.identification import write_csv as write_data
from linearity.identification.logfiles import canonical_column
from linearity.model.robot import load_robot
from linearity.simulation import PD, simulate
from linearity.simulation.output import csv_text, write_csv


@pytest.fixture(scope="module")
def run():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("odtu_aselsan")
    return simulate(robot, PD([10] * 3, [1] * 3), np.radians([20, 20, -20]), t_final=2.0, dt=0.05)


def _same(m: Measurements, res) -> None:
    """The file holds 10 significant digits: read back to 1e-9 relative."""
    np.testing.assert_allclose(m.t, res.t, rtol=1e-9, atol=1e-12)
    for got, want in ((m.q, res.q), (m.v, res.v), (m.a, res.a), (m.tau, res.tau)):
        assert got is not None
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


def test_simulate_csv_reads_as_identification_data(run, tmp_path):
    path = write_csv(run, tmp_path / "run.csv")
    header = path.read_text().split("\n", 1)[0].split(",")
    assert header[:4] == ["t", "q1", "q2", "q3"] and "dq1" in header and "ddq3" in header
    _same(read_csv(path, 3), run)


def test_old_simulate_column_names_still_read(run, tmp_path):
    head, body = csv_text(run).split("\n", 1)
    old = head.replace("dq", "qdot").replace("ddq", "qddot").replace("dqdot", "qddot")
    old = "t_s" + old[1:]
    assert old.startswith("t_s,q1,q2,q3,qdot1") and "qddot1" in old
    p = tmp_path / "old.csv"
    p.write_text(old + "\n" + body)
    _same(read_csv(p, 3), run)


def test_aliases_only_rename_the_prefix():
    assert [canonical_column(h) for h in (" T_s", "qdot2", "QDDOT12", "τ3", "q_des1", "e_dot2", "i1")] == \
        ["t", "dq2", "ddq12", "tau3", "q_des1", "e_dot2", "i1"]


def test_save_data_round_trip(run, tmp_path):
    m = Measurements(t=run.t, q=run.q, tau=run.tau, v=run.v, a=run.a, source="sim")
    p = write_data(m, tmp_path / "d.csv")
    _same(read_csv(p, 3), run)


def test_identify_data_accepts_simulate_csv(tmp_path, capsys):
    """End to end: the files of ``simulate --csv`` and ``identify --save-data`` go into
    ``identify --data``; the simulated torques are reproduced by the identified model."""
    data = tmp_path / "run.csv"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert cli_main(["identify", "odtu_aselsan", "--simulate", "--duration", "10", "--starts", "1",
                         "--save-data", str(data), "--json"]) == 0
        capsys.readouterr()
        assert cli_main(["identify", "odtu_aselsan", "--data", str(data), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert max(d["holdout_rms"]) < 0.1   # N·m: the 0.05 N·m noise, not a misread column
