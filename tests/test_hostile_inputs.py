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
                ["export", str(folder), "--output", str(tmp_path / "x.xml")]):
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
    assert main(["export", str(f), "--output", str(out), "--no-meshes"]) == 0
    m = mujoco.MjModel.from_xml_path(str(out))
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name + "L") >= 0


# ---------------------------------------------------------------------- bounded work
def _npz_bomb(path: Path, rows: int) -> Path:
    """A small .npz whose arrays inflate to ``rows`` × 8 bytes each (zeros compress well)."""
    import zipfile

    import numpy as np
    header = {"descr": "<f8", "fortran_order": False, "shape": (rows,)}
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for name in ("t", "q1", "tau1"):
            with z.open(f"{name}.npy", "w", force_zip64=True) as f:
                np.lib.format.write_array_header_1_0(f, header)
                chunk = bytes(8 * 1024 * 1024)
                for _ in range(rows * 8 // len(chunk)):
                    f.write(chunk)
    return path


@pytest.mark.slow
def test_an_npz_bomb_is_refused_from_its_headers(tmp_path, capsys, monkeypatch):
    from linearity.dynamics import guard
    from linearity.identification.logfiles import read_table
    f = _npz_bomb(tmp_path / "bomb.npz", 64 * 1024 * 1024)     # 3 × 512 MB inflated, about 1.5 MB on disk
    assert f.stat().st_size < 5e6
    raw = f.read_bytes()
    assert guard.npz_bytes(raw, f) == 3 * 8 * 64 * 1024 * 1024
    monkeypatch.setattr(guard, "default_limit", lambda: 1024 ** 3)   # 1 GB: the estimate is 6 GB
    with pytest.raises(guard.ResourceError, match=r"bomb\.npz .*holding 1\.5 GB of arrays.*--force"):
        read_table(f)
    line = _one_line(capsys, ["identify", "planar_3r", "--data", str(f)])
    assert "bomb.npz" in line and "--force" in line


@pytest.mark.parametrize("text", ["a" + ".a" * 120_000 + " = 1", "x = " + "[" * 5000 + "]" * 5000,
                                  "x = " + "{a = " * 200 + "1" + "}" * 200, "[t" + ".u" * 500 + "]"])
def test_deep_toml_is_refused_before_parsing(tmp_path, capsys, text):
    import time
    f = tmp_path / "s.toml"
    f.write_text(text)
    t = time.perf_counter()
    for argv in (["info", "planar_3r", "--springs", str(f)], ["optimize", str(f)]):
        line = _one_line(capsys, argv)
        assert "nested more than 64 levels" in line and "s.toml" in line
    assert time.perf_counter() - t < 10


def test_a_large_toml_is_refused_without_force(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text("# x\n" * (1_200_000))
    line = _one_line(capsys, ["info", "planar_3r", "--springs", str(f)])
    assert "over the cap of 4 MB for TOML" in line


def test_a_huge_or_special_mesh_is_a_warning_naming_it(tmp_path, capsys, monkeypatch):
    from linearity.present.view import meshes
    monkeypatch.setattr(meshes, "MAX_MESH_BYTES", 1000)
    text = (ROOT / "models" / "planar_3r.urdf").read_text()
    from linearity.present.export.geometry import stl_bytes
    (tmp_path / "big.stl").write_bytes(stl_bytes(*meshes.box([0.1, 0.1, 0.1])) * 10)
    os.mkfifo(tmp_path / "fifo.stl")
    for mesh in ("big.stl", "fifo.stl"):
        f = tmp_path / f"r_{mesh}.urdf"
        f.write_text(text.replace('<link name="link1">',
                                  f'<link name="link1"><visual><geometry><mesh filename="{mesh}"/></geometry>'
                                  "</visual>", 1))
        assert main(["view", str(f), "--out", str(tmp_path / "v.png")]) == 0     # a FIFO would hang
        err = capsys.readouterr().err
        assert mesh in err and ("over the cap" in err or "not found" in err)


@pytest.mark.parametrize("geom,what", [('<mesh filename="nan.stl"/>', "nan.stl"),
                                       ('<mesh filename="ok.stl" scale="1e300 1e300 1e300"/>', "ok.stl"),
                                       ('<box size="1e300 1 1"/>', "box"), ('<sphere radius="1e300"/>', "sphere")])
def test_non_finite_or_huge_geometry_is_left_out_of_pictures(tmp_path, capsys, geom, what):
    stl = ("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex {x} 0 0\nvertex 0 1 0\nendloop\n"
           "endfacet\nendsolid x\n")
    (tmp_path / "nan.stl").write_text(stl.format(x="nan"))
    (tmp_path / "ok.stl").write_text(stl.format(x="0.5"))
    text = (ROOT / "models" / "planar_3r.urdf").read_text()
    f = tmp_path / "r.urdf"
    f.write_text(text.replace('<link name="link1">', f'<link name="link1"><visual><geometry>{geom}</geometry>'
                              "</visual>", 1))
    for out in ("v.png", "v.html"):
        assert main(["view", str(f), "--out", str(tmp_path / out)]) == 0
        err = capsys.readouterr().err
        assert "link link1" in err and what in err and "left out of the picture" in err
    assert "Infinity" not in (tmp_path / "v.html").read_text() and "NaN" not in (tmp_path / "v.html").read_text()


# ---------------------------------------------------------------------- failing writes, environment
def test_a_write_past_ulimit_f_names_the_output(tmp_path):
    # no bytecode is written by the child: a cache file cut at the limit would break later imports
    code = ("import sys; sys.dont_write_bytecode = True; import resource; "
            "resource.setrlimit(resource.RLIMIT_FSIZE, (2000, 2000)); "
            "from linearity.cli.main import main; sys.exit(main(sys.argv[1:]))")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPYCACHEPREFIX"} | {"PYTHONDONTWRITEBYTECODE": "1"}
    for argv, name in ((["export", "planar_3r", "--output", str(tmp_path / "a.xml")], "a.xml"),
                       (["view", "planar_3r", "--out", str(tmp_path / "v.png")], "v.png")):
        p = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, timeout=300,
                           env=env)
        err = p.stderr.strip().splitlines()
        assert p.returncode == 2 and err[-1].startswith("linearity: error: cannot write") and name in err[-1], err
        assert "Traceback" not in p.stderr and not (tmp_path / name).exists()


def test_a_full_disk_on_an_export_mesh_names_it(tmp_path, capsys, monkeypatch):
    import errno
    real = Path.write_bytes

    def full(self, data):
        if self.suffix == ".stl":
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(self, data)
    f = _planar(tmp_path, "m")
    from linearity.present.export.geometry import stl_bytes
    from linearity.present.view.meshes import box
    (tmp_path / "m.stl").write_bytes(stl_bytes(*box([0.05, 0.05, 0.2])))
    f.write_text(f.read_text().replace('<link name="link1">', '<link name="link1"><visual><geometry>'
                                       '<mesh filename="m.stl"/></geometry></visual>', 1))
    monkeypatch.setattr(Path, "write_bytes", full)
    line = _one_line(capsys, ["export", str(f), "--output", str(tmp_path / "a.xml")])
    assert "cannot write --output mesh" in line and "m.stl" in line and "No space left" in line
    assert not (tmp_path / "a.xml").exists() and not (tmp_path / "a_meshes").exists()


def test_a_bogus_mpl_backend_falls_back_to_agg(tmp_path):
    p = subprocess.run([sys.executable, "-m", "linearity", "view", "planar_3r", "--out", str(tmp_path / "v.png")],
                       capture_output=True, text=True, timeout=300, env={**os.environ, "MPLBACKEND": "bogus"})
    assert p.returncode == 0 and "MPLBACKEND=bogus is not a matplotlib backend; using Agg" in p.stderr
    assert (tmp_path / "v.png").is_file()


def test_no_temporary_folder_is_needed_to_load_a_model(tmp_path, monkeypatch):
    import tempfile

    from linearity.model.robot import load_robot

    def none(*a, **k):
        raise FileNotFoundError("No usable temporary directory found")
    monkeypatch.setattr(tempfile, "TemporaryFile", none)
    monkeypatch.setattr(tempfile, "mkstemp", none)
    assert load_robot("planar_3r").n == 3


# ---------------------------------------------------------------------- non-Dask addresses
def _fake_server(mode: str) -> str:
    """A local TCP server that accepts and then stays silent, answers HTTP or sends garbage."""
    import socket
    import threading
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen(8)
    held = []

    def run():
        while True:
            c, _ = s.accept()
            held.append(c)                     # kept open: the peer never hears a close
            if mode == "http":
                c.sendall(b"HTTP/1.1 200 OK\r\nContent-Length: 2\r\n\r\nok")
            elif mode == "garbage":
                c.sendall(b"\x00\xff" * 5000)
    threading.Thread(target=run, daemon=True).start()
    return f"tcp://127.0.0.1:{s.getsockname()[1]}"


@pytest.mark.parametrize("mode,words", [("silent", "no answer within 1 s"),
                                        ("http", "not in Dask's protocol"),
                                        ("garbage", "not in Dask's protocol")])
def test_a_peer_that_is_no_dask_scheduler_is_one_line_within_the_timeout(mode, words):
    import time

    from linearity._util.errors import UserError
    from linearity._util.parallel import dask_client
    pytest.importorskip("distributed")
    addr = _fake_server(mode)
    t = time.perf_counter()
    with pytest.raises(UserError, match=words) as e:
        dask_client(addr, timeout=1.0)
    assert time.perf_counter() - t < 8 and "\n" not in str(e.value)        # s; was past 90 s


@pytest.mark.parametrize("content,words", [(b"{}", '"address" is missing'), (b'{"address": 5}', '"address" is 5'),
                                           (b"[1, 2]", "not a Dask scheduler file"),
                                           (b"\x00\xff\xfe garbage", "not a Dask scheduler file"),
                                           (b"not json", "not a Dask scheduler file"),
                                           (b'{"address": "http://x:80/"}', "not a scheduler address")])
def test_a_bad_scheduler_file_is_one_line(tmp_path, capsys, content, words):
    pytest.importorskip("distributed")
    f = tmp_path / "scheduler.json"
    f.write_bytes(content)
    line = _one_line(capsys, ["sweep", "planar_3r", "--param", "M3", "--values", "0:1:0.5", "--kp", "1,1,1",
                              "--kv", "1,1,1", "--duration", "0.1", "--scheduler", str(f)])
    assert words in line and "scheduler" in line


def test_a_garbage_server_through_the_cli(capsys):
    """(A scheduler without workers: tests/cli/test_scheduler_errors.py.)"""
    pytest.importorskip("distributed")
    argv = ["sweep", "planar_3r", "--param", "M3", "--values", "0:1:0.5", "--kp", "1,1,1", "--kv", "1,1,1",
            "--duration", "0.1", "--scheduler"]
    assert "not in Dask's protocol" in _one_line(capsys, [*argv, _fake_server("garbage")])
