"""The suite's bytecode cache (``tests/conftest.py``, ``tests/_support/bytecode.py``): the
staleness check agrees with Python's own, on a module of a temporary package."""
from __future__ import annotations

import os
import py_compile
import subprocess
import sys

from _support import bytecode


def test_staleness_follows_the_source(tmp_path, monkeypatch):
    pkg = tmp_path / "src" / "warm_probe_pkg"
    pkg.mkdir(parents=True)
    init = pkg / "__init__.py"
    init.write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path / "src"))
    monkeypatch.setattr(sys, "pycache_prefix", str(tmp_path / "cache"))
    assert bytecode._stale("warm_probe_pkg")            # nothing cached yet
    py_compile.compile(str(init), cfile=bytecode.importlib.util.cache_from_source(str(init)))
    assert not bytecode._stale("warm_probe_pkg")        # cached, matching
    init.write_text("X = 22\n")                         # other size
    assert bytecode._stale("warm_probe_pkg")
    assert not bytecode._stale("no_such_package_here")  # nothing to check


def test_the_suite_sets_the_cache_for_its_processes():
    """Where the machine forbids bytecode, the suite's processes get the cache (the conftest)."""
    if not sys.pycache_prefix:
        assert not os.environ.get("PYTHONPYCACHEPREFIX")
        return
    out = subprocess.run([sys.executable, "-c", "import sys; print(sys.pycache_prefix, sys.dont_write_bytecode)"],
                         capture_output=True, text=True, check=True).stdout.split()
    assert out == [sys.pycache_prefix, "False"]
