"""Shortest paths round group discs and walls (``simcrowd.nav.detour``), the cost-to-go of
``mpc``; and ``mpc`` with it on a row of standing groups that the straight line runs into."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nav_world import Person, ToyWorld, drive

from simcrowd.nav.detour import path_lengths
from simcrowd.nav.policies import PolicyError, SamplingMPC

NONE = (np.zeros((0, 2)), np.zeros(0))


def geodesic_round_unit_disc(d: float) -> float:
    """Exact shortest path from (-d, 0) to (d, 0) round the unit disc at the origin."""
    tangent = math.sqrt(d * d - 1)
    return 2 * tangent + (math.pi - 2 * math.acos(1 / d))


def test_a_clear_line_is_the_straight_distance():
    pts = np.array([[0.0, 0.0], [1.0, 5.0]])
    got = path_lengths(pts, np.array([4.0, 0.0]), np.array([[2.0, -3.0]]), np.array([1.0]))
    assert got == pytest.approx(np.linalg.norm(pts - [4, 0], axis=1))
    assert path_lengths(pts, np.array([4.0, 0.0]), *NONE) == pytest.approx([4.0, math.hypot(3, 5)])


@pytest.mark.parametrize("d", [1.5, 3.0, 6.0])
def test_round_a_disc_is_within_a_few_percent_of_the_geodesic(d):
    # the octagon round the disc: its sides are tangents, its arc a little longer
    got = path_lengths(np.array([[-d, 0.0]]), np.array([d, 0.0]), np.zeros((1, 2)), np.ones(1))
    exact = geodesic_round_unit_disc(d)
    assert exact <= got[0] <= 1.04 * exact


def test_a_point_inside_a_disc_pays_its_way_out_and_deeper_pays_more():
    # On the far side of the disc from the goal: both leave it at (-1, 0), the deeper one
    # 0.4 m later, then go round it; never a short cut through it.
    goal = np.array([3.0, 0.0])
    got = path_lengths(np.array([[-0.9, 0.0], [-0.5, 0.0]]), goal, np.zeros((1, 2)), np.ones(1))
    assert got[1] - got[0] == pytest.approx(0.4)
    # out (0.1 m), then along the circle from (-1, 0) to the tangent point, then the tangent
    round_from_edge = (math.pi - math.acos(1 / 3)) + math.sqrt(8)
    assert 0.1 + round_from_edge <= got[0] <= 0.1 + 1.04 * round_from_edge


def test_a_disc_holding_the_goal_does_not_count():
    got = path_lengths(np.array([[-3.0, 0.0]]), np.zeros(2), np.zeros((1, 2)), np.ones(1))
    assert got == pytest.approx([3.0])


def test_a_gap_between_discs_is_taken_when_it_is_wide_enough_and_not_otherwise():
    centre = np.array([[4.0, 0.0], [4.0, 3.4], [4.0, -3.4]])
    start, goal = np.array([[0.0, 0.0]]), np.array([8.0, 0.0])
    through = path_lengths(start, goal, centre, np.full(3, 1.6))[0]  # 0.2 m gaps
    closed = path_lengths(start, goal, centre, np.full(3, 1.9))[0]  # they overlap
    assert 8.0 < through < 9.0  # slips past the middle disc through a gap
    assert closed > 13.0  # round the whole row (its ends at y = +-5.3)


def test_a_wall_across_the_way_is_gone_round_at_its_end():
    wall_a, wall_b = np.array([[2.0, -1.0]]), np.array([[2.0, 1.0]])
    got = path_lengths(np.zeros((1, 2)), np.array([4.0, 0.0]), *NONE, wall_a, wall_b, 0.5)[0]
    # via a corner 0.5 m beyond an end: (0, 0) -> (2.5, 1.5) -> (4, 0)
    assert got == pytest.approx(math.hypot(2.5, 1.5) + math.hypot(1.5, 1.5), rel=1e-6)
    along = path_lengths(np.zeros((1, 2)), np.array([4.0, 0.0]), *NONE, wall_b, wall_b + [0, 1])
    assert along == pytest.approx([4.0])  # a wall beside the way changes nothing


def trio(cx: float, cy: float, group: int) -> list[Person]:
    return [
        Person((cx + 0.7 * math.cos(a), cy + 0.7 * math.sin(a)), group=group) for a in (0, 2.1, 4.2)
    ]


def test_mpc_goes_round_a_row_of_standing_groups_where_the_depth_rule_stops():
    # Three standing trios across the way, 3.4 m apart: their group spaces leave no gap the
    # robot would take, so the way is round an end of the row.
    people = trio(4, 0, 0) + trio(4, 3.4, 1) + trio(4, -3.4, 2)
    path = drive(ToyWorld(robot=(0, 0), goal=(8, 0), people=people), SamplingMPC(seed=0), 120)
    depth = drive(
        ToyWorld(robot=(0, 0), goal=(8, 0), people=people),
        SamplingMPC(seed=0, cost_to_go="depth"),
        120,
    )
    assert path["reached"] and min(path["disc_gap"].values()) > 0.3
    assert len(path["actions"]) < 80  # about 13 m of way at 1 m/s
    assert not depth["reached"]  # it waits in front of the row until the time runs out


def test_mpc_refuses_an_unknown_cost_to_go():
    with pytest.raises(PolicyError, match="cost_to_go"):
        SamplingMPC(cost_to_go="astar")


@pytest.mark.parametrize("offset", [0.3, 0.5])
def test_mpc_keeps_a_berth_from_a_walker_and_half_a_margin_from_a_standing_person(offset):
    # A walker's predicted place grows less sure with look-ahead (``uncertainty``, 0.3 m/s);
    # with ``standing_margin=0`` a standing person's does not: the same person passed
    # standing or walking head-on.
    # With ``standing_margin=0.5`` a standing person keeps half a walker's margin. (The toy
    # world's people do not see the robot; the personal-space weight is the one for people
    # who do, so that the berth measured is the margin's.)
    def gap(vel, start, uncertainty=0.3, standing_margin=0.0):
        people = [Person(start, vel=vel)]
        world = ToyWorld(robot=(0, 0), goal=(8, 0), people=people)
        policy = SamplingMPC(
            seed=0,
            uncertainty=uncertainty,
            standing_margin=standing_margin,
            w_personal_unseen=None,
        )
        r = drive(world, policy, 80)
        assert r["reached"]
        return r["min_gap"]

    walking, walking_sure = gap((-1.0, 0), (6, offset)), gap((-1.0, 0), (6, offset), 0.0)
    standing, standing_sure = gap((0, 0), (4, offset)), gap((0, 0), (4, offset), 0.0)
    assert walking > walking_sure + 0.08
    assert standing == pytest.approx(standing_sure)
    half = gap((0, 0), (4, offset), standing_margin=0.5)
    assert half > standing_sure + 0.03


def test_the_walker_margin_is_off_where_people_see_the_robot():
    # People who see the robot step aside: the margin is for those who do not (the circle
    # crossings); from_env reads it from the environment, and so does a residual's base.
    from simcrowd.nav.env import GroupNavEnv
    from simcrowd.nav.learned import base_policy

    assert SamplingMPC.from_env(GroupNavEnv(scenario="corridor")).people_see_robot
    assert not SamplingMPC.from_env(GroupNavEnv(scenario="circle-crossing")).people_see_robot
    assert base_policy("mpc", "holonomic", 1.0, 1.0, 0.25, robot_visible=True).people_see_robot

    def gap(**kw):  # (the personal-space weight of people who see it, as in test above)
        world = ToyWorld(robot=(0, 0), goal=(8, 0), people=[Person((6, 0.3), vel=(-1.0, 0))])
        return drive(world, SamplingMPC(seed=0, w_personal_unseen=None, **kw), 80)["min_gap"]

    assert gap(people_see_robot=True) == pytest.approx(gap(uncertainty=0.0))
    assert gap() > gap(people_see_robot=True) + 0.08
