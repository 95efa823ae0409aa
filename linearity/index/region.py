"""The region of an index: a box of joint space, ``[lo, hi]`` per joint (rad or m)."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .._util.errors import RegionError
from .._util.numbers import MIN_REGION_WIDTH

if TYPE_CHECKING:
    from ..model.robot import Robot


#: A joint range wider than this (rad or m) is a placeholder (``±999999`` on a mobile base),
#: not a workspace: integrating over it gives meaningless numbers (LE ~ 1e27).
MAX_DEFAULT_RANGE = 1e3


def _placeholder_error(robot: Robot, k: int, lo: float, hi: float) -> RegionError:
    unit = "rad" if robot.joint_types[k] == "revolute" else "m"
    return RegionError(f"joint {k + 1} ({robot.joint_names[k]}) has limits [{lo:g}, {hi:g}] {unit}, wider than "
                       f"{MAX_DEFAULT_RANGE:g}: a placeholder, not a workspace; give the region to integrate over "
                       "(--region lo:hi,… one per joint, * for a joint's own limits; or [region] in a design)")


def check_region(robot: Robot, region) -> np.ndarray:
    """The region as an (N, 2) array of ``[lo, hi]`` (rad or m); joint limits by default.
    Limits wider than :data:`MAX_DEFAULT_RANGE` are refused as a default region (the error
    names the joint): give the region.  The default region obeys the same rules as a given
    one (within ±1e4, at least :data:`~linearity._util.numbers.MIN_REGION_WIDTH` wide)."""
    src = "" if region is not None else " (the joint limits, the default region; give a region)"
    if region is None:
        reg = robot.limits().astype(float)
        for k, (lo, hi) in enumerate(reg):
            if hi - lo > MAX_DEFAULT_RANGE:
                raise _placeholder_error(robot, k, lo, hi)
    else:
        try:
            reg = np.asarray(region, dtype=float)
        except (TypeError, ValueError):
            raise RegionError(f"region: expected {robot.n} intervals lo:hi (numbers), got "
                              f"{type(region).__name__}") from None
    if reg.shape != (robot.n, 2):
        raise RegionError(f"region needs {robot.n} intervals lo:hi (one per joint), got shape {reg.shape}")
    for k, (lo, hi) in enumerate(reg):
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise RegionError(f"region of joint {k + 1} ({robot.joint_names[k]}) is not finite: [{lo}, {hi}]")
        from ..model.robot import MAX_JOINT_VALUE
        if max(abs(lo), abs(hi)) > MAX_JOINT_VALUE:
            raise RegionError(f"region of joint {k + 1} ({robot.joint_names[k]}) [{lo:g}, {hi:g}] reaches "
                              f"beyond ±{MAX_JOINT_VALUE:g} (rad or m){src}")
        if not hi > lo:
            raise RegionError(f"region of joint {k + 1} ({robot.joint_names[k]}) is empty or inverted: "
                              f"[{lo:g}, {hi:g}]; give lo < hi")
        if not hi - lo >= MIN_REGION_WIDTH:
            raise RegionError(f"region of joint {k + 1} ({robot.joint_names[k]}) [{lo:g}, {hi:g}] is "
                              f"{hi - lo:.3g} wide, below the narrowest {MIN_REGION_WIDTH:g} (rad or m); "
                              "widen it")
    return reg


def parse_region(text: str, robot: Robot) -> np.ndarray:
    """``"0:2*pi,-pi/2:pi/4,…"`` → (N, 2) array; one ``lo:hi`` per joint, or ``*`` for the
    joint's own limits (refused if they are a placeholder wider than :data:`MAX_DEFAULT_RANGE`)."""
    from .._util.numbers import NumberError, parse_intervals
    parts = text.split(",") if isinstance(text, str) else []
    star = [p.strip() == "*" for p in parts]
    try:   # '*' parsed as a stand-in interval, so that errors number the entries as given
        out = parse_intervals(",".join("0:1" if st else p for p, st in zip(parts, star)) if parts else text,
                              "--region")
    except NumberError as e:
        raise RegionError(str(e)) from None
    if len(out) != robot.n:
        raise RegionError(f"--region has {len(out)} intervals; {robot.name} has {robot.n} joints")
    for k, st in enumerate(star):
        if st:
            lo, hi = float(robot.lower[k]), float(robot.upper[k])
            if hi - lo > MAX_DEFAULT_RANGE:
                raise _placeholder_error(robot, k, lo, hi)
            out[k] = (lo, hi)
    return check_region(robot, out)
