"""The design specification (TOML), read with :mod:`tomllib` and validated.

Every problem is a :class:`~linearity._util.errors.UserError` that names the file and the key
(``links[2].mass``) and says what is expected.  Unknown keys are errors too, so that a typo
never silently drops a constraint.  The format is documented with examples in
``studies/designs/README.md``.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._util.errors import UserError
from .._util.numbers import MAX_STIFFNESS
from .._util.paths import safe_name
from ..model.params import PARAM_NAMES
from .bodies import MIRRORS, SHAPES
from .fields import DesignSpecError, _check_keys, _err, _interval, _link_ref, _num, _vec, _vec3
from .lengths import check_total_length, resolve_lengths
from .links import spring_links
from .robust import check_adjust, parse_payload_table, parse_tolerance_table

#: Names accepted in ``free``: the report's parameter names and three groups.
GROUPS = {"mass": ("M",), "com": ("MX", "MY", "MZ"),
          "inertia": ("XX", "XY", "XZ", "YY", "YZ", "ZZ"), "all": PARAM_NAMES}




@dataclass
class LinkSpec:
    """Free parameters of one link (its own parameters, without bolt-on bodies).

    ``free``: report names of the free entries of π_j; ``mass``: bounds on M (kg);
    ``com_lower/com_upper``: box for the centre of mass (m, link frame) — linear in π as
    ``MX − lo·M ≥ 0`` etc.; ``bounds``: bounds on single entries (SI units); ``fixed``:
    values given to entries (a modification, not a variable)."""

    link: int | str
    free: tuple[str, ...] = ()
    mass: tuple[float, float] | None = None
    com_lower: tuple[float, float, float] | None = None
    com_upper: tuple[float, float, float] | None = None
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    fixed: dict[str, float] = field(default_factory=dict)
    key: str = ""


@dataclass
class BodySpec:
    """A bolt-on body (or symmetric pair) on a link.

    ``position``: ``("at", p)``, ``("rail", (p0, p1))`` with the rail parameter s ∈ [0, 1],
    or ``("box", (lo, hi))``; ``mass``: (lo, hi) kg (equal for a fixed mass) of each body of
    a pair; ``mirror``: plane of the link for a symmetric pair (or None)."""

    name: str
    link: int | str
    shape: str = "point"
    radius: float = 0.0
    length: float = 0.0
    axis: str = "x"
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mass: tuple[float, float] = (0.0, 0.0)
    position: tuple[str, Any] = ("at", (0.0, 0.0, 0.0))
    mirror: str | None = None
    start: tuple[float, ...] | None = None
    key: str = ""

    @property
    def count(self) -> int:
        return 2 if self.mirror else 1


@dataclass
class SpringSpec:
    """A zero-free-length spring to design (``[[springs]]``, docs/springs.md).

    ``from_link``/``to_link``: link references (0 = ground for ``from``; default ``from`` = the
    parent of ``to``); ``stiffness``: (lo, hi) N/m (equal when fixed); ``at_from``/``at_to``:
    attachment positions as for bodies (``("at", p)``, ``("rail", (p0, p1))``, ``("box", (lo,
    hi))``, m, in ``B_from`` / ``B_to``); ``max_force`` (N) and ``max_length`` (m): limits over
    the whole region; ``mass``: spring mass (kg), half added at each attachment point."""

    name: str
    to_link: int | str
    from_link: int | str | None = None
    stiffness: tuple[float, float] = (0.0, 0.0)
    at_from: tuple[str, Any] = ("at", (0.0, 0.0, 0.0))
    at_to: tuple[str, Any] = ("at", (0.0, 0.0, 0.0))
    start_from: tuple[float, ...] | None = None
    start_to: tuple[float, ...] | None = None
    max_force: float | None = None
    max_length: float | None = None
    mass: float = 0.0
    #: geometry limits (m, docs/springs.md): shortest length over the region; largest distance
    #: of each point from its own link's collision geometry (the bracket); smallest distance of
    #: the spring (a capsule of ``radius``) from every other link, and of each point from the
    #: other attached link
    min_length: float | None = None
    max_offset: float | None = None
    clearance: float | None = None
    radius: float = 0.01
    key: str = ""
    #: re-set per payload level: "from", "to" (the point on its rail or in its box) or
    #: "stiffness"; None = shared by every level (docs/payload.md)
    adjust: str | None = None
    #: a real part (docs/springs.md, "Catalogue parts"): the catalogue ("builtin" or a CSV
    #: path), parts in parallel (lo, hi), block-and-tackle ratios tried, the mount, the body's
    #: link ("from" or "to"), the hook H (a position as for the points, in the body link's
    #: frame), the pulley radius (m) and the slack margin (m)
    catalogue: str | None = None
    count: tuple[int, int] = (1, 1)
    ratio: tuple[float, ...] = (1.0,)
    mount: str | None = None
    body: str = "from"
    hook: tuple[str, Any] | None = None
    pulley_radius: float = 0.015
    slack_margin: float = 0.005
    #: the mass (kg) of one pulley block; None: estimated from the radius (design/hardware.py)
    pulley_mass: float | None = None
    #: a swivel pulley block (docs/springs.md, "Real parts"): the hook may then be left out (the
    #: design puts it on the mount line that keeps the cable's deflection farthest from 0 and π)
    swivel: bool = False

    @property
    def label(self) -> str:
        return f"{self.key} ('{self.name}')"

    @property
    def geometric(self) -> bool:
        """True when the spring has a limit that needs the links' collision geometry."""
        return self.max_offset is not None or self.clearance is not None


