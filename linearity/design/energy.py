"""The energy a spring balancer stores, and the spring mass it takes (docs/springs.md, "Catalogue
parts": "Energy and mass").

A spring's wire stores ``F² / (2k)`` per part at pull ``F`` (torsion, linear elastic; the
initial tension is part of it), so a part holds at most ``U = F_max² / (2k)``, and a catalogue
holds at most ``e* = max U / m`` joules per kilogram.  Behind a pulley with the nulling preset
the parts of one spring store ``½ k_eff |P − A|²`` (``count`` parts, each at ``k |P − A| / ratio``).
Hence, for the lines of a design, a spring's parts weigh at least ``E_max / e*``, ``E_max`` its
energy at its longest line, ``e*`` the best of the parts that can carry its load (``max_load ≥
T_max · min(ratio) / max(count)``).

What balancing needs: the gravity and spring potentials of a balanced arm sum to a constant, so
the springs' energies swing by at least the gravity potential's swing ``ΔV`` over the region
(``Σ_s max E_s ≥ Σ_s swing E_s ≥ ΔV``): no set of springs from that catalogue that balances the
arm exactly at one payload weighs less than ``ΔV / e*``.  ``ΔV`` is the sampled range of
Pinocchio's potential over :func:`linearity.design.torques.torque_configurations` (a lower
estimate of the range: the floor stays a floor).
"""
from __future__ import annotations

import math

import numpy as np

from .torques import torque_configurations


def wire_energy(spring, line) -> np.ndarray:
    """The energy (J) in a spring's wire at line length ``line`` (m): ideal ``½ k (l − l0)²``; a
    real part ``count (F0 + k e)² / (2k)`` while stretched (``e ≥ 0``, :meth:`Spring.extension`),
    its coils closed below (``count F0² / (2k)``: the initial tension's share)."""
    line = np.asarray(line, float)
    if spring.mount is None:
        return 0.5 * spring.stiffness * (line - spring.free_length) ** 2
    e = np.maximum(spring.extension(line), 0.0)
    force = spring.initial_tension + spring.stiffness * e
    return spring.count * force ** 2 / (2.0 * spring.stiffness)


def part_capacity(part) -> float:
    """The most energy (J) one part's wire holds: ``F_max² / (2k)``."""
    return float(part.max_load) ** 2 / (2.0 * float(part.rate))


def best_density(parts, load: float = 0.0):
    """The part of ``parts`` with the most energy per kilogram (J/kg) among those with a mass
    and a largest load ≥ ``load`` (N), and that density; ``(None, nan)`` when none."""
    best, dens = None, math.nan
    for p in parts:
        if not p.mass or not p.max_load or p.max_load < load:
            continue
        d = part_capacity(p) / p.mass
        if best is None or d > dens:
            best, dens = p, d
    return best, dens


def potential_range(robot, pis: list[np.ndarray], region) -> list[float]:
    """The swing (J) of the gravity potential over ``region`` with each parameter vector of
    ``pis`` (report order): max − min of Pinocchio's potential energy over the sampled
    configurations (:func:`linearity.design.torques.torque_configurations`)."""
    from .._util.pin import pin
    Q = torque_configurations(np.asarray(region, float))
    out = []
    for pi in pis:
        r = robot.with_pi(pi)
        model = r.model
        data = model.createData()
        V = np.array([pin.computePotentialEnergy(model, data, q) for q in Q])
        out.append(float(V.max() - V.min()))
    return out


def spring_energy_rows(springs: list, boms: list[dict], catalogues: list[list], specs: list, choices: list
                       ) -> list[dict]:
    """Per chosen spring (its realised spring, bom entry, catalogue, ``[[springs]]`` spec and
    choice): its wire's energy at its shortest and longest line, the parts' capacity and use,
    their energy per kg, the catalogue's best for its load and the mass floor ``E_max / e*``
    (module docstring)."""
    rows = []
    for s, e, parts, sp, ch in zip(springs, boms, catalogues, specs, choices):
        lo, hi = e["details"]["line_range"]
        e_lo, e_hi = (float(wire_energy(s, x)) for x in (lo, hi))
        t_max = float(s.tension(hi))
        load = t_max * min(sp.ratio) / max(sp.count)        # what each part carries, at the least
        best, dens = best_density(parts, load)
        cap = s.count * part_capacity(ch.chosen.part)
        mass = float(ch.chosen.mass)
        rows.append({"spring": ch.name, "energy_max": e_hi, "energy_min": e_lo, "swing": e_hi - e_lo,
                     "capacity": cap, "capacity_used": e_hi / cap if cap > 0 else math.nan, "mass": mass,
                     "density": e_hi / mass if mass > 0 else math.nan, "tension_max": t_max,
                     "load_per_part_min": load, "best_part": None if best is None else best.part,
                     "best_density": dens, "mass_floor": e_hi / dens if dens > 0 else math.nan})
    return rows


def energy_report(res, springs: list, boms: list[dict], cats: list[list]) -> dict:
    """``report.json → energy`` of a design with catalogue parts (``cats``: each chosen spring's
    catalogue): the rows of :func:`spring_energy_rows`, their sums, the gravity potential's
    swing at every payload level (the design's parameters) and the floor ``ΔV / e*`` of an
    exact balance at each."""
    pr = res.problem
    choices = res.parts
    specs = [pr.springs[ch.index]["spec"] for ch in choices]
    rows = spring_energy_rows([springs[ch.index] for ch in choices], boms, cats, specs, choices)
    pl = pr.payload
    pi = np.asarray(res.pi_after, float)
    masses = pl["levels"] if pl else [0.0]
    pis = [pi if not m else pi + m * np.asarray(pl["direction"], float) for m in masses]
    swings = potential_range(pr.robot, pis, pr.index.region)
    _, dens = best_density([p for c in cats for p in c])
    return {"springs": rows, "energy_max": float(sum(r["energy_max"] for r in rows)),
            "swing": float(sum(r["swing"] for r in rows)),
            "parts_mass": float(sum(r["mass"] for r in rows)),
            "parts_mass_floor": float(sum(r["mass_floor"] for r in rows)),
            "gravity_swing": [{"mass": float(m), "swing": v, "mass_floor": v / dens if dens > 0 else math.nan}
                              for m, v in zip(masses, swings)],
            "catalogue_best_density": dens,
            "model": "wire energy F²/(2k) per part (torsion, the initial tension included); floors: energy / the "
                     "catalogue's best J/kg (parts_mass_floor: these lines; gravity_swing: an exact balance at "
                     "that payload); the potential's swing sampled over the static-torque configurations"}
