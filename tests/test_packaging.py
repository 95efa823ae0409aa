"""Packaging: every package is listed in pyproject.toml, and a wheel carries the built-in models.

A wheel installed apart from the checkout (``pip install --target``, run from another folder)
must load ``planar_3r``: the models are package data of ``linearity._models`` (pyproject maps
it to the top-level ``models/`` folder), not files found through the repository."""
from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _pyproject() -> dict:
    return tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))


def test_every_package_folder_is_listed_in_pyproject():
    listed = set(_pyproject()["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(REPO).parts) for p in (REPO / "linearity").rglob("__init__.py")}
    assert found | {"linearity._models"} == listed, sorted(listed ^ (found | {"linearity._models"}))


def test_the_model_data_globs_cover_every_shipped_file():
    import fnmatch
    globs = _pyproject()["tool"]["setuptools"]["package-data"]["linearity._models"]
    files = [p.relative_to(REPO / "models").as_posix() for p in (REPO / "models").rglob("*")
             if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".py"]
    missed = [f for f in files if not any(fnmatch.fnmatch(f, g) for g in globs)]
    assert not missed, f"models/ files a wheel would leave out: {missed}"


@pytest.mark.slow
def test_a_wheel_installed_elsewhere_loads_the_builtin_models(tmp_path):
    wheels, target, elsewhere = tmp_path / "wheels", tmp_path / "site", tmp_path / "cwd"
    elsewhere.mkdir()
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(REPO), "-w", str(wheels)],
                           capture_output=True, text=True, timeout=600)
    if build.returncode != 0 and "Could not find a version" in build.stderr + build.stdout:
        pytest.skip("no package index for the wheel's build requirements: " + build.stderr.strip()[-200:])
    assert build.returncode == 0, build.stderr
    (wheel,) = wheels.glob("linearity-*.whl")
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target), str(wheel)],
                   check=True, capture_output=True, timeout=300)
    env = {k: v for k, v in os.environ.items() if k != "LINEARITY_MODELS"}
    env["PYTHONPATH"] = str(target)
    code = ("import linearity, linearity.model.names as N, linearity.model.robot as R; r = R.load_robot('planar_3r'); "
            "print(linearity.__file__); print(N.MODELS_DIR); print(r.n, r.source)")
    run = subprocess.run([sys.executable, "-c", code], cwd=elsewhere, env=env, capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    init, models, last = run.stdout.strip().splitlines()
    assert Path(init).is_relative_to(target) and Path(models).is_relative_to(target)
    assert last.startswith("3 ") and Path(last.split(" ", 1)[1]).is_relative_to(target)
