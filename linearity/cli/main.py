"""The ``linearity`` command line: thin; every subcommand calls the public API.

Subcommands live in :mod:`linearity.cli`, one module each, and are found
automatically: a module ``linearity/cli/<name>.py`` defines ``add_parser(sub)`` (which
registers its parser and sets ``func``) and is listed in :data:`COMMANDS`.
"""
from __future__ import annotations

import argparse
import contextlib
import errno
import importlib
import os
import re
import signal
import sys
import warnings

from .._util import interrupts
from .._util.errors import UserError

#: Subcommand modules, in the order ``--help`` lists them.
COMMANDS = ("info", "dynamics", "index", "conditions", "equations", "baseparams",
            "optimize", "simulate", "sweep", "identify", "view", "export")

EPILOG = """examples:
  linearity info odtu_aselsan                      joints, limits, parameters, consistency
  linearity index ur5 --json                       the exact Linearity Index, for scripts
  linearity optimize studies/designs/ur5_springs_nonadjacent.toml --out out/ur5_springs --html

'linearity COMMAND --help' describes a command.  Documentation: README.md and docs/ in the
source tree (docs/README.md lists the pages)."""

_NEG_VALUE = re.compile(r"^-(\d|\.\d|pi\b|pi[*/:,])")


def _fix_negative_values(argv: list[str]) -> list[str]:
    """``--q -0.5,1`` → ``--q=-0.5,1`` so that argparse does not take the value for an option."""
    out: list[str] = []
    for tok in argv:
        if out and _NEG_VALUE.match(tok) and out[-1].startswith("--") and "=" not in out[-1]:
            out[-1] = f"{out[-1]}={tok}"
        else:
            out.append(tok)
    return out


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="linearity",
        description="Closed-form robot dynamics H(q)q'' + C(q)q'^2 + G(q) = tau, the Linearity "
                    "Index, and design for linear dynamics (MODISA-4, METU 1994).",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            mod = importlib.import_module(f"linearity.cli.{name}")
        except ModuleNotFoundError as e:
            if e.name == f"linearity.cli.{name}":
                continue  # not built yet
            raise
        mod.add_parser(sub)
    from ._examples import add_examples
    for name, p in sub.choices.items():
        add_examples(name, p)
        if "--force" not in p._option_string_actions:
            p.add_argument("--force", action="store_true",
                           help="lift the size caps of input files and the work estimates "
                                "(docs/errors.md)")
        if "--trust-xacro" not in p._option_string_actions:
            p.add_argument("--trust-xacro", action="store_true",
                           help="expand .xacro models with xacro's own Python evaluation: a .xacro is "
                                "a program, so only for files whose author you trust (docs/models.md)")
        _strict_types(p)
    for act in sub._choices_actions:   # a command without its own description shows its help line
        cmd = sub.choices[act.dest]
        if not cmd.description and act.help:
            cmd.description = act.help[0].upper() + act.help[1:] + "."
    return parser


#: Seeds (``--seed``) of every command: what numpy's generators take.
SEED_RANGE = (0, 2 ** 32 - 1)


def _strict_types(p: argparse.ArgumentParser) -> None:
    """Options declared ``type=int`` / ``type=float`` read ASCII decimal numbers only (Python's
    ``int``/``float`` accept ``１``, ``1_0``, ``nan``, ``inf``); ``--seed`` is 0 ≤ seed < 2**32;
    an empty value is an error."""
    from .._util.numbers import NumberError, parse_decimal, parse_int

    def typed(parse, name):
        def conv(text: str):
            try:
                return parse(text)
            except NumberError as e:  # argparse prefixes "argument --opt: "
                msg = str(e)
                raise argparse.ArgumentTypeError(msg.split(": ", 1)[1] if ": " in msg else msg) from None
        conv.__name__ = name
        return conv

    for a in p._actions:
        opt = a.option_strings[-1] if a.option_strings else a.dest
        if a.dest == "seed" and a.type in (int, None):
            a.type = typed(lambda t, o=opt: parse_int(t, o, *SEED_RANGE), "seed")
        elif a.type is int:
            a.type = typed(lambda t, o=opt: parse_int(t, o), "int")
        elif a.type is float:
            a.type = typed(lambda t, o=opt: parse_decimal(t, o), "float")
        elif a.type is None and a.nargs is None and a.option_strings and not a.const and \
                isinstance(a, argparse._StoreAction):
            a.type = typed(lambda t, o=opt: _nonempty(t, o), "value")


