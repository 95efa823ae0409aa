"""Hostile inputs, one table per class (issue 33): each case ends with exit status 2 and one
line last on stderr naming the problem, no traceback, no output written and no code run; or,
where the input is legitimate, with the right result."""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from linearity.cli.main import main

ROOT = Path(__file__).resolve().parents[1]


def _one_line(capsys, argv: list[str], rc: int = 2) -> str:
    got = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert got == rc, err
    assert err and err[-1].startswith("linearity: error: ") and not any("Traceback" in e for e in err)
    return err[-1]


# ---------------------------------------------------------------------- tampered design folders
@pytest.fixture
def folder(design_dir, tmp_path):
    """A copy of a solved design folder, to tamper with."""
    out = tmp_path / "d"
    shutil.copytree(design_dir, out)
    return out


def _tamper(folder: Path, **fields) -> Path:
    rp = folder / "report.json"
    rep = json.loads(rp.read_text())
    for k, v in fields.items():
        if v is None:
            rep.pop(k, None)
        else:
            rep[k] = v
    rp.write_text(json.dumps(rep))
    return rp


@pytest.mark.parametrize("field,value", [("model_source", 5), ("model_source", ["a"]), ("model", 3.5),
                                         ("design", {"a": 1}), ("locked", "j1"), ("locked", [1]),
                                         ("gravity", "down"), ("gravity", [0, 0]), ("urdf", [1]),
                                         ("spec", 7), ("urdf", {"path": 5})])
def test_report_fields_of_the_wrong_type_are_one_line(folder, tmp_path, capsys, field, value):
    _tamper(folder, **{field: value})
    for cmd in (["view", str(folder), "--out", str(tmp_path / "v.png")],
                ["export", str(folder), "--mjcf", str(tmp_path / "x.xml")]):
        line = _one_line(capsys, cmd)
        assert "report.json" in line and field.split(".")[0] in line
    assert not (tmp_path / "v.png").exists() and not (tmp_path / "x.xml").exists()


def test_a_model_source_xacro_never_runs_without_trust(folder, tmp_path, capsys):
    marker = tmp_path / "MARKER"
    evil = folder / "evil.urdf.xacro"
    evil.write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="e"><link name="'
                    "${(lambda: ().__class__)()}" f'"/><link name="$(eval open(\'{marker}\', \'w\'))"/></robot>')
    for src in (str(evil), "evil.urdf.xacro"):
        _tamper(folder, model_source=src)
        assert main(["view", str(folder), "--out", str(tmp_path / "v.html")]) == 0
        err = capsys.readouterr().err
        assert "not expanded without --trust-xacro" in err and not marker.exists()


@pytest.mark.parametrize("src", ["/etc/passwd", "../outside.urdf", "fifo.urdf"])
def test_a_model_source_outside_the_folder_or_special_is_left_out(folder, tmp_path, capsys, src):
    (tmp_path / "outside.urdf").write_text((ROOT / "models" / "planar_3r.urdf").read_text())
    if src == "fifo.urdf":
        os.mkfifo(folder / "fifo.urdf")
    _tamper(folder, model_source=src, model="planar_3r_x")
    assert main(["view", str(folder), "--out", str(tmp_path / "v.png")]) == 0   # a FIFO would hang
    err = capsys.readouterr().err
    assert "neither a regular file inside the folder nor a known model" in err


def test_a_known_model_and_a_file_inside_the_folder_are_used(folder, tmp_path):
    from linearity.design.folder import load_design_folder
    assert load_design_folder(folder).robot_before is not None           # the shipped odtu_aselsan
    shutil.copy(ROOT / "models" / "odtu_aselsan.urdf", folder / "before.urdf")
    _tamper(folder, model_source="before.urdf", model="renamed")
    assert load_design_folder(folder).robot_before is not None


# ---------------------------------------------------------------------- terminal controls
CONTROLS = ["\x1b]0;owned\x07", "\x1b[2J", "\x9b2J", "a\x7fb", "\u202eevil", "x\rY", "\x00z"]


@pytest.mark.parametrize("bad", CONTROLS)
def test_control_characters_never_reach_the_terminal(tmp_path, capsys, bad):
    from linearity._util.text import printable
    shown = printable(bad)
    assert not any(c in shown for c in "\x1b\x07\x9b\x7f\u202e\r\x00")
    urdf = (ROOT / "models" / "planar_3r.urdf").read_text().replace('name="joint1"', f'name="j{bad}"', 1)
    urdf = urdf.replace("\x00", "")            # XML cannot hold NUL: the rest still can
    f = tmp_path / "r.urdf"
    f.write_text(urdf.replace('<joint name="', '<joint name="', 1))
    main(["info", str(f)])
    out = capsys.readouterr()
    for stream in (out.out, out.err):
        assert not any(c in stream for c in "\x1b\x07\x9b\x7f\u202e\r\x00")
    line = _one_line(capsys, ["info", str(tmp_path / f"missing{bad}.urdf")])
    assert not any(c in line for c in "\x1b\x07\x9b\x7f\u202e\r\x00")


