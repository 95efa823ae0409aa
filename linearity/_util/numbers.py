"""Numbers typed by people: ``1e-3``, ``-pi/2``, ``3*pi/4``, ``2**-3``, comma lists and
``lo:hi`` intervals — parsed from the syntax tree (:mod:`ast`), never with ``eval``.

Allowed: decimal literals (``1``, ``0.5``, ``1e-3``), the name ``pi``, ``+ - * / **``,
unary ``+ -`` and parentheses; an angle may end in a unit, ``deg`` or ``rad`` (``30deg``,
``-pi/4rad``), and is then in radians.  Everything is evaluated in floating point, so no
arbitrarily large integer is ever built.  Bounds (so that no input can make the parser
slow, recurse deeply or run out of memory):

* :data:`MAX_CHARS` characters per expression and :data:`MAX_NODES` syntax-tree nodes,
  :data:`MAX_DEPTH` levels of nesting;
* ``|exponent| ≤`` :data:`MAX_EXPONENT` in ``a ** b``;
* every intermediate and the result must be a finite real number (overflow, ``1/0``,
  ``(-8)**0.5`` are errors).

Digits are ASCII decimal digits only: no hexadecimal, octal or binary literals (``0x10``,
``0o17``), no underscores (``1_0``) and no other Unicode digits (``２``, ``٣``) — Python's own
``float()``/``int()`` accept the last two, so every reader of numbers (command line, TOML and
JSON strings, CSV cells, URDF attributes) goes through :func:`parse_number`,
:func:`parse_decimal` or :func:`parse_int`.  Booleans (``True``, or a Python ``bool`` passed to
the API), complex numbers and empty list entries (``0.1,,0.2``) are refused everywhere alike.  Every problem is a
:class:`NumberError` naming the option or key (``what``) and the offending text.
"""
from __future__ import annotations

import ast
import math
import numbers as _numbers
import re
from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import UserError

#: Longest accepted expression (characters, after stripping blanks at both ends).
MAX_CHARS = 100
#: Most syntax-tree nodes in one expression.
MAX_NODES = 60
#: Deepest nesting of operations.
MAX_DEPTH = 20
#: Largest exponent magnitude in ``a ** b``.
MAX_EXPONENT = 1000.0
#: Longest comma list (entries).
MAX_ENTRIES = 10000

_BLANKS = " \t\r\n\f\v"  # ASCII blanks only: a no-break space is not stripped, it is refused
#: A decimal literal with ASCII digits (no sign): ``1``, ``0.5``, ``.5``, ``1e-3``.
_LITERAL = r"([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?"
DECIMAL = re.compile(rf"^[+-]?{_LITERAL}$", re.ASCII)
_LITERAL_RE = re.compile(rf"^{_LITERAL}$", re.ASCII)
_INT = re.compile(r"^[+-]?[0-9]+$", re.ASCII)
#: Longest integer accepted as text (digits).
MAX_INT_DIGITS = 20
_HINT = ("numbers and expressions in pi such as -pi/2 or 1e-3 are allowed, angles with a unit "
         "suffix such as 30deg or 0.5rad")


class NumberError(UserError):
    """A number, list or interval typed by a user cannot be read."""


