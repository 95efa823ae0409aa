"""Simulation of PD / PID / computed-torque control and the performance index (report ch. 3).

Public API: :func:`simulate` → :class:`SimResult`; controllers :class:`PD`, :class:`PID`,
:class:`ComputedTorque` (base :class:`Controller`); references :class:`JointStep`,
:class:`JointTrajectory`, :class:`QuinticJoint`, :func:`cartesian_point_to_point`,
:func:`ik_position`; the sweep :func:`sweep_parameter`, :func:`sweep_designs`.
"""
from .controllers import (
    PD,
    PID,
    ComputedTorque,
    ConstantInput,
    Controller,
    GainError,
    LinearModelControl,
    check_gains,
    make_controller,
)
from .forward import ForwardDynamics, SingularInertiaError, region_means
from .references import (
    IKError,
    JointStep,
    JointTrajectory,
    QuinticJoint,
    Reference,
    cartesian_point_to_point,
    ik_position,
    tool_frame,
    tool_position,
)
from .run import METHODS, SimResult, WorkLimitError, simulate
from .sweep import SweepResult, parse_values, spearman, sweep_designs, sweep_parameter, vary

__all__ = ["PD", "PID", "ComputedTorque", "ConstantInput", "WorkLimitError", "Controller", "GainError",
           "LinearModelControl", "region_means", "check_gains", "make_controller",
           "ForwardDynamics", "SingularInertiaError", "IKError", "JointStep", "JointTrajectory",
           "QuinticJoint", "Reference", "cartesian_point_to_point", "ik_position", "tool_frame",
           "tool_position", "METHODS", "SimResult", "simulate", "SweepResult", "parse_values",
           "spearman", "sweep_designs", "sweep_parameter", "vary"]
