"""xacro without running code: an allow-list evaluator for ``${…}`` and bounded expansion.

A ``.xacro`` file is a program: the ``xacro`` package evaluates every ``${…}`` with Python's
``eval`` (its ``safe_eval`` only refuses names that start with ``__`` at the top level, which a
lambda or a comprehension hides).  By default the toolkit expands a ``.xacro`` with the
``xacro`` package but with :func:`evaluate` in place of ``eval`` (the :class:`Guard` context):

* ``${…}`` may hold numbers, strings, ``True``/``False``/``None``, properties, arithmetic
  (``+ - * / // % **``), comparisons, ``and``/``or``/``not``, ``a if c else b``, lists, tuples,
  indexing and slicing, ``math`` functions and constants (``pi``, ``radians``…, also as
  ``math.pi``), the builtins xacro exposes that compute values (:data:`BUILTINS`), a few string
  methods (:data:`STR_METHODS`), ``xacro.arg``/``load_yaml``/``dotify``/``tokenize``/``fatal``
  /``warning``/``message``, and dotted access into namespaces and YAML dictionaries.  Nothing
  else — no lambda, comprehension, attribute of an object, ``__`` name, or call of a value that
  is not on the list; such an expression is :class:`XacroRefused`, naming the file and the
  expression.
* ``$(…)``: ``arg``, ``find``, ``dirname``, and ``eval`` (through :func:`evaluate`).
* ``<xacro:include>``, ``load_yaml`` and ``$(find …)`` read only regular files (opened
  non-blocking: never a FIFO) under the model's folder (:func:`model_root`), the
  ``--package-path`` folders, ``ROS_PACKAGE_PATH`` and the ROS packages (a folder with a
  ``package.xml``) that ``$(find …)`` names; symbolic links are followed before the check.
* The expansion is capped while it runs: :data:`MAX_ELEMENTS` elements visited,
  :data:`MAX_TEXT` characters per value and :data:`MAX_TOTAL_TEXT` in all, integers of at most
  :data:`MAX_INT_BITS` bits, :data:`MAX_INCLUDE_DEPTH` nested includes and
  :data:`MAX_MACRO_DEPTH` nested macro calls.  ``--force`` lifts the element and text caps.

``--trust-xacro`` skips the evaluator and the folder rule (xacro's own ``eval``, as ``xacro``
itself runs); the file checks and caps stay.
"""
from __future__ import annotations

import ast
import math
import operator
import os
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .._util.errors import UserError

#: Caps of one expansion (the element and text caps are lifted by ``--force``).
MAX_ELEMENTS = 20_000
MAX_TEXT = 1_000_000
MAX_TOTAL_TEXT = 50_000_000
MAX_INT_BITS = 4096
MAX_INCLUDE_DEPTH = 20
MAX_MACRO_DEPTH = 100
MAX_RANGE = 100_000
MAX_YAML_NODES = 1_000_000

#: Builtins (by xacro's names, top level and ``python.…``) that may be called.
BUILTINS = ("abs", "min", "max", "round", "len", "str", "float", "int", "bool", "sum", "sorted",
            "range", "list", "tuple", "dict", "zip", "enumerate", "any", "all", "reversed", "set",
            "divmod", "ord", "repr")
#: String methods that may be called (their result is size-checked).
STR_METHODS = ("upper", "lower", "strip", "lstrip", "rstrip", "split", "rsplit", "replace",
               "startswith", "endswith", "join", "capitalize", "title", "find", "count",
               "isdigit", "isalpha")
#: ``math`` functions left out: their work grows with the value of the argument.
MATH_EXCLUDED = ("factorial", "comb", "perm", "prod")
#: ``xacro.…`` functions that may be called.
XACRO_FUNCS = ("arg", "load_yaml", "dotify", "tokenize", "fatal", "warning", "message", "error",
               "abs_filename", "print_location")

_SUBFOLDERS = ("urdf", "urdfs", "robots", "robot", "xacro", "description", "model", "models")


