"""The designed springs as built (docs/springs.md, "Catalogue parts"): each chosen catalogue
part behind its pulley, the other springs as designed.  Below :mod:`linearity.design.parts`, so
that the geometry checks and the torque figures read the built springs without importing the
part search."""
from __future__ import annotations


def realise_springs(res, level: int = 0) -> list:
    """The designed springs at ``level`` as built: a chosen part behind its pulley (the nulling
    cable preset, and the wrap allowance that centres the pulley's length error over the
    design's region: the cable as cut), the others as designed; cached on the result."""
    key, parts = f"_realised{level}", getattr(res, "parts", None)
    got = res.__dict__.get(key)
    if got is None or got[0] is not parts:      # the parts are set on the result after its solve
        got = res.__dict__[key] = (parts, _realise(res, level))
    return list(got[1])


def _realise(res, level: int) -> list:
    import dataclasses

    from ..model.pulley import wrap_allowance
    from ..model.springs import Spring
    out = list(res.spring_objects(level))
    for ch in getattr(res, "parts", None) or []:
        s = out[ch.index]
        sp = res.problem.springs[ch.index]["spec"]
        c = ch.chosen
        p = c.part
        out[ch.index] = Spring(s.link, s.point_prev, s.point, p.rate, p.free_length, s.from_link, p.initial_tension,
                               "pulley", c.count, c.ratio, sp.body, ch.hook, sp.pulley_radius, None, p.max_load,
                               p.max_length, p.outer_diameter, p.wire_diameter, c.mass, p.rate_tolerance,
                               p.tension_tolerance, p.part, None if sp.swivel else ch.axis, swivel=sp.swivel)
        w0 = wrap_allowance(res.problem.robot, out[ch.index], res.problem.index.region)
        out[ch.index] = dataclasses.replace(out[ch.index], wrap_allowance=w0)
    return out
