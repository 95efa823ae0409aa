"""Robot models: resolve a name or a path to a URDF, load it into Pinocchio, lock joints.

A model can be named in three ways:

* a model shipped in ``models/`` (``odtu_aselsan``, ``planar_3r``, ``puma560``);
* an example-robot-data name (``ur5``, ``panda``, ``kinova``, ``z1``, ``double_pendulum``…),
  always loaded with a fixed base;
* a path to a URDF file.

Only 1-DOF revolute and prismatic joints are kept as degrees of freedom (any axis).
``continuous`` joints count as revolute over a full turn ``[-π, π]``; ``fixed`` joints
merge their child links into the parent (Pinocchio does this).  Floating and planar joints,
and models given directly with spherical or composite joints are refused with an error that
names the joint.  Mimic joints: a group (a joint and the joints that mimic it) that moves a
leaf sub-tree — a gripper — is locked at its reference position by default, with one note;
``mimic="couple"`` keeps them as coupled coordinates ``q = A q_r + b`` (:class:`Coupling`,
supported by ``index``, ``dynamics`` and ``info``); a URDF in which only mimic grippers move
keeps them coupled by default (locking would leave no joint).  urdfdom's requirements with an obvious value (a
``<limit>`` without ``effort`` or ``velocity``, a ``<robot>`` without ``name``) are filled
in with a warning.  ``.xacro`` files are expanded with the ``xacro`` package
(:mod:`linearity.model.packages`).

The parameter vector ``π`` of a :class:`Robot` is in the report's order and convention
(:mod:`linearity.model.params`): per moving link, about the joint-frame origin, in the joint
frame, links in Pinocchio's joint order.

This module holds :class:`Robot` and :func:`load_robot`; the names are resolved in
:mod:`linearity.model.names`, the URDF is prepared (locks, mimic joints, continuous joints) in
:mod:`linearity.model.prepare` and built by Pinocchio in :mod:`linearity.model.urdf_build`.
"""
from __future__ import annotations

import copy
import math
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .._util.errors import UserError
from .._util.numbers import finite_array, parse_list, parse_number  # noqa: F401  (re-exported; the parser lives in numbers.py)
from .._util.pin import pin
from .._util.result import Result
from . import params as P
from .errors import ModelError, ModelNote  # noqa: F401  (ModelNote re-exported: the loader's notes)
from .names import default_lock, resolve
from .prepare import Coupling, _prepare, coupling_for
from .urdf_build import _build_model

if TYPE_CHECKING:
    from .actuators import Actuators


DEFAULT_GRAVITY = np.array([0.0, 0.0, -9.81])
#: Largest accepted joint value (rad or m) in q and in Linearity-Index regions: beyond it a
#: revolute angle has lost its precision (sin of 1e17 rad is noise) and integrals overflow.
MAX_JOINT_VALUE = 1e4
#: Largest accepted gravity magnitude (m/s²): beyond it results overflow long before they mean anything.
MAX_GRAVITY = 1000.0

_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
_PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}


