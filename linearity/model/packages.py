"""ROS package paths and xacro: where ``package://`` files are, and ``.xacro`` → URDF text.

* :func:`package_paths` — the folders searched for packages: ``--package-path DIR`` (in the
  order given), then ``ROS_PACKAGE_PATH`` (``os.pathsep``-separated);
* :func:`resolve_uri` — ``package://pkg/sub/file``, ``file:///abs``, or a path relative to the
  robot file → an existing file, or ``None``.  A package ``pkg`` is found as ``DIR/pkg`` for a
  search folder ``DIR`` (or ``DIR`` itself when it is named ``pkg``), then among the parents of
  the robot file (vendor descriptions are usually checked out inside their package);
* :func:`expand_xacro` — run the ``xacro`` package (an optional extra) on a file with
  ``name:=value`` arguments; ``$(find pkg)`` and ``package://`` includes resolve through the
  same search.  A file that is needed and cannot be found is a one-line :class:`UserError`
  (meshes are not needed: a missing mesh is a warning where it is drawn or exported).
"""
from __future__ import annotations

import contextlib
import io
import os
import warnings
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from .._util.errors import UserError


def package_paths(extra: Sequence[str | os.PathLike] | None = None) -> list[Path]:
    """``extra`` (``--package-path``) followed by the entries of ``ROS_PACKAGE_PATH``."""
    out = [Path(p).expanduser() for p in (extra or ())]
    out += [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    return out


def find_package(pkg: str, paths: Sequence[Path], near: Path | None = None) -> Path | None:
    """The folder of package ``pkg``: ``DIR/pkg`` or ``DIR`` named ``pkg`` for each search
    folder, then the parents of ``near`` (a file inside the package, or beside it)."""
    if not pkg or "/" in pkg or pkg in (".", ".."):
        return None
    for d in paths:
        if (d / pkg).is_dir():
            return d / pkg
        if d.name == pkg and d.is_dir():
            return d
    if near is not None:
        for parent in Path(near).resolve().parents:
            if parent.name == pkg:
                return parent
            if (parent / pkg).is_dir():
                return parent / pkg
    return None


def resolve_uri(uri: str, paths: Sequence[str | os.PathLike] | None = None,
                base: str | os.PathLike | None = None) -> Path | None:
    """The existing file that ``uri`` names, or ``None``.

    ``uri``: ``package://pkg/sub/path``, ``file://`` + absolute path, or a plain path (relative
    paths are relative to the folder of ``base``, the robot file).  ``paths``: package search
    folders (:func:`package_paths` adds ``ROS_PACKAGE_PATH``)."""
    search = package_paths(paths)
    base_p = Path(base) if base else None
    if uri.startswith("package://"):
        pkg, _, sub = uri[len("package://"):].partition("/")
        root = find_package(pkg, search, base_p)
        if root is not None and (root / sub).is_file():
            return root / sub
        # a package folder named like the package may also sit beside a different parent
        if base_p is not None:
            for parent in base_p.resolve().parents:
                if (parent / pkg / sub).is_file():
                    return parent / pkg / sub
        return None
    if uri.startswith("file://"):
        p = Path(uri[len("file://"):])
    else:
        p = Path(uri)
        if not p.is_absolute() and base_p is not None:
            p = base_p.parent / p
    return p if p.is_file() else None


def parse_xacro_args(items: Sequence[str] | None) -> dict[str, str]:
    """``["name:=value", …]`` → ``{name: value}``; anything else is a one-line error."""
    out: dict[str, str] = {}
    for it in items or ():
        name, sep, value = it.partition(":=")
        if not sep or not name.strip():
            raise UserError(f"--xacro-arg '{it}': give name:=value")
        out[name.strip()] = value
    return out


def _require_xacro():
    try:
        import xacro
    except ImportError:
        raise UserError("reading .xacro files needs the xacro package: pip install -e \".[xacro]\" "
                        "(or pip install xacro)") from None
    return xacro


@contextlib.contextmanager
def _xacro_search(xacro, paths: list[Path], near: Path,
                  found: Callable[[Path], None] | None = None) -> Iterator[None]:
    """Within the block, ``$(find pkg)`` and ``package://`` includes resolve through
    :func:`find_package` (no ROS installation needed); ``found(folder)`` hears of each
    package that ``$(find …)`` names."""
    from xacro import substitution_args as sa

    def find(pkg: str) -> str:
        root = find_package(pkg, paths, near)
        if root is None:
            raise UserError(f"{near.name}: $(find {pkg}): package '{pkg}' not found; give its parent "
                            "folder with --package-path DIR (or ROS_PACKAGE_PATH)")
        if found is not None:
            found(root)
        return str(root.resolve())

    old_abs, old_find, old_dict = xacro.abs_filename_spec, sa._eval_find, sa._eval_dict.get("find")

    def abs_filename(spec: str) -> str:
        if spec.startswith("package://"):
            hit = resolve_uri(spec, paths, near)
            if hit is None:
                raise UserError(f"{near.name}: cannot resolve {spec} (an included file is needed); give "
                                "the folder that holds the package with --package-path DIR")
            return str(hit.resolve())
        return old_abs(spec)

    xacro.abs_filename_spec, sa._eval_find, sa._eval_dict["find"] = abs_filename, find, find
    try:
        yield
    finally:
        xacro.abs_filename_spec, sa._eval_find = old_abs, old_find
        sa._eval_dict["find"] = old_dict


def expand_xacro(path: str | os.PathLike, args: dict[str, str] | None = None,
                 paths: Sequence[str | os.PathLike] | None = None, trust: bool | None = None) -> str:
    """The URDF text of the xacro file ``path`` with ``args`` (``name → value``).

    ``trust``: run xacro's own Python evaluation (``--trust-xacro``); by default (``None``: the
    run's ``--trust-xacro``) the allow-list evaluator and the folder rule of
    :mod:`linearity.model.xacro_safe` apply.  Caps apply either way (``--force`` lifts them)."""
    from .._util.run import forced, trusted_xacro
    from .xacro_safe import Guard, model_root
    xacro = _require_xacro()
    p = Path(path)
    search = package_paths(paths)
    trusted = trusted_xacro() if trust is None else bool(trust)
    guard = Guard(xacro, p, [model_root(p), *search], trusted=trusted, force=forced())
    said = io.StringIO()     # xacro prints its warnings and error locations on sys.stderr
    with _xacro_search(xacro, search, p, guard.add_root), guard, contextlib.redirect_stderr(said):
        try:
            doc = xacro.process_file(str(p), mappings=dict(args or {}))
        except Exception as e:  # noqa: BLE001 - xacro raises many types; one line with its text
            if guard.failure is not None:
                raise guard.failure from None
            if isinstance(e, UserError):
                raise
            if isinstance(e, RecursionError):
                raise UserError(f"xacro could not expand {p}: it is nested too deeply") from None
            msg = " ".join(str(e).split()) or type(e).__name__
            raise UserError(f"xacro could not expand {p}: {_printable(msg)}") from None
    for line in said.getvalue().splitlines():
        if line.strip():
            warnings.warn(f"xacro ({p.name}): {line.strip()}", XacroWarning, stacklevel=2)
    return doc.toprettyxml(indent="  ")


def _printable(s: str, n: int = 300) -> str:
    """``s`` with control characters escaped, at most ``n`` characters."""
    from .xacro_safe import _shown
    return _shown(s, n)


class XacroWarning(UserWarning):
    """A message xacro printed while expanding a file."""
