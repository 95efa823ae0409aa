"""Bad input on the command line, table-driven: every row must give exit status 2, a last
stderr line ``linearity…: error: …`` that names the problem, and leave no file behind.

To add a case, append a :class:`Case` to ``CASES``: ``argv`` may use ``{d}`` for the test's
scratch folder (the working directory of the run) and names files from ``files``, a dict
``name → str | bytes | DIR | FIFO`` written before the run.  ``needle`` is a regular
expression searched in the last stderr line.  Runs are in-process (``linearity.cli.main.main``)."""
from __future__ import annotations

import os
import re
from dataclasses import dataclass, field

import pytest
from _support import ROOT

from linearity.cli.main import main

DIR, FIFO = object(), object()
P3R = (ROOT / "models" / "planar_3r.urdf").read_text()
J2_LIMIT = 'lower="-3.141592653589793" upper="3.141592653589793" effort="30.0"'


def urdf(old: str, new: str) -> str:
    assert old in P3R, old
    return P3R.replace(old, new, 1)


def design(extra: str, links: str = '[[links]]\nlink = 2\nfree = ["mass"]\nmass = [0.1, 5]\n',
           head: str = 'model = "planar_3r"\n') -> str:
    return head + extra + "\n" + links


RAIL = ('[[bodies]]\nname = "s"\nlink = 2\nmass = [0, 1]\nrail = [[0, 0, 0], [0.3, 0, 0]]\n')


@dataclass
class Case:
    id: str
    argv: list[str]
    needle: str
    files: dict = field(default_factory=dict)