@dataclass
class LengthSpec:
    """A joint origin that moves (``[[lengths]]``, docs/method.md §5.8).

    ``joint``: the joint (1-based number or name) whose origin, in its parent link's frame,
    moves along ``direction`` (unit after parsing; None = the published origin's direction) by
    an ``offset`` in (lo, hi) m (equal: fixed); ``link_model``: ``"fixed"`` (the parent link's
    inertia unchanged) or ``"rod"`` (a uniform thin rod of ``density`` kg/m added along the
    change, removed when shorter)."""

    name: str
    joint: int | str
    direction: tuple[float, float, float] | None = None
    offset: tuple[float, float] = (0.0, 0.0)
    link_model: str = "fixed"
    density: float = 0.0
    key: str = ""


@dataclass
class DesignSpec:
    model: str
    name: str = "design"
    lock: list[str] | None = None
    gravity: tuple[float, float, float] | None = None
    region: list[tuple[float, float]] | None = None
    h_target: str = "constant"
    c_target: str = "zero"
    g_target: str = "constant"
    weights: dict | None = None
    #: what the design minimises: "le" (the report's LE) or "torque" (LE_τ, N²·m², over the
    #: motion envelope vmax/amax: one number or one per joint, SI; vmax None = URDF limits)
    measure: str = "le"
    vmax: tuple[float, ...] | None = None
    amax: tuple[float, ...] | None = None
    links: list[LinkSpec] = field(default_factory=list)
    bodies: list[BodySpec] = field(default_factory=list)
    #: the catalogue springs' mounting hardware carried as fixed bodies (linearity.design.hardware
    #: Items, set by the part search's re-solve; empty otherwise)
    hardware: list = field(default_factory=list)
    springs: list[SpringSpec] = field(default_factory=list)
    lengths: list[LengthSpec] = field(default_factory=list)
    #: bounds (m) on the sum over [[lengths]] of the norms of the resulting origin vectors
    total_length: tuple[float, float] | None = None
    total_added_mass: tuple[float, float] | None = None
    #: N: the largest force the springs may add to any joint over the region (a constraint of the
    #: design, :mod:`linearity.design.loads`, docs/springs.md "Loads on the arm"; None: no limit)
    max_joint_load: float | None = None
    link_mass: dict[str, tuple[float, float]] = field(default_factory=dict)
    #: ``[payload]`` and ``[tolerance]`` (:mod:`linearity.design.robust`), None when absent
    payload: Any = None
    tolerance: Any = None
    multistart: int = 8
    seed: int = 0
    max_iter: int = 3000
    tol: float = 1e-10
    source: str = "<design>"

    def index_options(self, robot=None) -> dict:
        """Keyword arguments of :class:`linearity.index.le.LinearityIndex` for this design.

        With ``[[springs]]`` the index needs their link pairs (``spring_groups``), resolved on
        ``robot`` (required then)."""
        out = {"region": self.region, "weights": self.weights, "h_target": self.h_target,
               "c_target": self.c_target, "g_target": self.g_target}
        if self.springs:
            if robot is None:
                raise DesignSpecError(f"{self.source}: a design with [[springs]] needs the robot to build "
                                      "its index: spec.index_options(robot)")
            out["spring_groups"] = [spring_links(robot, sp) for sp in self.springs]
        return out


#: Largest accepted values in [solve] (the number of starts is bounded with the solver's work).
SOLVE_MAX = {"seed": 2 ** 63 - 1, "max_iter": 100000}


def build_index(spec: DesignSpec, robot, lengths: bool = True, **overrides):
    """The index a design minimises: :class:`~linearity.index.le.LinearityIndex`, or
    :class:`~linearity.index.torque.TorqueIndex` for ``measure = "torque"``, or with
    ``[[lengths]]`` (and ``lengths``) the exact index as a function of the joint-origin
    offsets (:class:`~linearity.index.lengths.LengthIndex`); ``overrides`` replace index
    options (e.g. ``region``, ``dynamics``, ``spring_groups``)."""
    if any(getattr(sp, "mount", None) == "pulley" for sp in getattr(robot, "springs", None) or []):
        import copy

        robot = copy.copy(robot)   # a realised pulley mount, stretched over the region by its choice: its ideal pull
        robot.springs = [sp.ideal() if sp.mount == "pulley" else sp for sp in robot.springs]
    opts = {**spec.index_options(robot), **overrides}
    if spec.lengths and lengths and spec.measure != "torque":
        from ..index.lengths import LengthIndex
        res = resolve_lengths(spec, robot)
        check_total_length(spec, res)
        opts.pop("dynamics", None)
        return LengthIndex(robot, [r.joint for r in res], [r.direction for r in res],
                           [(r.lo, r.hi) for r in res], **opts)
    if spec.measure == "torque":
        from ..index.torque import TorqueIndex, envelope
        if opts.pop("spring_groups", None):
            raise DesignSpecError(f"{spec.source}: index.measure: designed [[springs]] are not supported with "
                                  'measure = "torque" yet; use measure = "le", or give the springs fixed '
                                  "(--springs)")
        opts.pop("weights", None)
        envelope(robot, spec.vmax, spec.amax, flags=(f"{spec.source}: index.vmax", f"{spec.source}: index.amax"))
        return TorqueIndex(robot, vmax=spec.vmax, amax=spec.amax, **opts)
    from ..index.le import LinearityIndex
    return LinearityIndex(robot, **opts)


