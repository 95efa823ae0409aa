"""A .xacro is code: the allow-list evaluator refuses escapes, reads only regular files under
the model's folders, stops bombs while it expands, and gives the URDF xacro itself gives."""
from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from linearity.cli.main import main

xacro = pytest.importorskip("xacro")

ROOT = Path(__file__).resolve().parents[2]
HEAD = '<?xml version="1.0"?>\n<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="r">\n'
BODY = ('<link name="base"/>\n<link name="l1"><inertial><origin xyz="0 0 {z}"/><mass value="1"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>\n'
        '<joint name="{jn}" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n')


def _xacro(folder: Path, z: str = "0.1", extra: str = "", name: str = "x.urdf.xacro", jn: str = "j1") -> Path:
    f = folder / name
    f.write_text(HEAD + extra + BODY.format(z=z, jn=jn) + "</robot>\n")
    return f


def _run(capsys, *argv: str) -> tuple[int, list[str]]:
    rc = main(list(argv))
    err = capsys.readouterr().err.strip().splitlines()
    return rc, err


def _escape_expr(marker: Path) -> list[str]:
    """Payloads that run ``touch marker`` under xacro's own evaluation (or read a file)."""
    m = str(marker)
    return [
        # the audit's payload: a lambda hides the double-underscore names from xacro's check
        "(lambda: [c for c in ().__class__.__base__.__subclasses__() if c.__name__=='catch_warnings']"
        f"[0]()._module.__builtins__['__import__']('os').system('touch {m}'))()",
        # a comprehension over a generator's frame
        f"[g.gi_frame.f_globals for g in [(x for x in [1])]][0]['os'].system('touch {m}')",
        # attribute access on a plain value
        "(1).real.conjugate",
        # a call of a function that is not on the list
        "python.type(1)",
        "python.vars()",
        # xacro's own file reader at a system file
        "xacro.load_yaml('/etc/passwd')",
        "load_yaml('/etc/passwd')",
        # string formatting reaching attributes
        "'{0.__class__}'.format(1)",
        "dict.fromkeys([1])",
        "python.map(str, [1])",
        "math.factorial(100000)",
    ]


@pytest.mark.parametrize("k", range(11))
def test_escapes_are_one_line_and_run_nothing(tmp_path, capsys, k):
    marker = tmp_path / "MARKER"
    expr = _escape_expr(marker)[k]
    f = _xacro(tmp_path, z="${" + expr.replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;") + "}")
    rc, err = _run(capsys, "info", str(f))
    assert rc == 2 and err and err[-1].startswith("linearity: error: ")
    assert "Traceback" not in "\n".join(err) and not marker.exists()
    assert "x.urdf.xacro" in err[-1] and ("--trust-xacro" in err[-1] or "not defined" in err[-1]
                                          or "outside" in err[-1])
    assert "root:" not in err[-1]      # /etc/passwd is never printed


def test_the_audit_payload_runs_only_with_trust_xacro(tmp_path, capsys):
    marker = tmp_path / "MARKER"
    expr = _escape_expr(marker)[0]
    f = _xacro(tmp_path, z="${" + expr.replace("&", "&amp;").replace("<", "&lt;") + "}")
    for argv in (["info", str(f)], ["index", str(f)]):
        rc, err = _run(capsys, *argv)
        assert rc == 2 and "--trust-xacro" in err[-1] and not marker.exists()
    rc, err = _run(capsys, "info", str(f), "--trust-xacro")
    assert marker.exists()                 # what --trust-xacro means: the file's Python runs


@pytest.mark.parametrize("sub", ["$(env HOME)", "$(optenv HOME x)", "$(cwd)",
                                 "$(eval __import__('os'))", "$(eval [x for x in 'ab'])"])
def test_substitutions_outside_the_list_are_refused(tmp_path, capsys, sub):
    f = _xacro(tmp_path, z="0", jn=sub)
    rc, err = _run(capsys, "info", str(f))
    assert rc == 2 and len(err) == 1 and "x.urdf.xacro" in err[-1]


