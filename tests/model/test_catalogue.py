"""Spring catalogues: the built-in McMaster-Carr table, user CSVs, part mass, part choice."""
from __future__ import annotations

import pytest

from linearity.model.catalogue import (
    BUILTIN,
    CatalogueError,
    active_coils,
    candidate,
    choose_parts,
    parse_catalogue,
    read_catalogue,
    wire_mass,
)

HEADER = "part,rate,free_length,initial_tension,max_load,max_length,outer_diameter,wire_diameter"


def test_builtin_table_converts_and_matches_the_published_figures():
    parts = read_catalogue("builtin")
    assert len(parts) == 1284
    p = next(x for x in parts if x.part == "5108N001")     # first row, by hand from the published CSV
    assert (p.free_length, p.outer_diameter, p.wire_diameter, p.max_length) == (0.00635, 0.0016002, 0.0001778, 0.013716)
    assert (p.initial_tension, p.max_load, p.rate) == (0.1334466, 1.4234304, 175.126771653543)
    assert p.cost == pytest.approx(13.38 / 5)
    # the figures: the longest travel rated ≥ 300 N is 0.32 m (5108N92), ≥ 500 N 0.22 m
    for load, part, travel in ((300, "5108N92", 0.323342), (500, "5108N924", 0.219964)):
        best = max((x for x in parts if x.max_load >= load), key=lambda x: x.max_length - x.free_length)
        assert best.part == part and best.max_length - best.free_length == pytest.approx(travel)
    ratios = sorted(x.initial_tension / (x.rate * x.free_length) for x in parts)
    assert 0.09 <= ratios[len(ratios) // 2] <= 0.11 and ratios[-1] < 0.46
    assert (BUILTIN.parent / "LICENSE").read_text().startswith("MIT License")


def test_mass_from_the_wire_by_hand():
    """d = 4 mm, OD = 30 mm (D = 26 mm), k = 2000 N/m: n = 79.3e9·0.004⁴/(8·0.026³·2000) = 72.19
    coils; m = 7850·π·0.004²/4·π·0.026·(72.19 + 2) = 0.5978 kg."""
    assert active_coils(2000.0, 0.004, 0.030) == pytest.approx(72.19, abs=0.01)
    assert wire_mass(2000.0, 0.004, 0.030) == pytest.approx(0.5978, abs=5e-4)
    (p,) = parse_catalogue(HEADER + "\nX1,2000,0.3,40,400,0.6,0.030,0.004\n")
    assert p.mass == pytest.approx(0.5978, abs=5e-4) and "wire" in p.mass_from
    (q,) = parse_catalogue(HEADER + ",mass,cost\nX1,2000,0.3,40,400,0.6,0.030,0.004,0.61,12.5\n")
    assert q.mass == 0.61 and q.cost == 12.5 and q.mass_from == "catalogue"


@pytest.mark.parametrize("text, words", [
    ("part,rate\nX,1\n", "missing column(s) free_length"),
    (HEADER + "\nX1,0,0.3,40,400,0.6,0.030,0.004\n", "row 2, column rate"),
    (HEADER + "\nX1,abc,0.3,40,400,0.6,0.030,0.004\n", "not a number"),
    (HEADER + "\nX1,2000,0.3,40,400,0.2,0.030,0.004\n", "max_length"),
])
def test_bad_catalogue_is_one_line_naming_column_and_row(text, words):
    with pytest.raises(CatalogueError, match=words.replace("(", r"\(").replace(")", r"\)")):
        parse_catalogue(text)


def test_candidate_limits_and_choice():
    (p,) = parse_catalogue(HEADER + "\nX1,2000,0.3,40,400,0.6,0.030,0.004\n")
    c = candidate(p, 2, 1.0, 4000.0, 0.1, 0.15)
    assert c.rate == 4000.0 and c.load == pytest.approx(300.0) and c.extension == pytest.approx(0.13)
    assert c.body_length == pytest.approx(0.43) and c.breaks is None
    assert "load" in candidate(p, 1, 1.0, 2000.0, 0.1, 0.25).breaks
    assert "slack" in candidate(p, 1, 1.0, 2000.0, 0.02, 0.1).breaks
    assert "body" in candidate(p, 1, 1.0, 2000.0, 0.1, 0.15, room=0.3).breaks
    # a block and tackle: half the travel, a quarter of the rate per part
    c2 = candidate(p, 4, 2.0, 2000.0, 0.1, 0.4)
    assert c2.rate == 2000.0 and c2.extension == pytest.approx(0.18)
    parts = read_catalogue("builtin")
    fits, near = choose_parts(parts, 400.0, 0.1, 0.2, counts=(1, 4))
    assert fits and all(f.breaks is None and abs(f.rate_error) <= 0.25 for f in fits)
    assert abs(fits[0].rate_error) <= abs(fits[-1].rate_error)
    # the travel: 1.5 kN/m over 0.18 … 0.64 m has no part; the nearest names its limit
    fits, near = choose_parts(parts, 1500.0, 0.18, 0.64, counts=(1, 4))
    assert not fits and near is not None and near.breaks
    with pytest.raises(CatalogueError, match="count"):
        choose_parts([p], 1000.0, 0.1, 0.2, counts=(0, 2))