def _parse_measure(ix: dict, spec: DesignSpec, src: str) -> None:
    """``[index] measure = "le" | "torque"``, with ``vmax``/``amax`` (torque only)."""
    m = ix.get("measure", "le")
    if m not in ("le", "torque"):
        raise _err(src, "index.measure", f'must be "le" or "torque", got {m!r}')
    spec.measure = m
    for k, unit in (("vmax", "rad/s or m/s"), ("amax", "rad/s² or m/s²")):
        if k not in ix:
            continue
        if m != "torque":
            raise _err(src, f"index.{k}", 'applies only with measure = "torque"')
        v = ix[k]
        vals = [_num(x, src, f"index.{k}[{i}]") for i, x in enumerate(v)] if isinstance(v, list) \
            else [_num(v, src, f"index.{k}")]
        for i, x in enumerate(vals):
            if not x > 0:
                raise _err(src, f"index.{k}" + (f"[{i}]" if isinstance(v, list) else ""),
                           f"must be positive ({unit}), got {x:g}")
        setattr(spec, k, tuple(vals))
    if m == "torque":
        if spec.amax is None:
            raise _err(src, "index.amax", 'missing: measure = "torque" needs the joint accelerations amax '
                       "(one number or one per joint, rad/s² or m/s²)")
        if spec.weights is not None:
            raise _err(src, "index.weights", 'does not apply with measure = "torque" (its weights are the '
                       "motion moments)")


def _table_list(data: dict, key: str, src: str) -> list:
    """``[[key]]`` tables: a list of tables (missing = empty)."""
    v = data.get(key, [])
    if not isinstance(v, list):
        raise _err(src, key, f"expected [[{key}]] tables (a list of tables), got {type(v).__name__}")
    for i, t in enumerate(v):
        if not isinstance(t, dict):
            raise _err(src, f"{key}[{i}]", f"expected a table, got {type(t).__name__}")
    return v


# ---------------------------------------------------------------------------- helpers
def _free(v: Any, src: str, key: str) -> tuple[str, ...]:
    if isinstance(v, str):
        v = [v]
    if not isinstance(v, list):
        raise _err(src, key, "expected a list of parameter names or groups")
    out: list[str] = []
    for i, name in enumerate(v):
        if not isinstance(name, str):
            raise _err(src, f"{key}[{i}]", "expected a string")
        if name in GROUPS:
            out += [p for p in GROUPS[name] if p not in out]
        elif name in PARAM_NAMES:
            if name not in out:
                out.append(name)
        else:
            raise _err(src, f"{key}[{i}]", f"unknown parameter '{name}'; use "
                       f"{', '.join(PARAM_NAMES)} or a group ({', '.join(GROUPS)})")
    return tuple(p for p in PARAM_NAMES if p in out)


# ---------------------------------------------------------------------------- parsing
#: top-level keys of a design file
TOP_KEYS = ("model", "name", "lock", "gravity", "region", "index", "links", "bodies", "springs",
            "lengths", "constraints", "solve", "payload", "tolerance")
#: keys of a ``[[lengths]]`` table
LENGTH_KEYS = ("name", "joint", "direction", "offset", "link_model", "density")
#: keys of a ``[[springs]]`` table
SPRING_KEYS = ("name", "from", "to", "stiffness", "at_from", "rail_from", "box_from", "at_to", "rail_to",
               "box_to", "start_from", "start_to", "max_force", "max_length", "mass", "min_length",
               "max_offset", "clearance", "radius", "adjust", "catalogue", "count", "ratio", "mount", "body",
               "hook", "rail_hook", "box_hook", "pulley_radius", "slack_margin", "swivel", "pulley_mass")


def parse_design(data: dict, source: str = "<design>", base: Path | None = None) -> DesignSpec:
    """Validate a parsed TOML table and return a :class:`DesignSpec` (one step per table)."""
    src = source
    _check_keys(data, TOP_KEYS, src, "")
    spec = _parse_model(data, src, base)
    _parse_region(data, spec, src)
    _parse_index(data, spec, src)
    _parse_links(data, spec, src)
    _parse_bodies(data, spec, src)
    _parse_springs(data, spec, src)
    _parse_lengths(data, spec, src)
    _parse_robust(data, spec, src)
    _parse_constraints(data, spec, src)
    _parse_solve(data, spec, src)
    if not spec.links and not spec.bodies and not spec.springs and not spec.lengths:
        raise _err(src, "links", "nothing to design: add [[links]] with free parameters, [[bodies]], "
                   "[[springs]] or [[lengths]]")
    if spec.lengths and spec.measure == "torque":
        raise _err(src, "index.measure", 'designed [[lengths]] are not supported with measure = "torque" yet; '
                   'use measure = "le"')
    return spec