def test_allowed_expressions_give_their_values(tmp_path):
    from linearity.model.packages import expand_xacro
    props = ('<xacro:property name="a" value="0.25"/><xacro:property name="s" value="link"/>'
             '<xacro:property name="cfg" value="${dict(k=[1, 2, 3])}"/>'
             '<xacro:arg name="m" default="2"/>')
    exprs = {"${a*2 + 1}": 1.5, "${pi/2}": np.pi / 2, "${math.cos(0) - radians(180)/pi}": 0.0,
             "${-a**2}": -0.0625, "${7 // 2 % 3}": 0.0, "${1 if a &gt; 0.2 else 2}": 1.0,
             "${a == 0.25 and not False}": None, "${len(s + '_x')}": 6.0,
             "${cfg['k'][1:][0]}": 2.0, "${float(xacro.arg('m')) * 2}": 4.0,
             "$(arg m)": 2.0, "${python.abs(-3) + min(1, 2) + max([1, 5]) + round(2.6)}": 12.0,
             "${'%s' % 3}": 3.0, "${int(s.upper() == 'LINK')}": 1.0, "$(eval m * 2)": 4.0}
    for expr, want in exprs.items():
        f = _xacro(tmp_path, z=expr, extra=props)
        root = ET.fromstring(expand_xacro(f))
        got = root.find("link/inertial/origin").get("xyz").split()[2]
        if want is None:
            assert got == "True"
        else:
            assert float(got) == pytest.approx(want, abs=1e-12), expr


# ---------------------------------------------------------------------- file reads
def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("case", ["fifo_include", "fifo_yaml", "outside_include", "outside_yaml",
                                  "symlink_out", "etc_passwd_include", "find_escape"])
def test_file_reads_only_regular_files_in_the_model_folders(tmp_path, capsys, case):
    model = tmp_path / "pkg"
    model.mkdir()
    outside = tmp_path / "secret"
    outside.mkdir()
    (outside / "a.yaml").write_text("k: 1\n")
    (outside / "inc.xacro").write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro"/>')
    extra = {
        "fifo_include": f'<xacro:include filename="{_fifo(model / "f.xacro")}"/>' if case == "fifo_include" else "",
        "fifo_yaml": '<xacro:property name="y" value="${xacro.load_yaml(\'f.yaml\')}"/>',
        "outside_include": f'<xacro:include filename="{outside / "inc.xacro"}"/>',
        "outside_yaml": f'<xacro:property name="y" value="${{xacro.load_yaml(\'{outside / "a.yaml"}\')}}"/>',
        "symlink_out": '<xacro:include filename="link.xacro"/>',
        "etc_passwd_include": '<xacro:include filename="/etc/passwd"/>',
        "find_escape": '<xacro:include filename="$(find etc)/passwd"/>',
    }[case]
    if case == "fifo_yaml":
        _fifo(model / "f.yaml")
        extra += '<xacro:property name="z" value="${y}"/>'
    if case == "outside_yaml":
        extra += '<xacro:property name="z" value="${y}"/>'
    if case == "symlink_out":
        (model / "link.xacro").symlink_to(outside / "inc.xacro")
    f = _xacro(model, z="${z}" if "yaml" in case else "0", extra=extra)
    rc, err = _run(capsys, "info", str(f))        # a FIFO would block here: the test would hang
    assert rc == 2 and len(err) == 1, err
    assert ("outside" in err[-1] or "FIFO" in err[-1] or "not found" in err[-1]), err[-1]
    assert "root:" not in err[-1]


def test_includes_and_yaml_inside_the_folders_are_read(tmp_path, capsys):
    from linearity.model.robot import load_robot
    model = tmp_path / "pkg"
    (model / "urdf").mkdir(parents=True)
    (model / "config").mkdir()
    (model / "config" / "l.yaml").write_text("link: {z: 0.3}\nangle: !degrees 90\n")
    extra = ('<xacro:property name="c" value="${xacro.load_yaml(\'../config/l.yaml\')}"/>')
    f = _xacro(model / "urdf", z="${c.link.z + c['angle'] - pi/2}", extra=extra)
    r = load_robot(str(f))
    assert float(r.pi[6]) == pytest.approx(0.0) and float(r.pi[8]) == pytest.approx(0.3)