class XacroRefused(UserError):
    """A ``.xacro`` needs more than the allow-list (or breaks a cap); the message names the file,
    the expression and ``--trust-xacro``."""


def _shown(s: str, n: int = 80) -> str:
    from .._util.text import printable
    s = printable(" ".join(str(s).split()))
    return s if len(s) <= n else s[:n] + "…"


class _Refusal(Exception):
    """Raised inside the evaluator; turned into :class:`XacroRefused` with the file and text."""


def model_root(path: Path) -> Path:
    """The model's folder: the nearest folder (up to 3 levels above the file) holding a
    ``package.xml``, else the parent of a ``urdf/``, ``robots/``… folder, else the file's folder."""
    here = Path(os.path.realpath(path)).parent
    for d in [here, *list(here.parents)[:3]]:
        if (d / "package.xml").is_file():
            return d
    if here.name.lower() in _SUBFOLDERS:
        return here.parent
    return here


# ---------------------------------------------------------------------- the evaluator
_BINOPS: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
    ast.Div: operator.truediv, ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod,
    ast.Pow: operator.pow}
_CMPOPS: dict[type, Callable[[Any, Any], Any]] = {
    ast.Eq: operator.eq, ast.NotEq: operator.ne, ast.Lt: operator.lt, ast.LtE: operator.le,
    ast.Gt: operator.gt, ast.GtE: operator.ge, ast.In: lambda a, b: a in b,
    ast.NotIn: lambda a, b: a not in b, ast.Is: operator.is_, ast.IsNot: operator.is_not}
_UNOPS: dict[type, Callable[[Any], Any]] = {
    ast.USub: operator.neg, ast.UAdd: operator.pos, ast.Not: operator.not_}
_FORMAT_WIDTH = re.compile(r"%[-#0 +(\w)]*?(\d{3,}|\*)")


def weight(v: Any, cap: int = MAX_TEXT) -> int:
    """A size of ``v`` (characters of its strings, one per number), counted up to ``cap``."""
    total, stack = 0, [v]
    while stack and total <= cap:
        x = stack.pop()
        if isinstance(x, str):
            total += len(x) + 1
        elif isinstance(x, dict):
            total += 1
            stack += list(x.keys()) + list(x.values())
        elif isinstance(x, (list, tuple, set, frozenset)):
            total += 1
            stack += list(x)
        else:
            total += 1
    return total


