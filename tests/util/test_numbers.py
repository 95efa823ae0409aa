"""The number parser: values against Python's own arithmetic, and bad input always a
NumberError (never a traceback, never a non-finite or complex value)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from linearity._util.errors import UserError
from linearity._util.numbers import (
    NumberError,
    check_magnitude,
    parse_decimal,
    parse_int,
    parse_intervals,
    parse_list,
    parse_number,
    to_float,
)


@pytest.mark.parametrize("text, value", [
    ("1", 1.0), ("-0.5", -0.5), ("1e-3", 1e-3), ("pi", math.pi), ("-pi/2", -math.pi / 2),
    ("3*pi/4", 3 * math.pi / 4), ("2**-3", 0.125), ("(1+2)*3", 9.0), ("  +4 ", 4.0),
    ("2**3**2", 2.0 ** 9), ("9" * 99, 1e99), ("1e308", 1e308), (".5", 0.5), ("5.", 5.0),
])
def test_values(text, value):
    assert parse_number(text) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize("text, cause", [
    ("9**9**9", "exponent"), ("(9**9)**90", "overflows"), ("10**400", "overflows"), ("1" * 400, "too long"),
    ("(-8)**0.5", "not a real number"), ("+".join(["1"] * 5000), "too long"),
    ("True", "boolean"), ("False", "boolean"), ("1j", "not a real number"), ("1e400", "not finite"),
    ("nan", "unknown name"), ("inf", "unknown name"), ("1/0", "divides by zero"),
    ("__import__('os')", "not a number"), ("x", "unknown name"), ("", "empty"), ("2**2000", "exponent"),
    ("1e300*1e300", "overflows"), ("((((((((((((((((((((((1))))))))))))))))))))))", ""),
    ("-" * 25 + "1", "nested too deeply"), ("+".join(["1"] * 40), "too complex"),
    ("'1'", "not a real number"), ("[1]", "not a number"), ("1 if 1 else 2", "not a number"),
    ("0.1.2", "not a number"), ("1e", "not a number"),
])
def test_bad_text_is_a_clear_error(text, cause):
    if cause == "":  # parentheses alone add no depth: accepted
        assert parse_number(text) == 1.0
        return
    with pytest.raises(NumberError, match=cause) as e:
        parse_number(text, "--q")
    assert str(e.value).startswith("--q: ")


@pytest.mark.parametrize("v", [True, False, np.bool_(True), 1 + 2j, float("nan"), float("inf"), 10 ** 400,
                               None, [1.0], object()])
def test_bad_python_values(v):
    with pytest.raises(NumberError):
        to_float(v, "x")


def test_lists():
    assert parse_list("1,-0.5,pi/2", "--q").tolist() == [1.0, -0.5, math.pi / 2]
    assert parse_list([1, 2.5], "w").tolist() == [1.0, 2.5]
    for bad in ("0.1,,0.2", "1,2,", ",1", "", " , "):
        with pytest.raises(NumberError, match="empty"):
            parse_list(bad, "--q")
    with pytest.raises(NumberError, match="expected 3"):
        parse_list("1,2", "--gravity", 3)
    with pytest.raises(NumberError, match="boolean"):
        parse_list([1.0, True], "g")
    with pytest.raises(NumberError, match="NaN"):
        parse_list(np.array([0.0, np.nan]), "g")
    with pytest.raises(NumberError, match="too many"):
        parse_list(",".join(["1"] * 20000), "--q")


def test_intervals():
    assert parse_intervals("0:2*pi,-1:1", "--region", 2) == [(0.0, 2 * math.pi), (-1.0, 1.0)]
    for bad, cause in (("0:1,,0:1", "empty"), ("0:1", "expected 2"), ("0:1:2,0:1", "not lo:hi"),
                       ("0:True,0:1", "boolean")):
        with pytest.raises(NumberError, match=cause):
            parse_intervals(bad, "--region", 2)


# ---------------------------------------------------------------------- properties
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@given(finite)
def test_repr_of_any_float_parses_back_exactly(x):
    assert parse_number(repr(x)) == x
    assert parse_number(f"-({x!r})") == -x


_exprs = st.recursive(
    st.one_of(st.integers(-1000, 1000).map(lambda i: f"{i}.0"),
              st.floats(-1e3, 1e3, allow_nan=False).map(repr), st.just("pi")),
    lambda inner: st.one_of(
        st.tuples(inner, st.sampled_from("+-*/"), inner).map(lambda t: f"({t[0]}){t[1]}({t[2]})"),
        inner.map(lambda s: f"-({s})")),
    max_leaves=6)


def _python_float_value(text: str) -> tuple[float | None, bool]:
    """The reference: Python's own float arithmetic on the expression's tree (the same IEEE
    operations in the same order), and whether some intermediate value was not finite
    (``None`` for a division by zero)."""
    import ast
    import operator
    ops = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv}
    inf_seen = False

    def ev(node: ast.AST) -> float:
        nonlocal inf_seen
        if isinstance(node, ast.Constant):
            v = float(node.value)
        elif isinstance(node, ast.Name):
            v = math.pi
        elif isinstance(node, ast.UnaryOp):
            v = -ev(node.operand) if isinstance(node.op, ast.USub) else ev(node.operand)
        else:
            assert isinstance(node, ast.BinOp)
            v = ops[type(node.op)](ev(node.left), ev(node.right))
        inf_seen |= not math.isfinite(v)
        return v

    try:
        return ev(ast.parse(text, mode="eval").body), inf_seen
    except ZeroDivisionError:
        return None, inf_seen


@given(_exprs)
@settings(max_examples=300, deadline=None)
def test_expressions_match_python_float_arithmetic_or_fail_cleanly(text):
    expected, inf_seen = _python_float_value(text)
    try:
        got = parse_number(text)
    except NumberError as e:
        bounded = any(k in str(e) for k in ("too long", "too complex", "nested too deeply"))
        # refused: too big to parse, a division by zero, or a value (the result or an
        # intermediate, such as pi/(pi/2.2e-309), which Python silently takes to 0) beyond ±1.8e308
        assert bounded or expected is None or (inf_seen and "overflows" in str(e)), (text, str(e))
        return
    assert not inf_seen and got == expected


@pytest.mark.parametrize("text", ["(pi)/((pi)/(2.225073858507203e-309))", "(1e308)*(10.0)",
                                  "(1e308)*(10.0)-(1e308)*(10.0)"])
def test_an_intermediate_overflow_is_refused_not_taken_to_zero_or_nan(text):
    """Python's floats give 0.0, inf and nan here; the parser names the overflow."""
    assert _python_float_value(text)[1]
    with pytest.raises(NumberError, match="overflows"):
        parse_number(text)


