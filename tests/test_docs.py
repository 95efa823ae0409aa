"""The documentation runs: the front door's examples, the doctests of the main entry points,
the README's Python block; and ``import linearity`` stays cheap."""
import doctest
import re
import subprocess
import sys
import warnings

import pytest
from _support import DESIGNS, ROOT

import linearity
from linearity.index.le import LinearityIndex
from linearity.model.robot import load_robot
from linearity.present import entry_label, jsonable, table

#: objects whose docstring examples are part of the documentation
DOCUMENTED = [linearity, load_robot, LinearityIndex, table, jsonable, entry_label]


def _run_doctests(obj, monkeypatch) -> doctest.TestResults:
    monkeypatch.chdir(ROOT)                       # examples name files relative to the checkout
    finder = doctest.DocTestFinder(recurse=False)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = finder.find(obj, getattr(obj, "__name__", None))  # globals: its module's
    assert tests and any(t.examples for t in tests), f"{obj!r} has no examples"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for t in tests:
            runner.run(t)
    return runner.summarize(verbose=False)


@pytest.mark.parametrize("obj", DOCUMENTED, ids=lambda o: getattr(o, "__qualname__", o.__name__))
def test_docstring_examples(obj, monkeypatch):
    res = _run_doctests(obj, monkeypatch)
    assert res.attempted > 0 and res.failed == 0


def _readme_python_blocks() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_python_block_runs(monkeypatch, capsys):
    blocks = _readme_python_blocks()
    assert blocks, "README.md has no ```python block"
    monkeypatch.chdir(ROOT)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for code in blocks:
            exec(compile(code, "README.md", "exec"), {"__name__": "__readme__"})