class Evaluator:
    """Evaluates one ``${…}`` expression over xacro's symbol table, node by allowed node."""

    def __init__(self, calls: dict[int, tuple[Any, Callable]], namespaces: tuple[type, ...],
                 dict_types: tuple[type, ...], text_cap: int) -> None:
        self.calls = calls              # id(allowed callable) → (it, what to call instead)
        self.namespaces = namespaces    # xacro's NameSpace / Table: dotted access is a lookup
        self.dict_types = dict_types
        self.text_cap = text_cap

    def evaluate(self, expr: str, symbols: Any) -> Any:
        """The value of ``expr``; :class:`_Refusal` naming the construct if it is not allowed."""
        if "__" in expr:
            raise _Refusal("a name with a double underscore")
        try:
            tree = ast.parse(expr.strip(), mode="eval")
        except (SyntaxError, ValueError) as e:
            raise SyntaxError(f"invalid expression ({e.msg if isinstance(e, SyntaxError) else e})") from None
        return self.node(tree.body, symbols)

    def check(self, v: Any) -> Any:
        """Refuse a value over the caps (an integer's bits, a string's or a list's size)."""
        if isinstance(v, int) and not isinstance(v, bool) and v.bit_length() > MAX_INT_BITS:
            raise _Refusal(f"an integer of more than {MAX_INT_BITS} bits")
        if isinstance(v, (str, list, tuple, dict, set)) and weight(v, self.text_cap) > self.text_cap:
            raise _Refusal(f"a value of more than {self.text_cap:,} characters")
        return v

    def node(self, n: ast.AST, s: Any) -> Any:  # noqa: C901 - one branch per allowed node
        if isinstance(n, ast.Constant):
            if isinstance(n.value, (int, float, str, bool, type(None))):
                return self.check(n.value)
            raise _Refusal(f"a constant of type {type(n.value).__name__}")
        if isinstance(n, ast.Name):
            try:
                return s[n.id]
            except KeyError:
                raise NameError(f"name '{n.id}' is not defined") from None
        if isinstance(n, ast.BinOp) and type(n.op) in _BINOPS:
            return self.binop(n.op, self.node(n.left, s), self.node(n.right, s))
        if isinstance(n, ast.UnaryOp) and type(n.op) in _UNOPS:
            return self.check(_UNOPS[type(n.op)](self.node(n.operand, s)))
        if isinstance(n, ast.BoolOp):
            v = self.node(n.values[0], s)
            for x in n.values[1:]:
                if (isinstance(n.op, ast.And) and not v) or (isinstance(n.op, ast.Or) and v):
                    return v
                v = self.node(x, s)
            return v
        if isinstance(n, ast.Compare):
            left = self.node(n.left, s)
            for op, right_n in zip(n.ops, n.comparators):
                right = self.node(right_n, s)
                if not _CMPOPS[type(op)](left, right):
                    return False
                left = right
            return True
        if isinstance(n, ast.IfExp):
            return self.node(n.body if self.node(n.test, s) else n.orelse, s)
        if isinstance(n, (ast.List, ast.Tuple)):
            items = [self.node(e, s) for e in n.elts if not isinstance(e, ast.Starred) or self.refuse(e)]
            return self.check(items if isinstance(n, ast.List) else tuple(items))
        if isinstance(n, ast.Dict):
            if any(k is None for k in n.keys):
                raise _Refusal("a ** in a dictionary")
            return self.check({self.node(k, s): self.node(v, s) for k, v in zip(n.keys, n.values)
                               if k is not None})
        if isinstance(n, ast.Subscript):
            return self.subscript(self.node(n.value, s), n.slice, s)
        if isinstance(n, ast.Attribute):
            return self.attribute(self.node(n.value, s), n.attr)
        if isinstance(n, ast.Call):
            return self.call(n, s)
        return self.refuse(n)

    def refuse(self, n: ast.AST) -> Any:
        what = {"Lambda": "a lambda", "ListComp": "a comprehension", "SetComp": "a comprehension",
                "DictComp": "a comprehension", "GeneratorExp": "a generator",
                "NamedExpr": "an assignment (:=)", "Starred": "a * argument",
                "JoinedStr": "an f-string", "Await": "await", "Yield": "yield",
                "YieldFrom": "yield"}.get(type(n).__name__, f"Python syntax ({type(n).__name__})")
        raise _Refusal(what)

    def binop(self, op: ast.operator, a: Any, b: Any) -> Any:
        """``a op b`` with the size checked before the work: repetitions, powers, formats."""
        if isinstance(op, ast.Mult):
            seq, k = (a, b) if isinstance(a, (str, list, tuple)) else (b, a)
            if isinstance(seq, (str, list, tuple)) and isinstance(k, int) and \
                    weight(seq, self.text_cap) * max(k, 0) > self.text_cap:
                raise _Refusal(f"a value of more than {self.text_cap:,} characters")
        if isinstance(op, ast.Pow) and isinstance(a, int) and isinstance(b, int) and abs(a) > 1 and \
                b > 0 and b * math.log2(abs(a)) > MAX_INT_BITS:
            raise _Refusal(f"an integer of more than {MAX_INT_BITS} bits")
        if isinstance(op, ast.Mod) and isinstance(a, str):
            if _FORMAT_WIDTH.search(a):
                raise _Refusal("a % format with a field width of 100 or more")
            if isinstance(b, self.dict_types):
                raise _Refusal("a % format with a mapping")
        if isinstance(op, ast.Add) and isinstance(a, (str, list, tuple)) and isinstance(b, type(a)) and \
                weight(a, self.text_cap) + weight(b, self.text_cap) > self.text_cap:
            raise _Refusal(f"a value of more than {self.text_cap:,} characters")
        return self.check(_BINOPS[type(op)](a, b))

    def subscript(self, v: Any, sl: ast.AST, s: Any) -> Any:
        if not isinstance(v, (str, list, tuple, dict)):
            raise _Refusal(f"indexing a value of type {type(v).__name__}")
        if isinstance(sl, ast.Slice):
            parts = [None if x is None else self.node(x, s) for x in (sl.lower, sl.upper, sl.step)]
            if not all(p is None or isinstance(p, int) for p in parts):
                raise TypeError("slice indices must be integers")
            return v[slice(*parts)]
        key: Any = self.node(sl, s)
        if not isinstance(key, (int, str, float, bool, tuple)):
            raise _Refusal(f"an index of type {type(key).__name__}")
        seq: Any = v
        return seq[key]

    def attribute(self, v: Any, name: str) -> Any:
        if name.startswith("_"):
            raise _Refusal(f"the attribute .{name}")
        if isinstance(v, self.namespaces):
            space: Any = v
            try:
                return space[name]
            except KeyError:
                raise NameError(f"name '{name}' is not defined") from None
        if isinstance(v, dict):   # a YAML dictionary: dotted key access
            if name in v:
                return v[name] if isinstance(v, self.dict_types) else dict.__getitem__(v, name)
            raise AttributeError(f"the dictionary has no key '{name}'")
        if isinstance(v, str) and name in STR_METHODS:
            return _StrMethod(v, name, self)
        raise _Refusal(f"the attribute .{name} of a value of type {type(v).__name__}")

    def call(self, n: ast.Call, s: Any) -> Any:
        f = self.node(n.func, s)
        if any(isinstance(a, ast.Starred) for a in n.args) or any(k.arg is None for k in n.keywords):
            raise _Refusal("a * or ** argument")
        args = [self.node(a, s) for a in n.args]
        kwargs = {k.arg: self.node(k.value, s) for k in n.keywords if k.arg is not None}
        if isinstance(f, _StrMethod):
            return f(args, kwargs)
        entry = self.calls.get(id(f))
        target = entry[1] if entry is not None and entry[0] is f else None
        if target is None:
            name = n.func.id if isinstance(n.func, ast.Name) else \
                n.func.attr if isinstance(n.func, ast.Attribute) else type(n.func).__name__
            raise _Refusal(f"a call of {name}(), which is not on the allow-list")
        if target is range and abs(len(range(*args))) > MAX_RANGE:
            raise _Refusal(f"a range of more than {MAX_RANGE:,} numbers")
        if target is sum and not all(isinstance(x, (int, float)) for x in (args[0] if args else ())):
            raise _Refusal("sum() of values that are not numbers")
        return self.check(target(*args, **kwargs))