CASES = [
    # ---- 1. models that urdfdom would misread (exit 0 with a different robot before)
    Case("urdf-mass-text", ["index", "bad.urdf"], r"link 'link2'.*mass.*'heavy' is not a number",
         {"bad.urdf": urdf('<mass value="2.0"/>', '<mass value="heavy"/>')}),
    Case("urdf-ixx-nan", ["info", "bad.urdf"], r"link 'link2'.*ixx.*not a number",
         {"bad.urdf": urdf('ixx="0.0008333333333333335"', 'ixx="nan"')}),
    Case("urdf-izz-inf", ["info", "bad.urdf"], r"link 'link2'.*izz",
         {"bad.urdf": urdf('izz="0.015416666666666665"', 'izz="inf"')}),
    Case("urdf-com-inf", ["info", "bad.urdf"], r"link 'link2'.*<origin xyz=.*'inf'",
         {"bad.urdf": urdf('xyz="0.15 -0.01 0.0"', 'xyz="inf 0 0"')}),
    Case("urdf-mass-negative", ["info", "bad.urdf"], r"link 'link2'.*mass must be ≥ 0",
         {"bad.urdf": urdf('<mass value="2.0"/>', '<mass value="-1"/>')}),
    Case("urdf-lower-above-upper", ["index", "bad.urdf"], r"joint 'joint2'.*lower must be below upper",
         {"bad.urdf": urdf(J2_LIMIT, 'lower="1" upper="-1" effort="30.0"')}),
    Case("urdf-zero-axis", ["info", "bad.urdf"], r"joint 'joint1'.*axis.*zero vector",
         {"bad.urdf": P3R.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>')}),
    Case("urdf-duplicate-link", ["info", "bad.urdf"], r"two links are named 'link2'",
         {"bad.urdf": urdf('<link name="link3">', '<link name="link2">')}),
    Case("urdf-two-roots", ["info", "bad.urdf"], r"2 root links",
         {"bad.urdf": urdf("</robot>", '<link name="stray"/></robot>')}),
    Case("urdf-nan-joint-origin", ["info", "bad.urdf"], r"joint 'joint2'.*xyz.*NaN",
         {"bad.urdf": urdf('<origin xyz="0.4 0.0 0.0"', '<origin xyz="0.4 NaN 0.0"')}),
    Case("urdf-entity-bomb", ["info", "bad.urdf"], r"declares XML entities",
         {"bad.urdf": '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaa"><!ENTITY b "&a;&a;&a;">]>'
                      + P3R.split("?>", 1)[1]}),
    Case("urdf-xxe", ["info", "bad.urdf"], r"declares XML entities",
         {"bad.urdf": '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
                      + P3R.split("?>", 1)[1]}),
    Case("urdf-folder", ["info", "robot.urdf"], r"folder, not a regular file", {"robot.urdf": DIR}),
    Case("urdf-fifo", ["info", "pipe.urdf"], r"not a regular file", {"pipe.urdf": FIFO}),
    Case("urdf-binary", ["info", "bin.urdf"], r"cannot read URDF|malformed URDF", {"bin.urdf": b"\xff\xfe\x00\x81" * 50}),
    # ---- 2. the number parser
    Case("q-tower", ["dynamics", "planar_3r", "--q", "9**9**9,0,0"], r"--q: '9\*\*9\*\*9'.*exponent"),
    Case("q-overflow", ["dynamics", "planar_3r", "--q", "10**400,0,0"], r"--q: '10\*\*400' overflows"),
    Case("q-400-digits", ["dynamics", "planar_3r", "--q", "1" * 400 + ",0,0"], r"--q: .*too long"),
    Case("q-complex", ["dynamics", "planar_3r", "--q", "(-8)**0.5,0,0"], r"--q: .*not a real number"),
    Case("q-long-sum", ["dynamics", "planar_3r", "--q", "+".join(["1"] * 5000) + ",0,0"], r"--q: .*too long"),
    Case("q-true", ["dynamics", "planar_3r", "--q", "True,0,0"], r"--q: 'True' is a boolean"),
    Case("q-empty-entry", ["dynamics", "planar_3r", "--q", "0.1,,0.2"], r"--q: entry 2 .* is empty"),
    Case("q-name", ["dynamics", "planar_3r", "--q", "__import__('os'),0,0"], r"--q: .*not a number"),
    Case("region-empty-entry", ["index", "planar_3r", "--region", "0:1,,0:1,0:1"], r"--region: interval 2 .*empty"),
    Case("region-bool", ["index", "planar_3r", "--region", "0:True,0:1,0:1"], r"--region .*boolean"),
    Case("gravity-huge", ["index", "planar_3r", "--gravity", "0,0,1e200"], r"--gravity .*magnitude 1e\+200"),
    Case("gravity-empty", ["index", "planar_3r", "--gravity", "0,,1"], r"--gravity: entry 2"),
    Case("region-huge", ["index", "planar_3r", "--region", "0:1e308,0:1,0:1"], r"region of joint 1 .* beyond"),
    Case("q-huge", ["dynamics", "planar_3r", "--q", "1e200,0,0"], r"--q: joint 1 value 1e\+200 is beyond"),
    Case("free-empty-entry", ["conditions", "planar_3r", "--free", "1,,2"], r"--free: entry 2 .* is empty"),
    Case("free-superscript", ["conditions", "planar_3r", "--free", "²"], r"²"),
    Case("springs-bool", ["info", "planar_3r", "--springs", "s.toml"], r"point must be three",
         {"s.toml": '[[spring]]\nlink = 2\npoint_prev = [0, 0, 0]\npoint = [0.1, 0, true]\nstiffness = 1\n'}),
    Case("springs-stiffness-text", ["info", "planar_3r", "--springs", "s.toml"], r"stiffness must be a number",
         {"s.toml": '[[spring]]\nlink = 2\npoint_prev = [0, 0, 0]\npoint = [0.1, 0, 0]\nstiffness = "x"\n'}),
    Case("step-empty-entry", ["simulate", "planar_3r", "--step", "1,,2", "--kp", "1,1,1", "--kv", "1,1,1"],
         r"--step: entry 2"),
    # ---- 3. file structure
    Case("dh-list", ["equations", "t.json"], r"top level must be a table", {"t.json": "[1, 2]"}),
    Case("dh-row-not-table", ["equations", "t.toml"], r"joint 1: expected a table", {"t.toml": "joint = [1]\n"}),
    Case("dh-theta-sym", ["equations", "t.toml"], r"joint 1: theta is the offset .* not 'sym'",
         {"t.toml": '[[joint]]\ntype = "revolute"\ntheta = "sym"\n'}),
    Case("dh-units", ["equations", "t.toml"], r"joint 1 a: '0.3m' is not a number",
         {"t.toml": '[[joint]]\na = "0.3m"\n'}),
    Case("dh-bool", ["equations", "t.toml"], r"joint 1 alpha: .*boolean", {"t.toml": '[[joint]]\nalpha = true\n'}),
    Case("dh-list-value", ["equations", "t.toml"], r"joint 1 S: expected a number", {"t.toml": '[[joint]]\nS = [1]\n'}),
    Case("dh-type", ["equations", "t.toml"], r"type must be revolute or prismatic", {"t.toml": '[[joint]]\ntype = 3\n'}),
    Case("dh-unknown-key", ["equations", "t.toml"], r"unknown key 'lenght'", {"t.toml": '[[joint]]\nlenght = 3\n'}),
    Case("weights-binary", ["index", "planar_3r", "--weights", "w.json"], r"weights file w.json: it is not UTF-8 text",
         {"w.json": bytes(range(256))}),
    Case("weights-folder", ["index", "planar_3r", "--weights", "w.json"], r"not a regular file", {"w.json": DIR}),
    Case("weights-deep", ["index", "planar_3r", "--weights", "w.json"], r"nested too deeply",
         {"w.json": "[" * 5000 + "]" * 5000}),
    Case("weights-bool", ["index", "planar_3r", "--weights", "w.json"], r"not booleans", {"w.json": '{"G": [true, 1, 1]}'}),
    Case("baseparams-seed", ["baseparams", "planar_3r", "--seed", "-1"], r"--seed must be .* got -1"),
    Case("baseparams-samples", ["baseparams", "planar_3r", "--samples", "100000000"], r"--samples .* --force"),
    Case("equations-o-folder", ["equations", "planar_3r", "-o", "sub"], r"--output: cannot write sub: it is a folder",
         {"sub": DIR}),
    Case("identify-huge-torque", ["identify", "planar_3r", "--data", "d.csv"], r"'tau1': 1e\+308 is implausibly large",
         {"d.csv": "t,q1,q2,q3,tau1,tau2,tau3\n0,0,0,0,1e308,1,1\n0.1,0,0,0,1,1,1\n"}),
    Case("identify-superscript-column", ["identify", "planar_3r", "--data", "d.csv"], r"the data have 2 joints",
         {"d.csv": "t,q1,q2,q²,tau1,tau2,tau3\n0,0,0,0,1,1,1\n0.1,0,0,0,1,1,1\n"}),
    # ---- 3. design TOML structure
    Case("design-links-int", ["optimize", "d.toml"], r"links: expected \[\[links\]\] tables",
         {"d.toml": 'model = "planar_3r"\nlinks = 5\n'}),
    Case("design-bodies-int", ["optimize", "d.toml"], r"bodies\[0\]: expected a table",
         {"d.toml": 'model = "planar_3r"\nbodies = [1]\n'}),
    Case("design-mirror-list", ["optimize", "d.toml"], r"bodies\[0\].mirror: must be one of",
         {"d.toml": design('', RAIL + 'mirror = ["xy"]\n')}),
    Case("design-shape-list", ["optimize", "d.toml"], r"bodies\[0\].shape: must be one of",
         {"d.toml": design('', RAIL + 'shape = ["box"]\n')}),
    Case("design-target-list", ["optimize", "d.toml"], r"index.h_target: must be one of",
         {"d.toml": design('[index]\nh_target = ["constant"]\n')}),
    Case("design-deep", ["optimize", "d.toml"], r"nested too deeply",
         {"d.toml": 'model = "planar_3r"\nx = ' + "[" * 5000 + "]" * 5000 + "\n"}),
    Case("design-max-iter", ["optimize", "d.toml"], r"solve.max_iter: 9223372036854775807 is more than",
         {"d.toml": design('[solve]\nmax_iter = 9223372036854775807\n')}),
    Case("design-gravity-huge", ["optimize", "d.toml"], r"gravity .*magnitude",
         {"d.toml": design('gravity = [0, 0, 1e200]\n')}),
    # ---- 10. questionable acceptances
    Case("design-rail-start", ["optimize", "d.toml"], r"bodies\[0\].start: 1.5 is off the rail",
         {"d.toml": design('', RAIL + 'start = 1.5\n')}),
    Case("design-rail-start-negative", ["optimize", "d.toml"], r"bodies\[0\].start: -0.1 is off the rail",
         {"d.toml": design('', RAIL + 'start = -0.1\n')}),
    # ---- 6. outputs
    Case("same-path-twice", ["simulate", "planar_3r", "--kp", "1,1,1", "--kv", "1,1,1", "--time", "0.1",
                             "--csv", "x.png", "--plot", "x.png"], r"--plot and --csv both name x.png"),
    # ---- 8. security: a design name that would escape the output folder
    Case("design-name-traversal", ["optimize", "d.toml", "--out", "o"], r"name: 'x/\.\./\.\./\.\./ESCAPED' is not a usable name",
         {"d.toml": design('name = "x/../../../ESCAPED"')}),
    Case("design-name-dotdot", ["optimize", "d.toml"], r"name: '\.\.' is not a usable name",
         {"d.toml": design('name = ".."')}),
]


def _setup(tmp_path, files: dict) -> None:
    for name, content in files.items():
        p = tmp_path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if content is DIR:
            p.mkdir()
        elif content is FIFO:
            if not hasattr(os, "mkfifo"):
                pytest.skip("no FIFOs here")
            os.mkfifo(p)
        elif isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content)


def _tree(root) -> set[str]:
    out = set()
    for dirpath, dirnames, filenames in os.walk(root):
        for n in dirnames + filenames:
            out.add(os.path.relpath(os.path.join(dirpath, n), root))
    return out


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input(case: Case, tmp_path, monkeypatch, capsys):
    work = tmp_path / "work"
    work.mkdir()
    _setup(work, case.files)
    monkeypatch.chdir(work)
    before = _tree(tmp_path)
    argv = [a.replace("{d}", str(work)) for a in case.argv]
    try:
        rc = main(argv)
    except SystemExit as e:  # argparse
        rc = e.code
    out, err = capsys.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, (rc, err[-2000:])
    assert lines, "nothing on stderr"
    last = lines[-1]
    assert re.match(r"linearity( \w+)?: error: ", last), last
    assert re.search(case.needle, last), (case.needle, last)
    assert "Traceback" not in err
    assert _tree(tmp_path) == before, "files were left: " + ", ".join(sorted(_tree(tmp_path) - before))