@dataclass
class Robot(Result):
    """A serial (or tree) robot with N one-DOF joints and its 10N inertial parameters.

    Attributes
    ----------
    model: Pinocchio model with ``nq == nv == N``; joint ``k`` (1-based in Pinocchio) is
        the report's joint ``k``; gravity is ``model.gravity`` (base frame, m/s²).
    joint_types: ``"revolute"`` or ``"prismatic"`` per joint.
    continuous: True for joints that were URDF ``continuous`` (full turn).
    lower, upper: joint limits (rad or m), the default Linearity-Index region.
    link_names: the URDF child link of each joint (its frame is ``B_j``).
    """

    text_renderer = "linearity.present.text:robot_text"

    name: str
    model: pin.Model
    joint_names: list[str]
    joint_types: list[str]
    continuous: list[bool]
    lower: np.ndarray
    upper: np.ndarray
    link_names: list[str]
    source: str = ""
    urdf_text: str = ""
    locked: list[str] = field(default_factory=list)
    consistency: dict[str, list[str]] = field(default_factory=dict)
    #: Linear springs between adjacent links (:class:`linearity.model.springs.Spring`); their
    #: forces enter G and do not depend on π.
    springs: list = field(default_factory=list)
    #: Links replaced by ``load_robot(..., repair_inertia=True)`` (:class:`linearity.model.repair.LinkRepair`).
    repairs: list = field(default_factory=list)
    #: Per-joint gearbox, rotor inertia, friction and motor constants
    #: (:class:`linearity.model.actuators.Actuators`), None for ideal direct drive; used by the
    #: simulator and identification, not by H, C, G or LE.
    actuators: Actuators | None = None
    #: ``--mimic couple``: the full joints as ``q = A q_r + b`` (:class:`Coupling`), else None.
    coupling: Coupling | None = None
    #: Package search folders given at load time (``--package-path``), for ``package://`` meshes.
    package_path: list[str] = field(default_factory=list)

    def require_uncoupled(self, what: str) -> None:
        """Raise :class:`ModelError` if the robot keeps coupled mimic joints (``what`` names
        the computation that does not support them)."""
        if self.coupling is not None:
            raise ModelError(f"{what} does not support coupled mimic joints ("
                             + "; ".join(self.coupling.describe()) + "): only index (the Linearity "
                             "Index), dynamics and info do; lock the gripper instead (--mimic lock)")

    # ------------------------------------------------------------------ basic facts
    @property
    def n(self) -> int:
        """Number of joints N."""
        return self.model.nv

    @property
    def n_params(self) -> int:
        return P.N_PARAMS * self.n

    @property
    def param_names(self) -> list[str]:
        """``XX1 … M1, XX2 … MN`` (report names, 1-based link numbers)."""
        return P.param_names(self.n)

    @property
    def gravity(self) -> np.ndarray:
        """Gravity vector in the base frame (m/s²)."""
        return np.array(self.model.gravity.linear, dtype=float)

    @property
    def is_revolute(self) -> np.ndarray:
        return np.array([t == "revolute" for t in self.joint_types])

    @property
    def pi(self) -> np.ndarray:
        """Stacked report-order parameters ``π`` (10N)."""
        dp = np.concatenate([self.model.inertias[j].toDynamicParameters() for j in range(1, self.n + 1)])
        return P.report_from_pinocchio(dp)

    def recheck(self, where: str = "") -> None:
        """Check the robot as it is now (its model may have been changed after loading):
        finite parameters, masses in 0…1e6 kg, finite gravity within bounds, springs that fit;
        :class:`ModelError` naming what is wrong.  Called where a robot is used (the index,
        simulations)."""
        from .._util.numbers import MAX_MASS
        ctx = f"{where}: " if where else ""
        pi = self.pi
        masses = pi[P.N_PARAMS - 1::P.N_PARAMS]
        massive = np.repeat(masses != 0, P.N_PARAMS)  # a massless link's π reads back as 0/0
        bad_pi = massive & ~np.isfinite(pi)
        if bad_pi.any():
            k = int(np.argmax(bad_pi))
            raise ModelError(f"{ctx}{self.name}: parameter {self.param_names[k]} is {pi[k]} (changed after "
                             "loading?); every parameter must be finite")
        bad = ~((masses >= 0) & (masses <= MAX_MASS))
        if bad.any():
            k = int(np.argmax(bad))
            raise ModelError(f"{ctx}{self.name}: the mass of link {k + 1} is {masses[k]:g} kg, outside "
                             f"0…{MAX_MASS:g} kg")
        check_gravity(self.gravity, f"{ctx}gravity of {self.name}")
        if self.springs:
            from .springs import check_springs
            check_springs(self, self.springs)

    def limits(self) -> np.ndarray:
        """``[[lo, hi], …]`` (N×2), rad or m."""
        return np.column_stack([self.lower, self.upper])

    # ------------------------------------------------------------------ variants
    def with_pi(self, pi: np.ndarray, name: str | None = None) -> Robot:
        """A copy whose links carry the parameters ``pi`` (report order, 10N)."""
        pi = finite_array(pi, "π")
        if pi.size != self.n_params:
            raise ModelError(f"parameter vector has {pi.size} entries; {self.name} needs {self.n_params} "
                             "(10 per joint)")
        masses = pi[P.N_PARAMS - 1::P.N_PARAMS]
        if (masses < 0).any():
            k = int(np.argmax(masses < 0))
            raise ModelError(f"π: the mass of link {k + 1} ({self.link_names[k]}) is {masses[k]:g} kg; "
                             "a mass must be ≥ 0")
        from .._util.numbers import MAX_MASS
        if (masses > MAX_MASS).any():
            k = int(np.argmax(masses > MAX_MASS))
            raise ModelError(f"π: the mass of link {k + 1} is {masses[k]:g} kg, outside the plausible range "
                             f"0…{MAX_MASS:g} kg")
        model = self.model.copy()
        dp = P.pinocchio_from_report(pi).reshape(self.n, P.N_PARAMS)
        for j in range(self.n):
            model.inertias[j + 1] = pin.Inertia.FromDynamicParameters(dp[j])
        out = copy.copy(self)
        out.model = model
        out.name = name or self.name
        with warnings.catch_warnings():  # the record is kept up to date, silently
            warnings.simplefilter("ignore", P.PhysicalConsistencyWarning)
            out.consistency = P.check_links(pi, self.link_names, strict=False, context=f"{out.name}: ")
        return out

    def with_joint_origins(self, shifts: dict[int, ArrayLike], name: str | None = None) -> Robot:
        """A copy whose joint origins move: ``shifts[k]`` (0-based joint) is added to the
        translation of joint k's placement, in its parent's frame ``B_parent`` (m).  Every
        link keeps its parameters in its own frame; the URDF text is the published one."""
        model = self.model.copy()
        for k, v in shifts.items():
            d = finite_array(v, "joint origin shift").reshape(-1)
            if d.size != 3 or not 0 <= int(k) < self.n:
                raise ModelError(f"a joint origin shift needs a joint 0…{self.n - 1} and 3 numbers (m)")
            M = model.jointPlacements[int(k) + 1]
            model.jointPlacements[int(k) + 1] = pin.SE3(M.rotation, M.translation + d)
        out = copy.copy(self)
        out.model = model
        out.name = name or self.name
        out.consistency = {}
        return out

    def with_gravity(self, g: ArrayLike) -> Robot:
        """A copy with gravity ``g`` (base frame, m/s²)."""
        gv = check_gravity(g)
        model = self.model.copy()
        model.gravity = pin.Motion(gv, np.zeros(3))
        out = copy.copy(self)
        out.model = model
        return out

    def check_q(self, q: ArrayLike, what: str = "q") -> np.ndarray:
        """``q`` as a float vector of N finite values (rad or m); :class:`ModelError` otherwise
        (a string, complex or boolean entries included)."""
        if isinstance(q, (str, bytes)):
            raise ModelError(f"{what}: expected {self.n} numbers (a list or array), got the text {q!r:.40}")
        try:
            qv = finite_array(q, what)
        except UserError as e:
            raise ModelError(str(e)) from None
        if qv.size != self.n:
            raise ModelError(f"{what} has {qv.size} values; {self.name} has {self.n} joints "
                             f"({', '.join(self.joint_names)})")
        if not np.isfinite(qv).all():
            raise ModelError(f"{what} must be finite numbers, got {list(qv)}")
        if (np.abs(qv) > MAX_JOINT_VALUE).any():
            k = int(np.argmax(np.abs(qv) > MAX_JOINT_VALUE))
            raise ModelError(f"{what}: joint {k + 1} value {qv[k]:g} is beyond ±{MAX_JOINT_VALUE:g} "
                             "(rad or m): not a meaningful joint position")
        return qv

    def __repr__(self) -> str:
        kinds = "".join("R" if t == "revolute" else "P" for t in self.joint_types)
        extra = f", {len(self.springs)} springs" if self.springs else ""
        return f"Robot({self.name!r}, {self.n} joints {kinds}{extra})"

    def to_dict(self) -> dict:
        """A JSON-ready description: joints, limits, parameters, consistency."""
        pi = self.pi.reshape(self.n, P.N_PARAMS)
        return {
            "name": self.name,
            "source": self.source,
            "n": self.n,
            "joints": [
                {"index": k + 1, "name": self.joint_names[k], "type": self.joint_types[k],
                 "continuous": self.continuous[k], "link": self.link_names[k],
                 "lower": float(self.lower[k]), "upper": float(self.upper[k])}
                for k in range(self.n)],
            "locked": list(self.locked),
            "coupling": None if self.coupling is None else {
                "independent": list(self.coupling.names), "mimics": self.coupling.describe()},
            "gravity": self.gravity.tolist(),
            "parameters": {f"{p}{j + 1}": float(pi[j, i]) for j in range(self.n)
                           for i, p in enumerate(P.PARAM_NAMES)},
            "consistency": self.consistency,
        }


