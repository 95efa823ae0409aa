"""The view's scene: forward kinematics equal to Pinocchio's, meshes from the URDF visuals or
capsules, bodies and mirror twins at the report's positions, springs between their points."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from linearity._util.pin import pin
from linearity.model.robot import load_robot
from linearity.model.springs import Spring
from linearity.present.view.meshes import decimate, sphere
from linearity.present.view.scene import build_scene


@pytest.mark.parametrize("name", ["panda", "ur5", "odtu_aselsan"])
def test_world_transforms_match_pinocchio(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = load_robot(name)
    sc = build_scene(r, meshes=False)
    data = r.model.createData()
    for q in np.random.default_rng(1).uniform(r.lower, r.upper, (4, r.n)):
        pin.forwardKinematics(r.model, data, q)
        T = sc.world(q)
        for j in range(1, r.n + 1):
            np.testing.assert_allclose(T[j], data.oMi[j].homogeneous, atol=1e-12)


def test_panda_uses_visual_meshes_within_budget():
    r = load_robot("panda")
    sc = build_scene(r, face_budget=5000)
    assert sc.mesh_source == "URDF visuals"
    faces = sum(len(m.F) for m in sc.meshes if m.group == "link")
    assert 1000 < faces <= 5600
    assert {m.frame for m in sc.meshes} >= set(range(8))   # base and every link


def test_capsules_without_visuals():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = build_scene(load_robot("odtu_aselsan"))
    assert sc.mesh_source == "capsules" and sc.meshes
    assert len([ln for ln in sc.lines if ln.group == "axis"]) == 3
    assert len([m for m in sc.markers if m.group == "com_after"]) == 3


def test_springs_are_lines_between_attachments():
    r = load_robot("ur5")
    r.springs = [Spring(2, [0.1, 0.0, 0.2], [0.3, 0.0, 0.1], 100.0)]
    sc = build_scene(r, meshes=False)
    (ln,) = [ln for ln in sc.lines if ln.group == "spring"]
    assert (ln.fa, ln.fb) == (int(r.model.parents[2]), 2)
    np.testing.assert_array_equal(ln.b, [0.3, 0.0, 0.1])


def test_decimate_bounds_faces_and_keeps_shape():
    V, F = sphere(1.0, 40)
    Vd, Fd = decimate(V, F, 300)
    assert len(Fd) <= 300 and len(Fd) > 50
    assert Fd.max() < len(Vd)
    r = np.linalg.norm(Vd, axis=1)
    assert r.max() <= 1.0 + 1e-12 and r.min() > 0.85   # cluster means stay near the sphere


def test_missing_mesh_falls_back_to_capsules_with_a_note(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text("""<robot name="arm"><link name="base"/>
<link name="l1"><inertial><mass value="1"/><origin xyz="0.2 0 0"/>
<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
<visual><geometry><mesh filename="meshes/nowhere.stl"/></geometry></visual></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>""")
    sc = build_scene(load_robot(str(urdf)))
    assert sc.mesh_source == "capsules"
    assert any("nowhere.stl" in n and "capsules" in n for n in sc.notes)


def test_designed_springs_are_capsules_and_collision_hulls_move_with_their_links():
    from linearity.model.collision import load_collision
    from linearity.present.view.html import scene_data
    r = load_robot("ur5")
    r.springs = [Spring(3, [0.0, 0.03, 0.1], [0.07, 0.0, 0.1], 900.0, from_link=1),
                 Spring(2, [0.0, 0.1, 0.0], [0.0, 0.0, 0.2], 50.0, from_link=1)]
    sheets = [{"from": 1, "to": 3, "point_from": [0.0, 0.03, 0.1], "point_to": [0.07, 0.0, 0.1], "radius": 0.012,
               "distances": []}]
    sc = build_scene(r, meshes=False, report={"spring_spec_sheets": sheets, "bodies": []})
    springs = [ln for ln in sc.lines if ln.group == "spring"]
    assert [ln.radius for ln in springs] == [0.012, 0.0]      # only the designed one has a radius
    hulls = [m for m in sc.meshes if m.group == "collision"]
    cm = load_collision(r)
    assert [m.frame for m in hulls] == list(range(r.n + 1))
    q = np.random.default_rng(2).uniform(r.lower, r.upper)
    T = sc.world(q)
    P = cm.placements(r, q)
    for m, h in zip(hulls, cm.hulls):     # drawn hull vertices = the collision hull at q
        np.testing.assert_allclose(m.V @ T[m.frame][:3, :3].T + T[m.frame][:3, 3],
                                   h.vertices @ P[h.link][0].T + P[h.link][1], atol=1e-12)
    data = scene_data(sc)
    assert [ln["radius"] for ln in data["lines"] if ln["group"] == "spring"] == [0.012, 0.0]
    assert not any(m.group == "collision" for m in build_scene(r, meshes=False, collision=False).meshes)