def _parse_model(data: dict, src: str, base: Path | None) -> DesignSpec:
    """``model``, ``name``, ``lock``, ``gravity``."""
    if "model" not in data or not isinstance(data["model"], str) or not data["model"].strip():
        raise _err(src, "model", "missing: name the robot (odtu_aselsan, planar_3r, ur5, …) or a URDF path")
    model = data["model"].strip()
    if model.endswith((".urdf", ".xml", ".xacro")) and base is not None and not Path(model).is_absolute():
        cand = (base / model)
        if cand.is_file():
            model = str(cand)
    spec = DesignSpec(model=model, source=src)
    if "name" in data:
        if not isinstance(data["name"], str):
            raise _err(src, "name", "expected a string")
        spec.name = data["name"]
    else:
        stem = Path(src).stem if src != "<design>" else "design"
        spec.name = re.sub(r"[^A-Za-z0-9._-]", "_", stem).lstrip(".") or "design"
    try:  # it becomes a folder and file name: no path separators, no '..'
        safe_name(spec.name, "name")
    except UserError as e:
        raise _err(src, "name", str(e).split(": ", 1)[1]) from None
    if "lock" in data:
        v = data["lock"]
        if not isinstance(v, list) or not all(isinstance(s, str) for s in v):
            raise _err(src, "lock", "expected a list of joint names ([] locks nothing)")
        spec.lock = list(v)
    if "gravity" in data:
        spec.gravity = _vec3(data["gravity"], src, "gravity")
    return spec


def _parse_region(data: dict, spec: DesignSpec, src: str) -> None:
    """``[region]``: lower/upper per joint."""
    if "region" in data:
        r = data["region"]
        _check_keys(r, ("lower", "upper"), src, "region")
        if "lower" not in r or "upper" not in r:
            raise _err(src, "region", "give both lower = [...] and upper = [...] (rad or m, one per joint)")
        lo, hi = r["lower"], r["upper"]
        if not isinstance(lo, list) or not isinstance(hi, list) or len(lo) != len(hi):
            raise _err(src, "region", "lower and upper must be lists of the same length")
        spec.region = []
        for i, (a, b) in enumerate(zip(lo, hi)):
            a, b = _num(a, src, f"region.lower[{i}]"), _num(b, src, f"region.upper[{i}]")
            if b <= a:
                raise _err(src, f"region.upper[{i}]", f"must exceed region.lower[{i}] ({b:g} <= {a:g})")
            spec.region.append((a, b))


def _parse_index(data: dict, spec: DesignSpec, src: str) -> None:
    """``[index]``: targets and weights."""
    if "index" in data:
        ix = data["index"]
        _check_keys(ix, ("h_target", "c_target", "g_target", "weights", "measure", "vmax", "amax"), src, "index")
        for k, allowed in (("h_target", ("constant", "diagonal")), ("c_target", ("zero", "constant")),
                           ("g_target", ("constant", "zero"))):
            if k in ix:
                if not isinstance(ix[k], str) or ix[k] not in allowed:
                    raise _err(src, f"index.{k}", f"must be one of {', '.join(allowed)}, got {ix[k]!r}")
                setattr(spec, k, ix[k])
        if "weights" in ix:
            w = ix["weights"]
            _check_keys(w, ("H", "C", "G"), src, "index.weights")
            spec.weights = dict(w)
        _parse_measure(ix, spec, src)


def _parse_links(data: dict, spec: DesignSpec, src: str) -> None:
    """``[[links]]``: free, bounded and fixed link parameters."""
    for i, ld in enumerate(_table_list(data, "links", src)):
        key = f"links[{i}]"
        _check_keys(ld, ("link", "free", "mass", "com_lower", "com_upper", "bounds", "fixed"), src, key)
        if "link" not in ld:
            raise _err(src, f"{key}.link", "missing: which link (joint number or name)")
        ls = LinkSpec(link=_link_ref(ld["link"], src, f"{key}.link"), key=key)
        if "free" in ld:
            ls.free = _free(ld["free"], src, f"{key}.free")
        if "mass" in ld:
            ls.mass = _interval(ld["mass"], src, f"{key}.mass")
            if ls.mass[1] <= 0:
                raise _err(src, f"{key}.mass", "the upper bound must be positive: a link needs mass > 0")
        if ("com_lower" in ld) != ("com_upper" in ld):
            raise _err(src, f"{key}.com_lower", "give both com_lower and com_upper (m, link frame)")
        if "com_lower" in ld:
            ls.com_lower = _vec3(ld["com_lower"], src, f"{key}.com_lower")
            ls.com_upper = _vec3(ld["com_upper"], src, f"{key}.com_upper")
            for k in range(3):
                if ls.com_lower[k] > ls.com_upper[k]:
                    raise _err(src, f"{key}.com_lower[{k}]",
                               f"{ls.com_lower[k]:g} exceeds com_upper[{k}] = {ls.com_upper[k]:g}")
        for tab in ("bounds", "fixed"):
            if tab in ld:
                _check_keys(ld[tab], PARAM_NAMES, src, f"{key}.{tab}")
                for pn, v in ld[tab].items():
                    if tab == "bounds":
                        ls.bounds[pn] = _interval(v, src, f"{key}.bounds.{pn}")
                    else:
                        ls.fixed[pn] = _num(v, src, f"{key}.fixed.{pn}")
        both = set(ls.fixed) & set(ls.free)
        if both:
            raise _err(src, f"{key}.fixed", f"{', '.join(sorted(both))} is both free and fixed; "
                       "remove it from one of them")
        spec.links.append(ls)


def _parse_bodies(data: dict, spec: DesignSpec, src: str) -> None:
    """``[[bodies]]``: bolt-on bodies and symmetric pairs."""
    names: set[str] = set()
    for i, bd in enumerate(_table_list(data, "bodies", src)):
        spec.bodies.append(_parse_body(bd, f"bodies[{i}]", f"body{i + 1}", names, src))


