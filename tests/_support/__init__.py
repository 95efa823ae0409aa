"""Shared test helpers: checkout paths and the dynamics engines this machine has."""
from pathlib import Path

import pytest

from linearity._util.pin import HAVE_CPIN

ROOT = Path(__file__).resolve().parents[2]
STUDIES = ROOT / "studies"
DESIGNS = STUDIES / "designs"
NOTEBOOKS = ROOT / "notebooks"

#: engines to parametrise over; ``casadi`` only where ``pinocchio.casadi`` imports
ENGINES = ["regressor"] + (["casadi"] if HAVE_CPIN else [])
requires_cpin = pytest.mark.skipif(not HAVE_CPIN, reason="pinocchio.casadi not installed (PyPI's pin lacks it)")
