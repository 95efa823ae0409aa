"""``linearity info MODEL``: joints, limits, the parameter table in the report's names,
consistency warnings, and the default engine."""
from __future__ import annotations

import argparse

from ..present.text import robot_text
from ._common import add_model_args, emit, robot_from_args


def add_parser(sub) -> None:
    p = sub.add_parser("info", help="joints, limits, inertial parameters and consistency of a model")
    add_model_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..dynamics import default_engine
    robot = robot_from_args(args, coupled_ok=True)
    data = robot.to_dict()
    data["default_engine"] = default_engine()
    act = robot.actuators
    data["actuators"] = None if act is None else act.summary()
    return emit(args, data, lambda: robot_text(robot, default_engine(), consistency=False))   # warned once, on stderr
