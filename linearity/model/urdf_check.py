"""URDF validation before Pinocchio (urdfdom) sees a file.

urdfdom silently drops an ``<inertial>`` it cannot parse (``mass="heavy"``, ``ixx="nan"``),
prints C++ messages on stderr, and turns a revolute joint with ``lower ≥ upper`` into a full
turn; the toolkit would then compute for a different robot.  :func:`check_urdf` reads every
attribute Pinocchio uses — inertial origin, mass and inertia, joint origin, axis, limits,
dynamics, and the origins and geometry of visuals and collisions — and the tree structure,
and raises :class:`URDFError` naming the link or joint, the element and the attribute.

Rules (all are errors):

* numbers: decimal literals with ASCII digits only (``1``, ``-0.5``, ``1e-3``; not ``２``,
  ``0x10``, ``1_0``), finite; vectors (``xyz``, ``rpy``, box ``size``, mesh ``scale``) have
  exactly three;
* plausible magnitudes (:mod:`linearity._util.numbers`): joint and inertial origins within
  ±1e3 m, ``<mass value>`` present, ≥ 0 and ≤ 1e6 kg, all six ``<inertia>`` entries present
  and within ±1e6 kg·m² (joint limits are judged where they are used: as the default index
  region they obey the rules of ``--region``);
* ``<axis xyz>`` of a revolute, continuous or prismatic joint is not the zero vector;
* revolute and prismatic joints have a ``<limit>`` (``effort`` and ``velocity`` may be left
  out: :func:`fill_urdfdom_defaults` gives them 0, with a warning); if
  ``lower``/``upper`` are given, ``lower < upper`` — except ``lower = upper = 0`` (or both
  left out), urdfdom's "no limits": a revolute joint is then read over a full turn
  ``[-π, π]`` (like a continuous joint) and a prismatic joint is refused later;
* link and joint names are non-empty and distinct; every joint names an existing parent and
  child link, different from each other; a link is the child of at most one joint; there
  is exactly one root link and every link is reachable from it.

urdfdom's own requirements that have an obvious value are met on the user's behalf by
:func:`fill_urdfdom_defaults` before the checks, each with a :class:`URDFFixWarning` naming
the element: a ``<limit>`` without ``effort`` or ``velocity`` gets 0, a negative ``effort`` or
``velocity`` (Pinocchio's bound ± the value would have its lower end above the upper) its
absolute value, a ``<robot>`` without ``name`` gets the file name.

Document type declarations with entities (``<!ENTITY``) are refused before parsing, so that
neither an external entity (XXE) nor an entity bomb is ever expanded.  An entity can be
declared only inside a ``<!DOCTYPE``: a file without one whose ``<!ENTITY`` text sits only in
comments (a commented-out example) declares nothing and is read.
"""
from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Collection, Iterator
from typing import cast

from .._util.errors import UserError
from .._util.numbers import DECIMAL as _DECIMAL
from .._util.numbers import MAX_INERTIA, MAX_LENGTH, MAX_MASS

#: XML's white space (space, tab, CR, LF): what may surround or separate numbers in an
#: attribute; other characters Python counts as space (U+001F, U+2003, …) make it not a number
XML_SPACE = " \t\r\n"

#: Links plus joints above which a URDF is refused without ``--force`` (counted before parsing).
MAX_ELEMENTS = 10000
_ENTITY = re.compile(r"<!\s*ENTITY", re.IGNORECASE)
_DOCTYPE = re.compile(r"<!\s*DOCTYPE", re.IGNORECASE)
_MOVING = ("revolute", "continuous", "prismatic")


class URDFError(UserError):
    """A URDF that Pinocchio would misread; the message names the element and attribute."""


class URDFFixWarning(UserWarning):
    """A urdfdom requirement was met on the user's behalf (the message names the element)."""