def test_import_is_cheap():
    """``import linearity`` loads none of the heavy dependencies; a name loads its own."""
    code = ("import sys, linearity\n"
            "heavy = ('casadi', 'sympy', 'symengine', 'matplotlib', 'pinocchio', 'scipy')\n"
            "print(','.join(m for m in heavy if m in sys.modules))\n"
            "linearity.load_robot\n"
            "print('pinocchio' in sys.modules, 'matplotlib' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         timeout=60, check=True).stdout.split("\n")
    assert out[0] == ""
    assert out[1] == "True False"


def test_catalogue_names_resolve():
    """Every front-door name exists, and ``dir`` lists the catalogue."""
    for name in linearity.__all__:
        assert getattr(linearity, name) is not None, name
    assert set(linearity.__all__) <= set(dir(linearity))
    with pytest.raises(AttributeError):
        linearity.no_such_name  # noqa: B018


def test_functions_not_hidden_by_subpackages():
    """``simulate`` and ``identify`` are both subpackages and front-door functions."""
    import linearity.identification.pipeline  # noqa: F401  (sets the package attribute on import)
    import linearity.simulation.run  # noqa: F401
    from linearity.identification.pipeline import identify
    from linearity.simulation.run import simulate
    assert linearity.simulate is simulate and linearity.identify is identify
    from linearity.simulation import PD
    assert linearity.PD is PD


_SECTION_REF = re.compile(r"docs/method\.md §(\d+(?:\.\d+)?)(?:[–-](\d+(?:\.\d+)?))?")


def _method_sections() -> set[str]:
    text = (ROOT / "docs" / "method.md").read_text(encoding="utf-8")
    return set(re.findall(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", text, flags=re.M))


def test_method_sections_referenced_exist():
    """Every ``docs/method.md §n`` in the package, studies, tests, notebooks, models and
    benchmarks names a section that exists."""
    sections = _method_sections()
    assert {"1", "4", "5.4", "5.5", "8"} <= sections
    missing = []
    for folder in ("linearity", "studies", "tests", "notebooks", "models", "benchmarks", "docs"):
        for path in (ROOT / folder).rglob("*"):
            if path.suffix not in (".py", ".md", ".ipynb", ".toml") or not path.is_file():
                continue
            for m in _SECTION_REF.finditer(path.read_text(encoding="utf-8")):
                missing += [f"{path.relative_to(ROOT)}: §{s}" for s in m.groups() if s and s not in sections]
    assert not missing, missing


def test_docs_index_lists_every_page():
    index = (ROOT / "docs" / "README.md").read_text(encoding="utf-8")
    pages = [p.name for p in (ROOT / "docs").glob("*.md") if p.name != "README.md"]
    assert pages and all(f"({p})" in index for p in pages)


def test_all_is_the_catalogue():
    """``__all__`` is the catalogue in its order, and the result and error types are in it."""
    assert linearity.__all__ == list(linearity._CATALOGUE)
    from linearity._util.errors import UserError
    from linearity._util.result import Result
    kinds = {"Result", "Conditions", "DesignResult", "DesignRun", "SimResult", "SweepResult", "Identification",
             "UserError", "RegionError", "InfeasibleDesignError", "ModelError"}
    assert kinds <= set(linearity.__all__)
    assert issubclass(linearity.SimResult, Result) and issubclass(linearity.RegionError, UserError)


def test_every_result_class_has_to_dict_and_its_own_text():
    """Every Result subclass of the library gives its own to_dict() and names a text renderer of
    linearity.present that exists (cheap: no result is computed)."""
    import importlib

    from linearity._util.result import Result, renderer

    for mod in ("model.robot", "dynamics.ld.dh", "index.le", "index.torque", "index.real_springs", "index.conditions",
                "design.solve", "design.pipeline", "simulation.run", "simulation.sweep", "identification.pipeline"):
        importlib.import_module(f"linearity.{mod}")
    todo, seen = [Result], []
    while todo:
        for sub in todo.pop().__subclasses__():
            todo.append(sub)
            seen.append(sub)
    names = {c.__name__ for c in seen}
    assert {"Robot", "LinearityIndex", "TorqueIndex", "Conditions", "DesignResult", "DesignRun", "SimResult",
            "SweepResult", "Identification", "DHTable", "SpringIndex"} <= names
    for cls in seen:
        if cls.__name__ == "QuadraticIndex":
            continue
        assert cls.to_dict is not Result.to_dict, cls
        assert "summary" not in vars(cls), f"{cls.__name__}.summary: use to_dict()"
        assert "text_renderer" in vars(cls), f"{cls.__qualname__} names no text_renderer"
        assert cls.text_renderer.startswith("linearity.present."), cls.text_renderer
        assert callable(renderer(cls.text_renderer)), cls.text_renderer


def test_the_first_str_imports_its_renderer_only():
    """str() of a robot imports present/text.py, not CasADi nor the other result classes (CasADi
    may be there already: Pinocchio built with its CasADi bindings imports it with itself)."""
    import subprocess
    import sys

    code = ("import sys, linearity as L; r = L.load_robot('planar_3r'); before = set(sys.modules);"
            "s = str(r); assert s.startswith('model '), s; new = set(sys.modules) - before;"
            "bad = [m for m in ('casadi', 'linearity.design.solve', 'linearity.index.le') if m in new];"
            "assert not bad, bad; assert 'linearity.present.text' in new; print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def test_results_to_dict_is_json_and_text_is_registered(odtu):
    """A simulation result and the index of the ODTÜ robot: to_dict() is strict JSON, str() the
    renderer its class names (a short run; the end-to-end variant is slow)."""
    import json

    import numpy as np

    import linearity as L

    run = L.simulate(odtu, L.PD([10, 10, 10], [1, 1, 1]), np.radians([30, 45, 60]), t_final=0.2)
    from linearity.present import jsonable
    json.dumps(jsonable(run.to_dict()), allow_nan=False)
    assert f"{float(run.PI):.6g}" in str(run) and str(run).startswith("simulation of")
    assert str(odtu).startswith(f"model {odtu.name}") and "LE =" in str(L.LinearityIndex(odtu))
    json.dumps(odtu.to_dict(), default=float)


@pytest.mark.slow
def test_results_have_to_dict_and_text(odtu):
    """Design, simulation, sweep and identification results: JSON-ready dicts and readable text."""
    import json

    import numpy as np

    import linearity as L
    from linearity.simulation.sweep import sweep_parameter

    res = L.optimize(str(DESIGNS / "planar_3r_free.toml"))
    d = res.result.to_dict()
    json.dumps(d)
    assert d["LE_after"] == res.le_after and "LE" in str(res.result)
    run = L.simulate(odtu, L.PD([10, 10, 10], [1, 1, 1]), np.radians([30, 45, 60]), t_final=1.0)
    json.dumps(run.to_dict())
    assert f"{float(run.PI):.6g}" in str(run)
    sw = sweep_parameter(odtu, "M3", [1.0, 2.0, 3.0], lambda r: L.PD([10, 10, 10], [1, 1, 1]),
                         np.radians([30, 45, 60]), t_final=1.0)
    json.dumps(sw.to_dict(), default=float)
    assert "3 points" in str(sw)
    ident = L.simulated_identification(odtu, duration=4.0, seed=1, starts=1, maxiter=10)   # a short excitation search
    assert f"{ident.bp.rank} base parameters" in str(ident)
    json.dumps(ident.to_dict(), default=float)