def _parse_body(bd: dict, key: str, default_name: str, names: set[str], src: str) -> BodySpec:
    _check_keys(bd, ("name", "link", "shape", "radius", "length", "axis", "size", "mass",
                     "at", "rail", "box", "mirror", "start"), src, key)
    if "link" not in bd:
        raise _err(src, f"{key}.link", "missing: the link the body is bolted to")
    name = bd.get("name", default_name)
    if not isinstance(name, str) or name in names:
        raise _err(src, f"{key}.name", f"body names must be distinct strings, got {name!r}")
    names.add(name)
    b = BodySpec(name=name, link=_link_ref(bd["link"], src, f"{key}.link"), key=key)
    _parse_shape(bd, b, key, src)
    if "mass" not in bd:
        raise _err(src, f"{key}.mass", "missing: a mass (kg) or bounds [lower, upper]")
    b.mass = _interval(bd["mass"], src, f"{key}.mass", nonneg=True)
    b.position = _parse_position(bd, ("at", "rail", "box"), src, key)
    if "mirror" in bd:
        if not isinstance(bd["mirror"], str) or bd["mirror"] not in MIRRORS:
            raise _err(src, f"{key}.mirror", f"must be one of {', '.join(MIRRORS)} (the plane of "
                       "the link frame the pair is mirrored about)")
        b.mirror = bd["mirror"]
    if "start" in bd:
        b.start = _parse_start(bd["start"], b.position[0], src, f"{key}.start")
        _check_start(b.start, b.position, src, f"{key}.start")
    return b


def _parse_shape(bd: dict, b: BodySpec, key: str, src: str) -> None:
    b.shape = bd.get("shape", "point")
    if not isinstance(b.shape, str) or b.shape not in SHAPES:
        raise _err(src, f"{key}.shape", f"must be one of {', '.join(SHAPES)}, got {b.shape!r}")
    if b.shape == "cylinder":
        for k in ("radius", "length"):
            if k not in bd:
                raise _err(src, f"{key}.{k}", "missing: a cylinder needs radius and length (m)")
        b.radius = _num(bd["radius"], src, f"{key}.radius")
        b.length = _num(bd["length"], src, f"{key}.length")
        b.axis = bd.get("axis", "x")
        if not isinstance(b.axis, str) or b.axis not in ("x", "y", "z"):
            raise _err(src, f"{key}.axis", "must be x, y or z (an axis of the link frame)")
        if b.radius < 0 or b.length < 0:
            raise _err(src, f"{key}.radius", "radius and length must be ≥ 0")
    elif b.shape == "box":
        if "size" not in bd:
            raise _err(src, f"{key}.size", "missing: a box needs size = [lx, ly, lz] (m)")
        b.size = _vec3(bd["size"], src, f"{key}.size")
        if min(b.size) < 0:
            raise _err(src, f"{key}.size", "edges must be ≥ 0")
    for k in ("radius", "length", "axis", "size"):
        if k in bd and not ((b.shape == "cylinder" and k != "size") or (b.shape == "box" and k == "size")):
            raise _err(src, f"{key}.{k}", f"does not apply to shape '{b.shape}'")


def _parse_position(d: dict, keys: tuple[str, str, str], src: str, key: str,
                    frame: str = "link frame") -> tuple[str, Any]:
    """Exactly one of ``keys`` = (at, rail, box) names (e.g. ``at_to``, ``rail_to``,
    ``box_to``): ``("at", p)``, ``("rail", (p0, p1))`` or ``("box", (lo, hi))``, m."""
    at, rail, box = keys
    where = [k for k in keys if k in d]
    if len(where) != 1:
        raise _err(src, key, f"give exactly one of {at} = [x, y, z], {rail} = [[x0, y0, z0], "
                   f"[x1, y1, z1]] or {box} = [[xlo, ylo, zlo], [xhi, yhi, zhi]] (m, {frame})")
    w = where[0]
    if w == at:
        return ("at", _vec(d[at], 3, src, f"{key}.{at}"))
    v = d[w]
    if not isinstance(v, list) or len(v) != 2:
        raise _err(src, f"{key}.{w}", f"expected two points [[x, y, z], [x, y, z]] (m, {frame})")
    p0 = _vec(v[0], 3, src, f"{key}.{w}[0]")
    p1 = _vec(v[1], 3, src, f"{key}.{w}[1]")
    if w == box:
        for k in range(3):
            if p0[k] > p1[k]:
                raise _err(src, f"{key}.{box}", f"lower corner exceeds upper corner on axis {'xyz'[k]} "
                           f"({p0[k]:g} > {p1[k]:g})")
        return ("box", (p0, p1))
    if p0 == p1:
        raise _err(src, f"{key}.{rail}", f"the two ends of the rail coincide; use {at} = [x, y, z]")
    return ("rail", (p0, p1))


def _parse_start(sv: Any, kind: str, src: str, key: str) -> tuple[float, ...]:
    n = {"at": 0, "rail": 1, "box": 3}[kind]
    if n == 0:
        raise _err(src, key, "only a free position (rail or box) takes a start")
    return _vec(sv if isinstance(sv, list) else [sv], n, src, key)