def fill_urdfdom_defaults(root: ET.Element, source: str, name: str) -> list[str]:
    """Give urdfdom what it needs and the file omits, in place: ``effort="0"`` and
    ``velocity="0"`` on a ``<limit>`` of a revolute or prismatic joint, ``<robot name>`` =
    ``name`` (the file name).  Returns one message per change (also warned as
    :class:`URDFFixWarning`)."""
    import warnings

    notes: list[str] = []
    if not (root.get("name") or "").strip():
        root.set("name", name)
        notes.append(f"{source}: <robot> has no name; using '{name}' (urdfdom needs one)")
    for joint in root.findall("joint"):
        lim = joint.find("limit")
        if lim is None:
            continue
        for a in ("effort", "velocity"):
            raw = (lim.get(a) or "").strip(XML_SPACE)
            if _DECIMAL.match(raw) and math.isfinite(float(raw)) and float(raw) < 0:
                # Pinocchio reads [-effort, effort]: a negative one is a lower bound above the upper
                lim.set(a, repr(-float(raw)))
                notes.append(f"{source}: joint '{joint.get('name')}' <limit {a}=\"{raw}\"> is negative "
                             f"(a bound, ± the value); using {-float(raw):g}; fix the file with "
                             f"{a}=\"{-float(raw):g}\"")
        if joint.get("type") not in ("revolute", "prismatic"):
            continue
        for a in ("effort", "velocity"):
            if lim.get(a) is None:
                lim.set(a, "0")
                notes.append(f"{source}: joint '{joint.get('name')}' <limit> has no {a}; using 0 "
                             "(urdfdom needs it)")
    for msg in notes:
        warnings.warn(msg, URDFFixWarning, stacklevel=3)
    return notes


def refuse_entities(text: str, source: str) -> None:
    """Raise if ``text`` declares XML entities (XXE, entity bombs).

    With a ``<!DOCTYPE`` anywhere, any ``<!ENTITY`` is refused (a quoted ``<!--`` inside the
    declaration could hide one from a comment scan); without one, only an ``<!ENTITY``
    outside comments is."""
    if _ENTITY.search(text) and (_DOCTYPE.search(text) or _ENTITY.search(_outside_comments(text))):
        raise URDFError(f"URDF {source} declares XML entities (<!ENTITY …>); they are not allowed "
                        "in a robot description (expand them first)")


def _outside_comments(text: str) -> str:
    """``text`` without its ``<!-- … -->`` comments (one linear pass; an unterminated comment
    is kept)."""
    out, i = [], 0
    while (a := text.find("<!--", i)) >= 0 and (b := text.find("-->", a + 4)) >= 0:
        out.append(text[i:a])
        i = b + 3
    out.append(text[i:])
    return " ".join(out)


def _new_name(el: ET.Element, i: int, kind: str, seen: Collection[str], source: str) -> str:
    """The name of the ``i``-th (0-based) ``<link>`` or ``<joint>`` (``kind``): present and not
    among the names ``seen`` so far."""
    name = el.get("name")
    if not name or not name.strip():
        raise URDFError(f"{source}: {kind} {i + 1} has no name")
    if name in seen:
        raise URDFError(f"{source}: two {kind}s are named '{name}'; {kind} names must be distinct")
    return name


def check_urdf(root: ET.Element, source: str) -> None:
    """Validate a parsed ``<robot>`` element; :class:`URDFError` on the first problem."""
    if not (root.get("name") or "").strip():
        raise URDFError(f"{source}: the <robot> element has no name (urdfdom needs <robot name=\"…\">)")
    links: dict[str, ET.Element] = {}
    for i, link in enumerate(root.findall("link")):
        name = _new_name(link, i, "link", links, source)
        links[name] = link
        _check_link(link, f"{source}: link '{name}'")
    if not links:
        raise URDFError(f"{source}: the robot has no <link>")
    joints: set[str] = set()
    parent_of: dict[str, str] = {}
    children: dict[str, list[str]] = {n: [] for n in links}
    for i, joint in enumerate(root.findall("joint")):
        name = _new_name(joint, i, "joint", joints, source)
        joints.add(name)
        where = f"{source}: joint '{name}'"
        ends: dict[str, str] = {}
        for tag in ("parent", "child"):
            el = joint.find(tag)
            if el is None or not el.get("link"):
                raise URDFError(f"{where} lacks <{tag} link=\"…\"/>")
            if el.get("link") not in links:
                raise URDFError(f"{where}: {tag} link '{el.get('link')}' is not a <link> of the robot")
            ends[tag] = str(el.get("link"))
        if ends["parent"] == ends["child"]:
            raise URDFError(f"{where}: parent and child are the same link '{ends['child']}'")
        if ends["child"] in parent_of:
            raise URDFError(f"{source}: link '{ends['child']}' is the child of joints "
                            f"'{parent_of[ends['child']]}' and '{name}': closed kinematic loops are "
                            "not supported")
        parent_of[ends["child"]] = name
        children[ends["parent"]].append(ends["child"])
        _check_joint(joint, where)
    roots = [n for n in links if n not in parent_of]
    if len(roots) != 1:
        if not roots:
            raise URDFError(f"{source}: every link is the child of a joint (a closed loop): no root link")
        raise URDFError(f"{source}: {len(roots)} root links ({', '.join(roots[:5])}"
                        f"{', …' if len(roots) > 5 else ''}): every link but one must be the child "
                        "of a joint; connect them or remove the extra links")
    seen, stack = set(), [roots[0]]
    while stack:
        n = stack.pop()
        seen.add(n)
        stack += [c for c in children[n] if c not in seen]
    if len(seen) != len(links):
        lost = sorted(set(links) - seen)
        raise URDFError(f"{source}: links {', '.join(lost[:5])} form a closed loop not connected to "
                        f"the root '{roots[0]}'")


