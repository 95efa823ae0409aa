"""Linear springs between two links of one branch (report eq. 2.11–2.15, docs/springs.md).

A spring joins a point ``A`` fixed on link ``i`` (``from_link``; 0 is the ground; default the
parent of ``j``) to a point ``D`` fixed on a later link ``j`` (``link``) of the same branch.
With length ``l = |AD|`` and free length ``l0`` its energy is

    U_sp = ½ k (l − l0)² = ½ k (l² − 2 l0 l + l0²)                      (eq. 2.12)

and its generalized force ``∂U_sp/∂q`` enters ``G`` beside gravity, so that
``τ = H q̈ + C q̇² + G_gravity + G_spring``.

Frames.  ``point_prev`` is given in ``B_i``, the Pinocchio joint frame of joint ``i`` (the
base/universe frame for ``i = 0``); ``point`` in ``B_j``, the Pinocchio joint frame of joint
``j`` (the URDF child-link frame of joint ``j``).

``l`` depends only on the joints between ``i`` (exclusive) and ``j`` (inclusive), the spring's
*path*.  With ``l0 = 0``, ``l² = |a|² + |d|² + |p|² + 2 pᵀR d − 2 aᵀR d − 2 aᵀp`` with
``(R, p)`` the transform ``B_i → B_j`` (``a`` = ``point_prev``, ``d`` = ``point``): a
trigonometric polynomial of degree ≤ 1 in every revolute joint of the path (degree ≤ 2 in a
prismatic one), which keeps H, C, G and the exact Linearity Index closed form.  Its force is
linear in the 16 *spring features* ``σ = k (1, a, d, a ⊗ d)``: ``G_spring(q) = S(q) σ``
(:func:`spring_features`, :func:`feature_vector`); this is what makes springs design
variables of the index.  A non-zero free length brings in ``√(l²)`` and the equations are
no longer trigonometric polynomials (the report insists on ``l0 = 0``).
"""
from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._util.errors import UserError
from .._util.inputs import check_keys
from .._util.numbers import MAX_LENGTH, MAX_STIFFNESS, finite_array, to_float
from .._util.pin import pin


class SpringError(UserError):
    """A spring is ill-defined or does not fit the robot."""


_KEYS = {"link", "from", "point_prev", "point", "stiffness", "free_length", "initial_tension", "mount",
         "count", "ratio", "body", "hook", "pulley_radius", "cable_length", "max_load", "max_length",
         "outer_diameter", "wire_diameter", "mass", "rate_tolerance", "tension_tolerance", "part",
         "pulley_axis", "swivel", "wrap_allowance"}

#: number of spring features σ = k (1, a, d, a ⊗ d)
N_FEATURES = 16

#: mounts of a real spring: hooks at the two points, or the body on a link behind a pulley
MOUNTS = ("direct", "pulley")

#: default pulley radius (m)
PULLEY_RADIUS = 0.015


