"""Shared test helpers: checkout paths and the dynamics engines this machine has."""
import re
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


#: a decimal or scientific number inside text (URDF, TOML, CSV, printed tables)
_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def assert_same_numbers(got: str, expected: str, rtol: float = 1e-12, atol: float = 1e-15,
                        name: str = "") -> None:
    """Assert two texts are equal except for the last digits of their numbers.

    The text between numbers must match exactly; each pair of numbers must satisfy
    ``|a − b| ≤ atol + rtol·max(|a|, |b|)`` (the last printed digit of a float depends on the
    machine's BLAS and CPU, not on the code)."""
    parts_got, parts_exp = _NUMBER.split(got), _NUMBER.split(expected)
    nums_got, nums_exp = _NUMBER.findall(got), _NUMBER.findall(expected)
    assert parts_got == parts_exp and len(nums_got) == len(nums_exp), f"{name}: the text differs"
    for k, (a, b) in enumerate(zip(nums_got, nums_exp)):
        x, y = float(a), float(b)
        assert abs(x - y) <= atol + rtol * max(abs(x), abs(y)), f"{name}: number {k}: {a} vs {b}"
