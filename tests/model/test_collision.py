"""Collision hulls and distances (:mod:`linearity.model.collision`): the face bound that screens
coal calls is a lower bound on coal's signed distance, and the capsule frame is a rotation."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from linearity.model.collision import _rotation_z_to, load_collision, segment_distance, segment_lower_bound
from linearity.model.robot import load_robot


@pytest.fixture(scope="module")
def ur5():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("ur5")
        return robot, load_collision(robot)


def test_face_bound_is_below_coal_distance(ur5):
    """At 400 random configurations and segments (some crossing the links): the bound never
    exceeds coal's signed distance (capsule of radius 0.01), and it is tight somewhere."""
    robot, cm = ur5
    rng = np.random.default_rng(11)
    Q = rng.uniform(-3, 3, (400, robot.n))
    P = [cm.placements(robot, q) for q in Q]
    A = rng.uniform(-0.6, 0.6, (400, 3))
    D = A + rng.uniform(-0.3, 0.3, (400, 3))
    D[:50] = A[:50]                                   # points too
    for g, h in enumerate(cm.hulls):
        R = np.array([p[g][0] for p in P])
        t = np.array([p[g][1] for p in P])
        lb = segment_lower_bound(h, R, t, A, D, 0.01)
        exact = np.array([segment_distance(h, p[g], a, d, 0.01)[0] for p, a, d in zip(P, A, D)])
        assert np.all(lb <= exact + 1e-9), (g, float(np.max(lb - exact)))
        assert np.min(exact - lb) < 1e-3               # not vacuous: close where a face is nearest


def test_capsule_frame_is_a_rotation_onto_the_segment():
    rng = np.random.default_rng(2)
    for v in [*rng.normal(size=(50, 3)), np.array([1.0, 0, 0]), np.array([0, 0, -2.0])]:
        R = _rotation_z_to(v)
        np.testing.assert_allclose(R.T @ R, np.eye(3), rtol=0, atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
        assert R[:, 2] == pytest.approx(v / np.linalg.norm(v), abs=1e-12)


def test_segment_segment_distance_is_exact():
    """The closed-form segment distance against coal (two capsules of radius 0) on 2,000 random
    pairs, points, parallel and crossing segments included; the parameters give points that
    are that far apart."""
    import coal

    from linearity.model.collision import segment_segment
    rng = np.random.default_rng(5)
    n = 2000
    P0, Q0 = rng.uniform(-1, 1, (n, 3)), rng.uniform(-1, 1, (n, 3))
    P1, Q1 = P0 + rng.uniform(-0.6, 0.6, (n, 3)), Q0 + rng.uniform(-0.6, 0.6, (n, 3))
    P1[:100] = P0[:100]                                       # a point
    Q1[50:150] = Q0[50:150]
    Q1[200:300] = Q0[200:300] + 0.7 * (P1[200:300] - P0[200:300])   # parallel
    Q0[300:400] = 0.5 * (P0[300:400] + P1[300:400])                 # crossing at P's middle
    d, s, t = segment_segment(P0, P1, Q0, Q1)
    assert np.all((s >= 0) & (s <= 1) & (t >= 0) & (t <= 1))
    gap = (P0 + s[:, None] * (P1 - P0)) - (Q0 + t[:, None] * (Q1 - Q0))
    np.testing.assert_allclose(np.linalg.norm(gap, axis=1), d, rtol=0, atol=1e-12)
    assert np.all(d[300:400] < 1e-12)                          # crossing
    for k in range(n):
        shapes = []
        for A, B in ((P0[k], P1[k]), (Q0[k], Q1[k])):
            L = np.linalg.norm(B - A)
            if L < 1e-12:
                shapes.append((coal.Sphere(0.0), coal.Transform3s(np.eye(3), A)))
            else:
                shapes.append((coal.Capsule(0.0, L), coal.Transform3s(_rotation_z_to(B - A), 0.5 * (A + B))))
        ref = coal.distance(*shapes[0], *shapes[1], coal.DistanceRequest(), coal.DistanceResult())
        assert d[k] == pytest.approx(max(ref, 0.0), abs=1e-6), k


def test_bracket_length_is_the_distance_to_the_mesh_surface(ur5):
    """``surface_distance`` (the bracket length) against trimesh on UR5's collision meshes loaded
    from their files: at points around each link, outside the solid the distance to the
    nearest triangle equals trimesh's; inside (trimesh's ``contains``, where the mesh is
    watertight) it is 0; and it is never below the distance to the hull."""
    from pathlib import Path

    import pinocchio as pin
    import trimesh

    from linearity.model.collision import offset_distance, surface_distance
    robot, cm = ur5
    gm = pin.buildGeomFromUrdf(robot.model, robot.source, pin.GeometryType.COLLISION,
                               package_dirs=[str(p) for p in Path(robot.source).resolve().parents])
    rng = np.random.default_rng(8)
    pocket = 0
    for g in gm.geometryObjects:
        if not Path(g.meshPath).is_file():       # a primitive: its surface is its hull
            continue
        mesh = trimesh.load(g.meshPath, force="mesh")
        mesh.apply_scale(np.asarray(g.meshScale, float))
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = g.placement.rotation, g.placement.translation
        mesh.apply_transform(T)
        h = cm.hulls[g.parentJoint]
        lo, hi = h.vertices.min(0) - 0.06, h.vertices.max(0) + 0.06
        P = rng.uniform(lo, hi, (150, 3))
        ref = trimesh.proximity.closest_point(mesh, P)[1]
        inside = mesh.contains(P) if mesh.is_watertight else np.zeros(len(P), bool)
        for p, r, ins in zip(P, ref, inside):
            d = surface_distance(h, p)
            assert d >= offset_distance(h, p) - 1e-6      # coal GJK tolerance on the hull
            if ins:
                assert d == 0.0
            elif mesh.is_watertight or offset_distance(h, p) > 0:
                assert d == pytest.approx(r, abs=1e-9)
                pocket += int(d > offset_distance(h, p) + 1e-3)
    assert pocket > 0         # not vacuous: the mesh is farther than its hull somewhere