def _check_start(start: tuple[float, ...], position: tuple, src: str, key: str) -> None:
    """A start inside its rail (parameter 0…1) or box."""
    kind, where = position[0], position[1]
    if kind == "rail" and not 0.0 <= start[0] <= 1.0:
        raise _err(src, key, f"{start[0]:g} is off the rail: the rail parameter runs from 0 (first end) "
                   "to 1 (second end)")
    if kind == "box":
        lo, hi = where
        for k in range(3):
            if not lo[k] <= start[k] <= hi[k]:
                raise _err(src, f"{key}[{k}]", f"{start[k]:g} is outside the box [{lo[k]:g}, {hi[k]:g}] on "
                           f"axis {'xyz'[k]}")


def _parse_springs(data: dict, spec: DesignSpec, src: str) -> None:
    """``[[springs]]``: zero-free-length springs between two links of a branch."""
    items = _table_list(data, "springs", src)
    names = {b.name for b in spec.bodies}
    for i, sd in enumerate(items):
        spec.springs.append(_parse_spring(sd, f"springs[{i}]", f"spring{i + 1}", names, src))


def _spring_link(v: Any, src: str, key: str) -> int | str:
    if isinstance(v, int) and not isinstance(v, bool) and v == 0:
        return 0
    return _link_ref(v, src, key)


def _parse_spring(sd: dict, key: str, default_name: str, names: set[str], src: str) -> SpringSpec:
    _check_keys(sd, SPRING_KEYS, src, key)
    name = sd.get("name", default_name)
    if not isinstance(name, str) or name in names:
        raise _err(src, f"{key}.name", f"spring and body names must be distinct strings, got {name!r}")
    names.add(name)
    if "to" not in sd:
        raise _err(src, f"{key}.to", f"missing: the link spring '{name}' pulls (joint number or name)")
    sp = SpringSpec(name=name, to_link=_link_ref(sd["to"], src, f"{key}.to"), key=key)
    lab = sp.label
    if "from" in sd:
        sp.from_link = _spring_link(sd["from"], src, f"{key}.from")
        if isinstance(sp.from_link, int) and isinstance(sp.to_link, int) and sp.from_link >= sp.to_link:
            raise _err(src, f"{key}.from", f"spring '{name}': from = {sp.from_link} is not before "
                       f"to = {sp.to_link}; a spring runs from a link to a later link of its branch")
    if "stiffness" not in sd:
        raise _err(src, f"{key}.stiffness", f"missing: spring '{name}' needs a stiffness (N/m) or bounds [lo, hi]")
    sp.stiffness = _interval(sd["stiffness"], src, f"{key}.stiffness")
    if sp.stiffness[0] < 0:
        raise _err(src, f"{key}.stiffness", f"spring '{name}': lower bound {sp.stiffness[0]:g} N/m is "
                   "negative; a stiffness must be ≥ 0")
    if sp.stiffness[1] > MAX_STIFFNESS:     # the springs file's limit too (model.springs)
        raise _err(src, f"{key}.stiffness", f"spring '{name}': {sp.stiffness[1]:g} N/m is above "
                   f"{MAX_STIFFNESS:g} N/m; give a physical stiffness")
    sp.at_from = _parse_position(sd, ("at_from", "rail_from", "box_from"), src, key,
                                 "frame of the 'from' link, the base frame for the ground")
    sp.at_to = _parse_position(sd, ("at_to", "rail_to", "box_to"), src, key, "frame of the 'to' link")
    for end in ("from", "to"):
        if f"start_{end}" in sd:
            kind = (sp.at_from if end == "from" else sp.at_to)[0]
            setattr(sp, f"start_{end}", _parse_start(sd[f"start_{end}"], kind, src, f"{key}.start_{end}"))
    for k, unit in (("max_force", "N"), ("max_length", "m")):
        if k in sd:
            v = _num(sd[k], src, f"{key}.{k}")
            if v <= 0:
                raise _err(src, f"{key}.{k}", f"spring '{name}': must be positive ({unit})")
            setattr(sp, k, v)
    if "adjust" in sd:
        if not isinstance(sd["adjust"], str):
            raise _err(src, f"{key}.adjust", 'expected "from", "to" or "stiffness"')
        sp.adjust = sd["adjust"]
    if "mass" in sd:
        sp.mass = _num(sd["mass"], src, f"{key}.mass")
        if sp.mass < 0:
            raise _err(src, f"{key}.mass", f"spring '{name}': a mass must be ≥ 0 (kg)")
    _parse_spring_geometry(sd, sp, key, src)
    _parse_spring_part(sd, sp, key, src)
    del lab
    return sp