@given(st.text(max_size=300))
@settings(max_examples=500, deadline=None)
def test_any_text_is_a_finite_float_or_a_user_error(text):
    try:
        v = parse_number(text)
    except UserError:
        return
    assert isinstance(v, float) and math.isfinite(v)


@given(st.text(alphabet="0123456789.e+-*/()pi ,:", max_size=200))
@settings(max_examples=500, deadline=None)
def test_operator_soup_lists_and_intervals_never_crash(text):
    for fn in (lambda: parse_list(text, "--q"), lambda: parse_intervals(text, "--region")):
        try:
            out = fn()
        except UserError:
            continue
        assert np.isfinite(np.asarray(out, dtype=float)).all()


# ---------------------------------------------------------------------- ASCII decimals only
@pytest.mark.parametrize("text, cause", [
    ("0x10", "not a decimal number"), ("0o17", "not a decimal number"), ("0b1", "not a decimal number"),
    ("1_0", "underscores"), ("1_000", "underscores"), ("２.0", "non-ASCII digit '２'"),
    ("٣", "non-ASCII digit"), ("1e-３", "non-ASCII"), ("π/2", "non-ASCII character 'π'"),
    ("0X1p3", "not a"), ("1\u00a0", "non-ASCII"),
])
def test_only_ascii_decimal_digits(text, cause):
    for parse in (parse_number, parse_decimal):
        with pytest.raises(NumberError, match=cause if parse is parse_number or "decimal" not in cause
                           else "not a decimal number"):
            parse(text, "--q")


def test_decimal_and_int():
    assert parse_decimal(" -1.5e3 ", "x") == -1500.0
    for bad in ("pi", "1+1", "", "nan", "inf", "1e400", "0x1", "１"):
        with pytest.raises(NumberError):
            parse_decimal(bad, "x")
    assert parse_int("42", "--seed", 0, 2 ** 32 - 1) == 42
    for bad, cause in (("-1", "must be 0 ≤ --seed"), ("4294967296", "must be"), ("1" * 400, "too large"),
                       ("1.0", "not an integer"), ("１", "non-ASCII"), ("1_0", "underscores"),
                       ("0x1", "not an integer"), ("", "empty"), (True, "boolean")):
        with pytest.raises(NumberError, match=cause):
            parse_int(bad, "--seed", 0, 2 ** 32 - 1)


def test_magnitudes():
    assert check_magnitude([1, -2], "x", 10).tolist() == [1.0, -2.0]
    for bad in ([0, 11], [float("nan")], [float("inf")]):
        with pytest.raises(NumberError, match="plausible range ±10"):
            check_magnitude(bad, "x", 10)


_ASCII_NUM = "0123456789.eE+-"


@settings(max_examples=300, deadline=None)
@given(st.text(min_size=1, max_size=12))
def test_arbitrary_unicode_refused_or_parsed_as_ascii(text):
    """Any text in a numeric field is refused, or it is ASCII and parses exactly as float()."""
    for parse in (parse_number, parse_decimal):
        try:
            v = parse(text, "x")
        except NumberError:
            continue
        assert text.isascii() and "_" not in text
        if parse is parse_decimal or all(c in _ASCII_NUM + " " for c in text.strip()):
            try:
                ref = float(text)
            except ValueError:
                ref = None  # an expression such as 1+2
            if ref is not None:
                assert v == ref
    try:
        k = parse_int(text, "x")
    except NumberError:
        return
    assert text.isascii() and k == int(text)


# ------------------------------------------------------------------ angle unit suffixes
@pytest.mark.parametrize("text,value", [("30deg", math.pi / 6), ("-90 deg", -math.pi / 2), ("0.5rad", 0.5),
                                        ("-pi/4rad", -math.pi / 4), ("3*pi/4", 3 * math.pi / 4),
                                        ("180deg", math.pi)])
def test_angle_suffix_gives_radians(text, value):
    assert parse_number(text) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize("text", ["deg", "rad", "30degdeg", "1degg", "30 grad", "30°"])
def test_angle_suffix_errors(text):
    with pytest.raises(NumberError):
        parse_number(text, "--q")


def test_step_stays_degrees_unless_suffixed():
    import argparse

    from linearity.cli.simulate import parse_steps
    from linearity.model.robot import load_robot
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("odtu_aselsan")
    got = parse_steps(argparse.Namespace(step="30,0.5rad,-45deg"), robot)
    assert got == pytest.approx([math.pi / 6, 0.5, -math.pi / 4], rel=1e-15)
