"""Read what ``linearity optimize … --out DIR`` wrote: the report, the optimised URDF, the
springs, and (when it can still be found) the design specification with the bodies' shapes,
rails and boxes.  Used by ``linearity view`` and ``linearity export``.

A folder is recognised by its ``report.json``; the optimised URDF is the one the report names
(looked up in the folder by file name, so a moved folder still works); ``springs.toml`` in the
folder (``[[spring]]`` tables, :func:`linearity.model.springs.load_springs`) adds springs to the
optimised robot.
"""
from __future__ import annotations

import json
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._util.errors import UserError
from .spec import load_design


class DesignFolderError(UserError):
    """A design folder lacks its report or URDF, or they cannot be read."""


@dataclass
class DesignFolder:
    path: Path
    report: dict
    urdf: Path
    robot_after: Any
    robot_before: Any
    spec: Any = None          # DesignSpec when the TOML is still where the report says
    springs: list = field(default_factory=list)


def is_design_folder(target: str) -> bool:
    return Path(str(target)).expanduser().is_dir()


def _find_spec(rep: dict, folder: Path):
    src = rep.get("spec") or ""
    if src.startswith("<"):
        src = ""
    cands = [Path(src), folder / Path(src).name, folder / src, folder / "design.toml"]
    for cand in cands:
        if str(cand) not in ("", ".") and cand.is_file():
            try:
                return load_design(cand)
            except UserError:
                return None
    return None


#: report.json fields and the JSON types they must have (``None`` is accepted for each).
_FIELD_TYPES: dict[str, tuple[type, ...]] = {
    "design": (str,), "spec": (str,), "model": (str,), "model_source": (str,), "urdf": (dict,),
    "locked": (list,), "gravity": (list,)}


def _check_types(rep: dict, rp: Path) -> None:
    """Refuse (:class:`DesignFolderError`, one line) a report field of the wrong JSON type: a
    tampered or hand-edited report.json."""
    def bad(where: str, want: str, v: object) -> DesignFolderError:
        from .._util.text import printable
        return DesignFolderError(f"{rp}: {where} is {type(v).__name__} {printable(repr(v)[:60])}, expected "
                                 f"{want}; rewrite the folder with linearity optimize DESIGN.toml --out DIR")
    for k, types in _FIELD_TYPES.items():
        v = rep.get(k)
        if v is not None and (not isinstance(v, types) or isinstance(v, bool)):
            want: dict[type, str] = {str: "a string", dict: "an object", list: "a list"}
            raise bad(k, want[types[0]], v)
    for k in ("locked",):
        for x in rep.get(k) or []:
            if not isinstance(x, str):
                raise bad(f"an entry of {k}", "a joint name (string)", x)
    g = rep.get("gravity")
    if g is not None and (len(g) != 3 or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                 for x in g)):
        raise bad("gravity", "three numbers", g)
    info = rep.get("urdf") or {}
    if info.get("path") is not None and not isinstance(info["path"], str):
        raise bad("urdf.path", "a string", info["path"])
    lw = info.get("load_with_lock")
    if lw is not None and not (isinstance(lw, list) and all(isinstance(x, str) for x in lw)):
        raise bad("urdf.load_with_lock", "a list of joint names", lw)


def _before_source(rep: dict, folder: Path) -> tuple[str | None, str]:
    """``(model to load as the robot before the design, why not)``: the report's
    ``model_source`` only when it is a regular file inside the folder or a known model (a name
    from models/ or example-robot-data, or the file such a name resolves to), and a ``.xacro``
    only with ``--trust-xacro``: a design folder someone sent is input, never code."""
    import stat

    from .._util.run import trusted_xacro
    from .._util.text import printable
    from ..model.names import resolve
    src = rep.get("model_source") or rep.get("model")
    if not src:
        return None, ""
    shown = printable(src[:120])
    if src.lower().endswith(".xacro") and not trusted_xacro():
        return None, f"model_source {shown} is a .xacro (a program) and is not expanded without --trust-xacro"
    real = os.path.realpath(os.path.join(folder, src))
    inside = Path(real).is_relative_to(os.path.realpath(folder))
    try:
        if inside and stat.S_ISREG(os.stat(real).st_mode):
            return real, ""
    except OSError:
        pass
    name = rep.get("model") or ""
    for spec in dict.fromkeys([src, name]):
        if not spec or os.sep in spec or spec.endswith((".urdf", ".xml", ".xacro")):
            continue
        try:
            _, known = resolve(spec)
        except UserError:
            continue
        if spec == src or os.path.realpath(known) == os.path.realpath(src):
            return str(known), ""
    return None, (f"model_source {shown} is neither a regular file inside the folder nor a known model; copy "
                  "the model into the folder to compare before and after")


def load_design_folder(path: str | Path, repair_inertia: bool = False) -> DesignFolder:
    """The design in folder ``path`` (module docstring); :class:`DesignFolderError` if the
    report or the URDF is missing."""
    from ..model.robot import load_robot
    from ..model.springs import check_springs, load_springs

    folder = Path(path).expanduser()
    rp = folder / "report.json"
    if not rp.is_file():
        raise DesignFolderError(f"{folder} is not a design folder: it has no report.json "
                                f"(write one with linearity optimize DESIGN.toml --out {folder})")
    from .._util.reading import read_input_text
    try:
        rep = json.loads(read_input_text(rp, "design report"))
    except json.JSONDecodeError as e:
        raise DesignFolderError(f"cannot read {rp}: {e}") from None
    except RecursionError:
        raise DesignFolderError(f"cannot read {rp}: it is nested too deeply") from None
    if not isinstance(rep, dict):
        raise DesignFolderError(f"{rp} is not a design report (expected a JSON object)")
    _check_types(rep, rp)
    info = rep.get("urdf") or {}
    name = Path(info.get("path", "")).name if isinstance(info, dict) else ""
    urdf = folder / name if name else None
    if urdf is None or not urdf.is_file():
        cands = sorted(folder.glob("*.urdf"))
        if len(cands) != 1:
            raise DesignFolderError(f"{folder} has no optimised URDF"
                                    + (f" ({name} is missing)" if name else "")
                                    + "; rerun linearity optimize with --out pointing here")
        urdf = cands[0]
    lock: Sequence[str] | None = info.get("load_with_lock", rep.get("locked", [])) if isinstance(info, dict) else []
    gravity = rep.get("gravity")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        after = load_robot(str(urdf), lock=list(lock or []), gravity=gravity, repair_inertia=repair_inertia)
        before = None
        src, why = _before_source(rep, folder)
        if src:
            try:
                before = load_robot(src, lock=list(rep.get("locked", lock) or []), gravity=gravity)
            except UserError:
                before = None
    if why:
        warnings.warn(f"{rp}: {why}; the model before the design is left out", stacklevel=2)
    sp = folder / "springs.toml"
    springs = check_springs(after, load_springs(sp)) if sp.is_file() else []
    after.springs = springs
    after.name = rep.get("model", after.name) + ("_" + rep["design"] if rep.get("design") else "")
    return DesignFolder(path=folder, report=rep, urdf=urdf, robot_after=after, robot_before=before,
                        spec=_find_spec(rep, folder), springs=springs)