def check_gravity(g, what: str = "gravity") -> np.ndarray:
    """Three finite numbers (m/s², base frame) of magnitude at most :data:`MAX_GRAVITY`."""
    try:
        g = finite_array(g, what, 3)
    except UserError as e:
        raise ModelError(f"{e} (give three numbers gx,gy,gz in m/s²)") from None
    norm = math.hypot(*g)
    if norm > MAX_GRAVITY:
        raise ModelError(f"{what} ({', '.join(f'{x:g}' for x in g)}) has magnitude {norm:.3g} m/s²; "
                         f"at most {MAX_GRAVITY:g} m/s² (about 100 g) is accepted")
    return g


def _joint_kind(jm) -> str | None:
    short = jm.shortname()
    if short in _REVOLUTE:
        return "revolute"
    if short in _PRISMATIC:
        return "prismatic"
    return None


def from_pinocchio(model: pin.Model, name: str = "model", source: str = "", urdf_text: str = "",
                   continuous: set[str] | None = None, strict: bool = False,
                   locked: Sequence[str] = (), mimic_locked: Sequence[str] = ()) -> Robot:
    """Wrap a Pinocchio model of 1-DOF revolute/prismatic joints as a :class:`Robot`."""
    continuous = continuous or set()
    types: list[str] = []
    for j in range(1, model.njoints):
        kind = _joint_kind(model.joints[j])
        if kind is None:
            raise ModelError(f"joint '{model.names[j]}' is {model.joints[j].shortname()}: only 1-DOF "
                             "revolute and prismatic joints are supported (continuous joints are "
                             "read as revolute over a full turn); lock or remove it")
        types.append(kind)
    if model.nq != model.nv:
        raise ModelError("the model has joints with nq != nv; only 1-DOF revolute/prismatic joints are supported")
    n = model.nv
    if n == 0:
        held = f" (locked: {', '.join(locked)}; --lock none keeps them)" if locked else ""
        if mimic_locked:
            held = (f" once its mimic gripper is locked ({', '.join(mimic_locked)}); --mimic couple keeps "
                    "the gripper's coupled coordinate")
        raise ModelError(f"model '{name}' has no moving joints{held}")
    names = [model.names[j] for j in range(1, model.njoints)]
    lower = np.array(model.lowerPositionLimit, dtype=float).copy()
    upper = np.array(model.upperPositionLimit, dtype=float).copy()
    cont = [nm in continuous for nm in names]
    for k in range(n):
        if cont[k]:
            lower[k], upper[k] = -math.pi, math.pi
        unbounded = not (abs(lower[k]) < 1e300 and abs(upper[k]) < 1e300)  # Pinocchio's default ±max
        if unbounded or not upper[k] > lower[k]:
            if types[k] == "revolute":
                lower[k], upper[k] = -math.pi, math.pi
            else:
                raise ModelError(f"prismatic joint '{names[k]}' has no usable limits "
                                 f"[{lower[k]}, {upper[k]}]; give <limit lower=… upper=…> in metres")
    link_names = []
    for j in range(1, model.njoints):
        cands = [f.name for f in model.frames if f.parentJoint == j and f.type == pin.FrameType.BODY]
        link_names.append(cands[0] if cands else model.names[j])
    robot = Robot(name=name, model=model, joint_names=names, joint_types=types, continuous=cont,
                  lower=lower, upper=upper, link_names=link_names, source=source,
                  urdf_text=urdf_text, locked=list(locked))
    robot.consistency = P.check_links(robot.pi, link_names, strict=strict, context=f"{name}: ")
    return robot


