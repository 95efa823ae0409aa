"""The energy a spring balancer stores (linearity.design.energy): the wire's energy is the
potential of the pull (finite differences against the springs' generalized force), the
nulling preset stores ½ k_eff d², the gravity potential's swing against an independent sum
over the links' centres of mass, and the floors stay below the parts chosen."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from linearity.design.energy import best_density, part_capacity, potential_range, wire_energy
from linearity.design.pipeline import optimize
from linearity.design.realised import realise_springs
from linearity.design.torques import torque_configurations
from linearity.model.catalogue import read_catalogue
from linearity.model.springs import spring_force, spring_lengths

DESIGN = Path(__file__).resolve().parents[2] / "studies" / "designs" / "planar_3r_catalogue.toml"


@pytest.fixture(scope="module")
def run():
    return optimize(DESIGN, out=None, plots=False)


def _parts(res):
    return [s for s in realise_springs(res) if s.mount == "pulley"]


def test_wire_energy_is_the_potential_of_the_pull(run):
    """d/dq Σ E_wire(l(q)) = the springs' generalized force (central differences, 50 random
    configurations where every part is stretched), and E_wire − Spring.energy = count F0²/(2k)."""
    res = run.result
    robot = res.problem.robot
    springs = _parts(res)
    assert springs
    lo, hi = np.asarray(res.problem.index.region, float).T
    h = 1e-6
    for q in np.random.default_rng(5).uniform(lo, hi, size=(50, len(lo))):
        if np.any(spring_lengths(robot, springs, q) <= [s.slack_length + 1e-4 for s in springs]):
            continue
        def total(x):
            return sum(float(wire_energy(s, l)) for s, l in zip(springs, spring_lengths(robot, springs, x)))
        fd = np.array([(total(q + h * e) - total(q - h * e)) / (2 * h) for e in np.eye(len(q))])
        g = spring_force(robot, springs, q)
        assert np.allclose(fd, g, rtol=1e-5, atol=1e-5 * max(1.0, float(np.abs(g).max())))
    for s in springs:
        l = s.slack_length + 0.05
        extra = s.count * s.initial_tension ** 2 / (2 * s.stiffness)
        assert float(wire_energy(s, l)) - float(s.energy(l)) == pytest.approx(extra, rel=1e-9)


def test_the_nulling_preset_stores_half_k_eff_d_squared(run):
    for s in _parts(run.result):
        for d in (s.slack_length + 0.01, s.slack_length + 0.2):
            assert float(wire_energy(s, d)) == pytest.approx(0.5 * s.effective_rate * d * d, rel=1e-9)


def test_gravity_potential_swing_against_the_links_centres_of_mass():
    """potential_range against Σ m g·c over the same configurations (Pinocchio's placements, the
    centres of mass by hand): UR5 with 2.5 kg at the flange."""
    import pinocchio as pin

    from linearity.model.robot import load_robot
    robot = load_robot("ur5")
    region = np.array([[-math.pi, math.pi], [-math.pi, 0.0], [-2.0, 2.0]] + [[-math.pi, math.pi]] * 3)
    from linearity.model.params import report_vector
    pi = np.array(robot.pi, float)
    pi[50:60] += report_vector(2.5, np.zeros(3), np.zeros((3, 3)))     # 2.5 kg at link 6's origin
    got = potential_range(robot, [pi], region)[0]
    model = robot.model
    data = model.createData()
    g = np.asarray(model.gravity.linear)
    V = []
    for q in torque_configurations(region):
        pin.forwardKinematics(model, data, q)
        v = -sum(Y.mass * g @ data.oMi[k].act(Y.lever) for k, Y in enumerate(model.inertias) if k)
        V.append(v - 2.5 * g @ data.oMi[6].translation)
    assert got == pytest.approx(max(V) - min(V), rel=1e-9)
    assert 100.0 < got < 120.0                 # 109 J over a plain 20,000-point sample


def test_catalogue_capacity_implies_a_shear_stress_music_wire_takes():
    """U/m = τ² n / (4 G ρ (n + 2)) for a coil of n active turns: the builtin catalogue's best
    energy per kg implies τ ≤ 1.2 GPa (music wire's torsional strength is about half its
    1.6–2.4 GPa tensile strength), and every part's capacity is its F_max²/(2k)."""
    parts = read_catalogue("builtin")
    best, dens = best_density(parts)
    tau = math.sqrt(4 * 79.3e9 * 7850.0 * dens)
    assert 5e8 < tau < 1.2e9
    none, nan = best_density(parts, load=1e9)          # no part carries a meganewton
    assert none is None and math.isnan(nan)
    p = parts[0]
    assert part_capacity(p) == pytest.approx(p.max_load ** 2 / (2 * p.rate))


def test_the_floors_stay_below_the_parts_chosen(run):
    en = run.report["energy"]
    assert en["springs"] and en["parts_mass_floor"] <= en["parts_mass"] + 1e-12
    for r in en["springs"]:
        assert 0 < r["energy_min"] <= r["energy_max"] <= r["capacity"] * (1 + 1e-9)   # no part overloaded
        assert r["mass_floor"] <= r["mass"] + 1e-12 and r["best_density"] >= r["density"] - 1e-9
    floor = min(g["mass_floor"] for g in en["gravity_swing"])
    assert floor <= en["parts_mass_floor"] + 1e-12 or en["swing"] < min(g["swing"] for g in en["gravity_swing"])


def test_the_energy_table_is_in_the_text_and_the_html(run, tmp_path):
    from linearity.present.design_text import ENERGY_HEADERS, energy_rows, report_text
    en = run.report["energy"]
    text = report_text(run.report)
    assert "energy: the springs store up to" in text and "mass floor (kg)" in text
    rows = energy_rows(en)
    assert len(rows) == len(en["springs"]) and len(rows[0]) == len(ENERGY_HEADERS)
    assert rows[0][2] == pytest.approx(en["springs"][0]["energy_max"], rel=5e-3)     # three figures
    out = optimize(DESIGN, out=tmp_path / "run", plots=False, html=True)
    html = Path(out.files["html"]).read_text(encoding="utf-8")
    assert 'id="energy"' in html and "Energy and spring mass" in html