def parse_number(s: Any, what: str = "value") -> float:
    """A finite float from a number or a string holding a number or an expression in ``pi``.

    ``what`` names the source (``--q``, ``links[0].mass``) in the error message."""
    if not isinstance(s, str):
        return to_float(s, what)
    text, factor = split_angle_unit(s.strip(_BLANKS))
    if factor is not None:   # 30deg, 0.5rad: an angle, in radians
        if split_angle_unit(text)[1] is not None:
            raise NumberError(f"{what}: '{_short(s.strip(_BLANKS))}' has two units; give one (30deg or 0.5rad)")
        return _finite(parse_number(text, what) * factor, what, s.strip(_BLANKS))
    if not text:
        raise NumberError(f"{what}: empty value; {_HINT}")
    if len(text) > MAX_CHARS:
        raise NumberError(f"{what}: '{_short(text)}' is too long ({len(text)} characters; at most "
                          f"{MAX_CHARS} in one number)")
    _ascii_digits(text, what)
    try:
        tree = ast.parse(text, mode="eval")
    except (SyntaxError, ValueError, MemoryError, RecursionError):
        raise NumberError(f"{what}: '{_short(text)}' is not a number ({_HINT})") from None
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            lit = ast.get_source_segment(text, node) or ""
            if not _LITERAL_RE.match(lit):
                raise NumberError(f"{what}: '{_short(text)}': '{_short(lit)}' is not a decimal number "
                                  "(hexadecimal, octal and binary literals are not accepted)")
    for nodes, _ in enumerate(ast.walk(tree), start=1):
        if nodes > MAX_NODES:
            raise NumberError(f"{what}: '{_short(text)}' is too complex (more than {MAX_NODES} "
                              "terms); give the value as a number")
    try:
        v = _eval(tree.body, what, text, 0)
    except NumberError:
        raise
    except (OverflowError, RecursionError):
        raise NumberError(f"{what}: '{_short(text)}' overflows (its value is beyond ±1.8e308)") from None
    except ZeroDivisionError:
        raise NumberError(f"{what}: '{_short(text)}' divides by zero") from None
    except (ValueError, TypeError):  # math.pow domain: (-8)**0.5
        raise NumberError(f"{what}: '{_short(text)}' is not a real number") from None
    return _finite(v, what, text)


def parse_decimal(s: Any, what: str = "value") -> float:
    """A finite float from a plain decimal literal (``-0.5``, ``1e-3``; no expressions), as in
    CSV cells and URDF attributes; ASCII digits only."""
    text = s.strip(_BLANKS) if isinstance(s, str) else s
    if not isinstance(text, str) or not DECIMAL.match(text):
        if isinstance(text, str):
            _ascii_digits(text, what)
        raise NumberError(f"{what}: '{_short(str(s))}' is not a decimal number")
    return _finite(float(text), what, text)


def parse_int(s: Any, what: str = "value", lo: int | None = None, hi: int | None = None) -> int:
    """An integer from ASCII decimal digits (``-3``, ``42``; at most :data:`MAX_INT_DIGITS`
    digits), within ``lo ≤ v ≤ hi`` if given; or from a Python ``int`` (not a bool)."""
    if isinstance(s, (bool, np.bool_)):
        raise NumberError(f"{what}: expected an integer, got the boolean {s}")
    if isinstance(s, (int, np.integer)):
        v = int(s)
    elif isinstance(s, str):
        text = s.strip(_BLANKS)
        if not text:
            raise NumberError(f"{what}: empty value; give an integer")
        _ascii_digits(text, what)
        if not _INT.match(text):
            raise NumberError(f"{what}: '{_short(text)}' is not an integer (decimal digits only)")
        if len(text.lstrip("+-")) > MAX_INT_DIGITS:
            raise NumberError(f"{what}: '{_short(text)}' is too large ({len(text.lstrip('+-'))} digits)")
        v = int(text)
    else:
        raise NumberError(f"{what}: expected an integer, got {type(s).__name__}")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        rng = f"{'' if lo is None else f'{lo} ≤ '}{what}{'' if hi is None else f' ≤ {hi}'}"
        raise NumberError(f"{what} must be {rng}, got {_short(str(v))}")
    return v


def _ascii_digits(text: str, what: str) -> None:
    """Refuse non-ASCII characters and underscores in a number."""
    for ch in text:
        if not ch.isascii():
            kind = "digit" if ch.isdigit() else "character"
            raise NumberError(f"{what}: '{_short(text)}' contains the non-ASCII {kind} '{ch}' "
                              f"(U+{ord(ch):04X}); numbers take the ASCII digits 0-9 only")
    if "_" in text:
        raise NumberError(f"{what}: '{_short(text)}' is not a number: underscores are not accepted "
                          "(write 1000, not 1_000)")


#: Angle unit suffixes (``30deg``, ``-pi/4rad``) and their factor to radians.
ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}


def split_angle_unit(text: str) -> tuple[str, float | None]:
    """``"30deg"`` → ``("30", π/180)``; ``"0.5 rad"`` → ``("0.5", 1.0)``; text without a unit
    suffix → ``(text, None)``."""
    for unit, factor in ANGLE_UNITS.items():
        if text.endswith(unit) and text[:-len(unit)].strip():
            return text[:-len(unit)].strip(), factor
    return text, None