def load_robot(spec: str, lock: Sequence[str] | None = None, strict: bool = False,
               gravity: ArrayLike | None = None, repair_inertia: bool = False, mimic: str | None = None,
               xacro_args: dict[str, str] | None = None,
               package_path: Sequence[str | os.PathLike] | None = None) -> Robot:
    """Load a robot by name or URDF (or ``.xacro``) path.

    ``lock``: joint names to lock at 0 (their links merge into the parent); ``None`` uses the
    robot's default (:data:`DEFAULT_LOCK`), ``[]`` locks nothing.  Unless ``lock == []``,
    every mimic group that moves a leaf sub-tree (a gripper) is locked too, at its reference
    position, with one :class:`ModelNote`.  ``mimic="couple"`` keeps mimic joints as coupled
    coordinates instead (``robot.coupling``; :class:`Coupling`); ``mimic=None`` (the default)
    locks them, except in a URDF where only mimic grippers move (a standalone gripper): there
    locking would leave no joint, so they are coupled, with a note; ``mimic="lock"`` always
    locks.  ``strict``: physically
    inconsistent links raise :class:`~linearity.model.params.InconsistentInertiaError` instead of
    warning.  ``gravity``: base-frame vector (m/s²), default ``(0, 0, -9.81)``.
    ``repair_inertia``: replace each inconsistent link by the nearest consistent one with the
    same H, C, G (:mod:`linearity.model.repair`; ``robot.repairs`` lists the changes).
    ``xacro_args``: ``name → value`` for a ``.xacro`` file; ``package_path``: folders holding
    ROS packages for ``package://`` and ``$(find …)`` (``ROS_PACKAGE_PATH`` is searched too).

    >>> robot = load_robot("planar_3r")
    >>> robot.n, robot.joint_types
    (3, ['revolute', 'revolute', 'revolute'])
    >>> robot.param_names[:10]
    ['XX1', 'XY1', 'XZ1', 'YY1', 'YZ1', 'ZZ1', 'MX1', 'MY1', 'MZ1', 'M1']
    >>> float(robot.pi[9])      # M1, kg
    3.0
    """
    if mimic not in (None, "lock", "couple"):
        raise ModelError(f"mimic mode '{mimic}': use lock (grippers locked) or couple (coupled coordinates)")
    name, path = resolve(spec)
    raw = _read_description(path, xacro_args, package_path)
    auto = lock is None or list(lock) != []
    lock = list(default_lock(name, path) if lock is None else lock)
    prep = _prepare(raw, str(path), lock, mimic=mimic, auto_lock=auto, name=name)
    model = _build_model(prep.text, path)
    model.gravity = pin.Motion(DEFAULT_GRAVITY.copy() if gravity is None else check_gravity(gravity),
                               np.zeros(3))
    kw = dict(name=name, source=str(path), urdf_text=raw, continuous=prep.continuous, locked=prep.locked,
              mimic_locked=prep.mimic_locked)
    if not repair_inertia:
        robot = from_pinocchio(model, strict=strict, **kw)  # type: ignore[arg-type]
    else:
        from .repair import repair_robot
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", P.PhysicalConsistencyWarning)
            robot = from_pinocchio(model, strict=False, **kw)  # type: ignore[arg-type]
        robot = repair_robot(robot)[0]
    robot.package_path = [str(p) for p in (package_path or ())]
    if prep.mimics:
        robot.coupling = coupling_for(robot.joint_names, prep.mimics)
    return robot


def _read_description(path: Path, xacro_args: dict[str, str] | None,
                      package_path: Sequence[str | os.PathLike] | None) -> str:
    """The URDF text of ``path`` (a ``.xacro`` file is expanded first)."""
    if path.suffix.lower() == ".xacro":
        from .._util.reading import check_input
        from .._util.run import note_input
        from .packages import expand_xacro
        try:
            check_input(path, "xacro file")  # a FIFO or device is refused, never read
        except UserError as e:
            raise ModelError(str(e)) from None
        note_input(path, "xacro file")
        return expand_xacro(path, xacro_args, package_path)
    if xacro_args:
        raise ModelError(f"--xacro-arg applies to .xacro files; {path.name} is not one")
    from .._util.reading import read_input_text
    try:
        return read_input_text(path, "URDF")
    except UserError as e:
        raise ModelError(str(e)) from None
