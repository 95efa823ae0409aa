"""Extension-spring catalogues (docs/springs.md, "Catalogue parts").

A part: rate k (N/m), free length l0 (m), initial tension F0 (N), largest load (N), largest
length (m), outer and wire diameter (m), mass (kg, given or from the wire), cost (per part),
rate and initial-tension tolerances.  Its largest extension is
``min(max_length − l0, (max_load − F0) / k)``.

The built-in catalogue is the McMaster-Carr extension-spring table of
``jay-j/virtual-counterweight`` (``springs_english.csv``, 1,284 parts, MIT licence: its notice is
``data/mcmaster/LICENSE``), shipped as published and converted when read
(:func:`convert_virtual_counterweight`): it is in SI already (m, N, N/m); its columns map as
``length_natural → free_length``, ``od → outer_diameter``, ``wire_dia → wire_diameter``,
``length_max → max_length``, ``load_min → initial_tension`` (the catalogue's least load, the
load at which the coils open), ``load_max → max_load``, ``stiffness → rate``,
``part_number → part``, ``pkg_cost / pkg_qty → cost`` (USD per part).  It lists no mass: the
mass comes from the wire (:func:`wire_mass`).

A user's catalogue (CSV, one part a row, SI) has the columns ``part, rate, free_length,
initial_tension, max_load, max_length, outer_diameter, wire_diameter`` and optionally ``mass``,
``cost``, ``rate_tolerance``, ``tension_tolerance``; a missing column, a non-number or a
non-positive rate is a one-line error naming the column and the row.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

from .._util.errors import UserError

#: shear modulus of spring steel (music wire, ASTM A228), Pa
SHEAR_MODULUS = 79.3e9
#: density of steel, kg/m³
STEEL_DENSITY = 7850.0
#: the built-in table (published by jay-j/virtual-counterweight, commit 84645dd)
BUILTIN = Path(__file__).parent / "data" / "mcmaster" / "springs_english.csv"

COLUMNS = ("part", "rate", "free_length", "initial_tension", "max_load", "max_length", "outer_diameter",
           "wire_diameter")
OPTIONAL = ("mass", "cost", "rate_tolerance", "tension_tolerance")


class CatalogueError(UserError):
    """A spring catalogue cannot be read."""


@dataclass(frozen=True)
class Part:
    """One extension spring of a catalogue (SI units; ``mass`` and ``cost`` per part)."""

    part: str
    rate: float
    free_length: float
    initial_tension: float
    max_load: float
    max_length: float
    outer_diameter: float
    wire_diameter: float
    mass: float
    cost: float | None = None
    rate_tolerance: float = 0.1
    tension_tolerance: float = 0.2
    mass_from: str = "catalogue"

    @property
    def max_extension(self) -> float:
        """Largest extension (m): the length limit or the load limit, whichever comes first."""
        return max(0.0, min(self.max_length - self.free_length,
                            (self.max_load - self.initial_tension) / self.rate))


def active_coils(rate: float, wire: float, outer: float, shear_modulus: float = SHEAR_MODULUS) -> float:
    """Active coils ``n`` from ``k = G d⁴ / (8 D³ n)`` (D = outer − wire, the mean diameter)."""
    D = outer - wire
    return shear_modulus * wire ** 4 / (8.0 * D ** 3 * rate)


def wire_mass(rate: float, wire: float, outer: float, density: float = STEEL_DENSITY,
              shear_modulus: float = SHEAR_MODULUS) -> float:
    """Mass (kg) of an extension spring from its wire: the active coils (:func:`active_coils`)
    and one more coil's length of wire for each of its two hooks, ``ρ (π d²/4) π D (n + 2)``."""
    D = outer - wire
    n = active_coils(rate, wire, outer, shear_modulus)
    return density * math.pi * wire * wire / 4.0 * math.pi * D * (n + 2.0)


def convert_virtual_counterweight(text: str, where: str = "springs_english.csv") -> list[Part]:
    """The parts of ``jay-j/virtual-counterweight``'s ``springs_english.csv`` (module docstring)."""
    need = ("length_natural", "od", "wire_dia", "length_max", "load_min", "load_max", "stiffness",
            "pkg_qty", "part_number", "pkg_cost")
    rows = _rows(text, need, where)
    out = []
    for i, r in rows:
        num = {k: _pos(r, k, i, where, allow_zero=k in ("load_min", "pkg_cost")) for k in need if k != "part_number"}
        out.append(Part(r["part_number"].strip(), num["stiffness"], num["length_natural"], num["load_min"],
                        num["load_max"], num["length_max"], num["od"], num["wire_dia"],
                        wire_mass(num["stiffness"], num["wire_dia"], num["od"]), num["pkg_cost"] / num["pkg_qty"],
                        mass_from="wire (k = G d⁴ / (8 D³ n), G = 79.3 GPa, ρ = 7850 kg/m³, n + 2 coils)"))
    return out


def read_catalogue(source: str | Path) -> list[Part]:
    """``"builtin"`` (the McMaster-Carr table) or the path of a CSV in the documented columns."""
    if str(source) == "builtin":
        return convert_virtual_counterweight(BUILTIN.read_text(encoding="utf-8"), "built-in catalogue")
    from .._util.reading import read_input_text
    path = Path(source).expanduser()
    try:
        text = read_input_text(path, "spring catalogue")
    except UserError as e:
        raise CatalogueError(str(e)) from None
    return parse_catalogue(text, str(path))