@dataclass(frozen=True)
class Spring:
    """A spring from link ``from_link`` (default ``link``'s parent) to link ``link``.

    Attributes
    ----------
    link: distal link ``j`` (1-based).
    point_prev: attachment on the proximal link ``i``, (3,) m, in ``B_i`` (base frame for i = 0).
    point: attachment on link ``j``, (3,) m, in ``B_j``.
    stiffness: ``k`` ≥ 0, N/m (per part with ``count`` parts in parallel).
    free_length: ``l0`` ≥ 0, m (default 0; only 0 keeps ``G`` a trigonometric polynomial).
    from_link: proximal link ``i`` (0 = ground, 0 ≤ i < j); None = the parent of ``j``
        (:func:`proximal_link`); ``i`` must be an ancestor of ``j`` (checked against a robot by
        :func:`check_springs`).
    initial_tension: ``F0`` ≥ 0 (N) of a real extension spring (``mount`` given).
    mount: None (an ideal linear spring, ``T = k (l − l0)`` both ways), ``"direct"`` (a real
        extension spring hooked at the two points: ``T = count (F0 + k (l − l0))`` for
        ``l > l0``, 0 below) or ``"pulley"`` (the body on link ``body`` from ``hook`` H to a
        pulley at that link's point P, a cable over the pulley to the other point A).
    count, ratio: identical parts in parallel; block-and-tackle ratio (the spring travels
        ``1/ratio`` of the cable and pulls with ``ratio`` × its tension).
    body: ``"from"`` (P = ``point_prev``, H in ``B_i``) or ``"to"`` (P = ``point``, H in ``B_j``).
    hook: H, (3,) m, in the body link's frame (pulley mount).
    pulley_radius: m (> 0).
    cable_length: m, the cable from the spring's end to A (times ``ratio``), or None: the
        preset that nulls the initial tension, ``ratio (|H − P| − l0 + F0/k)``.
    max_load, max_length, outer_diameter, wire_diameter, mass: the part's largest load (N),
        largest length (m), diameters (m) and mass (kg, of all ``count`` parts), data only
        (the design puts the mass into the URDF).
    rate_tolerance, tension_tolerance: relative tolerances of k and F0 (default 0.1 and 0.2).
    part: the catalogue part number, or None.
    pulley_axis: the pulley's axis (3,), in the body link's frame, or None: normal to H, P and
        A at the centre of the joint limits (:func:`linearity.model.pulley.pulley_axis`); the
        cable wraps it counter-clockwise.
    swivel: False (a fixed pulley: its axis fixed on the body link) or True (a swivel-eye
        pulley block: it turns about the incoming cable, the mount line H → P, so that the
        cable runs in the plane of H, P and A at every configuration; pulley mount only, no
        ``pulley_axis``; docs/springs.md, "Real parts").
    wrap_allowance: m, the cable length the pulley's wrap takes beyond the point-pulley preset
        (pulley mount; the tangent law's ``w0``), as built, or None: the value that centres the
        path's length error over the region evaluated (the joint limits in ``export``).  A
        design writes the value over its own region.
    """

    link: int
    point_prev: Any
    point: Any
    stiffness: float
    free_length: float = 0.0
    from_link: int | None = None
    initial_tension: float = 0.0
    mount: str | None = None
    count: int = 1
    ratio: float = 1.0
    body: str = "from"
    hook: Any = None
    pulley_radius: float = PULLEY_RADIUS
    cable_length: float | None = None
    max_load: float | None = None
    max_length: float | None = None
    outer_diameter: float | None = None
    wire_diameter: float | None = None
    mass: float | None = None
    rate_tolerance: float = 0.1
    tension_tolerance: float = 0.2
    part: str | None = None
    pulley_axis: Any = None
    swivel: bool = False
    wrap_allowance: float | None = None

    def __post_init__(self) -> None:
        link = _link_number(self.link, "spring link", 1)
        object.__setattr__(self, "link", link)
        if self.from_link is not None:
            i = _link_number(self.from_link, f"spring to link {link}: from", 0)
            if i >= link:
                raise SpringError(f"spring {i}→{link}: 'from' (link {i}) must come before 'to' (link {link}) "
                                  "on the branch; swap them")
            object.__setattr__(self, "from_link", i)
        label = self.label
        for name in ("point_prev", "point", "hook", "pulley_axis"):
            if name in ("hook", "pulley_axis") and getattr(self, name) is None:
                continue
            object.__setattr__(self, name, _point(getattr(self, name), name, label))
        if self.pulley_axis is not None:
            nrm = float(np.linalg.norm(self.pulley_axis))
            if nrm < 1e-9:
                raise SpringError(f"{label}: pulley_axis must be a non-zero direction, got {self.pulley_axis.tolist()}")
            object.__setattr__(self, "pulley_axis", _point(self.pulley_axis / nrm, "pulley_axis", label))
        for name in ("stiffness", "free_length"):
            bound = MAX_STIFFNESS if name == "stiffness" else MAX_LENGTH
            unit = "N/m" if name == "stiffness" else "m"
            object.__setattr__(self, name, _number(getattr(self, name), name, label, unit, bound))
        self._check_part(label)

    def _check_part(self, label: str) -> None:
        """The real-spring fields: types, signs, and what a mount needs."""
        if self.mount is not None and self.mount not in MOUNTS:
            raise SpringError(f"{label}: mount must be one of {', '.join(MOUNTS)} (or left out for an ideal "
                              f"spring), got {self.mount!r}")
        if self.body not in ("from", "to"):
            raise SpringError(f"{label}: body must be 'from' or 'to', got {self.body!r}")
        c = self.count
        if isinstance(c, bool) or not isinstance(c, (int, np.integer)) or c < 1:
            raise SpringError(f"{label}: count must be an integer ≥ 1 (parts in parallel), got {c!r}")
        object.__setattr__(self, "count", int(c))
        units = {"initial_tension": "N", "max_load": "N", "max_length": "m", "outer_diameter": "m",
                 "wire_diameter": "m", "mass": "kg", "cable_length": "m", "rate_tolerance": "",
                 "tension_tolerance": ""}
        for name, unit in units.items():
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _number(getattr(self, name), name, label, unit, 1e7))
        for name in ("ratio", "pulley_radius"):
            v = _number(getattr(self, name), name, label, "" if name == "ratio" else "m", MAX_LENGTH)
            if v <= 0:
                raise SpringError(f"{label}: {name} must be > 0, got {v:g}")
            object.__setattr__(self, name, v)
        if self.part is not None:
            object.__setattr__(self, "part", str(self.part))
        if self.mount is None and (self.initial_tension or self.count != 1 or self.ratio != 1.0):
            raise SpringError(f"{label}: initial_tension, count and ratio describe a real part; "
                              "give mount = \"direct\" or \"pulley\"")
        if self.mount == "pulley" and self.hook is None:
            raise SpringError(f"{label}: mount = \"pulley\" needs hook = [x, y, z], the spring body's far "
                              f"end on link '{self.body}' of the spring, in that link's frame")
        if not isinstance(self.swivel, (bool, np.bool_)):
            raise SpringError(f"{label}: swivel must be true or false (a swivel pulley block), got {self.swivel!r}")
        object.__setattr__(self, "swivel", bool(self.swivel))
        if self.swivel and self.mount != "pulley":
            raise SpringError(f"{label}: swivel = true (a swivel pulley block) needs mount = \"pulley\"; "
                              "drop swivel or set mount = \"pulley\" with a hook")
        if self.swivel and self.pulley_axis is not None:
            raise SpringError(f"{label}: a swivel pulley turns with the cable and has no fixed pulley_axis; "
                              "drop pulley_axis or set swivel = false")
        if self.wrap_allowance is not None:
            w = _signed(self.wrap_allowance, "wrap_allowance", label, 1.0)
            if self.mount != "pulley":
                raise SpringError(f"{label}: wrap_allowance (the cable a pulley's wrap takes) needs mount = \"pulley\"")
            object.__setattr__(self, "wrap_allowance", w)
        if self.mount == "direct" and self.ratio != 1.0:
            raise SpringError(f"{label}: ratio (a block and tackle) needs mount = \"pulley\"")
        if self.mount is not None and self.stiffness <= 0:
            raise SpringError(f"{label}: a real part needs stiffness > 0 (N/m), got {self.stiffness:g}")

    @property
    def label(self) -> str:
        """``spring on link j`` (default proximal link) or ``spring i→j``."""
        return f"spring on link {self.link}" if self.from_link is None else f"spring {self.from_link}→{self.link}"

    def _key(self) -> tuple:
        arr = (tuple(self.point_prev), tuple(self.point), None if self.hook is None else tuple(self.hook),
               None if self.pulley_axis is None else tuple(self.pulley_axis))
        rest = tuple(getattr(self, f) for f in _SCALARS)
        return (self.link, self.from_link, *arr, *rest)

    def __eq__(self, other: object) -> bool:  # arrays break the generated __eq__
        if not isinstance(other, Spring):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    # ------------------------------------------------------------------ the force law
    @property
    def polynomial(self) -> bool:
        """An ideal zero-free-length spring: ``G`` stays a trigonometric polynomial."""
        return self.mount is None and self.free_length == 0.0

    @property
    def body_link(self) -> int | None:
        """The link carrying a pulley mount's body (None before ``from`` is resolved: the parent)."""
        return self.from_link if self.body == "from" else self.link

    @property
    def pulley(self) -> np.ndarray:
        """P: the pulley point (a pulley mount), in the body link's frame."""
        return self.point_prev if self.body == "from" else self.point

    @property
    def effective_rate(self) -> float:
        """The pull per metre of the line between the two points: ``count k / ratio²`` (N/m)."""
        return self.count * self.stiffness / (self.ratio ** 2 if self.mount == "pulley" else 1.0)

    @property
    def extension_offset(self) -> float:
        """The spring's extension ``e = l − l0`` when the line between the two points has zero
        length (m): ``−l0`` (direct), ``|H − P| − cable/ratio − l0`` (pulley; the nulling preset
        gives ``−F0/k``); the ideal law: ``−l0``."""
        if self.mount != "pulley":
            return -self.free_length
        if self.cable_length is None:
            return -self.initial_tension / self.stiffness
        return float(np.linalg.norm(self.hook - self.pulley)) - self.cable_length / self.ratio - self.free_length

    @property
    def slack_length(self) -> float:
        """The line length (m) below which a real part exerts no pull (−inf: ideal law)."""
        if self.mount is None:
            return -math.inf
        return -self.extension_offset * (self.ratio if self.mount == "pulley" else 1.0)

    @property
    def effective_free_length(self) -> float:
        """λ (m) with pull ``effective_rate · (l − λ)`` while stretched (l > :attr:`slack_length`)."""
        if self.mount is None:
            return self.free_length
        r = self.ratio if self.mount == "pulley" else 1.0
        return -r * (self.extension_offset + self.initial_tension / self.stiffness)

    def extension(self, l):
        """The part's extension ``s − l0`` (m) at line length ``l`` (m), may be < 0 (slack);
        ``l`` an array, or a CasADi expression."""
        r = self.ratio if self.mount == "pulley" else 1.0
        return self.extension_offset + (l if _symbolic(l) else np.asarray(l, float)) / r

    def tension(self, l):
        """The pull (N) along the line between the two points at its length ``l`` (m):
        ideal ``k (l − l0)``; a real part ``count (F0 + k e) / ratio`` while ``e > 0``, else 0;
        ``l`` an array, or a CasADi expression (the one formula for both)."""
        if not _symbolic(l):
            l = np.asarray(l, float)
        if self.mount is None:
            return self.stiffness * (l - self.free_length)
        e = self.extension(l)
        r = self.ratio if self.mount == "pulley" else 1.0
        pull = self.count * (self.initial_tension + self.stiffness * e) / r
        if _symbolic(e):
            import casadi as ca
            return ca.if_else(e > 0, pull, 0)
        return np.where(e > 0, pull, 0.0)

    def energy(self, l):
        """The stored energy (J) at line length ``l`` (m): ``∫ tension dl``, 0 when slack; ``l``
        an array, or a CasADi expression (the one formula for both)."""
        if not _symbolic(l):
            l = np.asarray(l, float)
        if self.mount is None:
            return 0.5 * self.stiffness * (l - self.free_length) ** 2
        e = self.extension(l)
        if _symbolic(e):
            import casadi as ca
            e = ca.fmax(e, 0)
        else:
            e = np.maximum(e, 0.0)
        return self.count * (self.initial_tension * e + 0.5 * self.stiffness * e * e)

    def ideal(self) -> Spring:
        """The ideal spring with the same pull while stretched: rate :attr:`effective_rate`,
        free length :attr:`effective_free_length` (0 for a pulley mount with the nulling preset)."""
        lam = self.effective_free_length
        lam = 0.0 if abs(lam) < 1e-12 else lam
        if lam < 0:
            raise SpringError(f"{self.label}: its pull k (l − λ) while stretched has λ = {lam:g} m < 0 (more "
                              "initial tension than rate × free length): no ideal spring has it")
        return Spring(self.link, self.point_prev, self.point, self.effective_rate, lam, self.from_link)

    def to_dict(self) -> dict:
        """The ``[[spring]]`` table of the ``--springs`` file (``from`` and the real-part keys
        only when given)."""
        out: dict = {"link": self.link}
        if self.from_link is not None:
            out["from"] = self.from_link
        out |= {"point_prev": self.point_prev.tolist(), "point": self.point.tolist(),
                "stiffness": self.stiffness, "free_length": self.free_length}
        if self.mount is None:
            return out
        out |= {"mount": self.mount, "initial_tension": self.initial_tension, "count": self.count}
        if self.mount == "pulley":
            out |= {"ratio": self.ratio, "body": self.body, "hook": self.hook.tolist(),
                    "pulley_radius": self.pulley_radius}
            if self.pulley_axis is not None:
                out["pulley_axis"] = self.pulley_axis.tolist()
            if self.swivel:
                out["swivel"] = True
            if self.wrap_allowance is not None:
                out["wrap_allowance"] = self.wrap_allowance
        for name in ("cable_length", "max_load", "max_length", "outer_diameter", "wire_diameter", "mass",
                     "part"):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name)
        return out | {"rate_tolerance": self.rate_tolerance, "tension_tolerance": self.tension_tolerance}


