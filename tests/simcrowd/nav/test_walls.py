"""Walls in GroupNav-v0: the observation's ``walls`` rows, and policies that keep clear of them
(hand-made observations of ``tests/helpers/nav_world.py``)."""

from __future__ import annotations

import numpy as np
import pytest
from nav_world import Person, ToyWorld, clipped_walls, drive

from simcrowd.nav.env import GroupNavEnv, wall_features
from simcrowd.nav.policies import (
    GroupAwareSocialForce,
    SamplingMPC,
    SocialForce,
    StraightToGoal,
    parse_observation,
)

KINDS = ("holonomic", "unicycle")
#: A 3 m wall square across the straight line from (0, 0) to the goal (8, 0).
BARRIER = [((4.0, -1.5), (4.0, 1.5))]
#: A corridor 3 m wide along x: walls at y = -1.5 and y = +1.5.
CORRIDOR = [((-5.0, -1.5), (30.0, -1.5)), ((-5.0, 1.5), (30.0, 1.5))]


def test_wall_rows_match_a_plain_reference_and_are_sorted_clipped_and_masked():
    rng = np.random.default_rng(0)
    for _ in range(30):
        segs = [
            (tuple(rng.uniform(-9, 9, 2)), tuple(rng.uniform(-9, 9, 2)))
            for _ in range(int(rng.integers(0, 12)))
        ]
        robot, yaw = rng.uniform(-2, 2, 2), float(rng.uniform(-3, 3))
        a = np.array([s[0] for s in segs], float).reshape(-1, 2)
        b = np.array([s[1] for s in segs], float).reshape(-1, 2)
        rows, mask = wall_features(a, b, robot, yaw, 6, 5.0)
        ref_rows, ref_mask = clipped_walls(segs, robot, yaw, 6, 5.0)
        np.testing.assert_array_equal(mask, ref_mask)
        np.testing.assert_allclose(rows, ref_rows, atol=2e-3)
        real = rows[mask == 1]
        assert np.all(np.hypot(real[:, 0], real[:, 1]) <= 5.0 + 1e-4) and np.all(
            np.hypot(real[:, 2], real[:, 3]) <= 5.0 + 1e-4
        )
        assert np.all(rows[mask == 0] == 0)
        o = parse_observation(
            {**ToyWorld(robot=(0, 0), goal=(1, 0)).obs(), "walls": rows, "walls_mask": mask}
        )
        d = o.wall_closest()[1]
        assert np.all(np.diff(d) >= -1e-5)


def test_a_long_wall_is_its_chord_in_range_and_a_far_one_is_left_out():
    a, b = np.array([[-20.0, 2.0], [-20.0, 7.0]]), np.array([[20.0, 2.0], [20.0, 7.0]])
    rows, mask = wall_features(a, b, np.zeros(2), 0.0, 8, 5.0)
    assert mask.tolist() == [1] + [0] * 7
    half = np.sqrt(25 - 4)
    np.testing.assert_allclose(rows[0], [-half, 2.0, half, 2.0], atol=1e-5)
    rows, _ = wall_features(
        a, b, np.zeros(2), np.pi / 2, 8, 5.0
    )  # facing the wall: it is ahead, x = 2
    np.testing.assert_allclose(rows[0], [2.0, half, 2.0, -half], atol=1e-5)


def test_the_corridor_env_lists_both_walls_in_its_space():
    env = GroupNavEnv(scenario="nav-corridor", max_walls=2, wall_range=4.0)
    obs, _ = env.reset(seed=0)
    assert env.observation_space["walls"].shape == (2, 4) and obs["walls_mask"].tolist() == [1, 1]
    assert env.observation_space.contains(obs)
    o = parse_observation(obs)
    q, d = o.wall_closest()
    x, y = env._robot_xy()
    assert sorted(np.round(d, 4)) == pytest.approx(sorted([y, 5 - y]), abs=1e-3)


def test_the_bounds_are_listed_with_the_walls_once_each():
    # The corridor's walls lie on its bounds (y = 0 and y = 5): only its open ends (x = 0,
    # x = 24) are added. The robot starts at x 3-4, so the west end is within 4.5 m.
    env = GroupNavEnv(scenario="nav-corridor", wall_range=4.5)
    assert len(env._walls) == 2 and len(env._seen_walls) == 4
    obs, _ = env.reset(seed=0)
    x, y = env._robot_xy()
    d = np.sort(parse_observation(obs).wall_closest()[1])
    assert obs["walls_mask"].sum() == 3
    np.testing.assert_allclose(d, np.sort([y, 5 - y, x]), atol=1e-3)
    off = GroupNavEnv(scenario="nav-corridor", wall_range=4.5, bounds_in_walls=False)
    obs_off, _ = off.reset(seed=0)
    assert obs_off["walls_mask"].sum() == 2 and len(off._seen_walls) == 2
    # crossing has no walls: its four bounds edges are all it lists
    assert len(GroupNavEnv(scenario="crossing")._seen_walls) == 4


@pytest.mark.parametrize("kind", KINDS)
def test_straight_drives_into_a_wall_across_the_way(kind):
    r = drive(
        ToyWorld(robot=(0, 0), goal=(8, 0), walls=BARRIER, kind=kind), StraightToGoal(robot=kind)
    )
    assert r["min_wall"] < 0  # the floor is blind to walls


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("policy", [SocialForce, GroupAwareSocialForce, SamplingMPC])
def test_policies_go_round_a_wall_between_robot_and_goal(kind, policy):
    r = drive(
        ToyWorld(robot=(0, 0), goal=(8, 0), walls=BARRIER, kind=kind),
        policy(robot=kind, seed=0),
        steps=120,
    )
    assert r["reached"], r["path"][-1]
    assert r["min_wall"] > 0.0


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("policy", [SocialForce, GroupAwareSocialForce, SamplingMPC])
def test_policies_stay_off_the_walls_of_a_corridor_with_a_group_ahead(kind, policy):
    # A standing pair against the left wall and a person walking head-on near the right:
    # the pushes drive the robot toward the right wall (without walls in the observation the
    # group-aware robot would drive 0.6 m through it).
    people = [
        Person((4, 1.0), group=0),
        Person((4.6, 0.9), group=0),
        Person((9, -0.8), vel=(-0.8, 0)),
    ]
    w = ToyWorld(robot=(0, 0.0), goal=(14, 0), walls=CORRIDOR, people=people, kind=kind)
    r = drive(w, policy(robot=kind, seed=0), steps=120)
    assert r["min_wall"] > 0.0
    free = drive(
        ToyWorld(robot=(0, 0.0), goal=(14, 0), people=people, kind=kind),
        policy(robot=kind, seed=0),
        steps=120,
    )
    assert (
        min(
            CORRIDOR[1][0][1] - free["path"][:, 1].max(),
            free["path"][:, 1].min() - CORRIDOR[0][0][1],
        )
        - 0.3
        < r["min_wall"]
    )


def test_an_observation_without_walls_still_parses():
    o = ToyWorld(robot=(0, 0), goal=(8, 0)).obs()
    del o["walls"], o["walls_mask"]
    assert parse_observation(o).wall_a.shape == (0, 2)