def parse_catalogue(text: str, where: str = "catalogue") -> list[Part]:
    """Parts from CSV text in the documented columns (module docstring)."""
    rows = _rows(text, COLUMNS, where)
    out = []
    for i, r in rows:
        v = {k: _pos(r, k, i, where, allow_zero=k == "initial_tension") for k in COLUMNS if k != "part"}
        if v["outer_diameter"] <= v["wire_diameter"]:
            raise CatalogueError(f"{where}: row {i}: outer_diameter {v['outer_diameter']:g} m must exceed "
                                 f"wire_diameter {v['wire_diameter']:g} m")
        if v["max_length"] <= v["free_length"]:
            raise CatalogueError(f"{where}: row {i}: max_length {v['max_length']:g} m must exceed free_length "
                                 f"{v['free_length']:g} m")
        extra = {k: _pos(r, k, i, where, allow_zero=True) for k in OPTIONAL if (r.get(k) or "").strip()}
        mass_from = "catalogue"
        if "mass" not in extra:
            extra["mass"] = wire_mass(v["rate"], v["wire_diameter"], v["outer_diameter"])
            mass_from = "wire (k = G d⁴ / (8 D³ n))"
        out.append(Part(r["part"].strip(), v["rate"], v["free_length"], v["initial_tension"], v["max_load"],
                        v["max_length"], v["outer_diameter"], v["wire_diameter"], mass_from=mass_from, **extra))
    if not out:
        raise CatalogueError(f"{where}: no parts (one part a row under the header)")
    return out


def _rows(text: str, need, where: str) -> list[tuple[int, dict]]:
    reader = csv.DictReader(io.StringIO(text))
    header = [h.strip() for h in (reader.fieldnames or [])]
    missing = [c for c in need if c not in header]
    if missing:
        raise CatalogueError(f"{where}: missing column(s) {', '.join(missing)}; a catalogue needs "
                             + ", ".join(need))
    reader.fieldnames = header
    return [(i + 2, r) for i, r in enumerate(reader)]     # row numbers as in a spreadsheet (header = 1)


def _pos(r: dict, k: str, i: int, where: str, allow_zero: bool = False) -> float:
    raw = (r.get(k) or "").strip()
    try:
        v = float(raw)
    except ValueError:
        raise CatalogueError(f"{where}: row {i}, column {k}: {raw!r} is not a number") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        need = "≥ 0" if allow_zero else "> 0"
        raise CatalogueError(f"{where}: row {i}, column {k}: {raw} must be finite and {need}")
    return v


@dataclass(frozen=True)
class Candidate:
    """A part and a count for a pulley-mounted spring whose line ``|P − A|`` runs over
    ``[d_min, d_max]`` (m): effective rate, the largest per-part load and extension, the
    stretched body length, the slack margin, and the first limit it breaks (None: it fits)."""

    part: Part
    count: int
    ratio: float
    rate: float
    rate_error: float
    load: float
    extension: float
    body_length: float
    slack_margin: float
    breaks: str | None

    @property
    def mass(self) -> float:
        return self.count * self.part.mass

    @property
    def cost(self) -> float | None:
        return None if self.part.cost is None else self.count * self.part.cost


def candidate(part: Part, count: int, ratio: float, rate_target: float, d_min: float, d_max: float,
              room: float | None = None, margin: float = 0.005) -> Candidate:
    """One part × ``count`` behind a pulley of block-and-tackle ``ratio`` with the nulling cable
    preset (pull ``count k / ratio² · d``); ``room``: the straight run (m) from the hook towards
    the pulley the stretched body may take (None: not checked); ``margin``: the slack margin
    (m) the shortest line keeps beyond ``ratio F0 / k``."""
    k = part.rate
    rate = count * k / ratio ** 2
    load = k * d_max / ratio                         # per part: F0 + k e = k d / ratio
    ext = d_max / ratio - part.initial_tension / k
    body = part.free_length + ext
    slack = d_min - ratio * part.initial_tension / k
    breaks = None
    if slack < margin:
        breaks = (f"the shortest line {d_min:.3g} m leaves {slack * 1e3:.3g} mm before it goes slack "
                  f"(ratio·F0/k = {ratio * part.initial_tension / k:.3g} m; {margin * 1e3:.3g} mm needed)")
    elif load > part.max_load:
        breaks = f"largest load {load:.4g} N > {part.max_load:.4g} N"
    elif ext > part.max_extension:
        breaks = f"largest extension {ext:.3g} m > {part.max_extension:.3g} m"
    elif room is not None and body > room:
        breaks = f"stretched body {body:.3g} m > the {room:.3g} m of mount line"
    return Candidate(part, count, ratio, rate, rate / rate_target - 1.0 if rate_target > 0 else math.inf,
                     load, ext, body, slack, breaks)


def choose_parts(parts: list[Part], rate_target: float, d_min: float, d_max: float, counts=(1, 4),
                 ratios=(1.0,), room: float | None = None, margin: float = 0.005, rate_window: float = 0.25,
                 label: str = "spring") -> tuple[list[Candidate], Candidate | None]:
    """The parts that fit, nearest ``rate_target`` (N/m) first, within ``rate_window``
    (relative) of it, and the nearest part by rate that does not fit (None if all do)."""
    lo, hi = int(counts[0]), int(counts[1])
    if lo < 1 or hi < lo:
        raise CatalogueError(f"{label}: count = [{lo}, {hi}] must be a range of integers ≥ 1")
    fits: list[Candidate] = []
    near: list[Candidate] = []
    for p in parts:
        for c in range(lo, hi + 1):
            for r in ratios:
                if abs(c * p.rate / r ** 2 / rate_target - 1.0) > rate_window:
                    continue
                cand = candidate(p, c, r, rate_target, d_min, d_max, room, margin)
                (fits if cand.breaks is None else near).append(cand)
    fits.sort(key=lambda c: (abs(c.rate_error), c.mass))
    near.sort(key=lambda c: abs(c.rate_error))
    return fits, (near[0] if near else None)