_SCALARS = ("stiffness", "free_length", "initial_tension", "mount", "count", "ratio", "body", "pulley_radius",
            "cable_length", "max_load", "max_length", "outer_diameter", "wire_diameter", "mass", "rate_tolerance",
            "tension_tolerance", "part", "swivel", "wrap_allowance")


def _point(v, name: str, label: str) -> np.ndarray:
    try:
        a = finite_array(v, name)
    except (TypeError, ValueError):
        raise SpringError(f"{label}: {name} must be three numbers (x, y, z in m), got {v!r}") from None
    if a.size != 3 or not np.isfinite(a).all():
        raise SpringError(f"{label}: {name} must be three finite numbers (x, y, z in m), got {v!r}")
    if not (np.abs(a) <= MAX_LENGTH).all():
        raise SpringError(f"{label}: {name} {a.tolist()} is outside the plausible range "
                          f"±{MAX_LENGTH:g} m; check the units")
    a = a.reshape(3).copy()
    a.setflags(write=False)
    return a


def _number(val, name: str, label: str, unit: str, bound: float) -> float:
    try:
        f = to_float(val, name)
    except (TypeError, ValueError):
        raise SpringError(f"{label}: {name} must be a number, got {val!r}") from None
    u = f" ({unit})" if unit else ""
    if not math.isfinite(f) or f < 0:
        raise SpringError(f"{label}: {name} must be finite and ≥ 0{u}, got {val!r}")
    if f > bound:
        raise SpringError(f"{label}: {name} {f:g} is outside the plausible range 0…{bound:g}{u}; "
                          "check the units")
    return f