# ---------------------------------------------------------------------- pieces
def number(el: ET.Element, attr: str, where: str, default: float | None = None) -> float | None:
    """The attribute ``attr`` of ``el`` as a finite float (``default`` if absent)."""
    raw = el.get(attr)
    if raw is None:
        return default
    return _num(raw.strip(XML_SPACE), f"{where}: <{el.tag} {attr}=\"{_short(raw)}\">")


def vector(el: ET.Element, attr: str, where: str, n: int = 3) -> tuple[float, ...] | None:
    raw = el.get(attr)
    if raw is None:
        return None
    parts = [p for p in re.split(f"[{XML_SPACE}]+", raw.strip(XML_SPACE)) if p]
    label = f"{where}: <{el.tag} {attr}=\"{_short(raw)}\">"
    if len(parts) != n:
        raise URDFError(f"{label}: expected {n} numbers separated by spaces, got {len(parts)}")
    return tuple(_num(p, label) for p in parts)


def _num(s: str, label: str) -> float:
    if not _DECIMAL.match(s):
        bad = next((c for c in s if not c.isascii() or not c.isprintable()), None)
        shown = f"'{bad}', " if bad is not None and bad.isprintable() else ""
        kind = "non-ASCII" if bad is not None and bad.isprintable() else "unprintable"
        what = "" if bad is None else f" (the {kind} character {shown}U+{ord(bad):04X}; use the digits 0-9)"
        raise URDFError(f"{label}: '{_short(s)}' is not a number{what}")
    x = float(s)
    if not math.isfinite(x):
        raise URDFError(f"{label}: '{_short(s)}' is not finite")
    return x


def _bounded(values: float | tuple[float, ...] | None, bound: float, label: str, unit: str) -> None:
    if values is None:
        return
    for x in (values if isinstance(values, tuple) else (values,)):
        if abs(x) > bound:
            raise URDFError(f"{label}: {x:g} is outside the plausible range ±{bound:g} {unit}; "
                            "check the units")


def _short(s: str, n: int = 40) -> str:
    return s if len(s) <= n else s[:n] + "…"


def _origin(parent: ET.Element, where: str, bounded: bool = False) -> None:
    for o in parent.findall("origin"):
        xyz = vector(o, "xyz", where)
        vector(o, "rpy", where)
        if bounded:
            _bounded(xyz, MAX_LENGTH, f"{where}: <origin xyz=\"{_short(o.get('xyz') or '')}\">", "m")


def _check_link(link: ET.Element, where: str) -> None:
    inertials = link.findall("inertial")
    if len(inertials) > 1:
        raise URDFError(f"{where} has {len(inertials)} <inertial> elements; give one")
    for inertial in inertials:
        w = f"{where} <inertial>"
        _origin(inertial, w, bounded=True)
        mass = inertial.find("mass")
        if mass is None or mass.get("value") is None:
            raise URDFError(f"{w} lacks <mass value=\"…\"/> (kg)")
        m = number(mass, "value", w)
        if m is not None and m < 0:
            raise URDFError(f"{w}: <mass value=\"{mass.get('value')}\">: a mass must be ≥ 0 (kg)")
        _bounded(m, MAX_MASS, f"{w}: <mass value=\"{_short(mass.get('value') or '')}\">", "kg")
        inertia = inertial.find("inertia")
        if inertia is None:
            raise URDFError(f"{w} lacks <inertia ixx=… ixy=… ixz=… iyy=… iyz=… izz=…/> (kg·m²)")
        for a in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            if inertia.get(a) is None:
                raise URDFError(f"{w}: <inertia> lacks {a} (kg·m², all six are needed)")
            _bounded(number(inertia, a, w), MAX_INERTIA, f"{w}: <inertia {a}=\"{_short(inertia.get(a) or '')}\">",
                     "kg·m²")
    for tag in ("visual", "collision"):
        for el in link.findall(tag):
            w = f"{where} <{tag}>"
            _origin(el, w)
            geo = el.find("geometry")
            if geo is None:
                continue
            for g in geo:
                if g.tag == "box":
                    vector(g, "size", w)
                elif g.tag in ("cylinder", "capsule"):
                    number(g, "radius", w)
                    number(g, "length", w)
                elif g.tag == "sphere":
                    number(g, "radius", w)
                elif g.tag == "mesh":
                    vector(g, "scale", w)