def to_float(v: Any, what: str = "value") -> float:
    """A finite float from a Python/numpy number (not a bool, not complex) or a string."""
    if isinstance(v, str):
        return parse_number(v, what)
    if isinstance(v, (bool, np.bool_)):
        raise NumberError(f"{what}: expected a number, got the boolean {v}")
    if isinstance(v, _numbers.Complex) and not isinstance(v, _numbers.Real):
        raise NumberError(f"{what}: expected a real number, got {v!r}")
    if not isinstance(v, _numbers.Real):
        raise NumberError(f"{what}: expected a number, got {type(v).__name__}")
    try:
        x = float(v)
    except OverflowError:  # a huge int
        raise NumberError(f"{what}: {_short(str(v))} is out of range (beyond ±1.8e308)") from None
    return _finite(x, what, str(v))


def parse_list(text: Any, what: str, n: int | None = None) -> np.ndarray:
    """``"1,-0.5,pi/2"`` (or a sequence of numbers) → float array; ``n`` = required count.

    Empty entries (``1,,2``, a trailing comma) are errors."""
    if isinstance(text, str):
        parts = [p.strip() for p in text.split(",")]
        if len(parts) > MAX_ENTRIES:
            raise NumberError(f"{what}: {len(parts)} entries is too many (at most {MAX_ENTRIES})")
        if parts == [""]:
            raise NumberError(f"{what}: empty list; give comma-separated numbers")
        for i, p in enumerate(parts):
            if not p:
                raise NumberError(f"{what}: entry {i + 1} of '{_short(text)}' is empty; give "
                                  "comma-separated numbers without empty entries")
        vals = [parse_number(p, what) for p in parts]
    else:
        if isinstance(text, (bool, np.bool_, _numbers.Number)):
            seq: Sequence = [text]
        elif isinstance(text, np.ndarray):
            if text.dtype == bool or text.dtype.kind == "c":
                raise NumberError(f"{what}: expected real numbers, got an array of {text.dtype}")
            seq = text.reshape(-1).tolist()
        else:
            try:
                seq = list(text)
            except TypeError:
                raise NumberError(f"{what}: expected a list of numbers, got {type(text).__name__}") from None
        vals = [to_float(v, f"{what}[{i}]") for i, v in enumerate(seq)]
        if not vals:
            raise NumberError(f"{what}: empty list")
    arr = np.array(vals, dtype=float)
    if n is not None and arr.size != n:
        raise NumberError(f"{what} has {arr.size} values; expected {n}")
    return arr


def parse_intervals(text: str, what: str, n: int | None = None) -> list[tuple[float, float]]:
    """``"0:2*pi,-pi/2:pi/4"`` → ``[(lo, hi), …]`` (one ``lo:hi`` per entry; order not checked)."""
    if not isinstance(text, str):
        raise NumberError(f"{what}: expected text like 0:pi,-1:1")
    parts = [p.strip() for p in text.split(",")]
    if len(parts) > MAX_ENTRIES:
        raise NumberError(f"{what}: {len(parts)} entries is too many (at most {MAX_ENTRIES})")
    for i, p in enumerate(parts):
        if not p:
            raise NumberError(f"{what}: interval {i + 1} of '{_short(text)}' is empty; give lo:hi per joint")
    if n is not None and len(parts) != n:
        raise NumberError(f"{what} has {len(parts)} intervals; expected {n} (one lo:hi per joint)")
    out = []
    for k, p in enumerate(parts):
        if p.count(":") != 1:
            raise NumberError(f"{what}: interval {k + 1} '{_short(p)}' is not lo:hi")
        lo, hi = p.split(":")
        out.append((parse_number(lo, f"{what} interval {k + 1}"), parse_number(hi, f"{what} interval {k + 1}")))
    return out


