"""A small, safe reader of straight-line numeric MATLAB functions (machine-generated
expressions such as a Symbolic Math Toolbox export), evaluated with NumPy over many samples.

Only what such files contain is understood, and nothing else is run:

* statements ``name = expression;`` (comments ``%``, continuation ``...``, the ``function``
  line and ``end`` are skipped; any other statement is ignored unless the requested result
  depends on it, then it is an error naming it);
* expressions of numbers, variables, ``+ - * / ^`` and their element-wise forms ``.* ./ .^``,
  parentheses, the functions :data:`FUNCTIONS`, 1-based indexing ``v(k)`` of a variable with
  integer constants, and matrix literals ``[a, b; c, d]`` (commas between elements).

Each expression is translated to Python syntax, parsed with :mod:`ast`, and the tree is checked
node by node and evaluated by this module's own interpreter (no ``eval``/``exec``/``compile``
of the text).  Long sums and products are evaluated iteratively, so the depth of generated
expressions does not matter.  Inputs are given as arrays (one entry per sample); every variable
and result is then an array of samples.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np

#: Functions an expression may call (element-wise).
FUNCTIONS = {"sin": np.sin, "cos": np.cos, "exp": np.exp, "sqrt": np.sqrt, "abs": np.abs,
             "sign": np.sign, "tan": np.tan}
_BIN = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide,
        ast.Pow: np.power}
_NAME = re.compile(r"[A-Za-z_]\w*$")


class MatlabError(ValueError):
    """A file this reader cannot evaluate (with the statement or construct named)."""


def _strip_comments(text: str) -> str:
    out = []
    for line in text.splitlines():
        k = line.find("%")
        out.append(line if k < 0 else line[:k])
    return "\n".join(out)


def statements(text: str) -> list[tuple[str, str]]:
    """``(left, right)`` of every top-level ``left = right`` statement, in order; statements
    without ``=`` (``end``, bare calls) and the ``function`` line are left out."""
    text = _strip_comments(text).replace("...\n", " ").replace("...", " ")
    out, buf, depth = [], [], 0
    for ch in text + "\n":
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        if depth == 0 and ch in ";\n":
            stmt = "".join(buf).strip()
            buf = []
            if stmt and not stmt.startswith("function ") and "=" in stmt:
                left, right = stmt.split("=", 1)
                if not right.startswith("="):
                    out.append((left.strip(), right.strip()))
            continue
        buf.append(ch)
    return out


def to_python(expr: str) -> str:
    """MATLAB expression text in Python syntax: element-wise operators to ``* / **``, ``^`` to
    ``**``, matrix literals ``[a, b; c, d]`` to nested lists ``[[a, b], [c, d]]``."""
    if "'" in expr or '"' in expr:
        raise MatlabError(f"strings or transposes are not supported: {expr[:60]}")
    s = expr.replace(".*", "*").replace("./", "/").replace(".^", "**").replace("^", "**")
    out, brackets, parens = [], 0, 0
    for ch in s:
        if ch == "[":
            brackets += 1
            out.append("[[" if brackets == 1 else "[")
        elif ch == "]":
            out.append("]]" if brackets == 1 else "]")
            brackets -= 1
        elif ch == "(":
            parens += 1
            out.append(ch)
        elif ch == ")":
            parens -= 1
            out.append(ch)
        elif ch == ";" and brackets == 1 and parens == 0:
            out.append("],[")
        else:
            out.append(ch)
    return "".join(out)


def parse(text: str) -> ast.Expression:
    """``ast.parse(text, mode="eval")``; a long generated sum nests one level per term, beyond
    the parser's default depth, so a too-deep expression is parsed again in a thread with a
    large stack and a raised recursion limit."""
    try:
        return ast.parse(text, mode="eval")
    except RecursionError:
        pass
    import sys
    import threading
    box: dict = {}

    def work() -> None:
        old = sys.getrecursionlimit()
        sys.setrecursionlimit(max(old, 400_000))
        try:
            box["tree"] = ast.parse(text, mode="eval")
        except (RecursionError, SyntaxError, MemoryError) as e:
            box["error"] = e
        finally:
            sys.setrecursionlimit(old)

    size = threading.stack_size(512 * 2 ** 20)
    try:
        th = threading.Thread(target=work)
        th.start()
        th.join()
    finally:
        threading.stack_size(size)
    if "error" in box:
        raise MatlabError(f"expression too deeply nested to read ({box['error']})")
    return box["tree"]


def _names(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def _check(tree: ast.AST, where: str) -> None:
    """Refuse every construct outside the module docstring's list."""
    allowed = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Constant, ast.Name, ast.Load, ast.Call,
               ast.List, ast.USub, ast.UAdd, *_BIN)
    for n in ast.walk(tree):
        if not isinstance(n, allowed):
            raise MatlabError(f"{where}: '{type(n).__name__}' is not allowed in an expression")
        if isinstance(n, ast.Constant) and (isinstance(n.value, bool) or not isinstance(n.value, (int, float))):
            raise MatlabError(f"{where}: constant {n.value!r} is not a number")
        if isinstance(n, ast.Call) and (not isinstance(n.func, ast.Name) or n.keywords):
            raise MatlabError(f"{where}: only calls of named functions or indexing are allowed")


