"""Bad input on the command line, table-driven: every row must give exit status 2, a last
stderr line ``linearity…: error: …`` that names the problem, and leave no file behind.

To add a case, append a :class:`Case` to ``CASES``: ``argv`` may use ``{d}`` for the test's
scratch folder (the working directory of the run) and names files from ``files``, a dict
``name → str | bytes | DIR | FIFO`` written before the run.  ``needle`` is a regular
expression searched in the last stderr line.  Runs are in-process (``linearity.cli.main.main``)."""
from __future__ import annotations

import hashlib
import os
import re
import stat
from dataclasses import dataclass, field

import pytest
from _support import ROOT

from linearity.cli.main import main

DIR, FIFO, DEV = object(), object(), object()  # DEV: a character device (a copy of /dev/full; root only)


class Sparse(int):
    """A sparse file of this many bytes (a size cap without writing the bytes)."""


class Link(str):
    """A symbolic link to this target."""
P3R = (ROOT / "models" / "planar_3r.urdf").read_text()
J2_LIMIT = 'lower="-3.141592653589793" upper="3.141592653589793" effort="30.0"'


def urdf(old: str, new: str) -> str:
    assert old in P3R, old
    return P3R.replace(old, new, 1)


def design(extra: str, links: str = '[[links]]\nlink = 2\nfree = ["mass"]\nmass = [0.1, 5]\n',
           head: str = 'model = "planar_3r"\n') -> str:
    return head + extra + "\n" + links


LOG_HEAD = "t,q1,q2,q3,tau1,tau2,tau3\n"
RAIL = ('[[bodies]]\nname = "s"\nlink = 2\nmass = [0, 1]\nrail = [[0, 0, 0], [0.3, 0, 0]]\n')


