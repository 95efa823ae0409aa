"""Issue 33's headline: opening a .xacro runs no code without --trust-xacro.

Each payload creates a marker file when Python runs it.  Without --trust-xacro every command
that opens the file ends with one error line and no marker; the payloads marked ``runs`` do
create the marker under --trust-xacro (xacro's own Python), so these tests would fail if the
default evaluator ran them."""
from __future__ import annotations

from pathlib import Path

import pytest

from linearity.cli.main import main

pytest.importorskip("xacro")

HEAD = '<?xml version="1.0"?>\n<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="r">\n'
LINKS = ('<link name="base"/>\n<link name="{name}"><inertial><origin xyz="0 0 {z}"/><mass value="1"/>'
         '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>\n'
         '<joint name="j1" type="revolute"><parent link="base"/><child link="{name}"/><axis xyz="0 0 1"/>'
         '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n')


def _attr(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;")


def _codes(marker: Path) -> dict[str, tuple[str, bool]]:
    """name -> ($(eval …) body, whether xacro's own Python runs it)."""
    m = str(marker)
    return {
        "import_os": (f"eval __import__('os').system('touch {m}')", False),   # xacro refuses '__'
        "eval_builtin": (f"eval eval('_'+'_import_'+'_')('os').system('touch {m}')", True),
        "open": (f"eval open('{m}', 'w').close() or 0", True),
        "exec": (f"eval exec('open(\\'{m}\\', \\'w\\')') or 0", True),
        "getattr": (f"eval getattr(open('{m}', 'w'), 'close')() or 0", True),
        "lambda": (f"eval (lambda: open('{m}', 'w'))() and 0", True),
        "comprehension": (f"eval [open('{m}', 'w') for i in [1]] and 0", True),
    }


def _file(folder: Path, body: str, where: str = "origin", name: str = "x.urdf.xacro") -> Path:
    """A .xacro whose ``$(eval …)`` (built from property ``c``, since xacro's lexer ends a
    ``$(…)`` at its first ')') sits at ``where``."""
    prop = f'<xacro:property name="c" value="{_attr(body)}"/>\n'
    z, lname, extra = "0.1", "l1", ""
    if where == "origin":
        z = "$(${c})"
    elif where == "link_name":
        lname = "l1$(${c})"
    elif where == "if":
        extra = '<xacro:if value="$(${c})"><link name="x"/></xacro:if>\n'
    elif where == "property":
        extra = '<xacro:property name="d" value="$(${c})"/>\n'
        z = "${d}"
    elif where == "macro_arg":
        extra = '<xacro:macro name="m" params="v"><link name="m${v}"/></xacro:macro><xacro:m v="$(${c})"/>\n'
    elif where == "element":
        extra = '<xacro:element xacro:name="$(${c})"/>\n'
    elif where == "include":
        extra = '<xacro:include filename="$(${c})"/>\n'
    elif where == "arg":             # the code arrives as a --xacro-arg value
        prop = '<xacro:arg name="c" default="0"/><xacro:property name="c" value="$(arg c)"/>\n'
        z = "$(${c})"
    f = folder / name
    f.write_text(HEAD + prop + extra + LINKS.format(z=z, name=lname) + "</robot>\n")
    return f


def _refused(capsys, argv: list[str]) -> str:
    rc = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and err and err[-1].startswith("linearity: error: "), err
    assert not any("Traceback" in e for e in err)
    return err[-1]


@pytest.mark.parametrize("code", list(_codes(Path("M"))))
def test_eval_substitutions_run_nothing(tmp_path, capsys, code):
    marker = tmp_path / "MARKER"
    body, runs = _codes(marker)[code]
    f = _file(tmp_path, body)
    line = _refused(capsys, ["info", str(f)])
    assert not marker.exists() and "x.urdf.xacro" in line
    main(["info", str(f), "--trust-xacro"])
    capsys.readouterr()
    assert marker.exists() == runs        # the payload is live: xacro's own Python runs it


@pytest.mark.parametrize("where", ["origin", "link_name", "if", "property", "macro_arg", "element",
                                   "include", "arg"])
def test_eval_runs_nothing_wherever_it_sits(tmp_path, capsys, where):
    marker = tmp_path / "MARKER"
    body, _ = _codes(marker)["open"]
    f = _file(tmp_path, body, where)
    extra = ["--xacro-arg", f"c:={body}"] if where == "arg" else []
    _refused(capsys, ["info", str(f), *extra])
    assert not marker.exists()
    main(["info", str(f), *extra, "--trust-xacro"])
    capsys.readouterr()
    assert marker.exists()


def test_the_headline_payload_written_as_is(tmp_path, capsys):
    """``$(eval __import__('os').system(...))`` typed straight into an attribute and into text."""
    marker = tmp_path / "MARKER"
    sub = f"$(eval __import__('os').system('touch {marker}'))"
    f = tmp_path / "x.urdf.xacro"
    f.write_text(HEAD + f"<xacro:property name='p'>{_attr(sub)}</xacro:property>"
                 + LINKS.format(z=_attr(sub), name="l1") + "</robot>\n")
    for argv in (["info", str(f)], ["index", str(f)]):
        _refused(capsys, argv)
        assert not marker.exists()


def test_every_command_that_opens_a_xacro_runs_nothing(tmp_path, capsys):
    marker = tmp_path / "MARKER"
    body, _ = _codes(marker)["open"]
    f = _file(tmp_path, body)
    design = tmp_path / "d.toml"
    design.write_text(f'model = "{f.name}"\nname = "d"\n[[links]]\nlink = 1\nfree = ["mass"]\nmass = [0.5, 2]\n')
    for argv in (["info", str(f)], ["index", str(f)], ["dynamics", str(f), "--q", "0"],
                 ["equations", str(f), "--format", "python", "-o", str(tmp_path / "eq.py")],
                 ["baseparams", str(f)], ["view", str(f), "--out", str(tmp_path / "v.html")],
                 ["export", str(f), "--output", str(tmp_path / "x.xml")],
                 ["optimize", str(design), "--out", str(tmp_path / "o"), "--no-plots"]):
        line = _refused(capsys, argv)
        assert not marker.exists(), argv
        assert "x.urdf.xacro" in line and "'$(eval open(" in line and "--trust-xacro" in line, (argv, line)
    assert not any((tmp_path / n).exists() for n in ("eq.py", "v.html", "x.xml", "o"))