def _signed(val, name: str, label: str, bound: float) -> float:
    """A finite number in [−bound, bound] (m)."""
    try:
        f = to_float(val, name)
    except (TypeError, ValueError):
        raise SpringError(f"{label}: {name} must be a number (m), got {val!r}") from None
    if not math.isfinite(f) or abs(f) > bound:
        raise SpringError(f"{label}: {name} must be finite and within ±{bound:g} m, got {val!r}; check the units")
    return f


def _link_number(v, what: str, lowest: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) and not (
            isinstance(v, float) and v.is_integer()):
        raise SpringError(f"{what} must be an integer link number ≥ {lowest}, got {v!r}")
    v = int(v)
    if v < lowest:
        if lowest == 1:
            raise SpringError(f"{what} must be ≥ 1 (the distal link of the spring; 0 is the ground), got {v}")
        raise SpringError(f"{what} must be ≥ 0 (0 is the ground), got {v}")
    return v


def _symbolic(x) -> bool:
    """Whether ``x`` is a CasADi expression (SX, MX or DM), not numbers."""
    return type(x).__module__.startswith("casadi")


def feature_vector(spring: Spring) -> np.ndarray:
    """``σ = k (1, a, d, vec(a dᵀ))`` (16,): the spring's features, with ``a`` = ``point_prev``
    (m, in ``B_i``), ``d`` = ``point`` (m, in ``B_j``); ``vec`` is row-major (``a_m d_n`` at
    ``7 + 3m + n``).  ``G_spring(q) = spring_features(…, q) @ σ``."""
    return spring.stiffness * np.array(feature_terms(spring.point_prev, spring.point), dtype=float)


def feature_terms(a, d) -> list:
    """``(1, a, d, vec(a dᵀ))`` (16 entries, row-major ``a_m d_n``) for any numbers or symbols
    ``a``, ``d`` (3 each): the one formula behind :func:`feature_vector` (numpy) and
    :func:`feature_vector_casadi`."""
    return [1.0, *a, *d, *(a[m] * d[n] for m in range(3) for n in range(3))]


def feature_vector_casadi(k, a, d):
    """:func:`feature_vector` for CasADi (or float) ``k`` and 3-lists ``a``, ``d``."""
    import casadi as ca
    return ca.vertcat(*[k * t for t in feature_terms(a, d)])


# ---------------------------------------------------------------------- input
def load_springs(source: str | Path | Iterable[Spring | dict] | dict | None) -> list[Spring]:
    """Springs from a TOML file, a TOML-like dict, or a list of dicts/``Spring``.

    File form (``--springs FILE``)::

        [[spring]]
        link = 2                       # distal link j
        # from = 1                     # proximal link i (0 = ground; default: j's parent)
        point_prev = [0.0, 0.1, 0.0]   # m, in B_i
        point = [0.2, 0.0, 0.0]        # m, in B_2
        stiffness = 100.0              # N/m
        free_length = 0.0              # m (optional, default 0)
    """
    if source is None:
        return []
    if isinstance(source, (str, Path)):
        from .._util.inputs import read_table
        path = Path(source).expanduser()
        data = read_table(path, "springs file", error=SpringError)
        where = str(path)
        return _from_table(data, where)
    if isinstance(source, dict):
        return _from_table(source, "springs")
    out: list[Spring] = []
    for i, item in enumerate(source):
        out.append(_one(item, f"spring #{i + 1}"))
    return out


def _from_table(data: dict, where: str) -> list[Spring]:
    extra = set(data) - {"spring"}
    if extra:
        raise SpringError(f"{where}: unknown top-level key(s) {', '.join(sorted(extra))}; "
                          "write each spring as a [[spring]] table")
    items = data.get("spring", [])
    if isinstance(items, dict):
        items = [items]
    if not isinstance(items, list):
        raise SpringError(f"{where}: 'spring' must be a list of [[spring]] tables")
    return [_one(item, f"{where}: spring #{i + 1}") for i, item in enumerate(items)]


#: the design file's ``[[springs]]`` names for the same things, read here too
DESIGN_NAMES = {"to": "link", "at_from": "point_prev", "at_to": "point"}


def _design_names(item: dict, where: str) -> dict:
    """``item`` with the design file's key names (``to``, ``at_from``, ``at_to``) as the springs
    file's (``link``, ``point_prev``, ``point``); both spellings of one key is an error."""
    out = dict(item)
    for new, old in DESIGN_NAMES.items():
        if new in out:
            if old in out:
                raise SpringError(f"{where}: give either '{new}' or '{old}' (the same key), not both")
            out[old] = out.pop(new)
    return out


def _one(item: Spring | dict, where: str) -> Spring:
    if isinstance(item, Spring):
        return item
    if not isinstance(item, dict):
        raise SpringError(f"{where}: expected a table with keys link, point_prev, point, "
                          f"stiffness[, from, free_length], got {type(item).__name__}")
    item = _design_names(item, where)
    missing = {"link", "point_prev", "point", "stiffness"} - set(item)
    if missing:
        raise SpringError(f"{where}: missing key(s) {', '.join(sorted(missing))}")
    check_keys(item, sorted(_KEYS), where, error=SpringError)
    kw = {k: v for k, v in item.items() if k != "from"}
    if "from" in item:
        kw["from_link"] = item["from"]
    try:
        return Spring(**kw)
    except SpringError as e:
        raise SpringError(f"{where}: {e}") from None


def check_springs(robot, springs: Sequence[Spring] | None = None) -> list[Spring]:
    """The springs (default ``robot.springs``), checked against the robot: links exist and
    ``from`` is an ancestor of ``link`` (one branch)."""
    springs = list(robot.springs if springs is None else springs)
    for s in springs:
        if not isinstance(s, Spring):
            raise SpringError(f"expected Spring objects, got {type(s).__name__}")
        if s.link > robot.n:
            raise SpringError(f"{s.label}: {robot.name} has only {robot.n} moving "
                              f"links (1…{robot.n})")
        if s.from_link is not None:
            chain = [int(k) for k in robot.model.supports[s.link]]
            if s.from_link not in chain:
                raise SpringError(f"{s.label}: links {s.from_link} and {s.link} are not on one branch of "
                                  f"{robot.name} (the chain of link {s.link} is "
                                  f"{', '.join(map(str, chain))}); join link {s.link} to one of these")
    return springs


