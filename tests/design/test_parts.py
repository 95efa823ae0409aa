"""Catalogue parts for designed springs: choice, re-solve with the rates fixed, bill of
materials, joint loads, the realised springs file, bad input."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from linearity._util.errors import UserError
from linearity.design.parts import BOM_KEYS
from linearity.design.pipeline import optimize
from linearity.design.spec import loads_design
from linearity.model.springs import load_springs

DESIGN = Path(__file__).resolve().parents[2] / "studies" / "designs" / "planar_3r_catalogue.toml"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cat") / "o"
    return optimize(DESIGN, out=out, plots=False), out


def test_parts_chosen_and_design_resolved_with_their_rates(run):
    r, out = run
    rep = r.report
    assert [p["spring"] for p in rep["parts"]] == ["shoulder", "elbow"]
    for p, sp in zip(rep["parts"], rep["springs"]):
        ch = p["chosen"]
        assert abs(ch["effective_rate"] / p["rate_continuous"] - 1) <= 0.3
        assert sp["stiffness"] == pytest.approx(ch["effective_rate"], rel=1e-11)   # the re-solve's rate
        assert ch["effective_rate"] == pytest.approx(ch["count"] * ch["rate"] / ch["ratio"] ** 2, rel=1e-14)
        assert all(a["LE"] > 0 for a in p["alternatives"])
    assert rep["continuous"]["LE_after"] <= rep["LE_after"] * (1 + 1e-9)   # a part cannot beat the optimum


def test_bom_keys_and_numbers_reproduce_the_report(run):
    r, out = run
    rep = r.report
    springs = load_springs(out / "springs.toml")
    assert len(rep["bom"]) == len(springs) == 2
    rows = list(csv.DictReader((out / "bom.csv").open()))
    for e, s, row, p in zip(rep["bom"], springs, rows, rep["parts"]):
        assert set(BOM_KEYS) <= set(e) and list(e)[:len(BOM_KEYS)] == list(BOM_KEYS)
        assert s.mount == "pulley" and s.part == e["part"] == p["chosen"]["part"] == row["part"]
        assert (s.stiffness, s.count, s.ratio, s.initial_tension) == (e["rate"], e["count"], e["ratio"],
                                                                       e["initial_tension"])
        assert e["pulley"] == s.pulley.tolist() and e["hook"] == s.hook.tolist()
        assert float(row["rate"]) == e["rate"] and float(row["cable_length"]) == pytest.approx(e["cable_length"])
        # the cable preset nulls F0: spring length l0 + d/r − F0/k, so the pull is k_eff·d
        h = float(np.linalg.norm(s.hook - s.pulley))
        assert e["cable_length"] == pytest.approx(s.ratio * (h - s.free_length + s.initial_tension / s.stiffness))
        assert s.effective_free_length == pytest.approx(0.0, abs=1e-15)
        lo, hi = e["details"]["line_range"]
        assert e["details"]["slack_margin"] >= 0.005 - 1e-12
        assert s.ratio * hi / s.ratio * s.stiffness / s.ratio <= s.max_load * (1 + 1e-12)
        assert e["details"]["body_length_range"][1] <= h - s.pulley_radius + 1e-12
    assert rep["bom"][1]["body_link"] == 1 and rep["bom"][0]["body_link"] == 0


def test_springs_file_reloads_to_the_reported_LE_through_the_cli(run, capsys):
    from linearity.cli.main import main
    r, out = run
    urdf = next(out.glob("*.urdf"))
    assert main(["index", str(urdf), "--springs", str(out / "springs.toml"), "--region", "-1:1,-1:1,-1:1",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["springs_evaluation"]["exact"]
    assert d["LE"] == pytest.approx(r.report["LE_after"], rel=1e-9)


def test_joint_loads_against_the_shoulder_springs_pull(run):
    """Joint 1 carries the ground spring's pull k_eff·|P − A| (nothing else crosses it) at most
    over the region: its largest length is at the region's edge q1 = −1."""
    r, _ = run
    rep = r.report
    k = rep["parts"][0]["chosen"]["effective_rate"]
    P, A = np.array([0.0, 0.2]), 0.2 * np.array([math.cos(-1.0), math.sin(-1.0)])  # B_1 x-y → base x-z
    d_max = float(np.linalg.norm(A - P))
    j1 = rep["joint_loads"][0]
    assert j1["max_force"] == pytest.approx(k * d_max, rel=0.02) and j1["max_force"] <= k * d_max * (1 + 1e-9)


