"""TOML text read with a size and a nesting cap, checked before ``tomllib`` parses it."""
from __future__ import annotations

import re

from .errors import UserError
from .paths import mb
from .run import forced

#: TOML inputs: the largest file (bytes) and the deepest nesting (brackets, or the parts of a
#: dotted key) read; ``tomllib`` takes quadratic time in a key's depth.  ``--force`` lifts both.
MAX_TOML_BYTES = 4 * 1024 ** 2
MAX_TOML_DEPTH = 64
_TOML_TOKEN = re.compile(r'"""|\'\'\'|\\.|["\'#\n\[\]{}.=,]')


def check_toml_text(text: str, what: str) -> None:
    """Refuse (:class:`UserError`) TOML text over :data:`MAX_TOML_BYTES` or nested deeper than
    :data:`MAX_TOML_DEPTH` (tables, arrays, dotted keys), before ``tomllib`` parses it; one
    pass over its punctuation, strings and comments skipped."""
    if forced():
        return
    if len(text) > MAX_TOML_BYTES:
        raise UserError(f"{what} is {mb(len(text))}, over the cap of {mb(MAX_TOML_BYTES)} for TOML "
                        "files; add --force to read it anyway")
    depth = deepest = dots = 0
    quote: str | None = None
    comment = value = False
    for m in _TOML_TOKEN.finditer(text):
        t = m.group(0)
        if comment:
            comment = t != "\n"
            continue
        if quote is not None:
            if t == quote or (t == "\n" and len(quote) == 1):
                quote = None
            continue
        if t in ('"', "'", '"""', "\'\'\'"):
            quote = t
        elif t == "#":
            comment = True
        elif t in "[{":
            depth += 1
        elif t in "]}":
            depth = max(depth - 1, 0)
        elif t == "." and not value:
            dots += 1
        elif t == "=":
            value = True
        if t in ("\n", ",", "{"):
            value, dots = False, 0
        deepest = max(deepest, depth + dots)
        if deepest > MAX_TOML_DEPTH:
            raise UserError(f"{what} is nested more than {MAX_TOML_DEPTH} levels deep (tables, arrays or "
                            "dotted keys); flatten it, or add --force to read it anyway")
