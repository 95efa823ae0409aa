"""Simulation starts where you say: ``q0=`` / ``--q0``, a warning when home is outside the joint
limits (with the nearest valid pose), and the limits drawn on ``--plot``."""
from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from _support import ROOT
from linearity.cli.main import main
from linearity.model.robot import load_robot
from linearity.simulation import PD, simulate


def test_home_outside_limits_warns_with_the_nearest_pose():
    panda = load_robot("panda")
    with pytest.warns(UserWarning, match=r"joint\(s\) 4 'panda_joint4'.*nearest valid pose is q0 = "
                                         r"0,0,0,-0\.0698\d*,0,0,0"):
        simulate(panda, PD([100] * 7, [10] * 7), np.zeros(7), t_final=0.05)


def test_q0_starts_there_without_a_warning(odtu):
    q0 = np.array([0.2, -1.0, -2.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        res = simulate(odtu, PD([10] * 3, [1] * 3), q0, q0=q0, t_final=0.2)
    np.testing.assert_allclose(res.q[0], q0, rtol=0, atol=1e-15)


def test_cli_q0_with_units_and_limits_kept(tmp_path, capsys):
    """The README's constant-voltage run from the lower limits stays within them."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rc = main(["simulate", "odtu_aselsan", "--actuators", str(ROOT / "models" / "odtu_aselsan_actuators.toml"),
                   "--voltage", "1.5,0.5,1.1", "--q0", "0,-90deg,-225deg", "--duration", "2", "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["limit_violations"] == []


def test_cli_q0_wrong_count_is_one_line(capsys):
    assert main(["simulate", "odtu_aselsan", "--kp", "1,1,1", "--kv", "1,1,1", "--q0", "0,0"]) == 2
    assert "--q0" in capsys.readouterr().err.strip().splitlines()[-1]


def test_plot_draws_the_limits(odtu, tmp_path):
    """One dashed line per finite limit on the position panel, at the limit (degrees)."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from linearity.present import simulation_plots as plots
    res = simulate(odtu, PD([10] * 3, [1] * 3), np.radians([30, -45, -60]), t_final=0.5)
    seen = {}
    orig = Figure.savefig

    def grab(self, *a, **k):
        seen["fig"] = self
        return orig(self, *a, **k)
    Figure.savefig = grab
    try:
        plots.plot_response(res, tmp_path / "r.png", limits=(odtu.lower, odtu.upper))
    finally:
        Figure.savefig = orig
    ax = seen["fig"].axes[0]
    dashed = sorted(round(ln.get_ydata()[0], 9) for ln in ax.get_lines()
                    if ln.get_linestyle() == "--" and len(ln.get_ydata()))
    want = sorted(round(math.degrees(v), 9) for v in np.concatenate([odtu.lower, odtu.upper]))
    assert dashed == want
    assert "joint limits" in [t.get_text() for t in ax.get_legend().get_texts()]
