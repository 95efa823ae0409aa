"""The speed-ups of the catalogue design (issue 29) change no result: each fast path against
the slow one it replaces."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from linearity.model.robot import load_robot


@pytest.fixture(scope="module")
def ur5():
    from linearity.model.collision import load_collision
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("ur5")
        return robot, load_collision(robot)


def test_pulley_summary_error_equals_the_per_configuration_forces():
    from linearity.model.pulley import pulley_force, pulley_summary, region_samples
    from linearity.model.springs import Spring, spring_force
    planar = load_robot("planar_3r")
    s = Spring(link=2, point_prev=[0.0, 0.1, 0.0], point=[0.2, 0.0, 0.0], stiffness=800.0, free_length=0.1,
               initial_tension=20.0, mount="pulley", hook=[-0.5, 0.1, 0.0], pulley_radius=0.015, ratio=2.0)
    region = np.array([[-1, 1], [-2.0, -0.3], [-1, 1]])
    summ = pulley_summary(planar, s, region)
    loop = np.max([np.abs(pulley_force(planar, s, q, summ["wrap_allowance"]) - spring_force(planar, [s.ideal()], q))
                   for q in region_samples(planar, region)], axis=0)
    np.testing.assert_allclose(summ["generalized_force_error"], loop, rtol=1e-12, atol=1e-12)
    assert max(loop) > 0


def test_spring_features_of_many_springs_are_the_single_ones_bit_for_bit(ur5):
    from linearity.model.springs import spring_features, spring_features_many
    robot, _ = ur5
    Q = np.random.default_rng(3).uniform(-3, 3, (40, robot.n))
    pairs = [(1, 2), (1, 3), (2, 3), (0, 2)]
    many = spring_features_many(robot, pairs, Q)
    for (i, j), S in zip(pairs, many):
        assert np.array_equal(S, np.array([spring_features(robot, i, j, q) for q in Q]))


def test_long_segment_beside_a_link_bound_is_valid_and_useful(ur5):
    """Long springs passing a link at any angle: the bound stays below coal's distance, never
    below the faces' bound, and where the ends straddle the face planes it still bounds."""
    from linearity.model.collision import segment_distance, segment_lower_bound
    robot, cm = ur5
    rng = np.random.default_rng(5)
    h = cm.hulls[2]                                         # the upper arm, 0.43 m long
    c = h.vertices.mean(axis=0)
    u = rng.normal(size=(400, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    side = np.cross(u, rng.normal(size=(400, 3)))
    side /= np.linalg.norm(side, axis=1)[:, None]
    mid = c + rng.uniform(0.1, 0.3, 400)[:, None] * side
    A, D = mid - 0.4 * u, mid + 0.4 * u                     # base = the link's frame (identity poses)
    R, t = np.tile(np.eye(3), (400, 1, 1)), np.zeros((400, 3))
    lb = segment_lower_bound(h, R, t, A, D, 0.01)
    exact = np.array([segment_distance(h, (np.eye(3), np.zeros(3)), a, d, 0.01)[0] for a, d in zip(A, D)])
    faces = np.max(np.minimum(A @ h.A.T + h.b, D @ h.A.T + h.b), axis=1) - 0.01
    assert np.all(lb <= exact + 1e-9) and np.all(lb >= faces)
    assert np.sum(lb > faces + 1e-3) >= 40                  # 146 of 400 here


def test_region_checks_are_kept_by_their_inputs(ur5, monkeypatch):
    """The same search again (as in the re-solve with catalogue rates) is not recomputed; the
    result handed out is a copy; another clearance is searched anew."""
    from dataclasses import replace

    import linearity.design.geometry as G
    robot, cm = ur5
    cm.__dict__.pop("_checks", None)
    sp = _spec()
    region = np.array([[-np.pi, np.pi], [-np.pi, 0.0], [-2.0, 2.0], [-np.pi, np.pi], [-np.pi, np.pi], [-np.pi, np.pi]])
    a, d = [0.0, -0.078, 0.14], [0.0, -0.087, 0.3]
    first = G.spring_check(robot, cm, sp, 1, 3, a, d, region, points=256)
    calls = []
    monkeypatch.setattr(G, "_spring_check", lambda *x, **k: calls.append(1) or {})
    again = G.spring_check(robot, cm, sp, 1, 3, a, d, region, points=256)
    assert again == first and not calls
    again["links"].clear()
    assert G.spring_check(robot, cm, sp, 1, 3, a, d, region, points=256) == first
    G.spring_check(robot, cm, replace(sp, clearance=0.01), 1, 3, a, d, region, points=256)
    assert calls == [1]


def _spec():
    from linearity.design.spec import loads_design
    text = """model = "ur5"
[[springs]]
name = "s"
from = 1
to = 3
stiffness = [0, 5000]
at_from = [0.0, -0.078, 0.14]
at_to = [0.0, -0.087, 0.3]
max_offset = 0.095
clearance = 0.005
radius = 0.01
"""
    return loads_design(text).springs[0]
