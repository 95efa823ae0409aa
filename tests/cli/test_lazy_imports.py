"""``linearity index`` loads nothing it does not use (matplotlib, SciPy's optimiser and
integrator, the design package: benchmarks/commands.py times it against 1.0 s), and the options of every command are
parsed without importing Pinocchio, so that ``optimize`` starts its figure process first."""
from __future__ import annotations

import subprocess
import sys

SCRIPT = """
import sys
from linearity.cli.main import main
rc = main(sys.argv[1:])
heavy = [m for m in ("matplotlib", "scipy.optimize", "scipy.integrate", "linearity.design",
                     "importlib.metadata", "yourdfpy", "trimesh") if m in sys.modules]
print(rc, ",".join(heavy) or "-")
"""


def _run(*argv: str) -> str:
    p = subprocess.run([sys.executable, "-c", SCRIPT, *argv], capture_output=True, text=True, timeout=300)
    return p.stdout.strip().splitlines()[-1] if p.stdout.strip() else p.stderr[-400:]


def test_index_imports_no_matplotlib_scipy_optimize_or_design():
    assert _run("index", "ur5", "--json") == "0 -"


def test_identify_from_data_imports_no_integrator(tmp_path):
    """Identification from a log needs no simulator's integrator (SciPy's, 0.5 s to import)."""
    import numpy as np

    from linearity._util.pin import pin
    from linearity.identification.data import Measurements
    from linearity.identification.logfiles import write_csv
    from linearity.model.robot import load_robot
    model = load_robot("planar_3r").model
    t = np.arange(400) * 0.01
    w = np.array([1.0, 1.7, 2.3])
    q, v, a = np.sin(np.outer(t, w)), np.cos(np.outer(t, w)) * w, -np.sin(np.outer(t, w)) * w ** 2
    data = model.createData()
    tau = np.array([pin.rnea(model, data, *x) for x in zip(q, v, a)])
    log = write_csv(Measurements(t=t, q=q, tau=tau, v=v, a=a), tmp_path / "log.csv")
    out = _run("identify", "planar_3r", "--data", str(tmp_path / "log.csv"), "--json")
    assert out.startswith("0 ") and "scipy.integrate" not in out, out


def test_index_plot_still_draws(tmp_path):
    """The heatmap imports matplotlib when asked (and only then)."""
    out = _run("index", "planar_3r", "--plot", str(tmp_path / "h.png"), "--json")
    assert out.startswith("0 ") and "matplotlib" in out
    assert (tmp_path / "h.png").stat().st_size > 1000


def test_parsing_the_options_imports_no_pinocchio():
    code = ("import sys; from linearity.cli.main import build_parser; "
            "build_parser().parse_args(['optimize', 'x.toml']); "
            "print(','.join(m for m in ('pinocchio', 'casadi', 'linearity.model.robot', 'linearity.index.le', "
            "'linearity.design', 'importlib.metadata') if m in sys.modules) or '-')")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.stdout.strip() == "-", p.stderr[-400:]


def test_written_out_choices_agree_with_the_library():
    from linearity.cli import dynamics as cli_dynamics
    from linearity.cli import index as cli_index
    from linearity.dynamics import ENGINES
    from linearity.index import quadratic

    assert cli_dynamics.ENGINE_CHOICES == ("auto",) + ENGINES
    assert (cli_index.H_TARGETS, cli_index.C_TARGETS, cli_index.G_TARGETS) == \
        (quadratic.H_TARGETS, quadratic.C_TARGETS, quadratic.G_TARGETS)


def test_version_is_read_when_asked():
    p = subprocess.run([sys.executable, "-m", "linearity", "--version"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and p.stdout.startswith("linearity ") and len(p.stdout.split()) >= 2