SPRING = ('[[springs]]\nname = "s"\nfrom = 1\nto = 2\nstiffness = [0, 100]\n'
          'at_from = [0.2, 0, 0]\nbox_to = [[0, -0.1, 0], [0.2, 0.1, 0]]\n')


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
    # ---- identification logs: real faults only (irregular steps are resampled)
    Case("identify-time-backwards", ["identify", "planar_3r", "--data", "d.csv"],
         r"d.csv: time goes backwards at row 5 \(t = 0.015 s after 0.02 s\)",
         {"d.csv": LOG_HEAD + "0,0,0,0,1,1,1\n0.01,0,0,0,1,1,1\n0.02,0,0,0,1,1,1\n0.015,0,0,0,1,1,1\n"}),
    Case("identify-gap", ["identify", "planar_3r", "--data", "d.csv"],
         r"gap of 2 s between row 6 \(t = 0.04 s\) and row 7 \(t = 2.04 s\).*--max-gap 10",
         {"d.csv": LOG_HEAD + "".join(f"{0.01 * k:g},0,0,0,1,1,1\n" for k in range(5))
          + "".join(f"{2.04 + 0.01 * k:g},0,0,0,1,1,1\n" for k in range(5))}),
    Case("identify-nan", ["identify", "planar_3r", "--data", "d.csv"],
         r"d.csv: row 3, column 'tau2' is missing \(NaN\); drop such rows with --drop-nan",
         {"d.csv": LOG_HEAD + "0,0,0,0,1,1,1\n0.01,0,0,0,1,nan,1\n0.02,0,0,0,1,1,1\n"}),
    Case("identify-validate-columns", ["identify", "planar_3r", "--data", "d.csv", "--validate", "v.csv"],
         r"--validate v.csv: its columns differ from those of --data d.csv \(missing tau1, tau2, tau3; "
         r"other i1, i2, i3\)",
         {"d.csv": LOG_HEAD + "0,0,0,0,1,1,1\n0.01,0,0,0,1,1,1\n",
          "v.csv": "t,q1,q2,q3,i1,i2,i3\n0,0,0,0,1,1,1\n0.01,0,0,0,1,1,1\n"}),
    Case("identify-rate", ["identify", "planar_3r", "--data", "d.csv", "--rate", "-5"], r"--rate must be a positive",
         {"d.csv": LOG_HEAD + "0,0,0,0,1,1,1\n0.01,0,0,0,1,1,1\n"}),
    Case("identify-max-gap", ["identify", "planar_3r", "--data", "d.csv", "--max-gap", "0.5"],
         r"--max-gap must be a number of median steps >= 1", {"d.csv": LOG_HEAD + "0,0,0,0,1,1,1\n"}),
    Case("identify-npz-not-zip", ["identify", "planar_3r", "--data", "d.npz"], r"cannot read d.npz as a NumPy .npz",
         {"d.npz": LOG_HEAD}),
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
    Case("design-deep", ["optimize", "d.toml"], r"d.toml is nested more than 64 levels deep.*--force",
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
    # ---- 11. geometry limits of designed springs
    *[Case(f"design-spring-{cid}", ["optimize", "d.toml"], needle, {"d.toml": design("", SPRING + extra)})
      for cid, extra, needle in (
          ("min-above-max", "max_length = 0.2\nmin_length = 0.3\n",
           r"springs\[0\].min_length: spring 's': min_length = 0.3 m exceeds max_length = 0.2 m"),
          ("offset-negative", "max_offset = -0.01\n", r"springs\[0\].max_offset: .*negative"),
          ("clearance-negative", "clearance = -1e-3\n", r"springs\[0\].clearance: .*negative"),
          ("radius-negative", "radius = -0.01\n", r"springs\[0\].radius: .*negative"),
          ("min-length-negative", "min_length = -0.05\n", r"springs\[0\].min_length: .*negative"),
          ("clearance-nan", "clearance = nan\n", r"springs\[0\].clearance: must be finite"),
          ("offset-inf", "max_offset = inf\n", r"springs\[0\].max_offset: must be finite"),
          ("radius-text", 'radius = "wide"\n', r"springs\[0\].radius: 'wide' is not a number"),
          ("cannot-leave-bracket", "max_offset = 0.01\nclearance = 0.015\nradius = 0.01\n",
           r"springs\[0\].clearance: spring 's': clearance \+ radius = 0.025 m exceeds twice max_offset .*"
           r"cannot leave its own bracket"),
      )],
    # ---- 6. outputs
    Case("same-path-twice", ["simulate", "planar_3r", "--kp", "1,1,1", "--kv", "1,1,1", "--duration", "0.1",
                             "--csv", "x.png", "--plot", "x.png"], r"--plot and --csv both name x.png"),
    # ---- 8. security: a design name that would escape the output folder
    Case("design-name-traversal", ["optimize", "d.toml", "--out", "o"], r"name: 'x/\.\./\.\./\.\./ESCAPED' is not a usable name",
         {"d.toml": design('name = "x/../../../ESCAPED"')}),
    Case("design-name-dotdot", ["optimize", "d.toml"], r"name: '\.\.' is not a usable name",
         {"d.toml": design('name = ".."')}),
]


# ---- round two (issue 23): outputs, inputs, magnitudes, estimates, the last tracebacks
SIM = ["--kp", "1,1,1", "--kv", "1,1,1", "--duration", "0.1"]
SPRING = '[[spring]]\nlink = 2\npoint_prev = [0, 0, 0]\npoint = [0.1, 0, 0]\nstiffness = 1\n'
CSV = "t,q1,q2,q3,tau1,tau2,tau3\n0,0,0,0,1,1,1\n0.1,0,0,0,1,1,1\n"
CHAIN7 = '[[joint]]\ntype = "revolute"\nalpha = 1.5\na = 0.3\nS = 0.1\ntheta = 0\n' * 7
LONG = "a" * 300