def test_a_toml_key_with_escapes_is_shown_escaped(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text('[[spring]]\n"k\\u001b]0;x\\u0007" = 1\n')
    line = _one_line(capsys, ["info", "planar_3r", "--springs", str(f)])
    assert "\x1b" not in line and "\x07" not in line


# ---------------------------------------------------------------------- encodings
@pytest.mark.parametrize("env", [{"LC_ALL": "C", "PYTHONUTF8": "0"}, {"PYTHONIOENCODING": "latin-1"},
                                 {"PYTHONIOENCODING": "ascii"}])
def test_a_terminal_that_cannot_encode_gets_replacement_characters(env):
    e = {**os.environ, **env}
    e.pop("PYTHONUTF8", None) if "PYTHONUTF8" not in env else None
    for argv in (["info", "planar_3r"], ["info", "nosuchmodel_µ²"]):
        p = subprocess.run([sys.executable, "-m", "linearity", *argv], capture_output=True, env=e, timeout=120)
        assert b"Traceback" not in p.stderr and b"UnicodeEncodeError" not in p.stderr
        assert p.returncode in (0, 2)


# ---------------------------------------------------------------------- generated code and pages
PY_PAYLOAD = 'q"""[:0]+str(__import__("os").system("touch {m}"))[:0]+"""\\'


def _planar(tmp_path: Path, name: str, joint: str = "joint1", link: str | None = None) -> Path:
    text = (ROOT / "models" / "planar_3r.urdf").read_text()
    import html as h
    text = text.replace('"joint1"', f'"{h.escape(joint, quote=True)}"')
    if link is not None:
        text = text.replace('"link1"', f'"{h.escape(link, quote=True)}"')
    f = tmp_path / f"{name}.urdf"
    f.write_text(text)
    return f


def test_generated_python_and_c_hold_hostile_names_as_text(tmp_path, capsys):
    import ast
    marker = tmp_path / "MARKER"
    from linearity.dynamics.ld.printing import c_comment_text, c_identifier, py_doc_text
    for name in (PY_PAYLOAD.format(m=marker), "a\\N{x}\"\"\"", "x\x00\x1b\u2028y'''", '"""'):
        src = f'"""H of {py_doc_text(name)} (x)."""\nimport math\n'
        tree = ast.parse(src)
        assert ast.get_docstring(tree, clean=False) == f"H of {name} (x)."
        comment = f"/* {c_comment_text(name + '*/ system(1); /*')} */"
        assert comment.count("*/") == 1 and comment.isascii()
        assert re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", c_identifier(name))
    f = _planar(tmp_path, PY_PAYLOAD.format(m=marker).replace("/", "_"))
    out = tmp_path / "eq.py"
    assert main(["equations", str(f), "--format", "python", "-o", str(out)]) == 0
    code = out.read_text()
    ast.parse(code)
    exec(compile(code, str(out), "exec"), {})          # importing the module runs nothing else
    assert not marker.exists()


def _scripts(page: str) -> list[str]:
    from html.parser import HTMLParser

    class P(HTMLParser):
        def __init__(self):
            super().__init__()
            self.scripts, self.inside = [], False

        def handle_starttag(self, tag, attrs):
            if tag == "script":
                self.inside = True
                self.scripts.append("")

        def handle_endtag(self, tag):
            if tag == "script":
                self.inside = False

        def handle_data(self, data):
            if self.inside:
                self.scripts[-1] += data
    p = P()
    p.feed(page)
    return p.scripts


@pytest.mark.parametrize("joint", ["<!--<script>", "</script><script>alert(1)</script>", "a&amp;b\u2028c",
                                   "]]></x>", "'\"`${x}`"])
def test_the_html_view_keeps_its_script_with_hostile_names(tmp_path, capsys, joint):
    f = _planar(tmp_path, "r", joint=joint, link=joint + "L")
    out = tmp_path / "v.html"
    assert main(["view", str(f), "--out", str(out), "--no-meshes"]) == 0
    scripts = _scripts(out.read_text())
    assert len(scripts) == 2 and scripts[1].strip().startswith("new LinearityViewer(")
    assert scripts[1].strip().endswith(");")
    data = scripts[1].strip()[len("new LinearityViewer(document.getElementById(\"lv\"), "):-2]
    assert json.loads(data)["joints"][0] == joint


def test_springs_toml_comments_hold_hostile_names(tmp_path):
    import tomllib

    import numpy as np

    from linearity.design.pipeline import springs_header
    from linearity.model.springs import Spring, dumps_springs
    sp = Spring(link=2, point_prev=np.array([0.0, 0.1, 0.0]), point=np.array([0.0, 0.0, 0.2]),
                stiffness=100.0, free_length=0.05)
    for name in ("a\x7fb\x1b[2J", "x\ny = 1\n[evil]", "q\r\"\"\"", "\u009b2J"):
        text = dumps_springs([sp], header=springs_header(name, name, f"{name}.urdf"))
        data = tomllib.loads(text)
        assert list(data) == ["spring"] and data["spring"][0]["link"] == 2


def test_mjcf_holds_hostile_names(tmp_path, capsys):
    mujoco = pytest.importorskip("mujoco")
    name = "a\"<b>&'c\u009b"
    f = _planar(tmp_path, "r", joint=name, link=name + "L")
    out = tmp_path / "r.xml"
    assert main(["export", str(f), "--mjcf", str(out), "--no-meshes"]) == 0
    m = mujoco.MjModel.from_xml_path(str(out))
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name + "L") >= 0
