"""``optimize`` of the UR5 spring design loads no SciPy optimiser, no pyplot and no URDF
library it does not use (they cost 1–2.4 s of import each: benchmarks/commands.py)."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest
from _support import DESIGNS

SCRIPT = """
import sys
from linearity.cli.main import main
rc = main(["optimize", sys.argv[1], "--out", sys.argv[2], "--json"])
heavy = [m for m in ("scipy.optimize", "matplotlib.pyplot", "yourdfpy", "trimesh") if m in sys.modules]
print(rc, ",".join(heavy) or "-")
"""


@pytest.mark.slow
def test_optimize_imports_only_what_it_uses(tmp_path):
    p = subprocess.run([sys.executable, "-c", SCRIPT, str(DESIGNS / "ur5_springs_nonadjacent.toml"),
                        str(tmp_path / "o")], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, MPLBACKEND="Agg"))
    last = p.stdout.strip().splitlines()[-1]
    assert last == "0 -", (last, p.stderr[-400:])
    assert (tmp_path / "o" / "contributions.png").is_file() and (tmp_path / "o" / "springs.toml").is_file()
