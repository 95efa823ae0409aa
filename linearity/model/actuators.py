"""Per-joint actuators and joint friction: gearbox, rotor inertia, friction, DC-motor constants.

For every joint k (1-based in messages) a :class:`Actuators` holds

* ``gear`` G_k (motor turns per joint turn, > 0; default 1);
* ``rotor_inertia`` I_r,k (kg·m², motor side, ≥ 0); the reflected **armature** on the joint is
  ``I_a,k = I_r,k·G_k²`` (kg·m² or kg), added to H's diagonal (Pinocchio's ``model.armature``);
* viscous ``Fv`` (N·m·s/rad; N·s/m), Coulomb ``Fc`` (N·m; N), both ≥ 0, and a constant
  ``offset`` (N·m; N, any sign) in the joint-side friction law

      τ_f = Fv·q̇ + Fc·sign(q̇) + offset,

  the torque the actuator spends on friction, so that
  ``τ = H(q) q̈ + C(q) q̇² + G(q) + I_a·q̈ + τ_f``;
* optional DC-motor constants ``kt`` (N·m/A, motor side), back-EMF ``ke`` (V·s/rad, motor side)
  and winding resistance ``R`` (Ω), all > 0: with terminal voltage V the joint torque is
  ``τ = G·kt·(V − ke·G·q̇)/R`` (inductance neglected).

Sources: a sidecar TOML file (:func:`load_actuators`, format in ``docs/actuators.md``) or the
``<rotor_params>`` of the robot's SRDF (:func:`from_srdf`, through Pinocchio's
``loadRotorParameters``, which gives rotor inertia and gear ratio).

The armature is a constant on H's diagonal. The Linearity Index centres every diagonal entry
on its mean over the region (the target of H_kk is H̄_kk for both ``h_target`` options), so the
constant drops out of ∫(H_kk − H̄_kk)² and LE does not change; it does change simulation and
identification.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._util.errors import UserError
from .._util.inputs import check_keys


class ActuatorError(UserError):
    """An actuator file or value that cannot be used (names the joint or the key)."""


#: TOML keys per joint: key → (attribute, what it is, unit, rule). Rules: "pos" > 0,
#: "nonneg" ≥ 0, "any" finite.
KEYS: dict[str, tuple[str, str, str]] = {
    "gear_ratio": ("gear", "pos", "motor turns per joint turn"),
    "rotor_inertia": ("rotor_inertia", "nonneg", "kg·m², motor side"),
    "armature": ("armature", "nonneg", "kg·m², reflected on the joint (instead of rotor_inertia)"),
    "viscous": ("Fv", "nonneg", "N·m·s/rad"),
    "coulomb": ("Fc", "nonneg", "N·m"),
    "offset": ("offset", "any", "N·m"),
    "kt": ("kt", "pos", "N·m/A, motor side"),
    "ke": ("ke", "pos", "V·s/rad, motor side"),
    "resistance": ("R", "pos", "Ω"),
}
MOTOR = ("kt", "ke", "R")


@dataclass
class Actuators:
    """Per-joint actuator and friction data (module docstring); arrays of length N, SI units.
    ``kt``, ``ke``, ``R`` are NaN where not given."""

    joint_names: list[str]
    gear: np.ndarray
    rotor_inertia: np.ndarray
    Fv: np.ndarray
    Fc: np.ndarray
    offset: np.ndarray
    kt: np.ndarray
    ke: np.ndarray
    R: np.ndarray
    source: str = ""
    #: armature given directly (kg·m², joint side) where the file says ``armature``.
    armature_given: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def n(self) -> int:
        return len(self.joint_names)

    @property
    def armature(self) -> np.ndarray:
        """Reflected rotor inertia ``I_r·G²`` per joint (kg·m²; kg for prismatic joints)."""
        arm = self.rotor_inertia * self.gear ** 2
        if self.armature_given.size:
            arm = np.where(np.isfinite(self.armature_given), self.armature_given, arm)
        return arm

    @property
    def has_motor(self) -> np.ndarray:
        """True per joint with all of kt, ke, R."""
        return np.isfinite(self.kt) & np.isfinite(self.ke) & np.isfinite(self.R)

    @property
    def has_friction(self) -> bool:
        return bool((self.Fv > 0).any() or (self.Fc > 0).any() or (self.offset != 0).any())

    def friction_torque(self, v: np.ndarray) -> np.ndarray:
        """``Fv·q̇ + Fc·sign(q̇) + offset`` (N·m), the slipping law (sign(0) = 0)."""
        return self.Fv * v + self.Fc * np.sign(v) + self.offset

    def motor_torque(self, voltage: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Joint torque of DC motors at terminal voltages ``voltage`` (V) and joint rates ``v``:
        ``G·kt·(V − ke·G·q̇)/R`` (N·m)."""
        return self.gear * self.kt * (voltage - self.ke * self.gear * v) / self.R

    def require_motor(self, what: str = "--drive voltage") -> None:
        """A :class:`ActuatorError` naming the first joint without kt, ke and R."""
        for k in range(self.n):
            if not self.has_motor[k]:
                miss = [nm for nm, a in (("kt", self.kt), ("ke", self.ke), ("resistance", self.R))
                        if not np.isfinite(a[k])]
                raise ActuatorError(f"{what} needs the motor constants kt, ke and resistance of every "
                                    f"joint; joint {k + 1} '{self.joint_names[k]}' lacks "
                                    + ", ".join(miss) + " (give them in the --actuators file)")

    def vector(self, terms: Sequence[str]) -> np.ndarray:
        """Stacked per-joint values of ``terms`` (names of :data:`TERM_ATTR`), term by term."""
        return np.concatenate([np.zeros(0)] + [np.asarray(getattr(self, TERM_ATTR[t]), float)
                                               for t in terms])

    def rows(self) -> list[dict]:
        """One dict per joint (JSON-ready; None where a motor constant is not given)."""
        def f(x: float) -> float | None:
            return float(x) if np.isfinite(x) else None

        return [{"joint": self.joint_names[k], "gear_ratio": float(self.gear[k]),
                 "rotor_inertia": float(self.rotor_inertia[k]), "armature": float(self.armature[k]),
                 "Fv": float(self.Fv[k]), "Fc": float(self.Fc[k]), "offset": float(self.offset[k]),
                 "kt": f(self.kt[k]), "ke": f(self.ke[k]), "R": f(self.R[k])} for k in range(self.n)]

    def summary(self) -> dict:
        return {"source": self.source, "joints": self.rows()}