# ---------------------------------------------------------------------- bombs
def _nested_macros(levels: int, fan: int) -> str:
    out = ['<xacro:macro name="m0"><link name="x"/></xacro:macro>']
    for i in range(1, levels + 1):
        out.append(f'<xacro:macro name="m{i}">' + f"<xacro:m{i - 1}/>" * fan + "</xacro:macro>")
    return "".join(out) + f"<xacro:m{levels}/>"


def test_bombs_stop_during_expansion_with_the_estimate(tmp_path, capsys):
    import time
    cases = {
        "macros": _nested_macros(6, 10),                       # 10^6 links
        "wide": _nested_macros(3, 100),                        # 10^6 links, 3 levels
        "doubling": '<xacro:property name="p0" value="xxxxxxxxxxxxxxxx"/>' + "".join(
            f'<xacro:property name="p{i}" value="${{p{i - 1}}}${{p{i - 1}}}"/>' for i in range(1, 41))
            + '<link name="${p40}"/>',
        "doubling_expr": '<xacro:property name="q0" value="${\'ab\'}"/>' + "".join(
            f'<xacro:property name="q{i}" value="${{q{i - 1} + q{i - 1}}}"/>' for i in range(1, 41))
            + '<link name="${q40}"/>',
        "repeat": '<link name="${\'a\' * 10**10}"/>',
        "power": '<link name="${9**9**9}"/>',
        "recursion": '<xacro:macro name="r"><xacro:r/></xacro:macro><xacro:r/>',
        "counted": '<xacro:macro name="r" params="n"><xacro:if value="${n > 0}"><link name="a"/>'
                   '<xacro:r n="${n - 1}"/><xacro:r n="${n - 1}"/></xacro:if></xacro:macro><xacro:r n="40"/>',
        "range": '<link name="${len(python.range(10**12))}"/>',
    }
    for name, extra in cases.items():
        f = _xacro(tmp_path, extra=extra, name=f"{name}.urdf.xacro")
        t = time.perf_counter()
        rc, err = _run(capsys, "info", str(f))
        assert rc == 2 and len(err) == 1 and f"{name}.urdf.xacro" in err[-1], (name, err)
        assert time.perf_counter() - t < 30, name                # seconds, on a loaded machine
        if name in ("macros", "wide"):
            est = int(re.search(r"about ([\d,]+) elements", err[-1]).group(1).replace(",", ""))
            assert 10 ** 6 <= est <= 3 * 10 ** 6 and "cap of 20,000" in err[-1], err[-1]


def test_deep_includes_stop(tmp_path, capsys):
    for i in range(30):
        (tmp_path / f"i{i}.xacro").write_text(
            f'<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:include filename="i{i + 1}.xacro"/></robot>')
    (tmp_path / "i30.xacro").write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro"/>')
    f = _xacro(tmp_path, extra='<xacro:include filename="i0.xacro"/>')
    rc, err = _run(capsys, "info", str(f))
    assert rc == 2 and len(err) == 1 and "nested more than 20 deep" in err[-1]
    (tmp_path / "self.xacro").write_text(
        '<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:include filename="self.xacro"/></robot>')
    f = _xacro(tmp_path, extra='<xacro:include filename="self.xacro"/>')
    rc, err = _run(capsys, "info", str(f))
    assert rc == 2 and len(err) == 1 and "includes itself" in err[-1]


# ---------------------------------------------------------------------- same URDF as xacro
def _numbers(urdf: str) -> dict[str, list]:
    """Every element's attributes (numbers parsed) keyed by path, for a tolerant comparison."""
    out: dict[str, list] = {}
    root = ET.fromstring(urdf)
    for el in root.iter():
        for k, v in sorted(el.attrib.items()):
            parts = v.split()
            try:
                val: object = [float(p) for p in parts]
            except ValueError:
                val = v
            out.setdefault(f"{el.tag}.{k}", []).append(val)
    return out