class _StrMethod:
    """A string method on the allow-list, bound to its string; the result size is checked."""

    def __init__(self, text: str, name: str, ev: Evaluator) -> None:
        self.text, self.name, self.ev = text, name, ev

    def __call__(self, args: list, kwargs: dict) -> Any:
        if self.name == "replace" and len(args) >= 2 and isinstance(args[0], str) and isinstance(args[1], str):
            grow = (self.text.count(args[0]) if args[0] else len(self.text) + 1) * len(args[1])
            if len(self.text) + grow > self.ev.text_cap:
                raise _Refusal(f"a value of more than {self.ev.text_cap:,} characters")
        if self.name == "join" and args:
            w = weight(args[0], self.ev.text_cap)
            if w + len(self.text) * min(w, self.ev.text_cap) > self.ev.text_cap:
                raise _Refusal(f"a value of more than {self.ev.text_cap:,} characters")
        return self.ev.check(getattr(self.text, self.name)(*args, **kwargs))


def allowed_calls(xacro: Any, load_yaml: Callable) -> dict[int, tuple[Any, Callable]]:
    """``id(callable in xacro's symbol table) → the callable to run``: the allow-list.  xacro's
    ``load_yaml`` (and its deprecated top-level alias) becomes the folder-checked ``load_yaml``."""
    g = xacro._global_symbols
    import builtins
    out: dict[int, tuple[Any, Callable]] = {}

    def allow(f: Any, target: Callable) -> None:
        out[id(f)] = (f, target)
    python: Any = dict.get(g, "python", {})
    for name in BUILTINS:
        real = getattr(builtins, name)
        allow(real, real)
        for where in (g, python):
            if dict.__contains__(where, name):
                allow(dict.__getitem__(where, name), real)
    for k, v in vars(math).items():
        if callable(v) and not k.startswith("_") and k not in MATH_EXCLUDED:
            allow(v, v)
            if dict.__contains__(g, k):
                allow(dict.__getitem__(g, k), v)
    ns: Any = dict.get(g, "xacro", {})
    for name in XACRO_FUNCS:
        for where in (ns, g):
            if dict.__contains__(where, name):
                f = dict.__getitem__(where, name)
                allow(f, load_yaml if name == "load_yaml" else f)
    return out


