"""MODEL or DESIGN_DIR for ``view`` and ``export``: a robot (with its springs), or the
optimised robot of a design folder together with the folder (report, specification)."""
from __future__ import annotations

import argparse
import warnings
from typing import TYPE_CHECKING

if TYPE_CHECKING:   # imported when the command runs, not to parse its options
    from ..design.folder import DesignFolder
    from ..model.robot import Robot


def add_target_args(p: argparse.ArgumentParser) -> None:
    """MODEL|DESIGN_DIR and the model options (--lock, --strict, --gravity, --springs, --json)."""
    from ._common import add_model_args

    add_model_args(p)
    for a in p._actions:
        if a.dest == "model":
            a.metavar = "MODEL|DESIGN_DIR"
            a.help = (a.help or "") + ("; or a folder written by linearity optimize --out (its report.json, "
                       "optimised URDF and springs.toml)")


def load_target(args: argparse.Namespace, repair_inertia: bool = False) -> tuple[Robot, DesignFolder | None]:
    """``(robot, design folder or None)``; ``repair_inertia`` replaces inconsistent links
    (:mod:`linearity.model.repair`), with ``robot.repairs`` saying what changed."""
    from ..design.folder import is_design_folder, load_design_folder
    from ..model.params import PhysicalConsistencyWarning
    from ..model.springs import check_springs, load_springs
    from ._common import robot_from_args

    if is_design_folder(args.model):
        folder = load_design_folder(args.model, repair_inertia=repair_inertia)
        robot = folder.robot_after
        if getattr(args, "springs", None):
            robot.springs = check_springs(robot, load_springs(args.springs))
        return robot, folder
    if not repair_inertia:
        return robot_from_args(args), None
    from ..model.repair import repair_robot
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PhysicalConsistencyWarning)
        robot = robot_from_args(argparse.Namespace(**{**vars(args), "strict": False}))
    springs = robot.springs
    robot, _ = repair_robot(robot)
    robot.springs = springs
    return robot, None