def _parse_spring_part(sd: dict, sp: SpringSpec, key: str, src: str) -> None:
    """``catalogue``, ``count``, ``ratio``, ``mount``, ``body``, ``hook``/``rail_hook``/``box_hook``,
    ``pulley_radius``, ``slack_margin``, ``swivel``, ``pulley_mass`` (docs/springs.md, "Catalogue parts")."""
    nm = sp.name
    if "catalogue" in sd:
        if not isinstance(sd["catalogue"], str) or not sd["catalogue"]:
            raise _err(src, f"{key}.catalogue", f'spring \'{nm}\': "builtin" or the path of a catalogue CSV')
        sp.catalogue = sd["catalogue"]
        sp.mount = "pulley"
    if "mount" in sd:
        if sd["mount"] not in ("pulley", "direct"):
            raise _err(src, f"{key}.mount", f'spring \'{nm}\': "pulley" or "direct", got {sd["mount"]!r}')
        sp.mount = sd["mount"]
    if "count" in sd:
        c = sd["count"]
        lo, hi = (c, c) if isinstance(c, int) and not isinstance(c, bool) else tuple(c) if isinstance(c, list) \
            and len(c) == 2 and all(isinstance(x, int) and not isinstance(x, bool) for x in c) else (None, None)
        if lo is None or hi is None or lo < 1 or hi < lo:
            raise _err(src, f"{key}.count", f"spring '{nm}': parts in parallel, an integer ≥ 1 or a range "
                       f"[lo, hi] with 1 ≤ lo ≤ hi, got {c!r}")
        sp.count = (int(lo), int(hi))
    if "ratio" in sd:
        r = sd["ratio"] if isinstance(sd["ratio"], list) else [sd["ratio"]]
        vals = tuple(_num(x, src, f"{key}.ratio") for x in r)
        if not vals or min(vals) < 1:
            raise _err(src, f"{key}.ratio", f"spring '{nm}': block-and-tackle ratios are ≥ 1, got {sd['ratio']!r}")
        sp.ratio = vals
    if "body" in sd:
        if sd["body"] not in ("from", "to"):
            raise _err(src, f"{key}.body", f"spring '{nm}': \"from\" or \"to\" (the link that carries the body)")
        sp.body = sd["body"]
    for k in ("pulley_radius", "slack_margin"):
        if k in sd:
            v = _num(sd[k], src, f"{key}.{k}")
            if v <= 0 if k == "pulley_radius" else v < 0:
                raise _err(src, f"{key}.{k}", f"spring '{nm}': {k} must be {'> 0' if k == 'pulley_radius' else '≥ 0'}"
                           f" (m), got {v:g}")
            setattr(sp, k, v)
    if "pulley_mass" in sd:
        v = _num(sd["pulley_mass"], src, f"{key}.pulley_mass")
        if not 0 <= v <= 50:
            raise _err(src, f"{key}.pulley_mass", f"spring '{nm}': the mass of one pulley block, 0-50 kg, got {v:g}")
        sp.pulley_mass = v
    if "swivel" in sd:
        if not isinstance(sd["swivel"], bool):
            raise _err(src, f"{key}.swivel",
                       f"spring '{nm}': true or false (a swivel pulley block), got {sd['swivel']!r}")
        sp.swivel = sd["swivel"]
        if sp.swivel and sp.mount != "pulley":
            raise _err(src, f"{key}.swivel", f"spring '{nm}': swivel = true (a swivel pulley block) needs mount = "
                       '"pulley" (or a catalogue)')
    if any(k in sd for k in ("hook", "rail_hook", "box_hook")):
        sp.hook = _parse_position(sd, ("hook", "rail_hook", "box_hook"), src, key, f"frame of the '{sp.body}' link")
    if sp.mount == "pulley" and sp.hook is None and not sp.swivel:
        raise _err(src, f"{key}.hook", f"spring '{nm}': mount = \"pulley\" needs a place for the body: hook = "
                   f"[x, y, z], rail_hook or box_hook (m, frame of the '{sp.body}' link)")
    if sp.mount is not None and sp.catalogue is None:
        raise _err(src, f"{key}.catalogue", f"spring '{nm}': a {sp.mount} mount picks its part from a catalogue: "
                   'catalogue = "builtin" or a CSV path')


def _parse_spring_geometry(sd: dict, sp: SpringSpec, key: str, src: str) -> None:
    """``min_length``, ``max_offset``, ``clearance``, ``radius`` (m, each ≥ 0)."""
    for k in ("min_length", "max_offset", "clearance", "radius"):
        if k in sd:
            v = _num(sd[k], src, f"{key}.{k}")
            if v < 0:
                raise _err(src, f"{key}.{k}", f"spring '{sp.name}': {v:g} m is negative; give a distance ≥ 0 (m)")
            setattr(sp, k, v)
    need = (sp.clearance or 0.0) + sp.radius
    if sp.clearance is not None and sp.max_offset is not None and need > 2 * sp.max_offset:
        raise _err(src, f"{key}.clearance", f"spring '{sp.name}': clearance + radius = {need:g} m exceeds twice "
                   f"max_offset ({2 * sp.max_offset:g} m): the spring cannot leave its own bracket (it must be "
                   "that far from its link max_offset along it); lower clearance or radius, or raise max_offset")
    if sp.min_length is not None and sp.max_length is not None and sp.min_length > sp.max_length:
        raise _err(src, f"{key}.min_length", f"spring '{sp.name}': min_length = {sp.min_length:g} m exceeds "
                   f"max_length = {sp.max_length:g} m; lower min_length or raise max_length")


def _parse_robust(data: dict, spec: DesignSpec, src: str) -> None:
    """``[payload]``, ``[tolerance]`` and the springs' ``adjust`` (:mod:`linearity.design.robust`)."""
    parse_payload_table(data, spec, src)
    parse_tolerance_table(data, spec, src)
    check_adjust(spec, src)
    if spec.lengths and (spec.payload is not None or spec.tolerance is not None):
        raise _err(src, "payload" if spec.payload is not None else "tolerance",
                   "is not supported together with [[lengths]] yet; design the lengths first, then the springs "
                   "for the payload with the lengths fixed")


