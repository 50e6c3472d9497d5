"""Group spaces, cut-throughs, reward terms and episode metrics, by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simcrowd.nav.groupspace import (
    GroupSpace,
    convex_hull,
    group_spaces,
    nearby_group_spaces,
    segments_intersect,
)
from simcrowd.nav.metrics import EpisodeRecorder, people_slowdown
from simcrowd.nav.rewards import REWARD_TERMS, RewardConfig, reward_terms


def test_a_walking_pair_is_a_capsule():
    g = GroupSpace.of(
        0, np.array([[0.0, -0.4], [0.0, 0.4]]), np.array([0.2, 0.25]), standing=False, margin=0.3
    )
    assert g.inflate == pytest.approx(0.55)
    assert g.contains(np.array([[0.5, 0.0], [0.0, 0.9], [0.6, 0.0], [0.0, 1.0]])).tolist() == [
        True,
        True,
        False,
        False,
    ]
    assert g.distance(np.array([[1.55, 0.4]]))[0] == pytest.approx(1.0)


def test_walking_triangle_hull_and_inside():
    pts = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 2.0], [1.0, 0.5]])
    assert len(convex_hull(pts)) == 3
    g = GroupSpace.of(1, pts, np.full(4, 0.2), standing=False, margin=0.3)
    assert g.contains(np.array([[1.0, 1.0]]))[0]
    assert g.distance(np.array([[1.0, -1.5]]))[0] == pytest.approx(1.0)


def test_standing_group_is_the_o_space_disc():
    ang = np.linspace(0, 2 * np.pi, 4, endpoint=False)
    pts = 0.8 * np.stack([np.cos(ang), np.sin(ang)], 1) + [5.0, 5.0]
    g = GroupSpace.of(2, pts, np.full(4, 0.2), standing=True)
    assert g.radius == pytest.approx(0.8)
    assert g.contains(np.array([[5.0, 5.7], [5.0, 5.9]])).tolist() == [True, False]


def test_a_fast_crossing_between_two_steps_is_caught_by_the_segment_test():
    g = GroupSpace.of(0, np.array([[0.0, -0.4], [0.0, 0.4]]), np.full(2, 0.2), standing=False)
    a, b = np.array([-2.0, 0.0]), np.array([2.0, 0.0])
    assert not g.contains(np.stack([a, b])).any()  # per-step inside tests miss it
    assert g.crosses_members(a, b) and g.segment_meets(a, b) and g.cut_through(a, b)
    # passing beside the pair: no cut-through
    assert not g.cut_through(np.array([-2.0, 2.0]), np.array([2.0, 2.0]))
    # grazing the capsule's end without passing between members: meets the space only
    c, d = np.array([-2.0, 0.8]), np.array([2.0, 0.8])
    assert not g.crosses_members(c, d) and g.segment_meets(c, d)


def test_segments_intersect_and_cull():
    assert segments_intersect(
        np.array([0.0, 0.0]), np.array([1.0, 1.0]), np.array([0.0, 1.0]), np.array([1.0, 0.0])
    )
    assert not segments_intersect(
        np.array([0.0, 0.0]), np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([1.0, 1.0])
    )
    pos = np.array([[0.0, -0.4], [0.0, 0.4], [10.0, 0.0], [10.0, 0.6], [5.0, 5.0]])
    rad, grp = np.full(5, 0.2), np.array([0, 0, 1, 1, -1])
    stand = np.zeros(5, bool)
    assert [g.label for g in group_spaces(pos, rad, grp, stand)] == [0, 1]
    assert [
        g.label
        for g in nearby_group_spaces(pos, rad, grp, stand, np.array([-2.0, 0]), np.array([-0.5, 0]))
    ] == [0]


def test_reward_terms_by_hand():
    cfg = RewardConfig()
    t = reward_terms(
        cfg,
        dt=0.25,
        collision=False,
        success=False,
        timeout=False,
        d_min=0.1,
        intrusions=1,
        new_cut_throughs=1,
        goal_before=5.0,
        goal_after=4.75,
    )
    assert tuple(t) == REWARD_TERMS
    assert t["discomfort"] == pytest.approx((0.1 - 0.2) * 0.5 * 0.25)
    assert (
        t["intrusion"] == pytest.approx(-0.25 * 0.25)
        and t["cut_through"] == -0.25
        and t["progress"] == 0.0
    )
    t = reward_terms(
        cfg,
        dt=0.25,
        collision=True,
        success=True,
        timeout=False,
        d_min=-0.1,
        intrusions=0,
        new_cut_throughs=0,
        goal_before=1.0,
        goal_after=1.0,
    )
    assert t["collision"] == -0.25 and t["goal"] == 0.0 and t["discomfort"] == 0.0
    t = reward_terms(
        RewardConfig(progress=2.0, timeout=-0.5),
        dt=0.25,
        collision=False,
        success=False,
        timeout=True,
        d_min=1.0,
        intrusions=0,
        new_cut_throughs=0,
        goal_before=2.0,
        goal_after=1.5,
    )
    assert t["progress"] == pytest.approx(1.0) and t["timeout"] == -0.5


def test_metrics_of_a_scripted_episode():
    rec = EpisodeRecorder((0.0, 0.0), (3.0, 0.0), dt=0.5)
    for k in range(6):  # 0.5 m per step along x, at 1 m/s
        rec.add_step(
            moved=0.5,
            velocity=(1.0, 0.0),
            heading=0.0,
            d_min=0.1 if k == 2 else 1.0,
            intruding=k in (3, 4),
            new_cut_throughs=int(k == 3),
            slowdown=(0.5, 1) if k == 1 else (0.0, 0),
        )
    rec.finish(True, False, False)
    m = rec.metrics()
    assert m["success"] and not m["collision"] and m["time_to_goal"] == 3.0
    assert m["path_length"] == pytest.approx(3.0) and m["path_ratio"] == pytest.approx(1.0)
    assert m["min_distance"] == pytest.approx(0.1) and m["discomfort_rate"] == pytest.approx(1 / 6)
    assert m["intrusion_rate"] == pytest.approx(2 / 6) and m["cut_throughs"] == 1
    # from rest to 1 m/s: a = 2 m/s^2 in the first step, then 0 -> jerk -4 then 0
    assert m["jerk"] == pytest.approx((4.0 + 0 + 0 + 0 + 0) / 5)
    assert m["angular_jerk"] == 0.0 and m["people_slowdown"] == pytest.approx(0.5)


def test_people_slowdown():
    s, n = people_slowdown(
        np.zeros(2),
        np.array([[1.0, 0], [5.0, 0], [0.5, 0]]),
        np.array([[0.5, 0], [0, 0], [1.5, 0]]),
        np.array([1.0, 1.0, 1.0]),
        np.array([True, True, True]),
        near=3.0,
    )
    assert n == 2 and s == pytest.approx(0.5)
    assert math.isnan(EpisodeRecorder((0, 0), (1, 0), 0.25).metrics()["people_slowdown"])
