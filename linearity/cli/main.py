"""The ``linearity`` command line: thin; every subcommand calls the public API.

Subcommands live in :mod:`linearity.cli`, one module each, and are found
automatically: a module ``linearity/cli/<name>.py`` defines ``add_parser(sub)`` (which
registers its parser and sets ``func``) and is listed in :data:`COMMANDS`.
"""
from __future__ import annotations

import argparse
import contextlib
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
    parser.add_argument("--version", action="version", version=f"linearity {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            mod = importlib.import_module(f"linearity.cli.{name}")
        except ModuleNotFoundError as e:
            if e.name == f"linearity.cli.{name}":
                continue  # not built yet
            raise
        mod.add_parser(sub)
    for act in sub._choices_actions:   # a command without its own description shows its help line
        cmd = sub.choices[act.dest]
        if not cmd.description and act.help:
            cmd.description = act.help[0].upper() + act.help[1:] + "."
    return parser


def _version() -> str:
    """The installed distribution's version (pyproject.toml)."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("linearity")
    except PackageNotFoundError:   # run from a source tree without an install
        return "unknown (not installed)"


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"linearity: warning: {message}", file=sys.stderr)


def _error(msg: str) -> None:
    """The error as the last stderr line (one line, whatever the message holds)."""
    try:
        if sys.stderr.isatty():  # clear a progress line left without its newline
            sys.stderr.write("\r\033[K")
    except (AttributeError, ValueError):
        pass
    one = " ".join(part.strip() for part in msg.splitlines() if part.strip()) or "unknown error"
    print(f"linearity: error: {one}", file=sys.stderr, flush=True)


def main(argv: list[str] | None = None) -> int:
    """Run one command; exit status 0, 2 (bad input, one line on stderr), 130 (Ctrl-C) or
    143 (SIGTERM), with ``linearity: interrupted`` as the last stderr line on a signal."""
    argv = _fix_negative_values(list(sys.argv[1:] if argv is None else argv))
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    rc: int | None = None
    try:
        with interrupts.catching():
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("default")
                    warnings.showwarning = _show_warning  # restored when the block ends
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
    except BrokenPipeError:  # output piped into head & co.
        with contextlib.suppress(OSError):
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115  (kept open: it replaces stdout)
        return 0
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


def _interrupted(signum: int) -> int:
    sys.stderr.flush()
    extra = " (SIGTERM)" if signum == signal.SIGTERM else ""
    print(f"linearity: interrupted{extra}", file=sys.stderr, flush=True)
    return interrupts.EXIT_STATUS[signum]


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
