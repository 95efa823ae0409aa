"""Mounting hardware of catalogue springs (linearity.design.hardware): pulley blocks and brackets
sized for their loads, carried by the design as fixed masses."""
from __future__ import annotations

import math

import numpy as np
import pytest

from linearity.design import hardware as H


def test_pulley_block_estimate():
    # an aluminium sheave of radius 18 mm and width 9 mm, three times, plus 20 g
    sheave = 2700 * math.pi * 0.018 ** 2 * 0.009
    assert H.pulley_block_mass(0.015) == pytest.approx(3 * sheave + 0.02, rel=1e-12)
    assert 0.08 < H.pulley_block_mass(0.015) < 0.11


@pytest.mark.parametrize("length,force", [(0.48, 1000.0), (0.2, 2500.0), (0.05, 300.0)])
def test_bracket_holds_its_load_at_the_allowed_stress(length, force):
    """The tube's bending stress at its root, from its own section (I of a hollow square),
    is the allowed 138 MPa, unless the 20 mm floor makes it lower."""
    b = H.bracket_side(length, force)
    t = 0.1 * b
    inertia = (b ** 4 - (b - 2 * t) ** 4) / 12
    stress = force * length * (b / 2) / inertia
    if b > H.MIN_SIDE:
        assert stress == pytest.approx(138e6, rel=1e-9)
    else:
        assert stress < 138e6
    area = b * b - (b - 2 * t) ** 2
    assert H.bracket_mass(length, force) == pytest.approx(2700 * area * length, rel=1e-12)


def test_a_0_48_m_outrigger_under_1_kN_is_a_33_mm_tube():
    """The UR5 layout's fa hook bracket: 480 N·m at the root needs ~33 mm, ~0.5 kg of aluminium."""
    assert H.bracket_side(0.48, 1000.0) == pytest.approx(0.0328, abs=5e-4)
    assert 0.45 < H.bracket_mass(0.48, 1000.0) < 0.55


def test_spring_hardware_items():
    items = H.spring_hardware("s", body_link=2, anchor_link=0, pulley=[0, 0, 0.3], hook=[0, 0, 0.8],
                              anchor=[0.1, 0, 0], body_centre=[0, 0, 0.55], ratio=3.0, tension_max=200.0,
                              pulley_radius=0.015, block_mass=None,
                              lengths={"pulley": 0.05, "hook": 0.1, "anchor": 0.02})
    what = [i.what for i in items]
    assert what == ["pulley block", "block and tackle (2 sheaves)", "pulley bracket", "hook bracket",
                    "anchor bracket"]
    block = H.pulley_block_mass(0.015)
    assert items[1].mass == pytest.approx(2 * block) and items[1].point == (0.0, 0.0, 0.55)
    loads = {i.what: i.load for i in items[2:]}
    assert loads == {"pulley bracket": 400.0, "hook bracket": 600.0, "anchor bracket": 200.0}
    assert items[-1].link == 0 and not items[-1].to_dict()["on_arm"]
    given = H.spring_hardware("s", body_link=2, anchor_link=1, pulley=np.zeros(3), hook=np.ones(3),
                              anchor=np.zeros(3), body_centre=np.ones(3), ratio=1.0, tension_max=10.0,
                              pulley_radius=0.015, block_mass=0.25, lengths={"pulley": 0.0})
    assert [i.what for i in given] == ["pulley block"] and given[0].mass == 0.25
