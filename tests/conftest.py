"""Fixtures shared by the whole suite, and one setting for its speed.

**Bytecode cache.** Where ``PYTHONDONTWRITEBYTECODE`` is set (some CI images set it), every
Python the suite starts (each ``linearity …`` command it runs, notebook kernels, process pools)
would compile numpy, scipy, Pinocchio's and the toolkit's sources again: about 2.5 s of CPU each.
The suite therefore keeps one bytecode cache of its own in ``.pytest_cache/bytecode`` (ignored
by git) and hands it to those processes through ``PYTHONPYCACHEPREFIX``.  Nothing outside the
checkout is written, and bytecode is checked against its source as usual, so this changes how
fast the tests run, not what they run.

**Property tests** (hypothesis) draw the same examples on every run, so the suite passes or
fails the same way each time and on every machine.  ``HYPOTHESIS_PROFILE=explore`` draws new
random examples on each run, to look for new failures; a failure found that way becomes
a regular example in the test file."""
import os
import sys
from pathlib import Path

if os.environ.get("PYTHONDONTWRITEBYTECODE") and "PYTHONPYCACHEPREFIX" not in os.environ:
    _prefix = Path(__file__).resolve().parents[1] / ".pytest_cache" / "bytecode"
    os.environ["PYTHONPYCACHEPREFIX"] = str(_prefix)
    del os.environ["PYTHONDONTWRITEBYTECODE"]
    sys.pycache_prefix, sys.dont_write_bytecode = str(_prefix), False

# One BLAS thread in every process of the suite (this one, its workers, the commands it runs):
# the suite runs two workers on two cores, and BLAS threads on top of them only wait for each
# other (linearity/_util/native.py measured it: 30x slower blocks of small products on a busy
# machine).  A value set outside is kept.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

# The suite's parallel runs are tiny on purpose; they must still go through the workers, not
# the serial fallback for work too short to pay (tests/util/test_parallel.py tests that one).
os.environ["LINEARITY_MIN_PARALLEL_S"] = "0"

import warnings

import pytest
from hypothesis import settings

settings.register_profile("suite", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "suite"))

warnings.filterwarnings("ignore", message="to-Python converter for", category=RuntimeWarning)


def pytest_configure(config):
    """In the controller, before any worker starts: fill a cold bytecode cache once
    (``tests/_support/bytecode.py``, loaded by path: ``_support`` itself imports Pinocchio)."""
    if hasattr(config, "workerinput") or not sys.pycache_prefix:
        return
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        "_support_bytecode", Path(__file__).parent / "_support" / "bytecode.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.warm_up()


def pytest_collection_modifyitems(config, items):
    """The end-to-end (``slow``) tests first, in their order, then the rest: the suite runs on
    every core (``-n auto`` in pyproject.toml), and the longest tests starting at once, rather
    than last on one core, is what keeps its wall time short."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)


@pytest.fixture(scope="session")
def odtu():
    """The ODTÜ-ASELSAN robot (its published link 1 is inconsistent: that warning is silenced)."""
    from linearity.model.robot import load_robot
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_robot("odtu_aselsan")


@pytest.fixture(scope="module")
def ur5():
    """The UR5 of example-robot-data (a fresh one per module: tests may change its parameters)."""
    from linearity.model.robot import load_robot
    return load_robot("ur5")


@pytest.fixture(scope="session")
def design_dir(tmp_path_factory):
    """The ODTÜ attachment design, solved once (one start), with report.html."""
    from _support import DESIGNS

    from linearity.cli.main import main

    out = tmp_path_factory.mktemp("odtu_design")
    rc = main(["optimize", str(DESIGNS / "odtu_aselsan_attachment.toml"), "--out", str(out),
               "--multistart", "1", "--no-plots", "--html", "--json"])
    assert rc == 0
    return out