def check_substitution(text: str, collect: Callable[[str], Sequence[str]]) -> None:
    """Refuse a ``$(…)`` other than ``arg``, ``find``, ``dirname`` (``eval`` is handled apart)."""
    for a in collect(text):
        cmd = (a.split() or [""])[0]
        if cmd not in ("arg", "find", "dirname"):
            raise _Refusal(f"the substitution $({cmd} …) (only $(arg), $(find), $(dirname) and "
                           "$(eval) are allowed)")


# ---------------------------------------------------------------------- the expansion guard
class Guard:
    """Within ``with Guard(...)``: xacro evaluates through :class:`Evaluator` (unless
    ``trusted``), reads files through the folder and file checks, and stops at the caps.  The
    first refusal is kept in :attr:`failure` (xacro wraps exceptions in its own)."""

    def __init__(self, xacro: Any, top: Path, roots: Sequence[Path], trusted: bool = False,
                 force: bool = False) -> None:
        self.x, self.top, self.trusted, self.force = xacro, top, trusted, force
        self.roots = [Path(os.path.realpath(r)) for r in roots]
        self.failure: UserError | None = None
        self.elements = self.text = 0
        self.files: list[str] = []
        self.texts: list[str] = []
        self.text_cap = MAX_TEXT if not force else 10 ** 12
        self.saved: dict[str, Any] = {}
        self.ev = Evaluator({}, (xacro.Table,), (xacro.YamlDictWrapper,), self.text_cap)

    def add_root(self, folder: Path) -> None:
        """A ROS package (a folder with a ``package.xml``) named by ``$(find …)``."""
        if (folder / "package.xml").is_file():
            self.roots.append(Path(os.path.realpath(folder)))

    # ------------------------------------------------------------------ helpers
    def current(self) -> str:
        stack = getattr(self.x, "filestack", None) or [str(self.top)]
        return _shown(str(stack[-1] or self.top), 200)

    def fail(self, msg: str, kind: type[UserError] = XacroRefused) -> Any:
        err = self.failure or kind(msg)
        self.failure = err
        raise err

    def refuse(self, expr: str, why: object) -> Any:
        return self.fail(f"{self.current()}: the xacro expression '{_shown(expr)}' uses {why}, which the "
                         "safe xacro evaluator does not run (a .xacro is a program); if you trust the "
                         "file's author, add --trust-xacro to expand it with xacro's full Python "
                         "(docs/models.md)")

    # ------------------------------------------------------------------ patched functions
    def safe_eval(self, expr: str, globals: Any, locals: Any = None) -> Any:
        try:
            return self.ev.evaluate(expr, locals if locals is not None else globals)
        except _Refusal as r:
            return self.refuse(expr, r)

    def eval_text(self, text: str, symbols: Any) -> Any:
        out = self.saved["eval_text"](text, symbols)
        if isinstance(out, str):
            if len(out) > self.text_cap:
                self.fail(f"{self.current()}: a xacro value grows past {self.text_cap:,} characters (a "
                          f"property that doubles, '{_shown(text, 60)}'); add --force to expand it anyway")
            self.text += len(out)
            if self.text > MAX_TOTAL_TEXT and not self.force:
                self.fail(f"{self.current()}: the xacro expansion produced more than {MAX_TOTAL_TEXT:,} "
                          "characters of values; add --force to expand it anyway")
        return out

    def eval_all(self, node: Any, macros: Any, symbols: Any) -> Any:
        self.elements += 1
        if self.elements > MAX_ELEMENTS and not self.force:
            est = estimate_elements(self.texts)
            how = (f"estimated {_count(est)} in all: macros called inside macros multiply" if est > MAX_ELEMENTS
                   else "it grows without a bound visible in the file: a macro that calls itself")
            self.fail(f"{self.top}: the xacro expansion passed {MAX_ELEMENTS:,} elements ({how}); a URDF "
                      "holds at most 10,000 links and joints; add --force to expand it anyway")
        return self.saved["eval_all"](node, macros, symbols)

    def handle_macro_call(self, node: Any, macros: Any, symbols: Any) -> Any:
        if len(self.x.macrostack or ()) >= MAX_MACRO_DEPTH:
            self.fail(f"{self.current()}: xacro macros nested more than {MAX_MACRO_DEPTH} deep (a macro "
                      f"that calls itself? '{_shown(node.tagName, 60)}')")
        return self.saved["handle_macro_call"](node, macros, symbols)

    def parse(self, inp: Any, filename: str | None = None) -> Any:
        if inp is None and filename is not None:
            if len(self.x.filestack or ()) > MAX_INCLUDE_DEPTH:
                self.fail(f"{self.top}: xacro includes nested more than {MAX_INCLUDE_DEPTH} deep (a file "
                          f"that includes itself? {_shown(filename, 120)})")
            inp = self.read(os.path.join(self.x.root_dir, filename), "xacro include")
        return self.saved["parse"](inp, filename)

    def read(self, filename: str, what: str) -> str:
        """The text of a file xacro reads: a regular file under the roots (unless trusted)."""
        from .._util.reading import read_input_text
        real = Path(os.path.realpath(filename))
        if not self.trusted and not any(real == r or r in real.parents for r in self.roots):
            where = ", ".join(str(r) for r in self.roots[:3])
            self.fail(f"{self.current()}: the {what} {_shown(filename, 120)} is outside the model's folder "
                      f"and the --package-path folders ({where}); give its folder with --package-path "
                      "DIR, or add --trust-xacro if you trust the file")
        try:
            text = read_input_text(filename, what)
        except UserError as e:
            return self.fail(str(e), UserError)
        self.files.append(filename)
        if what == "xacro include":
            self.texts.append(text)
            est = estimate_elements(self.texts)
            if est > MAX_ELEMENTS and not self.force:
                self.fail(f"{self.top}: the xacro file expands to about {_count(est)} elements (macros "
                          f"called inside macros multiply), over the cap of {MAX_ELEMENTS:,}; a URDF holds at "
                          "most 10,000 links and joints; add --force to expand it anyway")
        return text

    def load_yaml(self, filename: Any) -> Any:
        """xacro's ``load_yaml`` with the file checks and a node count (an alias bomb)."""
        import yaml  # type: ignore[import-untyped]
        for unit in self.x.ConstructUnits:
            yaml.SafeLoader.add_constructor(unit.value.tag, unit.constructor)
        if not isinstance(filename, str):
            raise _Refusal("load_yaml() of a value that is not a file name")
        name = self.x.abs_filename_spec(filename)
        text = self.read(os.path.join(self.x.root_dir, name), "YAML file")
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as e:
            return self.fail(f"{self.current()}: load_yaml({_shown(filename, 120)}): not YAML "
                             f"({_shown(str(e), 120)})", UserError)
        if weight(data, MAX_YAML_NODES) > MAX_YAML_NODES:
            self.fail(f"{self.current()}: load_yaml({_shown(filename, 120)}) holds more than "
                      f"{MAX_YAML_NODES:,} values (aliases that repeat?)")
        return self.x.YamlListWrapper.wrap(data)

    def eval_extension(self, s: str) -> Any:
        from xacro import substitution_args as sa
        inner = s[2:-1].strip()
        try:
            if inner == "cwd":
                raise _Refusal("$(cwd)")
            if inner.startswith("eval ") or inner == "eval":
                try:
                    return str(self.eval_substitution(inner[4:]))
                except NameError as e:    # name the substitution, not only the name
                    return self.fail(f"{self.current()}: the xacro substitution '{_shown(s)}': {_shown(str(e))} "
                                     "(only the arguments, arg(), true, false and math are defined in $(eval)); if "
                                     "you trust the file's author, add --trust-xacro to expand it with xacro's full "
                                     "Python (docs/models.md)")
            check_substitution(s, sa._collect_args)
        except _Refusal as r:
            return self.refuse(s, r)
        return self.saved["eval_extension"](s)

    def eval_substitution(self, expr: str) -> Any:
        """``$(eval expr)``: the allow-list over ``arg(name)``, the arguments, ``true``/``false``
        and ``math``."""
        from xacro import substitution_args as sa
        args = self.x.substitution_args_context.get("arg", {})

        def arg(name: str) -> Any:
            return sa.convert_value(args[name], "auto")
        table: dict[str, Any] = {k: v for k, v in vars(math).items() if not k.startswith("_")}
        table.update(true=True, false=False, arg=arg)
        scope = _Scope(table, {k: sa.convert_value(v, "auto") for k, v in args.items()})
        ev = Evaluator({**self.ev.calls, id(arg): (arg, arg)}, (self.x.Table,), (self.x.YamlDictWrapper,),
                       self.text_cap)
        return ev.evaluate(expr, scope)

    # ------------------------------------------------------------------ install / remove
    def __enter__(self) -> Guard:
        x = self.x
        names = ["eval_text", "eval_all", "handle_macro_call", "parse"]
        if not self.trusted:
            names += ["safe_eval", "eval_extension"]
            self.ev.calls = allowed_calls(x, self.load_yaml)
        for name in names:
            self.saved[name] = getattr(x, name)
            setattr(x, name, getattr(self, name))
        return self

    def __exit__(self, *exc: object) -> None:
        for name, f in self.saved.items():
            setattr(self.x, name, f)
        self.saved.clear()


