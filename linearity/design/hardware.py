"""The mounting hardware of a catalogue spring behind a pulley: its pulley blocks and its three
brackets, sized for their loads, as masses on their links (docs/springs.md, "Mounting hardware").

A spring that can be built is more than its part:

* **Pulley blocks.**  The redirect pulley at P, and a block and tackle of ratio r adds r − 1
  sheaves.  ``pulley_mass`` (kg per block, in ``[[springs]]``) gives the real one; by default a
  block is estimated from the pulley radius ρ: an aluminium sheave of radius 1.2 ρ and width
  0.6 ρ, three times that for the side plates, axle and bearing, plus 20 g of fasteners (0.094 kg
  at ρ = 15 mm; small sailing blocks rated for 3 kN weigh less).  The redirect block sits at P,
  the tackle's at the body's centre.
* **Brackets.**  Each point off its link's surface (the pulley P, the hook H, the anchor A) is on
  a bracket: a cantilever of the point's distance to the link's collision surface (the bracket
  length of the geometry checks), loaded at its end by the largest force there (H: the spring's
  pull; P: twice the cable's tension, its two runs folded back; A: the cable's tension).  It is an
  aluminium 6061-T6 square tube, wall 1/10 of its side, sized so that the bending stress stays at
  half the yield stress (138 MPa), at least 20 mm wide.  Its mass is put at the point, its far end
  (the larger moment of the two ends).
* What sits on the ground (link 0) moves nothing: it is listed, and not added to the arm.

These masses enter the design (the re-solve with the parts' rates fixed carries them as fixed
bodies, as it does the parts' own bodies) and ``added_mass``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: aluminium 6061-T6: density (kg/m³) and the allowed bending stress (Pa): half its 276 MPa yield
ALUMINIUM_DENSITY = 2700.0
ALLOWED_STRESS = 138e6
#: square tube: wall / side, and the smallest side (m)
WALL_RATIO = 0.1
MIN_SIDE = 0.02
#: fasteners of a pulley block (kg)
BLOCK_FASTENERS = 0.02

#: how the hardware is modelled, in one line (report.json → hardware_model)
MODEL = ("pulley blocks: pulley_mass, or an aluminium sheave of radius 1.2 rho and width 0.6 rho times 3 "
         "plus 20 g each (redirect at P, a tackle's r - 1 at the body's centre); brackets: 6061-T6 square "
         "tube (wall side/10, >= 20 mm) from the link's surface to the point, bending stress <= 138 MPa "
         "under the largest force there, its mass at the point; on the ground: listed, not added")

_INNER = 1.0 - 2 * WALL_RATIO
#: section modulus and area of the square tube of side b, over b³ and b²
_Z_COEF = (1.0 - _INNER ** 4) / 6.0
_A_COEF = 1.0 - _INNER ** 2


def pulley_block_mass(radius: float) -> float:
    """Estimated mass (kg) of one pulley block of pulley radius ``radius`` (m)."""
    sheave = ALUMINIUM_DENSITY * math.pi * (1.2 * radius) ** 2 * (0.6 * radius)
    return 3.0 * sheave + BLOCK_FASTENERS


def bracket_side(length: float, force: float) -> float:
    """Side (m) of the square tube that holds ``force`` (N) at the end of a ``length`` (m)
    cantilever at :data:`ALLOWED_STRESS`, at least :data:`MIN_SIDE`."""
    moment = max(force, 0.0) * max(length, 0.0)
    return max(MIN_SIDE, (moment / (ALLOWED_STRESS * _Z_COEF)) ** (1.0 / 3.0))


def bracket_mass(length: float, force: float) -> float:
    """Mass (kg) of that bracket."""
    b = bracket_side(length, force)
    return ALUMINIUM_DENSITY * _A_COEF * b * b * max(length, 0.0)


@dataclass(frozen=True)
class Item:
    """One piece of mounting hardware: what it is, on which link (0: the ground), where (m,
    that link's frame), its mass (kg), and for a bracket its length (m), load (N) and side (m)."""

    spring: str
    what: str
    link: int
    point: tuple[float, float, float]
    mass: float
    length: float | None = None
    load: float | None = None
    side: float | None = None

    def to_dict(self) -> dict:
        return {"spring": self.spring, "item": self.what, "link": self.link, "point": list(self.point),
                "mass": self.mass, "length": self.length, "load": self.load, "side": self.side,
                "on_arm": self.link != 0}


def spring_hardware(name: str, *, body_link: int, anchor_link: int, pulley, hook, anchor, body_centre,
                    ratio: float, tension_max: float, pulley_radius: float, block_mass: float | None,
                    lengths: dict[str, float]) -> list[Item]:
    """The hardware of one spring: pulley blocks and brackets.  ``tension_max``: the cable's
    largest tension (N) over the region; ``lengths``: the bracket length (m) of ``"pulley"``,
    ``"hook"`` and ``"anchor"``; points in their link's frame."""
    block = pulley_block_mass(pulley_radius) if block_mass is None else float(block_mass)
    tackle = max(int(round(ratio)) - 1, 0)

    def pt(p) -> tuple[float, float, float]:
        v = np.asarray(p, float).reshape(3)
        return float(v[0]), float(v[1]), float(v[2])
    items = [Item(name, "pulley block", body_link, pt(pulley), block)]
    if tackle:
        items.append(Item(name, f"block and tackle ({tackle} sheave{'s' if tackle > 1 else ''})", body_link,
                          pt(body_centre), tackle * block))
    for what, link, p, force in (("pulley", body_link, pulley, 2.0 * tension_max),
                                 ("hook", body_link, hook, ratio * tension_max),
                                 ("anchor", anchor_link, anchor, tension_max)):
        L = float(lengths.get(what, 0.0))
        if L <= 0:
            continue
        items.append(Item(name, f"{what} bracket", link, pt(p), bracket_mass(L, force), L, force,
                          bracket_side(L, force)))
    return items
