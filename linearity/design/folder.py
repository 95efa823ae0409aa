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
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._util.errors import UserError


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
    from . import load_design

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
    try:
        rep = json.loads(rp.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise DesignFolderError(f"cannot read {rp}: {e}") from None
    if not isinstance(rep, dict):
        raise DesignFolderError(f"{rp} is not a design report (expected a JSON object)")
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
        src = rep.get("model_source") or rep.get("model")
        if src:
            try:
                before = load_robot(src, lock=list(rep.get("locked", lock) or []), gravity=gravity)
            except UserError:
                before = None
    sp = folder / "springs.toml"
    springs = check_springs(after, load_springs(sp)) if sp.is_file() else []
    after.springs = springs
    after.name = rep.get("model", after.name) + ("_" + rep["design"] if rep.get("design") else "")
    return DesignFolder(path=folder, report=rep, urdf=urdf, robot_after=after, robot_before=before,
                        spec=_find_spec(rep, folder), springs=springs)
