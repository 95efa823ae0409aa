"""Text for a terminal: names from input files are shown, never obeyed.

A joint, link or file name, a TOML key or a design value can hold control characters: ESC
and BEL sequences set the terminal's title or clear the screen, U+009B is an 8-bit CSI, a
bidirectional override reorders the line.  :func:`printable` replaces each by a visible
escape (``\\x1b``, ``\\u009b``); every error line and every name printed goes through it.
"""
from __future__ import annotations

import re

#: C0 controls, DEL, C1 controls (U+0080–U+009F, U+009B is CSI), line and paragraph
#: separators, and the bidirectional embedding, override and isolate characters.
_CONTROLS = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069\ufeff]")
_KEEP_LINES = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069\ufeff]")


def _escape(m: re.Match) -> str:
    c = m.group(0)
    return f"\\x{ord(c):02x}" if ord(c) < 0x80 else f"\\u{ord(c):04x}"


def printable(text: object, lines: bool = False) -> str:
    """``text`` with every control character replaced by a visible escape; ``lines`` keeps
    newlines and tabs (a multi-line table), else they are escaped too."""
    s = text if isinstance(text, str) else str(text)
    return (_KEEP_LINES if lines else _CONTROLS).sub(_escape, s)