def _fixed_chain(n: int) -> str:
    links = "".join(f'<link name="l{k}"/>' for k in range(n + 1))
    joints = "".join(f'<joint name="j{k}" type="fixed"><parent link="l{k}"/><child link="l{k + 1}"/></joint>'
                     for k in range(n))
    return f'<?xml version="1.0"?><robot name="big">{links}{joints}</robot>'


CASES += [
    # 1. one output opener: inputs of the run, special files, long names, '-'
    Case("out-is-input-simulate", ["simulate", "r.urdf", *SIM, "--csv", "r.urdf"],
         r"r.urdf: it is an input of this run", {"r.urdf": P3R}),
    Case("out-is-input-equations", ["equations", "r.urdf", "-o", "r.urdf"], r"r.urdf: it is an input of this run",
         {"r.urdf": P3R}),
    Case("out-is-input-identify", ["identify", "r.urdf", "--simulate", "--excitation", "constant-velocity",
                                   "--duration", "1", "--save-data", "r.urdf"], r"it is an input of this run",
         {"r.urdf": P3R}),
    Case("out-is-input-symlink", ["simulate", "r.urdf", *SIM, "--csv", "l.csv"], r"l.csv: it is an input of this run",
         {"r.urdf": P3R, "l.csv": Link("r.urdf")}),
    Case("out-is-input-springs", ["simulate", "planar_3r", "--springs", "s.toml", *SIM, "--csv", "s.toml"],
         r"s.toml: it is an input of this run", {"s.toml": SPRING}),
    Case("out-is-input-dh", ["equations", "t.toml", "-o", "t.toml"], r"t.toml: it is an input of this run",
         {"t.toml": '[[joint]]\na = 0.3\n'}),
    Case("out-fifo", ["simulate", "planar_3r", *SIM, "--csv", "p"], r"cannot write p: it is a FIFO", {"p": FIFO}),
    Case("out-device", ["simulate", "planar_3r", *SIM, "--csv", "full"], r"cannot write full: it is a device",
         {"full": DEV}),
    Case("out-device-plot", ["index", "planar_3r", "--plot", "full"], r"cannot write full: it is a device",
         {"full": DEV}),
    Case("out-folder", ["simulate", "planar_3r", *SIM, "--csv", "d"], r"cannot write d: it is a folder", {"d": DIR}),
    Case("out-symlink-loop", ["simulate", "planar_3r", *SIM, "--csv", "a"], r"symbolic link loop",
         {"a": Link("b"), "b": Link("a")}),
    Case("out-long-name", ["equations", "planar_3r", "-o", LONG + ".txt"], r"file name is too long"),
    Case("out-plot-stdout", ["index", "planar_3r", "--plot", "-"], r"--plot: '-' \(standard output\) is not possible"),
    Case("design-name-long", ["optimize", "d.toml", "--out", "o"], r"file name is too long",
         {"d.toml": design(f'name = "{LONG}"')}),
    # 2. one input opener: FIFOs never block, devices, loops, size caps
    Case("in-springs-fifo", ["info", "planar_3r", "--springs", "p"], r"springs file p is a FIFO", {"p": FIFO}),
    Case("in-actuators-fifo", ["info", "planar_3r", "--actuators", "p.toml"], r"actuator file p.toml is a FIFO",
         {"p.toml": FIFO}),
    Case("in-data-fifo", ["identify", "planar_3r", "--data", "p"], r"data file p is a FIFO", {"p": FIFO}),
    Case("in-design-fifo", ["optimize", "p.toml"], r"design file p.toml is a FIFO", {"p.toml": FIFO}),
    Case("in-sweep-designs-fifo", ["sweep", "planar_3r", "--designs", "p.json", *SIM[:4]], r"p.json is a FIFO",
         {"p.json": FIFO}),
    Case("in-weights-fifo", ["index", "planar_3r", "--weights", "p.json"], r"weights file p.json is a FIFO",
         {"p.json": FIFO}),
    Case("in-dh-fifo", ["equations", "p.toml"], r"DH table p.toml is a FIFO", {"p.toml": FIFO}),
    Case("in-springs-dev-zero", ["info", "planar_3r", "--springs", "/dev/zero"], r"/dev/zero is a device"),
    Case("in-data-dev-zero", ["identify", "planar_3r", "--data", "/dev/zero"], r"/dev/zero is a device"),
    Case("in-urdf-loop", ["info", "a.urdf"], r"a.urdf is a symbolic link loop", {"a.urdf": Link("b.urdf"),
                                                                                 "b.urdf": Link("a.urdf")}),
    Case("in-dh-loop", ["equations", "a.toml"], r"a.toml is a symbolic link loop", {"a.toml": Link("a.toml")}),
    Case("in-dangling", ["info", "planar_3r", "--springs", "s.toml"], r"symbolic link to a missing file",
         {"s.toml": Link("nowhere.toml")}),
    Case("in-design-too-big", ["optimize", "d.toml"], r"d.toml is 51 MB, over the cap of 50 MB.*--force",
         {"d.toml": Sparse(51 * 1024 ** 2)}),
    Case("in-urdf-too-big", ["info", "r.urdf"], r"over the cap of 50 MB", {"r.urdf": Sparse(51 * 1024 ** 2)}),
    # 3. magnitudes and ASCII digits
    Case("urdf-fullwidth-mass", ["index", "bad.urdf"], r"link 'link2'.*'２.0' is not a number.*U\+FF12",
         {"bad.urdf": urdf('<mass value="2.0"/>', '<mass value="２.0"/>')}),
    Case("urdf-arabic-indic", ["info", "bad.urdf"], r"link 'link2'.*not a number.*U\+0663",
         {"bad.urdf": urdf('<mass value="2.0"/>', '<mass value="٣"/>')}),
    Case("urdf-hex", ["info", "bad.urdf"], r"'0x2' is not a number", {"bad.urdf": urdf('<mass value="2.0"/>',
                                                                                      '<mass value="0x2"/>')}),
    Case("urdf-origin-huge", ["index", "bad.urdf"], r"joint 'joint2'.*1e\+200 is outside the plausible range ±1000 m",
         {"bad.urdf": urdf('<origin xyz="0.4 0.0 0.0"', '<origin xyz="1e200 0.0 0.0"')}),
    Case("urdf-mass-huge", ["info", "bad.urdf"], r"link 'link2'.*1e\+300 is outside the plausible range ±1e\+06 kg",
         {"bad.urdf": urdf('<mass value="2.0"/>', '<mass value="1e300"/>')}),
    Case("urdf-inertia-huge", ["info", "bad.urdf"], r"ixx.*outside the plausible range ±1e\+06 kg·m²",
         {"bad.urdf": urdf('ixx="0.0008333333333333335"', 'ixx="1e7"')}),
    Case("urdf-limit-9e299", ["index", "bad.urdf"], r"joint 2 \(joint2\) has limits \[-9e\+299, 9e\+299\].*placeholder",
         {"bad.urdf": urdf(J2_LIMIT, 'lower="-9e299" upper="9e299" effort="30.0"')}),
    Case("urdf-limit-1e5", ["index", "bad.urdf"], r"joint 2 \(joint2\) has limits \[-100000, 100000\].*--region",
         {"bad.urdf": urdf(J2_LIMIT, 'lower="-1e5" upper="1e5" effort="30.0"')}),
    Case("urdf-too-many-links", ["info", "big.urdf"], r"more than 10,000 links and joints.*--force",
         {"big.urdf": _fixed_chain(6000)}),
    Case("springs-stiffness-huge", ["index", "planar_3r", "--springs", "s.toml"], r"stiffness 1e\+300 is outside",
         {"s.toml": SPRING.replace("stiffness = 1", "stiffness = 1e300")}),
    Case("springs-point-huge", ["index", "planar_3r", "--springs", "s.toml"], r"point .*outside the plausible range",
         {"s.toml": SPRING.replace("[0.1, 0, 0]", "[1e200, 0, 0]")}),
    Case("weights-huge", ["index", "planar_3r", "--weights", "w.json"], r"weights G: 1e\+308 is outside",
         {"w.json": '{"G": [1e308, 1, 1]}'}),
    Case("weights-400-digits", ["index", "planar_3r", "--weights", "w.json"], r"weights: a number is beyond ±1.8e308",
         {"w.json": '{"G": [' + "9" * 400 + ', 1, 1]}'}),
    Case("region-subnormal", ["index", "planar_3r", "--region", "0:5e-324,0:1,0:1"], r"below the narrowest 1e-09"),
    Case("region-1e-300", ["index", "planar_3r", "--region", "0:1e-300,0:1,0:1"], r"below the narrowest 1e-09"),
    Case("q-hex", ["dynamics", "planar_3r", "--q", "0x10,0,0"], r"'0x10' is not a decimal number"),
    Case("q-octal", ["dynamics", "planar_3r", "--q", "0o17,0,0"], r"'0o17' is not a decimal number"),
    Case("q-underscore", ["dynamics", "planar_3r", "--q", "1_0,0,0"], r"underscores are not accepted"),
    Case("q-fullwidth", ["dynamics", "planar_3r", "--q", "１,0,0"], r"non-ASCII digit '１'"),
    Case("int-option-fullwidth", ["baseparams", "planar_3r", "--samples", "１0"], r"--samples: .*non-ASCII digit"),
    Case("int-option-underscore", ["baseparams", "planar_3r", "--samples", "1_0"], r"--samples: .*underscores"),
    Case("design-string-hex", ["optimize", "d.toml"], r"mass\[0\]: '0x1' is not a number",
         {"d.toml": design('', '[[links]]\nlink = 2\nfree = ["mass"]\nmass = ["0x1", 5]\n')}),
    Case("csv-fullwidth", ["identify", "planar_3r", "--data", "d.csv"], r"row 2, column 'q1': '１' is not a number",
         {"d.csv": CSV.replace("0,0,0,0,1", "0,１,0,0,1", 1)}),
    Case("csv-underscore", ["identify", "planar_3r", "--data", "d.csv"], r"'1_0' is not a number",
         {"d.csv": CSV.replace("1,1,1\n0.1", "1_0,1,1\n0.1", 1)}),
    # 4. estimates before work
    Case("harmonics-huge", ["identify", "planar_3r", "--simulate", "--harmonics", "100000"],
         r"excitation search .* needs about .* TB .*lower --harmonics or --starts, or add --force"),
    Case("starts-huge", ["identify", "planar_3r", "--simulate", "--starts", "100000"],
         r"excitation search .* days, over the cap of 60 min"),
    Case("equations-long-chain", ["equations", "c.toml"], r"closed-form equations of 7 joints .* or add --force",
         {"c.toml": CHAIN7}),
    Case("design-1000-springs", ["optimize", "d.toml"], r"1000 springs and 0 bodies, more than 200 .*--force",
         {"d.toml": 'model = "planar_3r"\n' + "".join(
             f'[[springs]]\nname = "s{k}"\nto = 2\nstiffness = [0, 10]\n' for k in range(1000))}),
    Case("identify-dt-tiny", ["identify", "planar_3r", "--simulate", "--dt", "1e-9"], r"at --dt 1e-09 s .* raise --dt"),
    # 5. the last tracebacks
    Case("max-memory-1e999", ["index", "planar_3r", "--max-memory", "1e999"], r"--max-memory 1e999 is more than"),
    Case("design-seed-400-digits", ["optimize", "d.toml"], r"solve.seed",
         {"d.toml": design('[solve]\nseed = ' + "9" * 400 + '\n')}),
    Case("design-mass-400-digits", ["optimize", "d.toml"], r"links\[0\].mass\[1\]: 9+… is out of range",
         {"d.toml": design('', '[[links]]\nlink = 2\nfree = ["mass"]\nmass = [0, ' + "9" * 400 + ']\n')}),
    Case("sweep-designs-400-digits", ["sweep", "planar_3r", "--designs", "p.json", *SIM[:4]],
         r"design p.json: a number of π is beyond", {"p.json": "[" + "9" * 400 + ", 1]"}),
    Case("springs-stiffness-400-digits", ["info", "planar_3r", "--springs", "s.toml"], r"stiffness",
         {"s.toml": SPRING.replace("stiffness = 1", "stiffness = " + "9" * 400)}),
    Case("dh-400-digits", ["equations", "t.toml"], r"joint 1 a: 9+… is out of range",
         {"t.toml": "[[joint]]\na = " + "9" * 400 + "\n"}),
    Case("csv-field-huge", ["identify", "planar_3r", "--data", "d.csv"], r"d.csv is not a readable CSV table",
         {"d.csv": 't,q1,q2,q3,tau1,tau2,tau3\n"' + "1" * 200000 + '",0,0,0,1,1,1\n'}),
    Case("identify-seed-negative", ["identify", "planar_3r", "--simulate", "--seed", "-1"], r"--seed must be 0 ≤"),
    Case("baseparams-seed-2-32", ["baseparams", "planar_3r", "--seed", str(2 ** 32)], r"--seed must be"),
    Case("noise-tau-huge", ["identify", "planar_3r", "--simulate", "--noise-tau", "1e300"],
         r"--noise-tau: 1e\+300 is outside the plausible range"),
    Case("scheduler-not-url", ["sweep", "planar_3r", "--scheduler", "not a url", *SIM[:4]],
         r"--scheduler: 'not a url' is neither an address"),
    Case("scheduler-bad-port", ["sweep", "planar_3r", "--scheduler", "tcp://host:99999", *SIM[:4]],
         r"is not a scheduler address"),
    Case("view-elev-nan", ["view", "planar_3r", "--elev", "nan"], r"--elev: 'nan' is not a decimal number"),
    Case("view-azim-inf", ["view", "planar_3r", "--azim", "inf"], r"--azim: 'inf' is not a decimal number"),
    # 6. minor
    Case("gravity-empty-value", ["index", "planar_3r", "--gravity", ""], r"--gravity: empty value"),
    Case("region-empty-value", ["index", "planar_3r", "--region", ""], r"--region: empty value"),
    Case("lock-empty-value", ["index", "planar_3r", "--lock", ""], r"--lock: empty value"),
    Case("bare-linearity", [], r"no command given"),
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
        elif content is DEV:
            if os.geteuid() != 0:
                pytest.skip("mknod needs root")
            os.mknod(p, 0o666 | stat.S_IFCHR, os.makedev(1, 7))
        elif isinstance(content, Sparse):
            with open(p, "wb") as f:
                f.truncate(int(content))
        elif isinstance(content, Link):
            os.symlink(str(content), p)
        elif isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content)


def _tree(root) -> dict[str, tuple]:
    """Every path under ``root`` → (file type, mode, content hash of a regular file): inputs
    unchanged, special files intact, nothing added."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for n in dirnames + filenames:
            p = os.path.join(dirpath, n)
            st = os.lstat(p)
            digest = None
            if stat.S_ISREG(st.st_mode) and st.st_size < 1 << 20:
                with open(p, "rb") as f:
                    digest = hashlib.sha1(f.read()).hexdigest()
            out[os.path.relpath(p, root)] = (stat.S_IFMT(st.st_mode), stat.S_IMODE(st.st_mode), digest)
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
    after = _tree(tmp_path)
    assert after.keys() == before.keys(), "files were left: " + ", ".join(sorted(after.keys() - before.keys()))
    changed = [k for k in before if before[k] != after[k]]
    assert not changed, "files were changed: " + ", ".join(changed)
