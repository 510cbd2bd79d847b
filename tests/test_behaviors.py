"""Each behaviour against hand-computed values at and around the boundaries of its formula."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import make_world, percepts

from pushpull.behaviors import (
    AvoidObstacle,
    BindError,
    FollowShill,
    GoToGoal,
    Pursue,
    Repel,
    StayNear,
    Wander,
)
from pushpull.spec.parammodels import validate_params


def vec(cls, world, points, agents, **params):
    beh = cls(cls.Params(**params), world, agents)
    beh.reset(1)
    return beh(percepts(world, points))[0]


# --- Repel: (R - d) / R away from the other robot for d < R ---------------------------------
@pytest.mark.parametrize(
    ("d", "expected"),
    [(0.0, 0.0), (0.5, 0.75), (1.999, 0.0005), (2.0, 0.0), (2.001, 0.0), (5.0, 0.0)],
)
def test_repel_magnitude_around_its_sphere(d, expected):
    w = make_world({"mark": 2})
    v = vec(Repel, w, [(50, 50), (50 + d, 50)], slice(0, 1), sphere=2.0)
    # Pushed in -x, away from the robot on its right; at d = 0 the direction is undefined: 0.
    assert v[0] == pytest.approx([-expected, 0.0], abs=1e-9)


def test_repel_sums_over_robots_and_filters_roles():
    w = make_world({"mark": 3, "pusher": 1})
    pts = [(50, 50), (51, 50), (50, 51), (47, 50)]
    all_robots = vec(Repel, w, pts, slice(0, 1), sphere=4.0)
    assert all_robots[0] == pytest.approx([-0.75 + 0.25, -0.75])
    only_pusher = vec(Repel, w, pts, slice(0, 1), sphere=4.0, roles=["pusher"])
    assert only_pusher[0] == pytest.approx([0.25, 0.0])


def test_repel_ignores_robots_hidden_behind_an_obstacle():
    w = make_world({"mark": 2}, obstacles=[((51.0, 50.0), 0.3)])
    v = vec(Repel, w, [(50, 50), (52, 50)], slice(0, 1), sphere=4.0)
    assert v[0] == pytest.approx([0.0, 0.0])


def test_repel_unknown_role_is_a_bind_error():
    w = make_world({"mark": 2})
    with pytest.raises(BindError, match=r"no role 'pushr'"):
        Repel(Repel.Params(sphere=1.0, roles=["pushr"]), w, slice(0, 1))


# --- AvoidObstacle: inside for d <= r; (max - d)/(max - r) for r < d <= max; else 0 -----------
@pytest.mark.parametrize(
    ("d", "expected"),
    [
        (2.0, 1e6),  # inside the obstacle
        (3.5, 1e6),  # exactly at r = radius + margin
        (3.5001, 6 / 6 - 0.0001 / 6),
        (6.5, 0.5),
        (9.4999, 0.0001 / 6),
        (9.5, 0.0),  # exactly at max = r + sphere
        (9.6, 0.0),
    ],
)
def test_avoid_obstacle_measured_from_the_surface(d, expected):
    w = make_world({"mark": 1}, obstacles=[((50.0, 50.0), 3.0)])
    v = vec(AvoidObstacle, w, [(50 + d, 50)], slice(0, 1), sphere=6.0, margin=0.5)
    assert v[0] == pytest.approx([expected, 0.0], rel=1e-6, abs=1e-9)


def test_avoid_obstacle_measured_from_the_centre():
    w = make_world({"mark": 1}, obstacles=[((50.0, 50.0), 3.0)])
    # max = 6 from the centre, r = 3: at d = 4.5 the magnitude is (6 - 4.5) / 3 = 0.5.
    v = vec(AvoidObstacle, w, [(50, 54.5)], slice(0, 1), sphere=6.0, measured_from="center")
    assert v[0] == pytest.approx([0.0, 0.5])
    big = make_world({"mark": 1}, obstacles=[((50.0, 50.0), 10.0)])
    # A 6 m sphere from the centre of a 10 m obstacle never reaches outside it.
    out = vec(AvoidObstacle, big, [(50, 60.5)], slice(0, 1), sphere=6.0, measured_from="center")
    assert out[0] == pytest.approx([0.0, 0.0])


def test_avoid_obstacle_does_not_contribute_without_obstacles():
    w = make_world({"mark": 1})
    beh = AvoidObstacle(AvoidObstacle.Params(sphere=6.0), w, slice(0, 1))
    assert not beh.contributes()
    assert beh(percepts(w, [(50, 50)]))[0] == pytest.approx(np.zeros((1, 2)))


# --- StayNear: d / R_R toward the anchor for d <= R_R, else 0 ---------------------------------
@pytest.mark.parametrize(
    ("d", "expected"), [(0.0, 0.0), (5.0, 0.5), (9.999, 0.9999), (10.0, 1.0), (10.001, 0.0)]
)
def test_stay_near_magnitude(d, expected):
    w = make_world({"mark": 1})
    v = vec(StayNear, w, [(10 + d, 50)], slice(0, 1), anchors=["start"], radius=10.0)
    assert v[0] == pytest.approx([-expected, 0.0], abs=1e-9)


def test_stay_near_attracts_to_whichever_anchor_is_near():
    w = make_world({"mark": 2})
    v = vec(StayNear, w, [(10, 54), (85, 50)], slice(0, 2), radius=10.0)
    assert v[0] == pytest.approx([0.0, -0.4])
    assert v[1] == pytest.approx([0.5, 0.0])


# --- FollowShill: d / R_S toward the closest seen shill for d <= R_S, else 0 -----------------
@pytest.mark.parametrize(
    ("d", "expected"), [(0.0, 0.0), (4.0, 0.4), (9.999, 0.9999), (10.0, 1.0), (10.001, 0.0)]
)
def test_follow_shill_magnitude(d, expected):
    w = make_world({"mark": 1, "shill": 1})
    v = vec(FollowShill, w, [(50, 50), (50, 50 + d)], slice(0, 1), sphere=10.0)
    assert v[0] == pytest.approx([0.0, expected], abs=1e-9)


def test_follow_shill_picks_the_closest_seen_shill():
    w = make_world({"mark": 1, "shill": 2}, obstacles=[((50.0, 52.0), 0.5)])
    # The nearer shill (3 m up) is hidden by the obstacle; the one 6 m to the left is followed.
    v = vec(FollowShill, w, [(50, 50), (50, 53), (44, 50)], slice(0, 1), sphere=10.0)
    assert v[0] == pytest.approx([-0.6, 0.0])
    w2 = make_world({"mark": 1, "shill": 2})
    v2 = vec(FollowShill, w2, [(50, 50), (50, 53), (44, 50)], slice(0, 1), sphere=10.0)
    assert v2[0] == pytest.approx([0.0, 0.3])


def test_follow_shill_without_shills_is_zero():
    w = make_world({"mark": 2, "shill": 0})
    v = vec(FollowShill, w, [(50, 50), (55, 50)], slice(0, 2), sphere=10.0)
    assert v == pytest.approx(np.zeros((2, 2)))


# --- GoToGoal: unit vector toward the goal --------------------------------------------------
def test_go_to_goal_is_a_unit_vector_and_zero_at_the_centre():
    w = make_world({"shill": 2})
    v = vec(GoToGoal, w, [(90, 47), (90, 50)], slice(0, 2))
    assert v[0] == pytest.approx([0.0, 1.0])
    assert v[1] == pytest.approx([0.0, 0.0])


# --- Pursue: toward the point `distance` behind the centroid of seen marks -------------------
def test_pursue_heads_behind_the_centroid():
    w = make_world({"mark": 2, "pusher": 1})
    # Marks at (40, 48) and (40, 52): centroid (40, 50); the goal (90, 50) lies +x, so the point
    # 6 m behind is (34, 50). The pusher at (34, 58) heads straight down to it.
    v = vec(Pursue, w, [(40, 48), (40, 52), (34, 58)], slice(2, 3), distance=6.0, role="mark")
    assert v[0] == pytest.approx([0.0, -1.0])


def test_pursue_counts_only_marks_in_view_and_in_sight():
    w = make_world({"mark": 2, "pusher": 1}, obstacles=[((45.0, 50.0), 1.0)])
    pts = [(40, 50), (50, 50), (30, 50)]
    # The mark at (50, 50) is hidden by the obstacle: the centroid is (40, 50), target (34, 50).
    v = vec(Pursue, w, pts, slice(2, 3), distance=6.0)
    assert v[0] == pytest.approx([1.0, 0.0])
    # Out of view (15 m) nothing is pursued.
    far = vec(Pursue, w, [(40, 50), (41, 50), (10, 50)], slice(2, 3), distance=6.0, view=15.0)
    assert far[0] == pytest.approx([0.0, 0.0])
    # At d = view exactly the mark counts.
    edge = vec(Pursue, w, [(25, 50), (26, 50), (10, 50)], slice(2, 3), distance=6.0, view=15.0)
    assert edge[0] == pytest.approx([1.0, 0.0])


def test_pursue_can_ignore_marks_already_in_the_goal():
    w = make_world({"mark": 2, "pusher": 1})
    pts = [(60, 50), (88, 50), (50, 50)]
    v = vec(Pursue, w, pts, slice(2, 3), distance=6.0, ignore_in="goal")
    # Only the mark at (60, 50) counts: target (54, 50), straight along +x.
    assert v[0] == pytest.approx([1.0, 0.0])


# --- Wander: a random unit vector, held for `persistence` steps on average --------------------
def test_wander_is_a_unit_vector_from_the_noise_stream():
    w = make_world({"mark": 2})
    beh = Wander(Wander.Params(), w, slice(0, 2))
    beh.reset(1)
    noise = np.array([[[0.25, 0.9], [0.5, 0.1]]])
    v = beh(percepts(w, [(50, 50), (60, 50)], noise=noise))[0]
    assert v == pytest.approx(np.array([[0.0, 1.0], [-1.0, 0.0]]), abs=1e-12)


def test_wander_persistence_holds_the_direction():
    w = make_world({"mark": 1})
    beh = Wander(Wander.Params(persistence=4), w, slice(0, 1))
    beh.reset(1)
    pts = [(50, 50)]
    first = beh(percepts(w, pts, noise=np.array([[[0.25, 0.0]]])))[0, 0]
    # u2 = 0.5 >= 1/4: the direction is kept even though the angle draw changed.
    kept = beh(percepts(w, pts, noise=np.array([[[0.75, 0.5]]])))[0, 0]
    # u2 = 0.1 < 1/4: redrawn.
    fresh = beh(percepts(w, pts, noise=np.array([[[0.75, 0.1]]])))[0, 0]
    assert first == pytest.approx([0.0, 1.0], abs=1e-12)
    assert kept == pytest.approx([0.0, 1.0], abs=1e-12)
    assert fresh == pytest.approx([0.0, -1.0], abs=1e-12)


def test_params_forbid_unknown_fields_and_bad_ranges():
    from pydantic import ValidationError

    with pytest.raises(ValidationError):
        validate_params(Repel.Params, dict(sphere=2.0, shpere=3.0))
    with pytest.raises(ValidationError):
        validate_params(Repel.Params, dict(sphere=-1.0))
    with pytest.raises(ValidationError):
        validate_params(Wander.Params, dict(persistence=0.5))