#: Identification term → Actuators attribute.
TERM_ATTR = {"viscous": "Fv", "coulomb": "Fc", "offset": "offset", "armature": "armature"}


def neutral(joint_names: Sequence[str], source: str = "none") -> Actuators:
    """Direct drive without friction: G = 1, no rotor, no friction, no motor constants."""
    n = len(joint_names)
    z, nan = np.zeros(n), np.full(n, np.nan)
    return Actuators(list(joint_names), np.ones(n), z.copy(), z.copy(), z.copy(), z.copy(),
                     nan.copy(), nan.copy(), nan.copy(), source=source, armature_given=nan.copy())


def _check_value(key: str, value, where: str) -> float:
    attr, rule, unit = KEYS[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ActuatorError(f"{where}: '{key}' must be a number ({unit}), got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ActuatorError(f"{where}: '{key}' must be finite, got {value!r}")
    if rule == "pos" and not v > 0:
        raise ActuatorError(f"{where}: '{key}' must be > 0 ({unit}), got {v:g}")
    if rule == "nonneg" and v < 0:
        raise ActuatorError(f"{where}: '{key}' must be >= 0 ({unit}), got {v:g}")
    return v


def from_tables(joint_names: Sequence[str], joints: dict, defaults: dict | None = None,
                source: str = "") -> Actuators:
    """Build from ``{joint name: {key: value}}`` and optional ``defaults`` (same keys) applied to
    every joint not overriding them. Without ``defaults`` every joint must be listed."""
    names = list(joint_names)
    act = neutral(names, source=source)
    if not isinstance(joints, dict):
        raise ActuatorError(f"{source}: [joint.NAME] tables expected")
    for jn in joints:
        if jn not in names:
            raise ActuatorError(f"{source}: unknown joint '{jn}'; the robot's joints are "
                                + ", ".join(names))
    if defaults is None:
        missing = [jn for jn in names if jn not in joints]
        if missing:
            raise ActuatorError(f"{source}: joint '{missing[0]}' has no [joint.{missing[0]}] table "
                                f"(missing: {', '.join(missing)}); list every joint or give a "
                                "[defaults] table")
    for k, jn in enumerate(names):
        merged: dict = {}
        for where, tab in ((f"{source} [defaults]", defaults or {}), (f"{source} [joint.{jn}]", joints.get(jn, {}))):
            if not isinstance(tab, dict):
                raise ActuatorError(f"{where}: expected a table of keys")
            check_keys(tab, KEYS, where, error=ActuatorError)
            for key, val in tab.items():
                merged[key] = (_check_value(key, val, where), where)
        if "rotor_inertia" in merged and "armature" in merged:
            raise ActuatorError(f"{merged['armature'][1]}: give rotor_inertia (motor side) or "
                                f"armature (joint side) for joint '{jn}', not both")
        for key, (val, _) in merged.items():
            attr = KEYS[key][0]
            target = act.armature_given if attr == "armature" else getattr(act, attr)
            target[k] = val
    return act


def load_actuators(path, joint_names: Sequence[str]) -> Actuators:
    """Read a sidecar TOML actuator file (``docs/actuators.md``) for the given joints."""
    from .._util.inputs import read_table
    p = Path(path)
    data = read_table(p, "actuator file", error=ActuatorError)
    for key in data:
        if key not in ("joint", "defaults"):
            raise ActuatorError(f"{p}: unknown top-level key '{key}'; use [defaults] and [joint.NAME] tables")
    return from_tables(joint_names, data.get("joint", {}), data.get("defaults"), source=str(p))


def from_srdf(model, srdf_path, joint_names: Sequence[str]) -> Actuators | None:
    """Rotor inertia and gear ratio from an SRDF's ``<rotor_params>`` (Pinocchio
    ``loadRotorParameters``, on a copy of ``model``); None when the file has none."""
    from .._util.pin import pin
    from .._util.reading import read_input
    text = read_input(srdf_path, "SRDF").decode("utf-8", errors="replace")
    if "rotor_params" not in text:
        return None
    m = model.copy()
    try:
        ok = pin.loadRotorParameters(m, str(srdf_path), False)
    except Exception as e:  # Pinocchio raises with its own text
        raise ActuatorError(f"cannot read rotor parameters from {srdf_path}: {e}") from None
    if not ok:
        return None
    act = neutral(joint_names, source=f"{srdf_path} (rotor_params)")
    act.rotor_inertia = np.array(m.rotorInertia, dtype=float).copy()
    act.gear = np.array(m.rotorGearRatio, dtype=float).copy()
    for k, jn in enumerate(joint_names):
        if not (act.gear[k] > 0 and np.isfinite(act.gear[k])):
            raise ActuatorError(f"{srdf_path}: joint '{jn}' has gear ratio {act.gear[k]:g}; it must be > 0")
        if not (act.rotor_inertia[k] >= 0 and np.isfinite(act.rotor_inertia[k])):
            raise ActuatorError(f"{srdf_path}: joint '{jn}' has rotor inertia {act.rotor_inertia[k]:g}; "
                                "it must be >= 0")
    return act


def srdf_path(robot_name: str) -> Path | None:
    """The example-robot-data SRDF of a robot name, if it has one."""
    from .names import erd_file
    p = erd_file(robot_name, "srdf")
    return p if p is not None and p.is_file() else None


def for_robot(robot) -> Actuators:
    """The robot's actuators: ``robot.actuators`` if set, else neutral ones."""
    act = getattr(robot, "actuators", None)
    return act if act is not None else neutral(robot.joint_names)


def actuators_from_option(value: str, robot) -> Actuators:
    """``--actuators``: a TOML file, an SRDF file, or ``srdf`` (the robot's own SRDF)."""
    v = str(value).strip()
    if v.lower() == "srdf":
        p = srdf_path(robot.name)
        if p is None:
            raise ActuatorError(f"--actuators srdf: {robot.name} ships no SRDF; give a TOML file")
        act = from_srdf(robot.model, p, robot.joint_names)
        if act is None:
            raise ActuatorError(f"--actuators srdf: {p} has no <rotor_params>; give a TOML file")
        return act
    if v.lower().endswith(".srdf"):
        if not Path(v).is_file():
            raise ActuatorError(f"SRDF file {v} not found")
        act = from_srdf(robot.model, v, robot.joint_names)
        if act is None:
            raise ActuatorError(f"{v} has no <rotor_params>")
        return act
    return load_actuators(v, robot.joint_names)