@pytest.mark.parametrize("edit, words", [
    ('count = [1, 4]\nhook = [0.0, 0.0, 0.9]', ('count = [0, 4]\nhook = [0.0, 0.0, 0.9]', "count")),
    ('hook = [0.0, 0.0, 0.9]', ('pulley_radius = 0\nhook = [0.0, 0.0, 0.9]', "pulley_radius")),
    ('hook = [0.0, 0.0, 0.9]           # the body on the ground: 0.7 m of mount line', ('', "place for the body")),
    ('hook = [0.0, 0.0, 0.9]', ('pulley_mass = -0.1\nhook = [0.0, 0.0, 0.9]', "pulley_mass")),
])
def test_bad_part_keys_are_one_line_errors(edit, words):
    text = DESIGN.read_text().replace(edit, words[0], 1)
    with pytest.raises(UserError, match=words[1]):
        loads_design(text)


def test_short_mount_line_and_no_fitting_part_name_the_spring(tmp_path):
    text = DESIGN.read_text().replace("hook = [0.0, 0.0, 0.9]", "hook = [0.0, 0.0, 0.21]", 1)
    with pytest.raises(UserError, match="shoulder.*mount line.*shortest part"):
        optimize(loads_design(text), plots=False)
    text = DESIGN.read_text().replace("stiffness = [0, 3000]\nat_from = [0.0, 0.0, 0.2]",
                                      "stiffness = 60000\nat_from = [0.0, 0.0, 0.2]", 1)
    with pytest.raises(UserError, match="shoulder.*no part.*nearest"):
        optimize(loads_design(text), plots=False)
    assert not (tmp_path / "o").exists()


def test_expected_LE_under_rate_tolerance_by_gauss_rule(run):
    """E[LE] over independent uniform ±10 % rate errors: a 3-point Gauss-Legendre rule per spring
    (exact for LE, quadratic in each rate) against the reported curvature formula."""
    import itertools
    r, _ = run
    res = r.result
    tol = r.report["part_tolerance"]["rate"]
    nodes, weights = np.polynomial.legendre.leggauss(3)
    sig = np.asarray(res.sigma_after, float)
    total = 0.0
    for (x1, w1), (x2, w2) in itertools.product(zip(nodes, weights), repeat=2):
        s = sig.copy()
        s[0:16] *= 1 + 0.1 * x1
        s[16:32] *= 1 + 0.1 * x2
        total += 0.25 * w1 * w2 * res.index_after.value(res.pi_after, s)
    assert tol["LE_expected"] == pytest.approx(total, rel=1e-10)
    lo, hi = r.report["part_tolerance"]["initial_tension"]
    assert lo["error_estimate"] > 0 and hi["LE"] > 0


