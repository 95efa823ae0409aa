"""The region of an index: a box of joint space, ``[lo, hi]`` per joint (rad or m)."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .._util.errors import RegionError

if TYPE_CHECKING:
    from ..model.robot import Robot


def check_region(robot: Robot, region) -> np.ndarray:
    """The region as an (N, 2) array of ``[lo, hi]`` (rad or m); joint limits by default."""
    if region is None:
        return robot.limits().astype(float)
    reg = np.asarray(region, dtype=float)
    if reg.shape != (robot.n, 2):
        raise RegionError(f"region needs {robot.n} intervals lo:hi (one per joint), got shape {reg.shape}")
    for k, (lo, hi) in enumerate(reg):
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise RegionError(f"region of joint {k + 1} ({robot.joint_names[k]}) is not finite: [{lo}, {hi}]")
        from ..model.robot import MAX_JOINT_VALUE
        if max(abs(lo), abs(hi)) > MAX_JOINT_VALUE:
            raise RegionError(f"region of joint {k + 1} ({robot.joint_names[k]}) [{lo:g}, {hi:g}] reaches "
                              f"beyond ±{MAX_JOINT_VALUE:g} (rad or m)")
        if not hi > lo:
            raise RegionError(f"region of joint {k + 1} ({robot.joint_names[k]}) is empty or inverted: "
                              f"[{lo:g}, {hi:g}]; give lo < hi")
    return reg


def parse_region(text: str, robot: Robot) -> np.ndarray:
    """``"0:2*pi,-pi/2:pi/4,…"`` → (N, 2) array; one ``lo:hi`` per joint."""
    from .._util.numbers import NumberError, parse_intervals
    try:
        out = parse_intervals(text, "--region")
    except NumberError as e:
        raise RegionError(str(e)) from None
    if len(out) != robot.n:
        raise RegionError(f"--region has {len(out)} intervals; {robot.name} has {robot.n} joints")
    return check_region(robot, out)