def finite_array(x: Any, what: str, size: int | None = None) -> np.ndarray:
    """``x`` as a flat float array of finite real numbers (``size`` entries if given); for the
    Python API (NaN gravity or NaN π are errors, not NaN results)."""
    if isinstance(x, (str, list, tuple)):
        arr = parse_list(x, what)  # entry by entry: a True among floats is an error too
    else:
        try:
            arr = np.asarray(x)
        except (TypeError, ValueError):
            raise NumberError(f"{what}: expected numbers, got {type(x).__name__}") from None
        if arr.dtype == bool or arr.dtype.kind in "cOSUV":
            if arr.dtype.kind == "O":
                arr = parse_list(arr.reshape(-1).tolist(), what)
            else:
                raise NumberError(f"{what}: expected real numbers, got an array of {arr.dtype}")
        arr = arr.astype(float).reshape(-1)
    if size is not None and arr.size != size:
        raise NumberError(f"{what} has {arr.size} entries; expected {size}")
    bad = ~np.isfinite(arr)
    if bad.any():
        k = int(np.argmax(bad))
        raise NumberError(f"{what}: entry {k + 1} is {arr[k]} (every entry must be a finite number)")
    return arr


# ---------------------------------------------------------------------- internals
def _short(text: str, n: int = 40) -> str:
    return text if len(text) <= n else text[:n] + "…"


def _finite(x: float, what: str, text: str) -> float:
    if math.isnan(x):
        raise NumberError(f"{what}: '{_short(text)}' is not a number (NaN)")
    if not math.isfinite(x):
        raise NumberError(f"{what}: '{_short(text)}' is not finite (beyond ±1.8e308)")
    return x


def _eval(node: ast.AST, what: str, text: str, depth: int) -> float:
    if depth > MAX_DEPTH:
        raise NumberError(f"{what}: '{_short(text)}' is nested too deeply (more than {MAX_DEPTH} levels)")
    if isinstance(node, ast.Constant):
        v = node.value
        if isinstance(v, bool):
            raise NumberError(f"{what}: '{_short(text)}' is a boolean, not a number")
        if isinstance(v, (int, float)):
            return _finite(float(v), what, text)  # float(int) raises OverflowError past 1.8e308
        raise NumberError(f"{what}: '{_short(text)}' is not a real number ({_HINT})")
    if isinstance(node, ast.Name):
        if node.id == "pi":
            return math.pi
        raise NumberError(f"{what}: '{_short(text)}' is not a number: unknown name '{node.id}' ({_HINT})")
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        x = _eval(node.operand, what, text, depth + 1)
        return -x if isinstance(node.op, ast.USub) else x
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)):
        a = _eval(node.left, what, text, depth + 1)
        b = _eval(node.right, what, text, depth + 1)
        if isinstance(node.op, ast.Add):
            r = a + b
        elif isinstance(node.op, ast.Sub):
            r = a - b
        elif isinstance(node.op, ast.Mult):
            r = a * b
        elif isinstance(node.op, ast.Div):
            r = a / b
        else:
            if abs(b) > MAX_EXPONENT:
                raise NumberError(f"{what}: '{_short(text)}': exponent {b:g} is too large "
                                  f"(|exponent| ≤ {MAX_EXPONENT:g})")
            r = math.pow(a, b)  # real only: ValueError for (-8)**0.5, OverflowError past 1.8e308
        if not math.isfinite(r):
            raise OverflowError
        return r
    raise NumberError(f"{what}: '{_short(text)}' is not a number ({_HINT})")


# ---------------------------------------------------------------------- plausible magnitudes
#: Plausible ranges of the numbers that enter the physics (SI); beyond them squares and
#: products overflow or lose all precision, and the value is almost surely a unit mistake.
MAX_LENGTH = 1e3        # m: positions, lengths, CoMs, spring points, origins
MAX_MASS = 1e6          # kg
MAX_INERTIA = 1e6       # kg·m²
MAX_STIFFNESS = 1e9     # N/m
MAX_WEIGHT = 1e12       # Linearity-Index weights
MIN_REGION_WIDTH = 1e-9  # rad or m: the narrowest Linearity-Index interval


def check_magnitude(x: Any, what: str, bound: float, unit: str = "") -> np.ndarray:
    """Refuse (:class:`NumberError`) an entry of ``x`` with ``|x| > bound``, naming the value
    and the range; returns ``x`` as a float array."""
    arr = np.asarray(x, dtype=float).reshape(-1)
    bad = ~(np.abs(arr) <= bound)
    if bad.any():
        v = arr[int(np.argmax(bad))]
        raise NumberError(f"{what}: {v:g} is outside the plausible range ±{bound:g}"
                          f"{' ' + unit if unit else ''}; check the units")
    return arr