def proximal_link(robot, spring: Spring) -> int:
    """The link ``i`` the spring starts from (1-based; 0 = ground)."""
    return int(robot.model.parents[spring.link]) if spring.from_link is None else spring.from_link


def path_joints(robot, from_link: int, link: int) -> list[int]:
    """Joints (1-based, root first) between link ``from_link`` (exclusive) and ``link``
    (inclusive): those the spring's length depends on."""
    chain = [int(k) for k in robot.model.supports[link]]
    if from_link not in chain:
        raise SpringError(f"spring {from_link}→{link}: links {from_link} and {link} are not on one branch "
                          f"of {robot.name} (the chain of link {link} is {', '.join(map(str, chain))})")
    return chain[chain.index(from_link) + 1:]


def is_polynomial(springs: Iterable[Spring]) -> bool:
    """True when every spring has zero free length (``l0 = 0``), so that the spring part of
    ``G`` is a trigonometric polynomial (report §2.2, after eq. 2.15)."""
    return all(s.polynomial for s in springs)


# ---------------------------------------------------------------------- numeric (Pinocchio)
def _point_jacobian(model, data, joint: int, local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World position (3,) and world-frame position Jacobian (3, nv) of a point fixed in joint
    frame ``joint`` (0 = universe).  Needs ``computeJointJacobians`` done on ``data``."""
    if joint == 0:
        return local.copy(), np.zeros((3, model.nv))
    M = data.oMi[joint]
    r = M.rotation @ local
    J = np.asarray(pin.getJointJacobian(model, data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                   ).reshape(6, model.nv)
    # v_point = v_O + ω × r = v_O − [r]× ω
    rx = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    return M.translation + r, J[:3, :] - rx @ J[3:, :]


def _prepare(robot, q) -> tuple[Any, Any, np.ndarray]:
    q = robot.check_q(q)
    model = robot.model
    data = model.createData()
    pin.computeJointJacobians(model, data, q)  # also runs forward kinematics (data.oMi)
    return model, data, q


def spring_lengths(robot, springs: Sequence[Spring] | None, q) -> np.ndarray:
    """Length ``l = |AD|`` of each spring at ``q`` (m)."""
    springs = check_springs(robot, springs)
    model, data, q = _prepare(robot, q)
    out = []
    for s in springs:
        pa, _ = _point_jacobian(model, data, proximal_link(robot, s), s.point_prev)
        pd, _ = _point_jacobian(model, data, s.link, s.point)
        out.append(float(np.linalg.norm(pd - pa)))
    return np.array(out)


def spring_potential(robot, springs: Sequence[Spring] | None, q) -> float:
    """Total spring energy ``Σ ½ k (l − l0)²`` at ``q`` (J), eq. 2.12.

    ``springs=None`` uses ``robot.springs``."""
    springs = check_springs(robot, springs)
    if not springs:
        return 0.0
    lengths = spring_lengths(robot, springs, q)
    return float(sum(float(s.energy(l)) for s, l in zip(springs, lengths)))


def spring_force(robot, springs: Sequence[Spring] | None, q) -> np.ndarray:
    """Generalized spring force ``∂U_sp/∂q`` (N,) at ``q`` (N·m for revolute, N for prismatic
    joints), the spring part of ``G``.

    Analytic: ``∂U/∂q = k (1 − l0/l) dᵀ (J_D − J_A)`` with ``d = D − A`` in the world frame and
    ``J_A, J_D`` the position Jacobians of the attachment points.  At ``l = 0`` with ``l0 > 0``
    the force is undefined; the value returned there is 0 (a subgradient)."""
    springs = check_springs(robot, springs)
    n = robot.n
    if not springs:
        return np.zeros(n)
    model, data, q = _prepare(robot, q)
    g = np.zeros(n)
    for s in springs:
        pa, Ja = _point_jacobian(model, data, proximal_link(robot, s), s.point_prev)
        pd, Jd = _point_jacobian(model, data, s.link, s.point)
        d = pd - pa
        if s.polynomial:
            factor = s.stiffness
        else:
            l = float(np.linalg.norm(d))
            factor = 0.0 if l == 0.0 else float(s.tension(l)) / l
        g += factor * (d @ (Jd - Ja))
    return g


def _frame(model, data, joint: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(R, p, Jv, Jw)`` of joint frame ``joint`` (0 = universe): rotation and origin in the
    world, and the world-aligned Jacobians of its origin velocity and angular velocity."""
    if joint == 0:
        z = np.zeros((3, model.nv))
        return np.eye(3), np.zeros(3), z, z
    M = data.oMi[joint]
    J = np.asarray(pin.getJointJacobian(model, data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                   ).reshape(6, model.nv)
    return np.asarray(M.rotation), np.asarray(M.translation), J[:3], J[3:]


def spring_features(robot, from_link: int, link: int, q) -> np.ndarray:
    """``S(q)`` (N × 16) with ``G_spring(q) = S(q) σ`` for every zero-free-length spring from link
    ``from_link`` (0 = ground) to link ``link``, ``σ`` = :func:`feature_vector`.

    From ``G = k uᵀ(J_A − J_D)`` with ``u = A − D = c₀ + R_i a − R_j d`` (world frame) and
    ``J_A − J_D = V₀ − [R_i a]× Jω_i + [R_j d]× Jω_j``: the columns are ``c₀ᵀV₀`` (1),
    ``−(c₀ × r_m)ᵀJω_i + r_mᵀV₀`` (a_m, ``r_m = R_i e_m``), ``(c₀ × s_n)ᵀJω_j − s_nᵀV₀``
    (d_n, ``s_n = R_j e_n``) and ``(r_m × s_n)ᵀ(Jω_j − Jω_i)`` (a_m d_n); the terms in
    ``|a|²`` and ``|d|²`` do not depend on q."""
    path_joints(robot, from_link, link)
    model, data, q = _prepare(robot, q)
    return _features(model, data, from_link, link)


def spring_features_many(robot, pairs: Sequence[tuple[int, int]], Q) -> list[np.ndarray]:
    """:func:`spring_features` of every ``(from_link, link)`` of ``pairs`` at every row of ``Q``:
    one (S, N, 16) array per pair, from one Pinocchio pass per configuration."""
    for i, j in pairs:
        path_joints(robot, i, j)
    Q = np.atleast_2d(np.asarray(Q, float))
    model = robot.model
    data = model.createData()
    out = [np.empty((len(Q), model.nv, N_FEATURES)) for _ in pairs]
    for s, q in enumerate(Q):
        pin.computeJointJacobians(model, data, robot.check_q(q))
        for k, (i, j) in enumerate(pairs):
            out[k][s] = _features(model, data, i, j)
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of 3-vectors along the last axis (broadcast), the same operations without
    its overhead (the same numbers, bit for bit)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _features(model, data, from_link: int, link: int) -> np.ndarray:
    """``S(q)`` of :func:`spring_features` from ``data`` (``computeJointJacobians`` done)."""
    Ri, pi_, Jvi, Jwi = _frame(model, data, from_link)
    Rj, pj, Jvj, Jwj = _frame(model, data, link)
    c0 = pi_ - pj
    V0 = Jvi - Jvj
    S = np.empty((model.nv, N_FEATURES))
    S[:, 0] = c0 @ V0
    r, sd = Ri.T, Rj.T                          # rows: R_i e_m, R_j e_n
    S[:, 1:4] = (-_cross(c0, r) @ Jwi + r @ V0).T
    S[:, 4:7] = (_cross(c0, sd) @ Jwj - sd @ V0).T
    dW = Jwj - Jwi
    S[:, 7:] = (_cross(r[:, None, :], sd[None, :, :]).reshape(9, 3) @ dW).T
    return S


def relative_transform(robot, from_link: int, link: int, q) -> tuple[np.ndarray, np.ndarray]:
    """``(R, p)``: the pose of ``B_j`` (``link``) in ``B_i`` (``from_link``, 0 = base) at ``q``, so
    that a spring from ``a`` (in ``B_i``) to ``d`` (in ``B_j``) has ``l² = |a − p − R d|²``."""
    path_joints(robot, from_link, link)
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, robot.check_q(q))
    Mi = pin.SE3.Identity() if from_link == 0 else data.oMi[from_link]
    Mij = Mi.inverse() * data.oMi[link]
    return np.array(Mij.rotation), np.array(Mij.translation)


def relative_transforms(robot, from_link: int, link: int, Q) -> tuple[np.ndarray, np.ndarray]:
    """:func:`relative_transform` at every row of ``Q`` at once: ``R`` (S, 3, 3), ``p`` (S, 3),
    composed along the path in numpy (the images of the origin and of the three unit vectors)."""
    chain = _path_chain(robot, from_link, link)
    p = _chain_points(chain, np.zeros(3), Q)
    cols = [_chain_points(chain, e, Q) - p for e in np.eye(3)]
    return np.stack(cols, axis=2), p


def points_in_from_frame(robot, from_link: int, link: int, d, Q) -> np.ndarray:
    """Positions (npts, 3) in ``B_i`` (``from_link``; base for 0) of the point ``d`` of ``B_j``
    (``link``) at the configurations ``Q`` (npts × N), composed along the path in numpy."""
    return _chain_points(_path_chain(robot, from_link, link), d, Q)


def _path_chain(robot, from_link: int, link: int) -> list[tuple[bool, np.ndarray, int, np.ndarray, np.ndarray]]:
    """The joints from ``link`` back to ``from_link``: ``(revolute, unit axis e, q index,
    placement rotation, placement translation)`` each, for :func:`_chain_points`."""
    model = robot.model
    out = []
    for k in reversed(path_joints(robot, from_link, link)):
        kind, e = joint_axis(model, k)
        pl = model.jointPlacements[k]
        out.append((kind == "revolute", e, int(model.joints[k].idx_q), np.array(pl.rotation),
                    np.array(pl.translation)))
    return out


def _chain_points(chain, d, Q) -> np.ndarray:
    Q = np.atleast_2d(np.asarray(Q, float))
    w = np.tile(np.asarray(d, float), (len(Q), 1))
    for revolute, e, iq, R, t in chain:
        qk = Q[:, iq]
        if revolute:   # Rodrigues: w cos + (e × w) sin + e (e·w)(1 − cos)
            c, sn = np.cos(qk)[:, None], np.sin(qk)[:, None]
            exw = np.stack([e[1] * w[:, 2] - e[2] * w[:, 1], e[2] * w[:, 0] - e[0] * w[:, 2],
                            e[0] * w[:, 1] - e[1] * w[:, 0]], axis=1)
            w = w * c + exw * sn + np.outer(w @ e, e) * (1 - c)
        else:
            w = w + qk[:, None] * e
        w = w @ R.T + t
    return w


def length_max(robot, from_link: int, link: int, a, d, region, points: int = 4096
               ) -> tuple[float, np.ndarray]:
    """Largest length ``max_R |a − D(q)|`` (m) of a spring from ``a`` (in ``B_i``) to ``d``
    (in ``B_j``) over the box ``region`` ((N, 2), rad or m), and a configuration where it is
    reached.  Only the path joints vary: a grid of about ``points`` configurations (bounds
    included), then exact coordinate ascent from the best grid points, vectorised (module
    docstring of :func:`_coordinate_ascent`); never below the grid's best."""
    return _length_extreme(robot, from_link, link, a, d, region, points, 1.0)


def length_min(robot, from_link: int, link: int, a, d, region, points: int = 4096
               ) -> tuple[float, np.ndarray]:
    """Shortest length ``min_R |a − D(q)|`` (m) over ``region`` and a configuration where it is
    reached; the search of :func:`length_max`, minimising."""
    return _length_extreme(robot, from_link, link, a, d, region, points, -1.0)


def _length_extreme(robot, from_link: int, link: int, a, d, region, points: int, sign: float
                    ) -> tuple[float, np.ndarray]:
    """``sign`` = 1: the largest length; −1: the shortest (m), and where.

    The largest: along one joint, the others fixed, ``D`` moves on a circle (revolute) or a
    line (prismatic), so ``l² = c0 + c1 cos q + c2 sin q`` or a convex quadratic in q: three
    evaluations give its coefficients and its maximum over the interval in closed form.  Exact
    for a spring across one joint; across several, a coordinate-wise maximum no lower than the
    grid's.  The shortest the same way on −l² (along a prismatic joint its maximum may be the
    vertex of the quadratic).  Numerical searches, not certificates (tested against an
    independent denser grid)."""
    import itertools

    a = np.asarray(a, float)
    region = np.asarray(region, float)
    path = [k - 1 for k in path_joints(robot, from_link, link)]
    base = 0.5 * (region[:, 0] + region[:, 1])

    chain = _path_chain(robot, from_link, link)

    def l2(qp):
        qp = np.atleast_2d(qp)
        Q = np.tile(base, (len(qp), 1))
        Q[:, path] = qp
        v = a - _chain_points(chain, d, Q)
        return np.einsum("ij,ij->i", v, v)

    if not path:
        return math.sqrt(float(l2(np.zeros((1, 0)))[0])), base
    m = max(3, min(64, int(round(points ** (1.0 / len(path))))))
    axes = [np.linspace(region[k, 0], region[k, 1], m) for k in path]
    grid = np.array(list(itertools.product(*axes)))
    def f(qp):       # the quantity maximised: l² for the largest length, −l² for the shortest
        return sign * l2(qp)

    vals = f(grid)
    top = np.argsort(-vals)[:8]
    X, fv = _coordinate_ascent(f, grid[top].copy(), vals[top].copy(), region[path],
                               np.asarray(robot.is_revolute, bool)[path])
    b = int(np.argmax(fv))
    q = base.copy()
    q[path] = X[b]
    return math.sqrt(max(sign * float(fv[b]), 0.0)), q


def _coordinate_ascent(l2, X: np.ndarray, f: np.ndarray, box: np.ndarray, revolute: np.ndarray,
                       sweeps: int = 60, rtol: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    """Maximise ``l2`` over ``box`` ((P, 2)) from the rows of ``X`` ((S, P), values ``f``) one
    coordinate at a time, each exactly (see :func:`length_max`); never decreases ``f``.  One
    vectorised ``l2`` call per coordinate and sweep; stops when a sweep gains < ``rtol``."""
    S, rows = len(X), np.arange(len(X))
    for _ in range(sweeps):
        f_start = f.copy()
        for j in range(X.shape[1]):
            lo, hi = box[j]
            probe = (0.0, 0.5 * np.pi, np.pi) if revolute[j] else (lo, 0.5 * (lo + hi), hi)
            Y = np.tile(X, (len(probe), 1))
            Y[:, j] = np.repeat(probe, S)
            v = l2(Y).reshape(len(probe), S)
            if revolute[j]:   # c0 + c1 cos q + c2 sin q = c0 + r cos(q − φ)
                c0, c1 = 0.5 * (v[0] + v[2]), 0.5 * (v[0] - v[2])
                c2 = v[1] - c0
                phi = np.arctan2(c2, c1)
                top = phi + 2 * np.pi * np.ceil((lo - phi) / (2 * np.pi))
                C = np.stack([np.full(S, lo), np.full(S, hi), np.where(top <= hi, top, lo)])
                V = c0 + c1 * np.cos(C) + c2 * np.sin(C)
            else:   # along the axis ±l² is a quadratic: the ends and its clipped vertex
                h = 0.5 * (hi - lo)
                a2 = (v[0] - 2 * v[1] + v[2]) / (2 * h * h)
                a1 = (v[2] - v[0]) / (2 * h)
                with np.errstate(divide="ignore", invalid="ignore"):
                    vert = np.where(a2 < 0, np.clip(0.5 * (lo + hi) - a1 / (2 * a2), lo, hi), lo)
                u = vert - 0.5 * (lo + hi)
                C = np.stack([np.full(S, lo), np.full(S, hi), vert])
                V = np.stack([v[0], v[2], v[1] + a1 * u + a2 * u * u])
            k = V.argmax(axis=0)
            better = V[k, rows] > f
            X[better, j] = C[k, rows][better]
            f = np.where(better, V[k, rows], f)
        if np.all(f - f_start <= rtol * np.maximum(np.abs(f), 1e-300)):
            break
    return X, l2(X)   # the values at the final points, evaluated directly


def sample_configurations(robot, from_link: int, link: int, region, max_points: int = 243) -> np.ndarray:
    """A tensor grid (bounds included) over the spring's path joints, the others at the
    centre of ``region``: at most ``max_points`` configurations (N columns)."""
    import itertools
    region = np.asarray(region, float)
    path = [k - 1 for k in path_joints(robot, from_link, link)]
    base = 0.5 * (region[:, 0] + region[:, 1])
    if not path:
        return base[None]
    m = max(2, min(9, int(math.floor(max_points ** (1.0 / len(path)) + 1e-9))))
    axes = [np.linspace(region[k, 0], region[k, 1], m) for k in path]
    out = np.tile(base, (m ** len(path), 1))
    out[:, path] = np.array(list(itertools.product(*axes)))
    return out


# ---------------------------------------------------------------------- CasADi
def joint_axis(model, j: int) -> tuple[str, np.ndarray]:
    """``("revolute"|"prismatic", unit axis in B_j)`` of Pinocchio joint ``j`` (1-DOF)."""
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)
    J = np.asarray(pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL)).reshape(6, model.nv)
    col = J[:, model.joints[j].idx_v]
    lin, ang = col[:3], col[3:]
    if np.linalg.norm(ang) > 1e-12:
        return "revolute", ang / np.linalg.norm(ang)
    return "prismatic", lin / np.linalg.norm(lin)