def _nonempty(text: str, opt: str) -> str:
    if not text.strip():
        from .._util.numbers import NumberError
        raise NumberError(f"{opt}: empty value; give a value or leave the option out")
    return text



class _VersionAction(argparse.Action):
    """``--version``: the version is read (importlib.metadata, 30–70 ms) only when asked."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0,
                         help=help or "show program's version number and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        parser._print_message(f"linearity {_version()}\n", sys.stdout)
        parser.exit()


def _version() -> str:
    """The installed distribution's version (pyproject.toml)."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("linearity")
    except PackageNotFoundError:   # run from a source tree without an install
        return "unknown (not installed)"


def _warning_printer():
    """``warnings.showwarning`` for one command: each distinct message once, on stderr, as
    ``linearity: warning: MESSAGE`` on one line, never with Python's source line (docs/cli.md)."""
    from .._util.text import printable
    seen: set[str] = set()

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        text = " ".join(str(message).split())
        if text not in seen:
            seen.add(text)
            _print_err(f"linearity: warning: {printable(text)}")
    return show


def _error(msg: str) -> None:
    """The error as the last stderr line (one line, whatever the message holds)."""
    try:
        if sys.stderr.isatty():  # clear a progress line left without its newline
            sys.stderr.write("\r\033[K")
    except (AttributeError, ValueError):
        pass
    from .._util.text import printable
    one = " ".join(part.strip() for part in msg.splitlines() if part.strip()) or "unknown error"
    _print_err(f"linearity: error: {printable(one)}")


def _print_err(line: str) -> None:
    """``line`` on stderr; characters its encoding cannot hold are replaced, not an error."""
    try:
        print(line, file=sys.stderr, flush=True)
    except UnicodeEncodeError:
        enc = getattr(sys.stderr, "encoding", None) or "ascii"
        print(line.encode(enc, "backslashreplace").decode(enc, "replace"), file=sys.stderr, flush=True)


def main(argv: list[str] | None = None) -> int:
    """Run one command; exit status 0, 2 (bad input, one line on stderr), 130 (Ctrl-C) or
    143 (SIGTERM), with ``linearity: interrupted`` as the last stderr line on a signal."""
    argv = _fix_negative_values(list(sys.argv[1:] if argv is None else argv))
    _replace_unencodable()
    _check_mpl_backend()
    if hasattr(signal, "SIGXFSZ"):   # ulimit -f: a write past the limit is an OSError (EFBIG), one line
        with contextlib.suppress(ValueError, OSError):   # not the main thread
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    if not _stdout_usable():
        _error("standard output is closed; run with an output (e.g. > FILE)")
        return 1
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_usage(sys.stderr)
        _error("no command given; choose one of " + ", ".join(COMMANDS) + " (linearity --help)")
        return 2
    rc = _run(args)
    if rc in (0, 1):
        rc = _flush_stdout(rc)
    return rc


def _replace_unencodable() -> None:
    """A terminal that cannot encode a character (``LC_ALL=C``, ``PYTHONIOENCODING=latin-1``)
    gets a replacement character (``?``) instead of a ``UnicodeEncodeError``."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(AttributeError, ValueError, OSError):
            if (getattr(stream, "errors", None) or "strict") in ("strict", "surrogateescape"):
                stream.reconfigure(errors="replace")  # type: ignore[union-attr]


#: matplotlib's built-in backends (``MPLBACKEND`` may also be ``module://…``).
MPL_BACKENDS = {"gtk3agg", "gtk3cairo", "gtk4agg", "gtk4cairo", "macosx", "nbagg", "notebook", "qtagg",
                "qtcairo", "qt5agg", "qt5cairo", "tkagg", "tkcairo", "webagg", "wx", "wxagg", "wxcairo",
                "agg", "cairo", "pdf", "pgf", "ps", "svg", "template", "inline"}


def _check_mpl_backend() -> None:
    """An ``MPLBACKEND`` matplotlib does not know would stop its import: Agg instead, with a note
    (the toolkit draws with Agg anyway)."""
    value = os.environ.get("MPLBACKEND")
    if value is None or value.lower() in MPL_BACKENDS or value.startswith("module://"):
        return
    from .._util.text import printable
    os.environ["MPLBACKEND"] = "Agg"
    _print_err(f"linearity: note: MPLBACKEND={printable(value)!s} is not a matplotlib backend; using Agg")


#: Options (argparse ``dest``) naming input files: remembered as inputs of the run at once, so
#: that an output naming one is refused before the work.
INPUT_OPTIONS = ("model", "design", "springs", "actuators", "data", "weights", "designs", "target")


def _values(v) -> list[str]:
    if isinstance(v, str):
        return [s for s in ([v] + v.split(",")) if s]
    if isinstance(v, (list, tuple)):
        return [s for s in v if isinstance(s, str)]
    return []


def _stdout_usable() -> bool:
    """False when stdout is closed (``>&-``); a stdout without a file descriptor (a test's
    capture) is usable."""
    if sys.stdout is None:
        return False
    try:
        fd = sys.stdout.fileno()
    except (OSError, ValueError, AttributeError):
        return True
    try:
        os.fstat(fd)
    except OSError:
        return False
    return True


def _flush_stdout(rc: int) -> int:
    """Flush stdout; a full or failing stdout (``> /dev/full``) is exit 1 with one line."""
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
    except OSError as e:
        _silence_stdout()
        _error(f"cannot write to standard output: {e.strerror or e}")
        return 1
    return rc


def _silence_stdout() -> None:
    """Point file descriptor 1 at /dev/null so that the interpreter's last flush is silent."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        fd = os.open(os.devnull, os.O_WRONLY)
        os.dup2(fd, sys.stdout.fileno())
        os.close(fd)


