"""Identification of the inertial (base) parameters from joint torques (report ch. 4).

* :mod:`.regressor` — stacked observation matrix ``τ = W_B β`` (eq. 4.13–4.14), base reduction;
* :mod:`.excitation` — optimised Fourier excitation, and the report's constant-velocity motion;
* :mod:`.data` — the measurements, derivative estimation by zero-phase filtering, time stamps;
* :mod:`.logfiles` — measurement logs read and written (CSV, text, ``.npz``; torques, currents or
  shunt voltages);
* :mod:`.simulated` — simulated measurements;
* :mod:`.solve` — OLS/WLS with condition number and standard deviations, ill-conditioning flags,
  physically consistent least squares (pseudo-inertia ⪰ 0);
* :mod:`.pipeline` — one run end to end (:func:`identify`, :func:`simulated_identification`).
"""
from .data import DataError, Measurements, estimate_derivatives
from .excitation import (
    ConstantVelocity,
    ExcitationResult,
    FourierTrajectory,
    Limits,
    constant_velocity,
    joint_limits,
    optimise_fourier,
    trajectory_condition,
)
from .logfiles import REPORT_SHUNT_OHM, read_csv, write_csv
from .pipeline import EXCITATIONS, Identification, identify, make_excitation, simulated_identification
from .regressor import Regression, base_regressor, build_regression, condition_number, stacked_regressor
from .simulated import synthetic
from .solve import (
    COND_LIMIT,
    ConsistentEstimate,
    Estimate,
    consistent_least_squares,
    full_least_squares,
    implied_parameters,
    least_squares,
    link_report,
    prediction_rms,
)

__all__ = ["REPORT_SHUNT_OHM", "DataError", "Measurements", "estimate_derivatives", "read_csv",
           "synthetic", "write_csv", "ConstantVelocity", "ExcitationResult", "FourierTrajectory",
           "Limits", "constant_velocity", "joint_limits", "optimise_fourier", "trajectory_condition",
           "EXCITATIONS", "Identification", "identify", "make_excitation", "simulated_identification",
           "Regression", "base_regressor", "build_regression", "condition_number",
           "stacked_regressor", "COND_LIMIT", "ConsistentEstimate", "Estimate",
           "consistent_least_squares", "full_least_squares", "implied_parameters", "least_squares",
           "link_report", "prediction_rms"]