def _rodrigues(axis: np.ndarray, c, s):
    """Rotation about unit ``axis`` by the angle with cosine ``c`` and sine ``s`` (CasADi,
    same symbolic type as ``c``)."""
    import casadi as ca

    k = axis
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    KK = K @ K
    return ca.vertcat(*[ca.horzcat(*[(1.0 if a == b else 0.0) + s * K[a, b] + (1 - c) * KK[a, b]
                                     for b in range(3)]) for a in range(3)])


def _relative_point_casadi(robot, s: Spring, q_sx) -> tuple[Any, dict[int, Any]]:
    """``D − A`` in ``B_i`` (CasADi 3×1) and its derivatives by each joint of the path
    (``{0-based q index: 3×1}``), from the joint placements and axes only.

    Going from ``B_j`` down to ``B_i``: a point ``w`` of ``B_k`` is ``Pl_k (R(q_k) w)`` (revolute)
    or ``Pl_k (w + q_k e_k)`` (prismatic) in the parent frame; ``∂/∂q_k`` is ``e_k × R(q_k) w``
    or ``e_k`` in ``B_k``, carried down by the same rotations."""
    import casadi as ca

    model = robot.model
    w = ca.DM(s.point)
    derivs: dict[int, Any] = {}
    for k in reversed(path_joints(robot, proximal_link(robot, s), s.link)):
        kind, axis = joint_axis(model, k)
        iq = model.joints[k].idx_q
        qk = q_sx[iq]
        ax = ca.DM(axis)
        if kind == "revolute":
            R = _rodrigues(axis, ca.cos(qk), ca.sin(qk))
            w = ca.mtimes(R, w)
            derivs = {i: ca.mtimes(R, v) for i, v in derivs.items()}
            derivs[iq] = ca.cross(ax, w)
        else:
            w = w + qk * ax
            derivs[iq] = ax
        pl = model.jointPlacements[k]
        Rpl = ca.DM(np.array(pl.rotation))
        w = ca.mtimes(Rpl, w) + ca.DM(np.array(pl.translation))
        derivs = {i: ca.mtimes(Rpl, v) for i, v in derivs.items()}
    return w - ca.DM(s.point_prev), derivs


