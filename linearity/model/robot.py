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
"""
from __future__ import annotations

import contextlib
import copy
import math
import os
import sys
import tempfile
import warnings
import xml.etree.ElementTree as ET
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
from .urdf_check import check_urdf, fill_urdfdom_defaults, refuse_entities

if TYPE_CHECKING:
    from .actuators import Actuators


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

DEFAULT_GRAVITY = np.array([0.0, 0.0, -9.81])
#: Largest accepted joint value (rad or m) in q and in Linearity-Index regions: beyond it a
#: revolute angle has lost its precision (sin of 1e17 rad is noise) and integrals overflow.
MAX_JOINT_VALUE = 1e4
#: Largest accepted gravity magnitude (m/s²): beyond it results overflow long before they mean anything.
MAX_GRAVITY = 1000.0

_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
_PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}


class ModelError(UserError):
    """A model cannot be found, read, or used; the message names the problem and the fix."""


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


# ---------------------------------------------------------------------- resolving names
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
    own = shipped if shipped.is_file() else _erd_urdf_path(name)
    try:
        return joints if own is not None and os.path.samefile(own, path) else ()
    except OSError:
        return ()


def _erd_urdf_path(name: str) -> Path | None:
    try:
        import example_robot_data as erd
        from example_robot_data.utils import getModelPath
    except ImportError:  # pragma: no cover - dependency
        return None
    loader = erd.ROBOTS.get(name)
    if loader is None:
        return None
    sub = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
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
    erd_path = _erd_urdf_path(spec)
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


@contextlib.contextmanager
def _captured_stderr():
    """Redirect file descriptor 2 (urdfdom's C++ messages) into a buffer; yields a list that
    holds the captured text once the block ends."""
    out: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no usable fd 2: nothing to capture
        yield out
        return
    try:
        buf = _capture_file()
    except OSError:  # no memory file and no writable temporary folder: nothing is captured
        os.close(saved)
        yield out
        return
    with buf:
        os.dup2(buf.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            buf.seek(0)
            out.append(buf.read().decode("utf-8", "replace"))


def _capture_file():
    """A file for urdfdom's messages: an anonymous memory file (Linux, no temporary folder
    needed), else a temporary file."""
    if hasattr(os, "memfd_create"):
        with contextlib.suppress(OSError):
            return os.fdopen(os.memfd_create("linearity-urdfdom", getattr(os, "MFD_CLOEXEC", 0)), "w+b")
    return tempfile.TemporaryFile()


#: Above this many bytes of URDF, Pinocchio parses in a child process, so that Ctrl-C and
#: SIGTERM stop it at once (its C++ parser does not return to Python until it is done).
WORKER_BYTES = 2 * 1024 ** 2


def _build_model_any(text: str):
    """``(model, failure, captured stderr)``: Pinocchio's model of the URDF text (in a child
    process above :data:`WORKER_BYTES`)."""
    if len(text) > WORKER_BYTES and hasattr(os, "fork"):
        return _build_in_child(text)
    return _build_model_here(text)


def _build_in_child(text: str):
    """:func:`_build_model` in a forked child; the parent waits interruptibly and kills the
    child on a signal."""
    import multiprocessing as mp
    import pickle
    ctx = mp.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child_build, args=(text, send), daemon=True)
    proc.start()
    send.close()
    try:
        while not recv.poll(0.05):
            if not proc.is_alive() and not recv.poll(0):
                break
        try:
            payload, failure, cpp = recv.recv()
        except EOFError:  # the child died: urdfdom recurses once per link and overflows its stack
            proc.join(5)
            raise ModelError(f"Pinocchio's URDF parser crashed (exit status {proc.exitcode}) on this "
                             f"{len(text) / 1e6:.3g} MB description: the kinematic tree is too large or too "
                             "deep for it; merge fixed links") from None
        return (pickle.loads(payload) if payload is not None else None), failure, cpp
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join(1)
        recv.close()


def _child_build(text: str, send) -> None:  # pragma: no cover - runs in the child process
    import pickle
    import signal
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    model, failure, cpp = _build_model_here(text)
    try:
        payload = pickle.dumps(model) if model is not None else None
    except Exception as e:  # a model Pinocchio cannot serialise
        payload, failure = None, f"the model cannot be passed back from the parser ({e})"
    send.send((payload, failure, cpp))
    send.close()


def _build_model_here(text: str):
    with _captured_stderr() as cpp:
        try:
            return pin.buildModelFromXML(text), None, cpp
        except Exception as e:  # Pinocchio's parser raises RuntimeError/ValueError with its own text
            return None, (str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__), cpp


# ---------------------------------------------------------------------- URDF preprocessing
class ModelNote(UserWarning):
    """Something the loader did on the user's behalf (locked a mimic gripper, dropped a
    coupling); the message names the joints and the option that undoes it."""


@dataclass
class Mimic:
    """A mimic follower ``q_joint = multiplier · q_driver + offset``, with ``driver`` the root
    of the mimic chain (a joint that mimics no other)."""

    joint: str
    driver: str
    multiplier: float
    offset: float


@dataclass
class Coupling:
    """Coupled coordinates of ``--mimic couple``: the full joint vector (the Pinocchio
    model's N joints) is ``q = A q_r + b`` in terms of the ``n_r`` independent joints
    ``names`` (rad or m); velocities are ``q̇ = A q̇_r``.  Generalized forces reduce by ``Aᵀ``."""

    A: np.ndarray
    b: np.ndarray
    names: list[str]
    mimics: list[Mimic]

    @property
    def n(self) -> int:
        """Number of independent joints n_r."""
        return int(self.A.shape[1])

    def full_q(self, q_r: ArrayLike) -> np.ndarray:
        return self.A @ np.asarray(q_r, dtype=float) + self.b

    def reduce_H(self, H: np.ndarray) -> np.ndarray:
        """``Aᵀ H A`` (n_r × n_r)."""
        return self.A.T @ np.asarray(H) @ self.A

    def reduce_G(self, G: np.ndarray) -> np.ndarray:
        """``Aᵀ G`` (n_r)."""
        return self.A.T @ np.asarray(G)

    def reduce_C(self, C: np.ndarray) -> np.ndarray:
        """The report-layout velocity-product matrix (N × N(N+1)/2, pairs ``i ≤ j``) of the
        reduced coordinates: ``Aᵀ c(q, A q̇_r)`` as n_r × n_r(n_r+1)/2 coefficients of
        ``q̇_ra q̇_rb`` (a ≤ b)."""
        N, n = self.A.shape
        full = [(i, j) for i in range(N) for j in range(i, N)]
        T = np.zeros((N, n, n))
        for p, (i, j) in enumerate(full):
            T += np.asarray(C)[:, p][:, None, None] * np.outer(self.A[i], self.A[j])[None]
        S = T + np.transpose(T, (0, 2, 1))   # 2 × the symmetric part
        cols = [S[:, a, a] / 2 if a == b else S[:, a, b] for a in range(n) for b in range(a, n)]
        return self.A.T @ np.column_stack(cols)

    def describe(self) -> list[str]:
        return [f"{m.joint} = {m.multiplier:g}·{m.driver} + {m.offset:g}" for m in self.mimics]


def mimic_chains(root, source: str) -> dict[str, Mimic]:
    """Every ``<mimic>`` follower that can move, resolved to the root of its chain (``a``
    mimics ``b`` mimics ``c`` → ``a`` in terms of ``c``); an unknown or circular target is an
    error.  ``<mimic>`` on a fixed joint is ignored; the followers of a fixed joint are held at
    their offset (:func:`_prepare`)."""
    direct: dict[str, tuple[str, float, float]] = {}
    names = {j.get("name", "?") for j in root.findall("joint")}
    for j in root.findall("joint"):
        m = j.find("mimic")
        if m is None or j.get("type") == "fixed":   # a fixed joint does not move: its <mimic> is void
            continue
        name, target = j.get("name", "?"), m.get("joint")
        if target not in names:
            raise ModelError(f"joint '{name}' in {source} mimics '{target}', which is not a joint of the robot")
        direct[name] = (str(target), float(m.get("multiplier", 1.0)), float(m.get("offset", 0.0)))
    out: dict[str, Mimic] = {}
    for name in direct:
        mult, off, cur, seen = 1.0, 0.0, name, {name}
        while cur in direct:
            t, m_, o_ = direct[cur]
            mult, off = mult * m_, mult * o_ + off
            if t in seen:
                raise ModelError(f"joint '{name}' in {source}: its <mimic> chain is circular; break it")
            seen.add(t)
            cur = t
        out[name] = Mimic(name, cur, mult, off)
    return out


def _is_leaf_group(root, group: set[str]) -> bool:
    """True when every moving joint below the joints of ``group`` belongs to it: the group
    moves a leaf sub-tree of links (a gripper)."""
    below: dict[str, list] = {}
    for j in root.findall("joint"):
        parent = j.find("parent")
        below.setdefault(parent.get("link") if parent is not None else "", []).append(j)
    joints = {j.get("name"): j for j in root.findall("joint")}
    stack = [joints[g] for g in group if g in joints]
    while stack:
        j = stack.pop()
        if j.get("name") not in group and j.get("type") != "fixed":
            return False
        child = j.find("child")
        stack += below.get(child.get("link") if child is not None else "", [])
    return True


def _bake_joint_value(j, value: float) -> None:
    """Make joint element ``j`` fixed at ``value`` (rad or m): its motion is folded into the
    origin, ``T_origin · T_joint(value)``."""
    if value != 0.0:
        o = j.find("origin")
        if o is None:
            o = ET.SubElement(j, "origin")
        xyz = np.array([float(x) for x in (o.get("xyz") or "0 0 0").split()])
        R = pin.rpy.rpyToMatrix(*[float(x) for x in (o.get("rpy") or "0 0 0").split()])
        ax_el = j.find("axis")
        axis = np.array([float(x) for x in ((ax_el.get("xyz") if ax_el is not None else None) or "1 0 0").split()])
        axis = axis / np.linalg.norm(axis)
        if j.get("type") == "prismatic":
            xyz = xyz + R @ axis * value
        else:
            R = R @ pin.AngleAxis(value, axis).matrix()
        o.set("xyz", " ".join(repr(float(x)) for x in xyz))
        o.set("rpy", " ".join(repr(float(x)) for x in pin.rpy.matrixToRpy(R)))
    j.set("type", "fixed")
    for tag in ("mimic", "limit", "axis"):
        for el in j.findall(tag):
            j.remove(el)


def _lock_values(lock: Sequence[str], mimics: dict[str, Mimic]) -> dict[str, float]:
    """Locked joint → its value: 0 for named joints, ``multiplier · 0 + offset`` for the
    followers of a locked driver, named or not (the mimic's reference position)."""
    values = {jn: 0.0 for jn in lock}
    for m in mimics.values():
        if m.driver in values:
            values[m.joint] = m.multiplier * values[m.driver] + m.offset
    return values


@dataclass
class _Prepared:
    text: str
    continuous: set[str]
    locked: list[str]
    mimics: list[Mimic]
    #: locked joints that are mimic followers or drivers (named by the no-joint error)
    mimic_locked: list[str] = field(default_factory=list)


def _gripper_locks(root, source: str, mimics: dict[str, Mimic], lock: list[str]) -> list[str]:
    """Drivers of mimic groups to lock by default: every group that moves a leaf sub-tree
    (a gripper); a group inside the arm is an error naming the option to use."""
    out: list[str] = []
    for driver in dict.fromkeys(m.driver for m in mimics.values()):
        group = {driver} | {m.joint for m in mimics.values() if m.driver == driver}
        if group <= set(lock) or driver in lock:
            continue
        if not _is_leaf_group(root, group):
            follower = next(m.joint for m in mimics.values() if m.driver == driver)
            raise ModelError(f"joint '{follower}' in {source} mimics '{driver}', which moves more than a "
                             f"gripper; lock them (--lock {driver}) or keep the coupling (--mimic couple)")
        out.append(driver)
    return out


def _prepare(text: str, source: str, lock: Sequence[str] = (), mimic: str | None = "lock",
             auto_lock: bool = False, name: str = "robot") -> _Prepared:
    """Validate a URDF (urdfdom's requirements filled in with warnings), lock joints (named
    ones at 0, mimic followers at their reference), handle the remaining mimic joints
    (``mimic``: ``"lock"`` locks leaf mimic groups when ``auto_lock``, ``"couple"`` keeps them
    as coupled coordinates, ``None`` locks them unless nothing else moves, then couples them,
    with a note; kept joints otherwise become independent with a warning), and turn
    ``continuous`` joints into revolute ones over [-π, π]."""
    refuse_entities(text, source)
    from .._util.run import forced
    from .urdf_check import parse_urdf_xml
    try:
        root = parse_urdf_xml(text, source, force=forced())
    except ET.ParseError as e:
        raise ModelError(f"malformed URDF {source}: {e}") from None
    if root.tag != "robot":
        raise ModelError(f"malformed URDF {source}: the root element is <{root.tag}>, not <robot>")
    fill_urdfdom_defaults(root, source, name)
    check_urdf(root, source)
    all_joints = [j.get("name", "?") for j in root.findall("joint")]
    for jn in lock:
        if jn not in all_joints:
            raise ModelError(f"cannot lock joint '{jn}': {source} has joints " + ", ".join(all_joints))
    mimics = mimic_chains(root, source)
    lock = list(lock)
    if mimic is None:   # the default: lock mimic grippers, unless that leaves nothing that moves
        mimic = "lock"
        if auto_lock and mimics:
            extra = _gripper_locks(root, source, mimics, lock)
            moving = {j.get("name", "?") for j in root.findall("joint") if j.get("type") != "fixed"}
            if extra and moving <= set(_lock_values(lock + extra, mimics)):
                mimic = "couple"
                warnings.warn(f"{name}: only a mimic gripper moves: kept as coupled coordinates "
                              f"({', '.join(extra)} independent; --mimic lock locks it and leaves no joint)",
                              ModelNote, stacklevel=4)
    if auto_lock and mimic == "lock" and mimics:
        extra = _gripper_locks(root, source, mimics, lock)
        if extra:
            values = _lock_values(extra, mimics)
            warnings.warn(f"{name}: locked mimic gripper joints at their reference position: "
                          f"{', '.join(values)} (--lock none keeps them)", ModelNote, stacklevel=4)
            lock += extra
    fixed = [j.get("name", "?") for j in root.findall("joint") if j.get("type") == "fixed"]
    values = _lock_values(lock + [d for d in dict.fromkeys(m.driver for m in mimics.values()) if d in fixed],
                          mimics)
    values = {jn: v for jn, v in values.items() if jn not in fixed}
    kept = [m for jn, m in mimics.items() if jn not in values]
    if kept and mimic != "couple":
        warnings.warn(f"{name}: mimic joints {', '.join(m.joint for m in kept)} are kept as independent "
                      "joints (--mimic couple keeps the coupling)", ModelNote, stacklevel=4)
    continuous = _rewrite_joints(root, source, values)
    in_groups = set(mimics) | {m.driver for m in mimics.values()}
    return _Prepared(ET.tostring(root, encoding="unicode"), continuous, list(values),
                     kept if mimic == "couple" else [], [jn for jn in values if jn in in_groups])


def _rewrite_joints(root, source: str, values: dict[str, float]) -> set[str]:
    """Lock the joints in ``values``, drop remaining ``<mimic>`` tags, refuse unsupported
    joint types and closed loops; returns the names of the continuous joints (made revolute)."""
    from .urdf_check import normalized_axis, vector
    continuous: set[str] = set()
    for j in root.findall("joint"):
        name = j.get("name", "?")
        if name in values:
            _bake_joint_value(j, values[name])
        for el in j.findall("mimic"):
            j.remove(el)
        jtype = j.get("type")
        if jtype in ("floating", "planar"):
            raise ModelError(f"joint '{name}' in {source} is {jtype}: only revolute, continuous, "
                             "prismatic and fixed joints are supported; make it fixed or remove it")
        if jtype not in ("revolute", "continuous", "prismatic", "fixed"):
            raise ModelError(f"joint '{name}' in {source} has unsupported type '{jtype}'; "
                             "use revolute, continuous, prismatic or fixed")
        if j.find("parent") is None or j.find("child") is None:
            raise ModelError(f"malformed URDF {source}: joint '{name}' lacks <parent> or <child>")
        for ax in j.findall("axis"):  # urdfdom's own normalisation overflows for 1e200
            v = vector(ax, "xyz", f"{source}: joint '{name}'")
            if v is not None and any(v):
                ax.set("xyz", " ".join(repr(x) for x in normalized_axis(v)))
        if jtype == "continuous":
            continuous.add(name)
            j.set("type", "revolute")
            lim = j.find("limit")
            if lim is None:
                lim = ET.SubElement(j, "limit", {"effort": "0", "velocity": "0"})
            lim.set("lower", repr(-math.pi))
            lim.set("upper", repr(math.pi))
    # A link may be the child of at most one joint: anything else is a closed loop.
    children: dict[str, str] = {}
    for j in root.findall("joint"):
        child = j.find("child")
        c = child.get("link") if child is not None else None
        if c is None:       # Pinocchio's parser reports a joint without a child link
            continue
        if c in children:
            raise ModelError(f"link '{c}' in {source} is the child of joints '{children[c]}' and "
                             f"'{j.get('name')}': closed kinematic loops are not supported")
        children[c] = j.get("name", "")
    return continuous


def _prepare_urdf(text: str, source: str, lock: Sequence[str] = ()) -> tuple[str, set[str]]:
    """Validate a URDF, lock the joints in ``lock`` at 0 (they become fixed), and turn
    ``continuous`` joints into revolute ones over [-π, π] (:func:`_prepare` without the
    mimic defaults).  Returns the rewritten XML text and the names of the continuous joints."""
    p = _prepare(text, source, lock)
    return p.text, p.continuous


def coupling_for(names: Sequence[str], mimics: Sequence[Mimic]) -> Coupling:
    """``q = A q_r + b`` for the model's joints ``names`` (Pinocchio order) given the kept mimics."""
    follow = {m.joint: m for m in mimics}
    free = [nm for nm in names if nm not in follow]
    A = np.zeros((len(names), len(free)))
    b = np.zeros(len(names))
    for i, nm in enumerate(names):
        if nm in follow:
            m = follow[nm]
            A[i, free.index(m.driver)] = m.multiplier
            b[i] = m.offset
        else:
            A[i, free.index(nm)] = 1.0
    return Coupling(A, b, free, list(mimics))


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


def _build_model(text: str, path: Path) -> pin.Model:
    """Pinocchio's model of the prepared URDF text; urdfdom's own message on failure."""
    model, failure, cpp = _build_model_any(text)
    if failure is not None:
        # urdfdom's own messages (if any) name the cause better than "not a valid URDF model"
        cause = [ln.strip() for ln in "".join(cpp).splitlines() if ln.strip()]
        raise ModelError(f"Pinocchio could not build {path}: "
                         + (f"{cause[0]} ({failure})" if cause else failure))
    return model
