"""The import rules of docs/architecture.md: no module imports from a layer above its own.

Every module of ``linearity/`` is parsed with ``ast``; every ``import`` and ``from … import``
(at module level or inside a function, absolute or relative) is resolved to a dotted name and
its layer compared with the importing module's.  Presentation reaches the lower layers only
through :class:`linearity._util.result.Result` (renderers named by ``present``)."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "linearity"

#: lowest first; a module may import its own layer and the layers before it
LAYERS: list[tuple[str, ...]] = [("_util",), ("model",), ("dynamics",), ("index",), ("design",),
                                 ("simulation",), ("identification",), ("present",), ("testing",), ("cli",)]
RANK = {name: k for k, names in enumerate(LAYERS) for name in names}
TOP = len(LAYERS)          # linearity/__init__.py, __main__.py: the front door

#: imports that still break the rules; the list may only shrink (a test fails when an entry
#: no longer occurs)
KNOWN: set[tuple[str, str]] = set()


def layer_of(dotted: str) -> int:
    """The rank of a dotted module name inside linearity (TOP for the package's own root)."""
    parts = dotted.split(".")
    if len(parts) < 2 or parts[1] not in RANK:
        return TOP
    return RANK[parts[1]]


def module_name(path: Path, root: Path = ROOT) -> tuple[str, str]:
    """``(module, package)`` dotted names of a file under ``root`` (the linearity/ folder)."""
    rel = path.relative_to(root.parent).with_suffix("")
    name = ".".join(rel.parts)
    if rel.name == "__init__":
        pkg = name[: -len(".__init__")]
        return pkg, pkg
    return name, name.rsplit(".", 1)[0]


def _type_checking_only(node: ast.AST) -> bool:
    """``if TYPE_CHECKING:`` (imports for type checkers, never run)."""
    return isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"


def imports(path: Path, root: Path = ROOT, typing: bool = True) -> list[tuple[int, str, str | None]]:
    """``(line, imported module, enclosing function)`` of every import in a file (``typing=False``:
    without those under ``if TYPE_CHECKING:``)."""
    _, pkg = module_name(path, root)
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: list[tuple[int, str, str | None]] = []

    def visit(node: ast.AST, func: str | None) -> None:
        for child in ast.iter_child_nodes(node):
            if not typing and _type_checking_only(child):
                continue
            f = child.name if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)) else func
            if isinstance(child, ast.Import):
                out.extend((child.lineno, a.name, func) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = pkg.split(".")[: len(pkg.split(".")) - (child.level - 1)]
                    full = ".".join(base + ([child.module] if child.module else []))
                else:
                    full = child.module or ""
                if child.module is None or full.count(".") == 0:   # from . import x / from linearity import x
                    out.extend((child.lineno, f"{full}.{a.name}", func) for a in child.names)
                else:
                    out.append((child.lineno, full, func))
            visit(child, f)
    visit(tree, None)
    return out


def violations(root: Path = ROOT) -> list[tuple[str, int, str]]:
    """``(module, line, imported module)`` of every import from a layer above."""
    bad = []
    for path in sorted(root.rglob("*.py")):
        name, _ = module_name(path, root)
        mine = layer_of(name)
        for line, target, _ in imports(path, root):
            if not target.startswith("linearity"):
                continue
            if layer_of(target) > mine:
                bad.append((name, line, target))
    return bad


def test_no_module_imports_from_a_layer_above_its_own():
    bad = [f"{m}:{line} imports {t}" for m, line, t in violations() if (m, t) not in KNOWN]
    assert not bad, "imports against docs/architecture.md:\n" + "\n".join(bad)


def test_the_list_of_known_exceptions_only_shrinks():
    found = {(m, t) for m, _, t in violations()}
    assert not KNOWN - found, f"fixed: remove {sorted(KNOWN - found)} from KNOWN"


def test_every_package_is_a_layer():
    packages = {p.name for p in ROOT.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert packages == set(RANK), packages ^ set(RANK)
    assert {p.name for p in ROOT.glob("*.py")} <= {"__init__.py", "__main__.py"}


@pytest.mark.parametrize("source, target, ok", [
    ("from ..present import text\n", "linearity.index.le", False),
    ("def f():\n    from ...present.text import x\n", "linearity.dynamics.ld.dh", False),
    ("import linearity.cli.main\n", "linearity.model.robot", False),
    ("from .._util.errors import UserError\n", "linearity.index.le", True),
])
def test_the_check_sees_relative_and_lazy_imports(tmp_path, source, target, ok):
    """The checker itself: a lazy or relative upward import is caught, a downward one is not."""
    parts = target.split(".")
    root = tmp_path / "linearity"
    path = root.joinpath(*parts[1:-1], parts[-1] + ".py")
    path.parent.mkdir(parents=True)
    path.write_text(source, encoding="utf-8")
    assert (not violations(root)) == ok


# ---------------------------------------------------------------- cycles inside a package
#: import cycles (strongly connected sets of modules, module-level or lazy imports) that still
#: exist inside a package; the list may only shrink, and a new cycle fails
KNOWN_CYCLES: list[frozenset[str]] = []


def import_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """Module → the linearity modules it imports when it runs (a package's import counts as its
    __init__; imports for type checkers only are left out)."""
    names = {module_name(p, root)[0] for p in root.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for path in sorted(root.rglob("*.py")):
        name, _ = module_name(path, root)
        out = graph.setdefault(name, set())
        for _, target, _ in imports(path, root, typing=False):
            while target and target not in names:      # from .pkg import name → pkg (or pkg.name)
                target = target.rpartition(".")[0]
            if target and target != name:
                out.add(target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """The strongly connected components with more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[frozenset[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(frozenset(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def _package_cycles(root: Path = ROOT) -> list[frozenset[str]]:
    """Cycles between modules of one package (edges to a package's own ``__init__`` left out:
    a package re-exporting its modules is not a cycle of its design)."""
    graph = import_graph(root)
    inner = {m: {t for t in ts if t.rpartition(".")[0] == m.rpartition(".")[0]
                 and not _is_package_init(t, root)} for m, ts in graph.items()}
    return cycles(inner)


def _is_package_init(name: str, root: Path) -> bool:
    return root.parent.joinpath(*name.split("."), "__init__.py").is_file()


def test_no_new_import_cycle_inside_a_package():
    new = [sorted(c) for c in _package_cycles() if not any(c <= k for k in KNOWN_CYCLES)]
    assert not new, "import cycles inside a package (break them: move the shared piece down):\n" + \
        "\n".join(" <-> ".join(c) for c in new)


def test_the_known_cycles_only_shrink():
    found = _package_cycles()
    gone = [sorted(k) for k in KNOWN_CYCLES if not any(c == k for c in found)]
    assert not gone, f"a known cycle changed or is gone: update KNOWN_CYCLES to what remains: {gone}"


def test_the_cycle_check_sees_a_lazy_cycle(tmp_path):
    root = tmp_path / "linearity"
    (root / "design").mkdir(parents=True)
    (root / "design" / "__init__.py").write_text("", encoding="utf-8")
    (root / "design" / "a.py").write_text("from .b import x\n", encoding="utf-8")
    (root / "design" / "b.py").write_text("def f():\n    from .a import y\n", encoding="utf-8")
    (root / "design" / "c.py").write_text("from . import a\n", encoding="utf-8")
    assert _package_cycles(root) == [frozenset({"linearity.design.a", "linearity.design.b"})]


# ---------------------------------------------------------------- presentation at the end
#: modules outside present/ and cli/ that still draw (matplotlib, or the figure helpers of
#: present.figures); none is left, and the list may only shrink
KNOWN_DRAWING: set[str] = set()
DRAWING = ("matplotlib", "linearity.present.figures")


def drawing_modules(root: Path = ROOT) -> set[str]:
    """Modules outside ``present/`` and ``cli/`` that import matplotlib or a figure helper."""
    out = set()
    for path in sorted(root.rglob("*.py")):
        name, _ = module_name(path, root)
        if layer_of(name) in (RANK["present"], RANK["cli"]):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            mods = []
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                mods = [f"{node.module}.{a.name}" for a in node.names]
                mods = [m.replace("_util.files", "linearity._util.files") if node.level else m for m in mods]
            if any(m.startswith(d) for m in mods for d in DRAWING):
                out.add(name)
    return out


def test_presentation_libraries_only_in_present_and_cli():
    new = drawing_modules() - KNOWN_DRAWING
    assert not new, f"figures are drawn in present/ (the CLI calls them): {sorted(new)}"
    gone = KNOWN_DRAWING - drawing_modules()
    assert not gone, f"fixed: remove {sorted(gone)} from KNOWN_DRAWING"


def test_simulation_does_not_import_identification():
    """identification may simulate an experiment; simulation never needs identification."""
    bad = [f"{m}:{line}" for m, line, t in violations() if m.startswith("linearity.simulation")
           and t.startswith("linearity.identification")]
    assert not bad and RANK["simulation"] < RANK["identification"], bad


def test_import_linearity_loads_no_numpy():
    import subprocess
    import sys
    code = "import sys, linearity; print(sorted(m for m in ('numpy', 'pinocchio', 'casadi') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "[]", out.stdout + out.stderr


# ---------------------------------------------------------------- design/ as a straight line
def test_design_has_no_lazy_sibling_imports():
    """design/ reads as a line (docs/architecture.md): its modules import their siblings at the
    top, where the order is seen, never inside a function (a lazy sibling import hid the cycles
    this package had)."""
    lazy = []
    for path in sorted((ROOT / "design").glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lazy += [f"design/{path.name}:{sub.lineno} {node.name}" for sub in ast.walk(node)
                         if isinstance(sub, ast.ImportFrom) and sub.level == 1]
    assert not lazy, "lazy sibling imports in design/: " + ", ".join(lazy)