def spring_potential_casadi(robot, springs: Sequence[Spring] | None, q_sx):
    """Total spring energy (J) as a CasADi expression of ``q_sx`` (N×1 SX)."""
    import casadi as ca

    springs = check_springs(robot, springs)
    u = 0
    for s in springs:
        d, _ = _relative_point_casadi(robot, s, q_sx)
        l2 = ca.dot(d, d)
        # a zero-free-length spring stays polynomial in q (no square root of l²)
        u += 0.5 * s.stiffness * l2 if s.polynomial else s.energy(ca.sqrt(l2))
    return u


def spring_force_casadi(robot, springs: Sequence[Spring] | None, q_sx):
    """``∂U_sp/∂q`` (N×1 CasADi) as an expression of ``q_sx`` (any SX/MX of length N).

    Built from the joint placements and axes (``robot.model.jointPlacements``) without
    ``pinocchio.casadi``: the spring's length depends only on the joints of its path.  With
    ``l0 = 0`` the result is ``k dᵀ ∂d/∂q_k`` for each joint ``k`` of the path, a
    trigonometric polynomial of degree 1 in every revolute joint of the path."""
    import casadi as ca

    springs = check_springs(robot, springs)
    terms: list = [0] * robot.n
    for s in springs:
        d, dd = _relative_point_casadi(robot, s, q_sx)
        if s.polynomial:
            factor = s.stiffness
        else:                       # the pull along the line over its length (Spring.tension)
            l = ca.sqrt(ca.dot(d, d))
            factor = s.tension(l) / l
        for iq, v in dd.items():
            terms[iq] = terms[iq] + factor * ca.dot(d, v)
    zero = q_sx[0] * 0 if robot.n else 0
    return ca.vertcat(*[t if not isinstance(t, int) else zero for t in terms])


