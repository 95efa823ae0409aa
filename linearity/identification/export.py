"""The identified robot as files (``identify … --out DIR``).

* ``identified.urdf``: the model's URDF with every moving link carrying the physically
  consistent estimate's π (:func:`.solve.consistent_least_squares`); the directions the data
  cannot see (the null space of the base-parameter map K) come from the prior, and a comment
  at the top of the file says so.  ``linearity index DIR/identified.urdf`` reads it.
* ``actuators.toml``: per joint viscous and Coulomb friction, offset, armature (identified
  where the run identified them, else the model's), gear ratio and k_t, in the ``--actuators``
  format (``docs/actuators.md``).  That format has no smooth or Stribeck law: their values are
  written as comments (a simulator reading the file uses sign(q̇) Coulomb friction).
* ``report.json``: the run's JSON report; ``torques.png`` and ``validateK.png``: the figures.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .._util.errors import UserError


def identified_urdf_text(robot, pi: np.ndarray, prior: str) -> str:
    """URDF text of ``robot`` carrying ``pi`` (10N, report order) with the provenance comment."""
    from ..design.urdf_out import optimised_urdf_text
    text = optimised_urdf_text(robot, np.asarray(pi, float)[:10 * robot.n], name=f"{robot.name}_identified")
    note = (f"<!-- Identified by linearity identify: the inertial parameters of the moving links are "
            f"the physically consistent least-squares estimate. Only the base parameters (combinations "
            f"K*pi) are seen by joint torques; the directions the data cannot see (the null space of K) "
            f"are taken from the prior ({prior}: {robot.source or robot.name}). -->\n")
    head, _, rest = text.partition("\n")
    return head + "\n" + note + rest


def actuators_toml_text(robot, ident, theta: np.ndarray) -> str:
    """``--actuators`` TOML of the identified friction and armature (module docstring)."""
    from ..model.actuators import for_robot
    act = for_robot(robot)
    n = robot.n
    vals = {"viscous": act.Fv.copy(), "coulomb": act.Fc.copy(), "offset": act.offset.copy(),
            "armature": act.armature.copy()}
    stribeck = np.zeros(n)
    for ti, t in enumerate(ident.terms):
        v = np.asarray(theta[10 * n + ti * n:10 * n + (ti + 1) * n], float)
        if t == "stribeck":
            stribeck = v
        else:
            vals[t] = v
    shape = ident.friction_shape or {}
    lines = ["# Identified by linearity identify (the physically consistent estimate's actuator terms).",
             "# Friction law of this format: tau_f = viscous*q' + coulomb*sign(q') + offset."]
    if shape.get("smooth_width") is not None:
        lines.append(f"# Identified with the smooth law coulomb*tanh(q'/v_s), v_s = {shape['smooth_width']:.6g} rad/s.")
    if "stribeck" in ident.terms:
        lines.append("# Stribeck excess Fst (static level coulomb + Fst, velocity "
                     f"{shape.get('stribeck_velocity', 0):.6g} rad/s) per joint, not representable here: "
                     + ", ".join(f"{x:.6g}" for x in stribeck) + " N*m.")
    for k, jn in enumerate(robot.joint_names):
        lines += ["", f'[joint."{jn}"]' if not jn.replace("_", "").isalnum() else f"[joint.{jn}]"]
        lines.append(f"gear_ratio = {float(act.gear[k])!r}")
        for key in ("viscous", "coulomb", "armature"):
            lines.append(f"{key} = {max(float(vals[key][k]), 0.0)!r}")
        lines.append(f"offset = {float(vals['offset'][k])!r}")
        for key, arr in (("kt", act.kt), ("ke", act.ke), ("resistance", act.R)):
            if np.isfinite(arr[k]):
                lines.append(f"{key} = {float(arr[k])!r}")
    return "\n".join(lines) + "\n"


def write_identified(robot, ident, paths: dict) -> list[Path]:
    """Write the ``--out`` set's model files (``identified.urdf``, ``actuators.toml``) to the
    staged ``paths`` (``out:NAME`` keys); returns them.  The command writes its figures
    (:mod:`linearity.present.identification_plots`) and ``report.json``."""
    from .._util.atomic import atomic_write
    cons = ident.consistent
    if cons is None:
        raise UserError("--out writes the physically consistent estimate as a URDF: add --consistent")
    out = []
    p = paths["out:identified.urdf"]
    atomic_write(p, identified_urdf_text(robot, cons.pi, cons.prior))
    out.append(p)
    p = paths["out:actuators.toml"]
    atomic_write(p, actuators_toml_text(robot, ident, cons.pi))
    out.append(p)
    return out