def _parse_lengths(data: dict, spec: DesignSpec, src: str) -> None:
    """``[[lengths]]``: joint origins that move along a direction (docs/method.md §5.8)."""
    names = {b.name for b in spec.bodies} | {sp.name for sp in spec.springs}
    for i, ld in enumerate(_table_list(data, "lengths", src)):
        key = f"lengths[{i}]"
        _check_keys(ld, LENGTH_KEYS, src, key)
        name = ld.get("name", f"length{i + 1}")
        if not isinstance(name, str) or name in names:
            raise _err(src, f"{key}.name", f"length, spring and body names must be distinct strings, got {name!r}")
        names.add(name)
        if "joint" not in ld:
            raise _err(src, f"{key}.joint", "missing: the joint whose origin moves (joint number or name)")
        ls = LengthSpec(name=name, joint=_link_ref(ld["joint"], src, f"{key}.joint"), key=key)
        if "direction" in ld:
            d = _vec3(ld["direction"], src, f"{key}.direction")
            nrm = math.sqrt(sum(v * v for v in d))
            if not nrm > 1e-12:
                raise _err(src, f"{key}.direction", "is zero; give a non-zero vector in the parent link's frame "
                           "(or leave it out: the published origin's own direction)")
            ls.direction = (d[0] / nrm, d[1] / nrm, d[2] / nrm)
        if "offset" not in ld:
            raise _err(src, f"{key}.offset", "missing: the change of the origin along direction, m "
                       "([lower, upper] or a number)")
        ls.offset = _interval(ld["offset"], src, f"{key}.offset")
        model = ld.get("link_model", "fixed")
        if model not in ("fixed", "rod"):
            raise _err(src, f"{key}.link_model", f'must be "fixed" or "rod", got {model!r}')
        ls.link_model = model
        if model == "rod":
            if "density" not in ld:
                raise _err(src, f"{key}.density", 'missing: link_model = "rod" needs the rod\'s density (kg/m)')
            ls.density = _num(ld["density"], src, f"{key}.density")
            if not ls.density > 0:
                raise _err(src, f"{key}.density", f"must be positive (kg/m), got {ls.density:g}")
        elif "density" in ld:
            raise _err(src, f"{key}.density", 'applies only with link_model = "rod"')
        spec.lengths.append(ls)


def _parse_constraints(data: dict, spec: DesignSpec, src: str) -> None:
    """``[constraints]``: total added mass, link masses and the total length."""
    if "constraints" in data:
        c = data["constraints"]
        _check_keys(c, ("total_added_mass", "link_mass", "total_length", "max_joint_load"), src, "constraints")
        if "max_joint_load" in c:
            spec.max_joint_load = _num(c["max_joint_load"], src, "constraints.max_joint_load")
            if spec.max_joint_load <= 0:
                raise _err(src, "constraints.max_joint_load", "must be positive (N)")
        if "total_length" in c:
            if not spec.lengths:
                raise _err(src, "constraints.total_length", "there are no [[lengths]] to constrain")
            spec.total_length = _interval(c["total_length"], src, "constraints.total_length")
            if spec.total_length[0] < 0:
                raise _err(src, "constraints.total_length", f"lower bound {spec.total_length[0]:g} is negative; "
                           "a sum of lengths is ≥ 0 (m)")
        if "total_added_mass" in c:
            spec.total_added_mass = _interval(c["total_added_mass"], src, "constraints.total_added_mass",
                                              nonneg=True)
        if "link_mass" in c:
            if not isinstance(c["link_mass"], dict):
                raise _err(src, "constraints.link_mass", "expected a table {link = [lo, hi]}")
            for k, v in c["link_mass"].items():
                spec.link_mass[k] = _interval(v, src, f"constraints.link_mass.{k}")


def _parse_solve(data: dict, spec: DesignSpec, src: str) -> None:
    """``[solve]``: multistart, seed, max_iter, tol."""
    if "solve" in data:
        s = data["solve"]
        _check_keys(s, ("multistart", "seed", "max_iter", "tol"), src, "solve")
        for k in ("multistart", "seed", "max_iter"):
            if k in s:
                if not isinstance(s[k], int) or isinstance(s[k], bool) or s[k] < (0 if k == "seed" else 1):
                    raise _err(src, f"solve.{k}", "expected a positive integer")
                if k in SOLVE_MAX and s[k] > SOLVE_MAX[k]:
                    raise _err(src, f"solve.{k}", f"{s[k]} is more than {SOLVE_MAX[k]}"
                               + ("" if k == "seed" else " (the limit of the design solver)"))
                setattr(spec, k, s[k])
        if "tol" in s:
            spec.tol = _num(s["tol"], src, "solve.tol")
            if not 0 < spec.tol < 1:
                raise _err(src, "solve.tol", "expected a number in (0, 1)")


def load_design(path: str | Path) -> DesignSpec:
    """Read and validate a design TOML file."""
    from .._util.inputs import read_table
    p = Path(path)
    data = read_table(p, "design file", json_format=False, error=DesignSpecError)
    from ..dynamics.guard import check_design_size

    def count(key: str) -> int:
        v = data.get(key) if isinstance(data, dict) else None
        return len(v) if isinstance(v, list) else 0
    check_design_size(count("springs"), count("bodies"))  # before the tables are read one by one
    return parse_design(data, source=str(p), base=p.parent)


def loads_design(text: str, source: str = "<design>", base: Path | None = None) -> DesignSpec:
    """Parse a design from a TOML string."""
    from .._util.inputs import parse_table
    data = parse_table(text, source, "design", error=DesignSpecError)
    return parse_design(data, source=source, base=base)