def require_polynomial(springs: Iterable[Spring], what: str = "this computation") -> None:
    """Raise :class:`SpringError` if a spring has a non-zero free length (``l0 ≠ 0`` makes
    ``G`` irrational in ``q``, so closed-form integrals such as the exact LE do not exist)."""
    bad = [s for s in springs if not s.polynomial]
    if bad:
        links = ", ".join(f"{s.label} (l0 = {s.free_length:g} m)" if s.mount is None else
                          f"{s.label} (a real part, mount = {s.mount})" for s in bad)
        fix = ("set free_length = 0" if all(s.mount is None for s in bad) else
               "set free_length = 0, or evaluate real parts with `linearity index` (exact for a stretched "
               "pulley mount, numerical otherwise)")
        raise SpringError(f"{what} needs zero-free-length springs (l0 = 0, report §2.2): "
                          f"{links} make(s) G non-polynomial; {fix}")


def spring_trig_coefficients(robot, spring: Spring) -> tuple[str, np.ndarray]:
    """Closed form of a zero-free-length spring's generalized force on its own joint ``j``.

    Revolute: ``("revolute", [b, c])`` with ``G_j = b cos q_j + c sin q_j`` (N·m), where, with
    ``w = R_plᵀ (t − a)`` (``a`` = ``point_prev``, ``(R_pl, t)`` the joint placement), ``e`` the
    unit axis and ``p`` = ``point``: ``b = k wᵀ(e × p)``, ``c = −k wᵀ(p − (eᵀp) e)``.
    Prismatic: ``("prismatic", [p0, p1])`` with ``G_j = p0 + p1 q_j`` (N),
    ``p0 = k eᵀ(p + w)``, ``p1 = k``.  All other entries of ``G`` are zero."""
    if not spring.polynomial:
        require_polynomial([spring], "a trigonometric-polynomial spring force")
    check_springs(robot, [spring])
    model = robot.model
    if proximal_link(robot, spring) != int(model.parents[spring.link]):
        raise SpringError(f"{spring.label}: the closed form on one joint is for springs between adjacent "
                          "links; use spring_features for a spring across several joints")
    kind, e = joint_axis(model, spring.link)
    pl = model.jointPlacements[spring.link]
    w = np.array(pl.rotation).T @ (np.array(pl.translation) - spring.point_prev)
    p, k = spring.point, spring.stiffness
    if kind == "revolute":
        return kind, np.array([k * w @ np.cross(e, p), -k * w @ (p - (e @ p) * e)])
    return kind, np.array([k * e @ (p + w), k])


# ---------------------------------------------------------------------- output
def dumps_springs(springs: Iterable[Spring], header: str = "") -> str:
    """The ``--springs`` TOML text of ``springs`` (full precision; ``from`` when given)."""
    lines = [f"# {ln}" for ln in header.splitlines()] if header else []
    for s in springs:
        d = s.to_dict()
        lines += ["", "[[spring]]"]
        for k, v in d.items():
            if isinstance(v, bool):
                lines.append(f"{k} = {'true' if v else 'false'}")
            elif isinstance(v, list):
                lines.append(f"{k} = [{', '.join(repr(float(x)) for x in v)}]")
            elif isinstance(v, float):
                lines.append(f"{k} = {v!r}")
            elif isinstance(v, str):
                lines.append(f"{k} = {json.dumps(v)}")
            else:
                lines.append(f"{k} = {v}")
    return "\n".join(lines).lstrip("\n") + "\n"


def write_springs(path: str | Path, springs: Iterable[Spring], header: str = "") -> Path:
    """Write a ``--springs`` file atomically; returns the path."""
    from .._util.atomic import atomic_write
    return atomic_write(Path(path), dumps_springs(springs, header))