def _check_joint(joint: ET.Element, where: str) -> None:
    jtype = joint.get("type")
    _origin(joint, where, bounded=True)
    axis = joint.find("axis")
    if axis is not None:
        v = vector(axis, "xyz", where)
        if v is not None and jtype in _MOVING and not any(v):
            raise URDFError(f"{where}: <axis xyz=\"{axis.get('xyz')}\">: the axis of a {jtype} joint "
                            "must not be the zero vector")
    for el in joint.findall("dynamics"):
        number(el, "damping", where)
        number(el, "friction", where)
    for el in joint.findall("safety_controller"):
        for a in ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"):
            number(el, a, where)
    for el in joint.findall("calibration"):
        for a in ("rising", "falling"):
            number(el, a, where)
    for el in joint.findall("mimic"):
        for a in ("multiplier", "offset"):
            number(el, a, where)
    lim = joint.find("limit")
    if lim is None:
        if jtype in ("revolute", "prismatic"):
            raise URDFError(f"{where} is {jtype} without <limit lower=… upper=… effort=… velocity=…/>; "
                            + ("give its range (rad), or make it continuous" if jtype == "revolute"
                               else "give its range (m)"))
        return
    lo = number(lim, "lower", where)
    hi = number(lim, "upper", where)
    for a in ("effort", "velocity"):
        if lim.get(a) is None and jtype in ("revolute", "prismatic"):
            raise URDFError(f"{where}: <limit> lacks {a} (urdfdom needs it; 0 is accepted)")
        number(lim, a, where)
    if jtype in ("revolute", "prismatic"):
        lo0, hi0 = (0.0 if lo is None else lo), (0.0 if hi is None else hi)
        if (lo0, hi0) == (0.0, 0.0):
            return  # urdfdom's "no limits"; see the module docstring
        if not lo0 < hi0:
            raise URDFError(f"{where}: <limit lower=\"{lim.get('lower', '0')}\" upper=\""
                            f"{lim.get('upper', '0')}\">: lower must be below upper"
                            + (" (rad; for a full turn make the joint continuous)" if jtype == "revolute"
                               else " (m)"))


# ---------------------------------------------------------------------- parsing
#: Bytes fed to the XML parser at a time: Ctrl-C and SIGTERM are handled between chunks.
CHUNK = 1 << 20


def parse_urdf_xml(text: str, source: str, force: bool = False) -> ET.Element:
    """Parse URDF text in chunks (so that a signal stops a long parse within a fraction of a
    second), counting the links and joints on the way: more than :data:`MAX_ELEMENTS` is
    refused (:class:`URDFError`, before any more work) unless ``force``.  ``ET.ParseError``
    for malformed XML."""
    parser: ET.XMLPullParser = ET.XMLPullParser(events=("start", "end"))
    root: ET.Element | None = None
    depth, count, fed = 0, 0, 0
    for chunk in _chunks(text):
        parser.feed(chunk)
        fed += len(chunk)
        for pair in parser.read_events():
            event, el = cast("tuple[str, ET.Element]", pair)
            if event == "start":
                depth += 1
                if root is None:
                    root = el
                elif depth == 2 and el.tag in ("link", "joint"):
                    count += 1
            else:
                depth -= 1
        if count > MAX_ELEMENTS and not force:
            raise URDFError(f"URDF {source} has more than {MAX_ELEMENTS:,} links and joints ({count:,} in "
                            f"its first {fed / len(text):.0%}); parsing and the dynamics grow quickly "
                            "with the size (minutes for 100,000): merge fixed links, or add --force")
    parser.close()
    for _ in parser.read_events():
        pass
    if root is None:
        raise ET.ParseError("no element found")
    return root


def _chunks(text: str) -> Iterator[str]:
    for i in range(0, len(text), CHUNK):
        yield text[i:i + CHUNK]


def normalized_axis(v: tuple[float, ...]) -> tuple[float, ...]:
    """``v / |v|`` computed without overflow or underflow, whatever the scale of ``v``."""
    s = max(abs(x) for x in v)
    if s == 0.0:
        return tuple(v)
    w = [x / s for x in v]
    n = math.sqrt(math.fsum(x * x for x in w))
    return tuple(x / n for x in w)