class _Interpreter:
    """Evaluates checked trees with the variables in ``env`` (arrays over samples)."""

    def __init__(self, env: dict, where: str):
        self.env, self.where = env, where

    def value(self, node: ast.AST):
        if isinstance(node, ast.Expression):
            return self.value(node.body)
        if isinstance(node, ast.Constant):
            return float(node.value)
        if isinstance(node, ast.Name):
            if node.id not in self.env:
                raise MatlabError(f"{self.where}: '{node.id}' is not defined")
            return self.env[node.id]
        if isinstance(node, ast.UnaryOp):
            v = self.value(node.operand)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.BinOp):
            return self.chain(node)
        if isinstance(node, ast.Call):
            return self.call(node)
        if isinstance(node, ast.List):
            return [self.value(e) for e in node.elts]
        raise MatlabError(f"{self.where}: cannot evaluate '{type(node).__name__}'")

    def chain(self, node: ast.BinOp):
        """A left-nested run of binary operations, evaluated without recursion on its spine."""
        spine = []
        while isinstance(node, ast.BinOp) and not isinstance(node.op, ast.Pow):
            spine.append((node.op, node.right))
            node = node.left
        if isinstance(node, ast.BinOp):   # a power at the bottom
            acc = np.power(self.value(node.left), self.value(node.right))
        else:
            acc = self.value(node)
        for op, right in reversed(spine):
            acc = _BIN[type(op)](acc, self.value(right))
        return acc

    def call(self, node: ast.Call):
        name = node.func.id  # type: ignore[attr-defined]  # checked: a Name
        if name in FUNCTIONS and name not in self.env:
            if len(node.args) != 1:
                raise MatlabError(f"{self.where}: {name}() takes one argument")
            return FUNCTIONS[name](self.value(node.args[0]))
        if name not in self.env:
            raise MatlabError(f"{self.where}: unknown function or variable '{name}'")
        idx = node.args
        if len(idx) != 1 or not (isinstance(idx[0], ast.Constant) and isinstance(idx[0].value, int)):
            raise MatlabError(f"{self.where}: only v(k) indexing with a constant k is supported")
        seq = self.env[name]
        k = int(idx[0].value) - 1
        if not 0 <= k < len(seq):
            raise MatlabError(f"{self.where}: index {k + 1} outside {name} (length {len(seq)})")
        return seq[k]


def _flat(value) -> list:
    """A matrix literal's rows flattened (column-major order is not needed: vectors only)."""
    if isinstance(value, list):
        return [x for row in value for x in (_flat(row) if isinstance(row, list) else [row])]
    return [value]


def evaluate(path, result: str, inputs: dict) -> np.ndarray:
    """Evaluate the statements of MATLAB file ``path`` that ``result`` depends on, with the
    named ``inputs`` (vectors: a list or (k, S) array, indexed ``q(1)`` …; S samples).  Returns
    the result as an array: (rows, columns, S) for a matrix literal, or as computed."""
    path = Path(path)
    stmts = statements(path.read_text(encoding="utf-8", errors="replace"))
    parsed: list[tuple[str, ast.Expression]] = []
    for left, right in stmts:
        if not _NAME.match(left):
            parsed.append((left, None))  # type: ignore[arg-type]  # unsupported; fine if unused
            continue
        try:
            tree = parse(to_python(right))
        except (SyntaxError, MatlabError):
            tree = None  # type: ignore[assignment]
        parsed.append((left, tree))
    needed = {result}
    for left, tree in reversed(parsed):
        if left in needed:
            if tree is None:
                raise MatlabError(f"{path.name}: cannot read the statement defining '{left}'")
            needed |= _names(tree) - set(FUNCTIONS)
    env: dict = {name: list(np.asarray(v, dtype=float)) if np.ndim(v) > 1 or isinstance(v, list)
                 else v for name, v in inputs.items()}
    if not any(left == result for left, _ in parsed):
        raise MatlabError(f"{path.name}: no statement defines '{result}'")
    for left, tree in parsed:
        if left not in needed or left in inputs:
            continue
        where = f"{path.name}: {left}"
        _check(tree, where)
        v = _Interpreter(env, where).value(tree)
        env[left] = _flat(v) if isinstance(v, list) and left != result else v
    out = env[result]
    if not isinstance(out, list):
        return np.asarray(out, dtype=float)
    rows = [r if isinstance(r, list) else [r] for r in out]
    if len({len(r) for r in rows}) != 1:
        raise MatlabError(f"{path.name}: the rows of '{result}' have different lengths")
    cells = np.broadcast_arrays(*[np.asarray(x, dtype=float) for r in rows for x in r])
    return np.array(cells).reshape((len(rows), len(rows[0])) + cells[0].shape)
