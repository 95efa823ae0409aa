"""Model names: a shipped model (``models/``), an example-robot-data name or a path, resolved
to a URDF (:func:`resolve`, with "did you mean" for a near miss), and the joints known robots
lock by default (:data:`DEFAULT_LOCK`)."""
from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from .._util.errors import UserError
from .errors import ModelError


def _models_dir() -> Path:
    """The shipped models: the repository's ``models/``, installed as the package data of
    ``linearity._models`` (a checkout's editable install maps it to the folder itself)."""
    import importlib.util
    spec = importlib.util.find_spec("linearity._models")
    for where in (spec.submodule_search_locations or []) if spec is not None else []:
        if Path(where, "planar_3r.urdf").is_file():
            return Path(where)
    return Path(__file__).resolve().parents[2] / "models"


#: Where the shipped URDFs live (``models/``, package data); override with LINEARITY_MODELS.
MODELS_DIR = Path(os.environ.get("LINEARITY_MODELS") or _models_dir())

#: Joints locked by default for known robots, so that only the arm remains (``--lock none``
#: keeps everything).
DEFAULT_LOCK: dict[str, tuple[str, ...]] = {
    "panda": ("panda_finger_joint1", "panda_finger_joint2"),
    "panda_collision": ("panda_finger_joint1", "panda_finger_joint2"),
    "z1": ("jointGripper",),
    # mimic grippers: locking the driving joint locks its mimic followers too
    "baxter": ("l_gripper_l_finger_joint", "r_gripper_l_finger_joint"),
    "talos_arm": ("gripper_left_joint",),
}


def shipped_models() -> list[str]:
    """Names of the URDFs in ``models/``."""
    if not MODELS_DIR.is_dir():
        return []
    return sorted(p.stem for p in MODELS_DIR.glob("*.urdf"))


def default_lock(name: str, path: Path) -> tuple[str, ...]:
    """The joints :data:`DEFAULT_LOCK` locks for the known robot ``name``, if ``path`` is that
    robot's own file (shipped or example-robot-data); nothing for another URDF that happens to
    have the same name (an OEM ``baxter.urdf`` lacks example-robot-data's gripper joints)."""
    joints = DEFAULT_LOCK.get(name, ())
    if not joints:
        return ()
    shipped = MODELS_DIR / f"{name}.urdf"
    own = shipped if shipped.is_file() else erd_file(name)
    try:
        return joints if own is not None and os.path.samefile(own, path) else ()
    except OSError:
        return ()


def erd_file(name: str, kind: str = "urdf") -> Path | None:
    """Where example-robot-data keeps the ``kind`` file (``"urdf"`` or ``"srdf"``) of the robot
    ``name``; None for an unknown name, a robot without one, or without the package."""
    try:
        import example_robot_data as erd
        from example_robot_data.utils import getModelPath
    except ImportError:  # pragma: no cover - dependency
        return None
    loader = erd.ROBOTS.get(name)
    if loader is None or not getattr(loader, f"{kind}_filename", ""):
        return None
    sub = os.path.join(loader.path, getattr(loader, f"{kind}_subpath"), getattr(loader, f"{kind}_filename"))
    try:
        root = getModelPath(sub)
    except OSError:
        return None
    return Path(root) / sub


def resolve(spec: str) -> tuple[str, Path]:
    """A model name or path → ``(name, URDF path)``; :class:`ModelError` if not found."""
    spec = str(spec).strip()
    if not spec:
        raise ModelError("no model given: name one of models/ (" + ", ".join(shipped_models())
                         + "), an example-robot-data name such as ur5, or a path to a URDF")
    p = Path(spec).expanduser()
    looks_like_path = spec.endswith((".urdf", ".xml", ".xacro")) or os.sep in spec
    if looks_like_path:
        _regular_file(p, spec)
        return _stem(p), p
    shipped = MODELS_DIR / f"{spec}.urdf"
    if shipped.is_file():
        return spec, shipped
    erd_path = erd_file(spec)
    if erd_path is not None and erd_path.is_file():
        return spec, erd_path
    if p.is_file():
        return p.stem, p
    if p.exists() or p.is_symlink():
        _regular_file(p, spec)
    try:
        import example_robot_data as erd
        names = sorted(erd.ROBOTS)
        known = ", ".join(names)
    except ImportError:  # pragma: no cover
        names, known = [], "(example-robot-data not installed)"
    where = (f"not in models/ ({', '.join(shipped_models())})" if shipped_models() else
             f"no shipped models found at {MODELS_DIR} (install from a checkout with pip install -e ., "
             "or set LINEARITY_MODELS to the models/ folder)")
    raise ModelError(f"unknown model '{spec}'{did_you_mean(spec, [*shipped_models(), *names])}: {where}, "
                     f"not an example-robot-data name ({known}), and not a file")


def did_you_mean(spec: str, names: Sequence[str]) -> str:
    """`` (did you mean 'ur5'?)``: the known name equal to ``spec`` but for case, else the
    nearest known names (case-insensitive); empty when none is near."""
    import difflib
    low = {n.lower(): n for n in names}
    key = spec.strip().lower()
    if key in low:
        return f" (did you mean {low[key]!r}?)"
    near = [low[m] for m in difflib.get_close_matches(key, list(low), n=3, cutoff=0.6)]
    near += [n for n in names if len(key) >= 3 and n.lower().startswith(key) and n not in near]
    return f" (did you mean {' or '.join(repr(n) for n in near[:3])}?)" if near else ""


def _stem(p: Path) -> str:
    """``arm.urdf.xacro`` → ``arm``; ``arm.urdf`` → ``arm``."""
    name = p.name
    for ext in (".xacro", ".urdf", ".xml"):
        if name.lower().endswith(ext):
            name = name[: -len(ext)]
    return name or p.stem


def _regular_file(p: Path, spec: str) -> None:
    """Raise unless ``p`` is a regular file (a folder or FIFO is named as such, not 'not found')."""
    from .._util.reading import check_input
    try:
        check_input(p, "URDF")
    except UserError as e:
        raise ModelError(str(e)) from None