def _xacro_files() -> list[Path]:
    files = sorted((ROOT / "models" / "xacro").rglob("*.urdf.xacro"))
    try:
        import example_robot_data  # noqa: F401
        from example_robot_data.robots_loader import getModelPath
        erd = Path(getModelPath("hector_description/robots/quadrotor_base.urdf.xacro"))
        files += sorted(erd.rglob("*.xacro"))
    except Exception:  # noqa: BLE001 - example-robot-data is optional here
        pass
    return files


@pytest.mark.parametrize("path", _xacro_files(), ids=lambda p: p.name)
def test_allow_list_gives_the_urdf_xacro_gives(path):
    from linearity.model.packages import expand_xacro
    try:
        trusted = expand_xacro(path, trust=True)
    except Exception as e:  # noqa: BLE001 - a file xacro itself cannot expand is not a comparison
        pytest.skip(f"xacro itself fails: {e}")
    safe = expand_xacro(path, trust=False)
    a, b = _numbers(trusted), _numbers(safe)
    assert a.keys() == b.keys()
    for k in a:
        for x, y in zip(a[k], b[k], strict=True):
            if isinstance(x, list):
                np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-15)
            else:
                assert x == y
    assert len(re.findall("<link", safe)) == len(re.findall("<link", trusted))


RICH = HEAD + """
  <xacro:arg name="use_tool" default="true"/>
  <xacro:property name="L" value="${0.3 + 0.05*2}"/>
  <xacro:property name="limits" value="${dict(lo=-radians(170), hi=math.radians(170))}"/>
  <xacro:property name="cfg" value="${xacro.load_yaml('cfg.yaml')}"/>
  <xacro:macro name="seg" params="name parent *origin mass:=1.5 ln:=0.2">
    <link name="${name}"><inertial><origin xyz="0 0 ${ln/2}" rpy="0 ${pi/2 if mass &gt; 1 else 0} 0"/>
      <mass value="${mass}"/><inertia ixx="${mass*ln**2/12}" ixy="0" ixz="0" iyy="${mass*ln**2/12}"
      iyz="0" izz="${1e-4*mass}"/></inertial></link>
    <joint name="${name}_joint" type="revolute"><parent link="${parent}"/><child link="${name}"/>
      <xacro:insert_block name="origin"/><axis xyz="0 0 1"/>
      <limit lower="${limits['lo']}" upper="${limits['hi']}" effort="${cfg.effort[0]}" velocity="${cfg['vel']}"/>
    </joint>
  </xacro:macro>
  <link name="base"/>
  <xacro:seg name="a" parent="base"><origin xyz="0 0 ${L}" rpy="0 0 ${math.atan2(1, 1)}"/></xacro:seg>
  <xacro:seg name="b" parent="a" mass="${2.5 * cfg.scale}" ln="${L*0.75}"><origin xyz="0 0 ${L}"/></xacro:seg>
  <xacro:if value="$(arg use_tool)">
    <xacro:seg name="tool" parent="b" mass="0.5"><origin xyz="0 0 ${round(L*0.75, 3)}"/></xacro:seg>
  </xacro:if>
  <xacro:unless value="${len('ab') == 2}"><link name="never"/></xacro:unless>
</robot>
"""


def test_allow_list_matches_xacro_on_a_feature_rich_file(tmp_path):
    from linearity.model.packages import expand_xacro
    (tmp_path / "cfg.yaml").write_text("effort: [12.5, 3]\nvel: 2.0\nscale: !millimeters 1000\n")
    f = tmp_path / "rich.urdf.xacro"
    f.write_text(RICH)
    a, b = (_numbers(expand_xacro(f, trust=t)) for t in (True, False))
    assert a.keys() == b.keys() and len(a["link.name"]) == 4
    for k in a:
        for x, y in zip(a[k], b[k], strict=True):
            if isinstance(x, list):
                np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-15)
            else:
                assert x == y