def test_bad_catalogue_through_the_cli_is_one_line_exit_2_nothing_written(tmp_path, capsys):
    from linearity.cli.main import main
    (tmp_path / "cat.csv").write_text("part,rate\nX,1\n", encoding="utf-8")
    design = tmp_path / "d.toml"
    design.write_text(DESIGN.read_text().replace('catalogue = "builtin"', 'catalogue = "cat.csv"'), encoding="utf-8")
    assert main(["optimize", str(design), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "shoulder" in err[-1] and "missing column(s) free_length" in err[-1]
    assert not (tmp_path / "o").exists()


def test_report_html_has_the_bom_table(run):
    from linearity.present.view.design_report import report_html
    r, _ = run
    page = report_html(r.report, None, None)
    assert 'id="bom"' in page and r.report["bom"][0]["part"] in page and 'id="joint-loads"' in page


@pytest.mark.slow
def test_adjustable_design_gives_every_levels_bom_and_springs_file(tmp_path, capsys):
    """The shoulder spring's anchor on link 1 slides on a rail per payload level: each level's bom
    has its own anchor, and each level's springs file reloads to the level's LE (the pipeline
    checks it to 1e-9; here again through the CLI)."""
    from linearity.cli.main import main
    text = DESIGN.read_text().replace("at_to = [0.2, 0.0, 0.0]          # the anchor on link 1",
                                      'rail_to = [[0.15, 0.0, 0.0], [0.3, 0.0, 0.0]]\nadjust = "to"', 1)
    text = text.replace("[[springs]]", "[payload]\nmass = [0, 1]\nlevels = 3\n\n[[springs]]", 1)
    design = tmp_path / "adj.toml"
    design.write_text(text, encoding="utf-8")
    r = optimize(design, out=tmp_path / "o", plots=False)
    levels = r.report["payload"]["levels"]
    assert len(levels) == 3 and all(len(lv["bom"]) == 2 for lv in levels)
    anchors = [lv["bom"][0]["anchor"] for lv in levels]
    assert anchors[0] != anchors[-1]
    assert all(set(BOM_KEYS) <= set(lv["bom"][0]) for lv in levels)
    urdf = next((tmp_path / "o").glob("*.urdf"))
    for lv in levels:
        springs = load_springs(tmp_path / "o" / lv["springs"])
        assert springs[0].mount == "pulley" and springs[0].point.tolist() == lv["bom"][0]["anchor"]
        pl = r.report["payload"]
        payload = f"{lv['mass']!r}@{pl['link']}:{','.join(repr(float(v)) for v in pl['point'])}"
        assert main(["index", str(urdf), "--springs", str(tmp_path / "o" / lv["springs"]), "--payload", payload,
                     "--region=-1:1,-1:1,-1:1", "--json"]) == 0
        d = json.loads(capsys.readouterr().out)
        assert d["springs_evaluation"]["exact"] and d["LE"] == pytest.approx(lv["LE_after"], rel=1e-9)
    # the drawings show every level's anchor where it moved, with its bracket
    from linearity.model.collision import load_collision
    from linearity.present.drawings import design_drawings
    drawings = {dr.link: dr for dr in design_drawings(r.result, r.report)}
    tags = {p.tag: p for p in drawings[1].points}
    cm = load_collision(r.result.problem.robot)
    for k, lv in enumerate(levels[1:], start=2):
        a = np.asarray(lv["bom"][0]["anchor"], float)
        if np.linalg.norm(a - np.asarray(anchors[0], float)) > 1e-4:
            pt = tags[f"A1 L{k}"]
            assert pt.point.tolist() == a.tolist()
            from linearity.design.geometry import bracket_length
            assert pt.bracket == pytest.approx(bracket_length(cm.hulls[1], a), abs=1e-9)
    assert "A1 L3" in tags and "A1 L2" not in {p.tag for p in drawings[0].points}
    assert any("Lk" in n for n in drawings[1].notes)


def test_max_joint_load_is_a_constraint_of_both_stages(tmp_path):
    """200 N binds the continuous optimum (215 N without it): its cost is reported there, and
    the parts chosen for the limited rates keep it; at 50 N the nearest parts are stiffer than
    the limited rates and break it: softer fitting parts are taken instead, and said so."""
    r = optimize(loads_design(DESIGN.read_text() + "\n[constraints]\nmax_joint_load = 200\n"), plots=False)
    jl = r.report["joint_load_limit"]
    assert jl["continuous"]["active"] and jl["continuous"]["cost"] > 0
    assert all(j["max_force"] <= 200 * (1 + 1e-6) for j in jl["largest"] + r.report["joint_loads"])
    assert r.report["limits_check"]["all_hold"]
    r = optimize(loads_design(DESIGN.read_text() + "\n[constraints]\nmax_joint_load = 50\n"), plots=False)
    rep = r.report
    assert any(w.startswith("the nearest parts' rates broke max_joint_load; softer parts") for w in rep["warnings"])
    p = rep["parts"][0]
    assert p["chosen"]["effective_rate"] <= p["rate_continuous"] * (1 + 1e-12)
    assert all(j["max_force"] <= 50 * (1 + 1e-6) for j in rep["joint_loads"]) and rep["limits_check"]["all_hold"]
    with pytest.raises(UserError, match="max_joint_load"):
        loads_design(DESIGN.read_text() + "\n[constraints]\nmax_joint_load = -1\n")


def test_mounting_hardware_is_in_the_designed_arm(run):
    """The pulley blocks and brackets of the report are the design's fixed bodies: link 1 (the
    elbow spring's body link) gains exactly the part's body and the hardware on it, in its mass
    and first moment; what stands on the ground is listed but not added."""
    from linearity.design.geometry import bracket_length
    from linearity.design.hardware import bracket_mass, pulley_block_mass
    from linearity.model.collision import load_collision
    r, _ = run
    rep, res = r.report, r.result
    hw = rep["hardware"]
    assert {h["spring"] for h in hw} == {"shoulder", "elbow"}
    on1 = [h for h in hw if h["link"] == 1]
    assert [h["item"] for h in on1][:2] == ["pulley block", "block and tackle (1 sheave)"]
    assert on1[0]["mass"] == pytest.approx(pulley_block_mass(0.015))
    cm = load_collision(res.problem.robot)
    for h in hw:
        if h["length"] is not None:
            assert h["length"] == pytest.approx(bracket_length(cm.hulls[h["link"]], h["point"]), abs=1e-9)
            assert h["mass"] == pytest.approx(bracket_mass(h["length"], h["load"]))
    assert all(not h["on_arm"] for h in hw if h["spring"] == "shoulder")    # its pulley and hook on the ground
    elbow = rep["bom"][1]
    added = elbow["mass"] + sum(h["mass"] for h in on1)
    before, after = np.asarray(res.pi_before, float), np.asarray(res.pi_after, float)
    assert after[9] - before[9] == pytest.approx(added, rel=1e-9)             # link 1: π[0:10], M last
    first = elbow["mass"] * np.asarray(res.problem.spec.bodies[0].position[1]) + sum(
        h["mass"] * np.asarray(h["point"]) for h in on1)
    assert after[6:9] - before[6:9] == pytest.approx(first, abs=1e-9)        # MX, MY, MZ
    assert rep["added_mass_hardware"] == pytest.approx(sum(h["mass"] for h in on1))
    assert rep["added_mass"] == pytest.approx(rep["added_mass_parts_on_arm"] + rep["added_mass_hardware"])


def test_the_springs_file_carries_the_cable_as_cut_and_the_export_uses_it(run):
    """The wrap allowance is the design's (centred over its region, ±1 rad here), written to
    springs.toml, and MuJoCo's tendon is that cable: springlength = h + w0 + λ, not the value
    centred over the joint limits."""
    import dataclasses
    import xml.etree.ElementTree as ET

    from linearity.model.pulley import wrap_allowance
    from linearity.present.export.mjcf import mjcf_text
    r, out = run
    res = r.result
    robot = res.problem.robot
    springs = load_springs(out / "springs.toml")
    region = np.asarray(res.problem.index.region, float)
    limits = [(-np.pi, np.pi)] * 3
    for s in springs:
        bare = dataclasses.replace(s, wrap_allowance=None)
        assert s.wrap_allowance == pytest.approx(wrap_allowance(robot, bare, region), abs=1e-12)
        assert abs(s.wrap_allowance - wrap_allowance(robot, bare, limits)) > 1e-4   # the region matters
    built = robot.with_pi(res.pi_after)
    built.springs = springs
    xml = ET.fromstring(mjcf_text(built, check=False))
    for i, s in enumerate(springs):
        t = xml.find(f".//tendon/spatial[@name='spring{i + 1}']")
        rest = float(t.get("springlength").split()[1])
        h = float(np.linalg.norm(s.hook - s.pulley))
        assert rest == pytest.approx(h + s.wrap_allowance + max(s.effective_free_length, 0.0), abs=1e-9)


@pytest.mark.parametrize("value, words", [("inf", "wrap_allowance"), ("2.0", "±1 m"), ('"a"', "number")])
def test_a_bad_wrap_allowance_is_a_one_line_error(tmp_path, value, words):
    from linearity.model.springs import SpringError
    text = ("[[spring]]\nlink = 2\nfrom = 1\npoint_prev = [0.2, 0.05, 0]\npoint = [0.15, 0, 0]\nstiffness = 30\n"
            'mount = "pulley"\nhook = [-0.3, -0.45, 0]\n' f"wrap_allowance = {value}\n")
    p = tmp_path / "s.toml"
    p.write_text(text)
    with pytest.raises(SpringError, match=words):
        load_springs(p)
    p.write_text(text.replace('mount = "pulley"\nhook = [-0.3, -0.45, 0]\n', 'mount = "direct"\n')
                 .replace(value, "0.01"))
    with pytest.raises(SpringError, match="needs mount"):
        load_springs(p)