class _Scope(dict):
    """Functions first, then the ``$(eval)`` arguments."""

    def __init__(self, functions: dict[str, Any], args: dict[str, Any]) -> None:
        super().__init__(functions)
        self.args = args

    def __missing__(self, key: str) -> Any:
        return self.args[key]


def _count(n: float) -> str:
    return "more than 10^15" if n > 1e15 else f"{int(n):,}"


def estimate_elements(texts: Sequence[str]) -> float:
    """The number of elements the xacro files ``texts`` (the top file first, then its
    includes) expand to, from their macro definitions and calls alone (both branches of a
    conditional count; a macro that calls itself counts once): computed without expanding."""
    import xml.dom.minidom as md
    macros: dict[str, Any] = {}
    docs = []
    for t in texts:
        try:
            doc = md.parseString(t)
        except Exception:  # noqa: BLE001 - an estimate only: a file that does not parse counts 0
            continue
        docs.append(doc)
        for m in doc.getElementsByTagName("xacro:macro"):
            macros[m.getAttribute("name")] = m
    memo: dict[str, float] = {}

    def size(node: Any, busy: frozenset) -> float:
        total = 1.0
        for c in node.childNodes:
            if c.nodeType != c.ELEMENT_NODE or c.tagName == "xacro:macro":
                continue
            name = c.tagName[6:] if c.tagName.startswith("xacro:") else None
            if name in macros and name not in busy:
                if name not in memo:
                    memo[name] = size(macros[name], busy | {name})
                total += memo[name]
            else:
                total += size(c, busy)
        return min(total, 1e300)

    return size(docs[0].documentElement, frozenset()) if docs else 0.0
