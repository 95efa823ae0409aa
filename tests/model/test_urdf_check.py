"""URDF validation: every attribute Pinocchio would misread is an error naming the link or
joint and the attribute; nothing from urdfdom reaches stderr."""
from __future__ import annotations

import os

import numpy as np
import pytest
from _support import ROOT

import linearity as L
from linearity._util.errors import UserError

BASE = (ROOT / "models" / "planar_3r.urdf").read_text()


def mutate(old: str, new: str, count: int = 1) -> str:
    assert BASE.count(old) >= 1, old
    return BASE.replace(old, new, count)


LINK2_MASS = '<mass value="2.0"/>'
J2_AXIS = '<origin xyz="0.4 0.0 0.0" rpy="0.0 0.0 0.0"/>\n    <axis xyz="0 0 1"/>'
J2_LIMIT = '<limit lower="-3.141592653589793" upper="3.141592653589793" effort="30.0" velocity="3.0"/>'

#: (mutated URDF text, words the message must contain)
CASES = {
    "mass not a number": (mutate(LINK2_MASS, '<mass value="heavy"/>'), ["link2", "mass", "heavy"]),
    "mass nan": (mutate(LINK2_MASS, '<mass value="nan"/>'), ["link2", "mass", "not a number"]),
    "mass negative": (mutate(LINK2_MASS, '<mass value="-2"/>'), ["link2", "mass", "≥ 0"]),
    "mass missing": (mutate(LINK2_MASS, '<mass/>'), ["link2", "mass"]),
    "ixx nan": (mutate('ixx="0.0008333333333333335"', 'ixx="nan"'), ["link2", "ixx"]),
    "izz inf": (mutate('izz="0.015416666666666665"', 'izz="inf"'), ["link2", "izz"]),
    "izz 1e400": (mutate('izz="0.015416666666666665"', 'izz="1e400"'), ["link2", "izz", "finite"]),
    "iyz missing": (mutate('iyz="0.0" izz="0.015416666666666665"', 'izz="0.015416666666666665"'),
                    ["link2", "iyz"]),
    "com inf": (mutate('<origin xyz="0.15 -0.01 0.0"', '<origin xyz="inf 0 0"'), ["link2", "xyz", "inf"]),
    "com two numbers": (mutate('<origin xyz="0.15 -0.01 0.0"', '<origin xyz="0.15 0"'),
                        ["link2", "xyz", "3 numbers"]),
    "joint origin nan": (mutate('<origin xyz="0.4 0.0 0.0"', '<origin xyz="0.4 NaN 0.0"'),
                         ["joint2", "xyz", "NaN"]),
    "joint rpy text": (mutate('rpy="0.0 0.0 0.0"/>\n    <axis', 'rpy="0 0 half"/>\n    <axis'),
                       ["joint2", "rpy", "half"]),
    "zero axis": (mutate(J2_AXIS, J2_AXIS.replace('"0 0 1"', '"0 0 0"')), ["joint2", "axis", "zero"]),
    "axis underscore": (mutate(J2_AXIS, J2_AXIS.replace('"0 0 1"', '"0 0 1_0"')), ["joint2", "axis"]),
    "lower above upper": (mutate(J2_LIMIT, J2_LIMIT.replace('lower="-3.141592653589793"', 'lower="1"')
                                 .replace('upper="3.141592653589793"', 'upper="0.5"')),
                          ["joint2", "lower", "upper"]),
    "lower equals upper": (mutate(J2_LIMIT, J2_LIMIT.replace('lower="-3.141592653589793"', 'lower="1"')
                                  .replace('upper="3.141592653589793"', 'upper="1"')),
                           ["joint2", "lower must be below upper"]),
    "limit text": (mutate(J2_LIMIT, J2_LIMIT.replace('upper="3.141592653589793"', 'upper="pi"')),
                   ["joint2", "upper", "pi"]),
    "limit missing": (mutate(J2_LIMIT, ""), ["joint2", "revolute", "<limit"]),
    "duplicate link": (mutate('<link name="link3">', '<link name="link2">'), ["two links", "link2"]),
    "duplicate joint": (mutate('<joint name="joint2"', '<joint name="joint1"'), ["two joints", "joint1"]),
    "two roots": (mutate('</robot>', '<link name="stray"/>\n</robot>'), ["2 root links", "stray"]),
    "unknown child": (mutate('<child link="link3"/>', '<child link="link9"/>'), ["joint3", "link9"]),
    "missing parent": (mutate('<parent link="link1"/>', ''), ["joint2", "<parent"]),
    "self loop": (mutate('<parent link="link1"/>', '<parent link="link2"/>'), ["joint2", "same link"]),
    "loop": (mutate('<parent link="base_link"/>', '<parent link="link3"/>'), ["closed loop"]),
    "visual box size": (mutate('</link>\n  <joint name="joint1"',
                               '<visual><geometry><box size="1 1"/></geometry></visual></link>\n'
                               '  <joint name="joint1"'), ["link1", "visual", "size"]),
    "entity": ('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY a "aaaaaaaaaa">]>\n' + BASE.split("?>", 1)[1],
               ["entities"]),
    # a quoted '<!--' in the DOCTYPE must not hide the entity from the comment scan
    "xxe behind a quoted comment": ('<?xml version="1.0"?>\n<!DOCTYPE r SYSTEM "<!--" [<!ENTITY x SYSTEM '
                                    '"file:///etc/passwd">]>\n' + BASE.split("?>", 1)[1] + "<!-- -->\n",
                                    ["entities"]),
    "xxe": ('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'
            + BASE.split("?>", 1)[1].replace('name="planar_3r"', 'name="&x;"'), ["entities"]),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_urdf_is_an_error_naming_the_cause(name, tmp_path, capfd):
    text, words = CASES[name]
    p = tmp_path / "bad.urdf"
    p.write_text(text)
    with pytest.raises(UserError) as e:
        L.load_robot(str(p))
    msg = str(e.value)
    for w in words:
        assert w in msg, (name, msg)
    assert "\n" not in msg
    out, err = capfd.readouterr()
    assert err == "" and out == ""  # no urdfdom C++ lines


def test_the_unchanged_file_loads_and_limits_zero_zero_mean_a_full_turn(tmp_path):
    p = tmp_path / "ok.urdf"
    p.write_text(BASE)
    assert L.load_robot(str(p)).n == 3
    p.write_text(mutate(J2_LIMIT, J2_LIMIT.replace('lower="-3.141592653589793"', 'lower="0"')
                        .replace('upper="3.141592653589793"', 'upper="0"')))
    r = L.load_robot(str(p))
    assert r.lower[1] == pytest.approx(-3.141592653589793) and r.upper[1] == pytest.approx(3.141592653589793)


@pytest.mark.parametrize("attr", ["effort", "velocity"])
def test_a_negative_effort_or_velocity_is_a_warning_with_the_fix(tmp_path, attr):
    """eve_r3's files: Pinocchio reads ±effort, so a negative one stopped it; the bound is the
    absolute value, with a warning naming the joint and the fix."""
    from linearity.model.urdf_check import URDFFixWarning
    old = {"effort": 'effort="30.0"', "velocity": 'velocity="3.0"'}[attr]
    p = tmp_path / "neg.urdf"
    p.write_text(mutate(J2_LIMIT, J2_LIMIT.replace(old, old.replace('="', '="-'))))
    with pytest.warns(URDFFixWarning, match=rf"joint 'joint2' <limit {attr}=\"-[0-9.]+\"> is negative.*"
                                            rf"fix the file with {attr}=\"[0-9.]+\""):
        r = L.load_robot(str(p))
    limit = r.model.effortLimit if attr == "effort" else r.model.velocityLimit
    assert float(limit[1]) == pytest.approx(30.0 if attr == "effort" else 3.0)


def test_a_comment_that_mentions_an_entity_is_no_declaration(tmp_path):
    p = tmp_path / "ok.urdf"
    p.write_text(mutate("</robot>", "<!-- an example: <!ENTITY len \"0.4\"> -->\n</robot>"))
    r = L.load_robot(str(p))
    assert r.n == 3 and float(r.pi[19]) == pytest.approx(2.0)     # M2, kg
    p.write_text(mutate("</robot>", "<!-- a note --><!ENTITY len \"0.4\">\n</robot>"))
    with pytest.raises(UserError, match="entities"):
        L.load_robot(str(p))


def test_folder_and_fifo_are_not_regular_files(tmp_path):
    d = tmp_path / "robot.urdf"
    d.mkdir()
    with pytest.raises(UserError, match="folder, not a regular file"):
        L.load_robot(str(d))
    if not hasattr(os, "mkfifo"):
        pytest.skip("no FIFOs on this system")
    f = tmp_path / "pipe.urdf"
    os.mkfifo(f)
    with pytest.raises(UserError, match="not a regular file"):
        L.load_robot(str(f))


def test_robot_without_name_gets_the_file_name_with_a_warning(tmp_path):
    from linearity.model.urdf_check import URDFFixWarning
    p = tmp_path / "odd.urdf"
    p.write_text(BASE.replace('<robot name="planar_3r">', '<robot>'))
    with pytest.warns(URDFFixWarning, match="<robot> has no name; using 'odd'"):
        robot = L.load_robot(str(p))
    assert robot.n == 3


@pytest.mark.parametrize("attr", ["effort", "velocity"])
def test_missing_effort_or_velocity_is_zero_with_a_warning(tmp_path, attr):
    """urdfdom needs effort and velocity on every <limit>: 0 is filled in, the warning names
    the joint and the attribute, and the robot is the same as with an explicit 0."""
    from linearity.model.urdf_check import URDFFixWarning
    value = {"effort": 'effort="30.0" ', "velocity": ' velocity="3.0"'}[attr]
    p = tmp_path / "fix.urdf"
    p.write_text(mutate(J2_LIMIT, J2_LIMIT.replace(value, "")))
    with pytest.warns(URDFFixWarning, match=f"joint 'joint2' <limit> has no {attr}; using 0"):
        robot = L.load_robot(str(p))
    q = [(0.3), (-0.7), (1.1)]
    ref = L.load_robot("planar_3r")
    assert robot.n == 3
    assert np.allclose(L.build_dynamics(robot).G(q), L.build_dynamics(ref).G(q), atol=1e-12)
    k = 1
    lim = robot.model.effortLimit if attr == "effort" else robot.model.velocityLimit
    assert float(lim[k]) == 0.0


def test_cpp_stderr_is_captured_at_the_descriptor(capfd):
    from linearity.model.urdf_build import _captured_stderr
    with _captured_stderr() as got:
        os.write(2, b"Error: something from C++\n")
    assert got == ["Error: something from C++\n"]
    os.write(2, b"after\n")
    assert capfd.readouterr().err == "after\n"


# ---------------------------------------------------------------------- issue 23
from hypothesis import example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=300, deadline=None)
@given(st.text(min_size=1, max_size=10))
@example("0\x1f")        # str.strip() takes U+001F for space, float() does not: it was read as 0
@example("1\u2003")
def test_urdf_numbers_are_ascii_decimals_or_refused(text):
    """Arbitrary Unicode in a URDF number: refused, or ASCII and read exactly as float()."""
    import xml.etree.ElementTree as ET

    from linearity.model.urdf_check import URDFError, number
    el = ET.Element("mass", {"value": text})
    try:
        v = number(el, "value", "link 'x'")
    except URDFError:
        return
    assert text.strip().isascii() and "_" not in text and v == float(text)


def test_urdf_vectors_are_separated_by_xml_space_only():
    """Tabs and newlines separate numbers (XML white space); U+001F or an em space does not."""
    import xml.etree.ElementTree as ET

    from linearity.model.urdf_check import URDFError, vector
    assert vector(ET.Element("origin", {"xyz": " 0\t0.5\n1 "}), "xyz", "joint 'j'") == (0.0, 0.5, 1.0)
    for raw in ("0\x1f0 1", "0\u20030 1", "0 0 1\x1f"):
        with pytest.raises(URDFError, match="joint 'j'"):
            vector(ET.Element("origin", {"xyz": raw}), "xyz", "joint 'j'")


def test_axis_normalised_at_any_scale():
    from linearity.model.urdf_check import normalized_axis
    for v in ((0, 0, 1e200), (0, 0, 1e-300), (3e300, 4e300, 0), (1, 1, 1)):
        u = normalized_axis(tuple(float(x) for x in v))
        assert abs(sum(x * x for x in u) - 1.0) < 1e-15
    assert normalized_axis((3e300, 4e300, 0.0)) == pytest.approx((0.6, 0.8, 0.0), rel=1e-15)