def _run(args: argparse.Namespace) -> int:
    """The command, with its exit status (see :func:`main`)."""
    from .._util.run import note_input, run_scope
    rc: int | None = None
    try:
        with interrupts.catching(), run_scope(force=bool(getattr(args, "force", False)),
                                                   trust_xacro=bool(getattr(args, "trust_xacro", False))):
            for dest in INPUT_OPTIONS:  # known before any output is opened
                for v in _values(getattr(args, dest, None)):
                    if os.path.isfile(v):
                        note_input(v, dest)
            try:
                if isinstance(getattr(args, "scheduler", None), str):
                    from .._util.parallel import probe_scheduler
                    probe_scheduler(args.scheduler)  # before any work: an answer within 10 s, with workers
                with warnings.catch_warnings():
                    warnings.simplefilter("always")        # the printer keeps one of each message
                    warnings.showwarning = _warning_printer()  # restored when the block ends
                    rc = int(args.func(args) or 0)
            except UserError as e:
                if interrupts.received() is None:   # an error caused by a swallowed Ctrl-C is one
                    _error(str(e))
                    return 2
            except RecursionError:  # a safety net: parsers bound their depth themselves
                _error("the input is nested too deeply")
                return 2
            except MemoryError:  # an estimate was too low: still one line, never a traceback
                _error("out of memory: the request is too large for this machine; lock joints (--lock) or "
                       "lower --max-memory so that the size guard refuses early (docs/errors.md)")
                return 2
            except OverflowError:  # a safety net: inputs are bounded (docs/errors.md) before the work
                _error("a number is out of range (overflow): an input is far outside its plausible "
                       "range (docs/errors.md lists them)")
                return 2
    except BrokenPipeError:  # output piped into head & co.
        _silence_stdout()
        return 0
    except OSError as e:
        if e.errno in (errno.ENOSPC, errno.EBADF, errno.EIO) and _is_stdout_error(e):
            _silence_stdout()
            _error(f"cannot write to standard output: {e.strerror or e}")
            return 1
        raise
    except KeyboardInterrupt as e:
        return _interrupted(signal.SIGTERM if isinstance(e, interrupts.Terminated) else signal.SIGINT)
    except Exception:
        # an interrupt raised inside a C extension can come out mangled (SystemError)
        if interrupts.received() is not None:
            return _interrupted(interrupts.received() or signal.SIGINT)
        raise
    got = interrupts.received()
    if got is not None:  # swallowed by a library (CasADi) but recorded
        return _interrupted(got)
    return rc or 0


def _is_stdout_error(e: OSError) -> bool:
    """Whether ``e`` came from writing stdout (an output file's error is a UserError with
    the file's name; an OSError without a file name is the stream's)."""
    return e.filename is None


def _interrupted(signum: int) -> int:
    sys.stderr.flush()
    extra = " (SIGTERM)" if signum == signal.SIGTERM else ""
    print(f"linearity: interrupted{extra}", file=sys.stderr, flush=True)
    return interrupts.EXIT_STATUS[signum]


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
